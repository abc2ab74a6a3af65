#include "sim_host/runner/truth_log.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

namespace needle::runner {

void write_truth_log(const std::string& dir, const sim::TargetTrackerSource& source, double end_s,
                     const std::string& scenario, std::uint64_t seed) {
  const std::string csv_path = dir + "/target_truth.csv";
  std::FILE* f = std::fopen(csv_path.c_str(), "w");
  if (!f) throw std::runtime_error(csv_path + ": cannot write");
  std::fprintf(
      f,
      "# lbr_sim target truth (noise-free), node time, %.3f s grid\nt_s,x_m,y_m,z_m,qw,qx,qy,qz\n",
      kTruthLogStep_s);
  const auto n = static_cast<long>(std::ceil(end_s / kTruthLogStep_s)) + 1;
  for (long i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) * kTruthLogStep_s;
    const robot::Pose p = source.truth_pose(t);
    const Eigen::Quaterniond q(p.rotation);
    std::fprintf(f, "%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", t, p.position_m(0),
                 p.position_m(1), p.position_m(2), q.w(), q.x(), q.y(), q.z());
  }
  std::fclose(f);
  const robot::Pose& g = source.goal();
  const Eigen::Quaterniond gq(g.rotation);
  nlohmann::json meta = {{"goal_position_m", {g.position_m(0), g.position_m(1), g.position_m(2)}},
                         {"goal_quaternion_wxyz", {gq.w(), gq.x(), gq.y(), gq.z()}},
                         {"scenario", scenario},
                         {"seed", seed},
                         {"tracker_latency_s", source.latency_s()}};
  std::ofstream(dir + "/truth_meta.json") << meta.dump(2) << '\n';
}

TruthLog::TruthLog(const std::string& dir) {
  const std::string meta_path = dir + "/truth_meta.json";
  std::ifstream meta_file(meta_path);
  if (!meta_file)
    throw std::runtime_error(meta_path + ": cannot open (lbr_sim --log-dir writes it)");
  const nlohmann::json meta = nlohmann::json::parse(meta_file);
  const auto gp = meta.at("goal_position_m").get<std::vector<double>>();
  const auto gq = meta.at("goal_quaternion_wxyz").get<std::vector<double>>();
  goal_.position_m = Eigen::Vector3d(gp.at(0), gp.at(1), gp.at(2));
  goal_.rotation =
      Eigen::Quaterniond(gq.at(0), gq.at(1), gq.at(2), gq.at(3)).normalized().toRotationMatrix();
  const std::string csv_path = dir + "/target_truth.csv";
  std::ifstream in(csv_path);
  if (!in) throw std::runtime_error(csv_path + ": cannot open");
  std::string line;
  bool header = false;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (!header) {
      header = true;
      continue;
    }
    double v[8];
    if (std::sscanf(line.c_str(), "%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf", &v[0], &v[1], &v[2], &v[3],
                    &v[4], &v[5], &v[6], &v[7]) != 8)
      throw std::runtime_error(csv_path + ": malformed row " + std::to_string(rows_.size() + 1));
    if (rows_.empty())
      t0_s_ = v[0];
    else if (std::fabs(v[0] - (t0_s_ + kTruthLogStep_s * static_cast<double>(rows_.size()))) > 1e-9)
      throw std::runtime_error(csv_path + ": rows are not on the " +
                               std::to_string(kTruthLogStep_s) + " s grid");
    rows_.push_back({Eigen::Vector3d(v[1], v[2], v[3]), Eigen::Vector4d(v[4], v[5], v[6], v[7])});
  }
  if (rows_.size() < 2) throw std::runtime_error(csv_path + ": fewer than two rows");
}

robot::Pose TruthLog::truth_pose(double t_s) const {
  const double x = (t_s - t0_s_) / kTruthLogStep_s;
  const double clamped = std::min(std::max(x, 0.0), static_cast<double>(rows_.size() - 1));
  const auto i = std::min(static_cast<std::size_t>(clamped), rows_.size() - 2);
  const double f = clamped - static_cast<double>(i);
  const Row& a = rows_[i];
  const Row& b = rows_[i + 1];
  Eigen::Vector4d qb = b.q;
  if (a.q.dot(qb) < 0.0) qb = -qb;
  const Eigen::Vector4d q = ((1.0 - f) * a.q + f * qb).normalized();
  robot::Pose pose;
  pose.position_m = (1.0 - f) * a.p + f * b.p;
  pose.rotation = Eigen::Quaterniond(q(0), q(1), q(2), q(3)).toRotationMatrix();
  return pose;
}

std::vector<double> read_sync_times(const std::string& joints_csv) {
  std::ifstream in(joints_csv);
  if (!in) throw std::runtime_error(joints_csv + ": cannot open (lbr_sim --log-dir writes it)");
  std::vector<double> t;
  std::string line;
  bool header = false;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (!header) {
      header = true;
      continue;
    }
    t.push_back(std::strtod(line.c_str(), nullptr));
  }
  return t;
}

}  // namespace needle::runner
