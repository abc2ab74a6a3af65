#pragma once
// Access to the reference data in tests/data (copied from ../shared/oracles; each file's
// README entry names the independent tool that made it).
#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace needle::test {

// Absolute path of a file in tests/data.
std::string data_path(const std::string& file_name);

// Parses a JSON file of tests/data; fails the calling test (ADD_FAILURE) and returns null on error.
nlohmann::json load_json(const std::string& file_name);

// JSON array of numbers -> vector; JSON array of arrays -> row-major matrix.
Eigen::VectorXd to_vector(const nlohmann::json& array);
Eigen::MatrixXd to_matrix(const nlohmann::json& rows);

}  // namespace needle::test
