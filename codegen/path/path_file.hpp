#pragma once
// The files of the planner: the intervention it reads and the path it writes.
//
// Both are JSON. The path file is a codegen/param_file document (format "needle-path",
// version 1, CRC-32 over the canonical payload), so a truncated or edited file is rejected.
// Rotations are stored as unit quaternions (w, x, y, z), joint data in rad, rad/s, rad/s^2.
#include <nlohmann/json.hpp>
#include <string>

#include "codegen/path/intervention.hpp"
#include "codegen/path/path_planner.hpp"

namespace needle::path {

inline constexpr const char* kPathFileFormat = "needle-path";
inline constexpr int kPathFileVersion = 1;
inline constexpr int kInterventionFileVersion = 1;

struct InterventionFile {
  Intervention intervention;
  PlannerMargins margins;
};

// Parses an intervention (see codegen/path/default_intervention.json for every field).
// Returns false with `error` naming the field on a missing/ill-typed/invalid entry.
bool parse_intervention(const nlohmann::json& document, InterventionFile& out, std::string& error);
bool read_intervention_file(const std::string& file_name, InterventionFile& out,
                            std::string& error);

nlohmann::json path_to_json(const PlannedPath& path, const PlannerMargins& margins);
bool write_path_file(const std::string& file_name, const PlannedPath& path,
                     const PlannerMargins& margins, std::string& error);

// Reads, checks format, version and CRC, and re-validates the samples (limits, margins,
// singular values) with validate_path before handing the path out.
bool path_from_json(const nlohmann::json& document, PlannedPath& path, PlannerMargins& margins,
                    std::string& error);
bool read_path_file(const std::string& file_name, PlannedPath& path, PlannerMargins& margins,
                    std::string& error);

}  // namespace needle::path
