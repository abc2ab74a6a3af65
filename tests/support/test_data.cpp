#include "tests/support/test_data.hpp"

#include <gtest/gtest.h>

#include <fstream>

namespace needle::test {

std::string data_path(const std::string& file_name) {
  return std::string(NEEDLE_TEST_DATA_DIR) + "/" + file_name;
}

nlohmann::json load_json(const std::string& file_name) {
  std::ifstream in(data_path(file_name));
  if (!in) {
    ADD_FAILURE() << "cannot open test data " << data_path(file_name);
    return nullptr;
  }
  nlohmann::json parsed = nlohmann::json::parse(in, nullptr, false);
  if (parsed.is_discarded()) {
    ADD_FAILURE() << "malformed JSON in " << data_path(file_name);
    return nullptr;
  }
  return parsed;
}

Eigen::VectorXd to_vector(const nlohmann::json& array) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(array.size()));
  for (std::size_t i = 0; i < array.size(); ++i)
    v(static_cast<Eigen::Index>(i)) = array[i].get<double>();
  return v;
}

Eigen::MatrixXd to_matrix(const nlohmann::json& rows) {
  const auto n_rows = static_cast<Eigen::Index>(rows.size());
  const auto n_cols = n_rows == 0 ? Eigen::Index{0} : static_cast<Eigen::Index>(rows[0].size());
  Eigen::MatrixXd m(n_rows, n_cols);
  for (Eigen::Index r = 0; r < n_rows; ++r)
    for (Eigen::Index c = 0; c < n_cols; ++c)
      m(r, c) = rows[static_cast<std::size_t>(r)][static_cast<std::size_t>(c)].get<double>();
  return m;
}

}  // namespace needle::test
