// tracked.csv and the simulation's start state of a fitted bout (koi/bout_kinematics.hpp).
#include "koi/bout_kinematics.hpp"

#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>

#include <Eigen/Dense>

namespace koi::fit {

using nlohmann::json;

std::string tracked_csv(const FitResult& r, double t0_s, double t1_s) {
  const WholeBody& w = r.body;
  const double L = r.length_m;
  std::string out = std::string(kTrackedCsvHeader) + "\n";
  double heading0 = std::numeric_limits<double>::quiet_NaN();
  char row[256];
  for (std::size_t i = 0; i < w.time_s.size(); ++i) {
    if (!w.valid[i] || w.time_s[i] < t0_s - 1e-9 || w.time_s[i] > t1_s + 1e-9) continue;
    double h = w.heading_rad[i] * 180.0 / std::numbers::pi;
    if (std::isnan(heading0)) heading0 = h;
    std::snprintf(row, sizeof row, "%.6f,%.9g,%.9g,%.9g,%.9g,%.9g,%.6f,%.6f\n", w.time_s[i], w.cm_L[i].x() * L,
                  w.cm_L[i].y() * L, w.velocity_L_per_s[i].x() * L, w.velocity_L_per_s[i].y() * L,
                  w.speed_L_per_s[i] * L, h, h - heading0);
    out += row;
  }
  return out;
}

void write_tracked_csv(const FitResult& r, double t0_s, double t1_s, const std::string& path) {
  write_file_atomic(path, tracked_csv(r, t0_s, t1_s));
}

// Before a burst the fish coasts: no tail motion, a smooth c.m. path. A quadratic in time
// through the c.m. (and a line through the heading) of the frames in [t0 − T/2, t0], evaluated
// at t0, gives the onset state from ~T/2 of data instead of the few frames of the
// Savitzky–Golay window: in the closed loop at 100 fps the SG speed of a fish at rest was
// 0.004–0.035 L/s of pure pixel noise (docs/pipeline.md). Without such a coast (a recording
// that starts with the burst, a cruise) the smoothed kinematics at t0 are used.
StartState start_state(const FitResult& r) {
  const WholeBody& w = r.body;
  const double L = r.length_m, t0 = r.time_origin_s, T = r.model.T_s;
  std::vector<std::size_t> pre;
  for (std::size_t i = 0; i < w.time_s.size(); ++i)
    if (w.valid[i] && std::isfinite(w.heading_rad[i]) && w.time_s[i] <= t0 + 1e-9 && w.time_s[i] >= t0 - 0.5 * T - 1e-9)
      pre.push_back(i);
  StartState s;
  const bool coast = r.mode != "cruise" && pre.size() >= 8 && t0 - w.time_s[pre.front()] >= 0.35 * T;
  if (coast) {
    Eigen::MatrixXd A(pre.size(), 3);
    Eigen::MatrixXd b(pre.size(), 3);
    for (std::size_t k = 0; k < pre.size(); ++k) {
      const std::size_t i = pre[k];
      const double u = (w.time_s[i] - t0) / T;
      A.row(k) << 1.0, u, u * u;
      b.row(k) << w.cm_L[i].x(), w.cm_L[i].y(), w.heading_rad[i];
    }
    Eigen::MatrixXd c = A.colPivHouseholderQr().solve(b);
    // The heading of a coasting fish changes slowly: a line (the quadratic term dropped).
    Eigen::VectorXd h = A.leftCols(2).colPivHouseholderQr().solve(b.col(2));
    s.cm_m = Vec2(c(0, 0), c(0, 1)) * L;
    s.velocity_m_s = Vec2(c(1, 0), c(1, 1)) * L / T;
    s.heading_rad = h(0);
    s.method = "coast fit";
    s.frames = static_cast<int>(pre.size());
    return s;
  }
  // Nearest valid frame at or after t0.
  for (std::size_t i = 0; i < w.time_s.size(); ++i)
    if (w.valid[i] && std::isfinite(w.heading_rad[i]) && w.time_s[i] >= t0 - 1e-9) {
      s.cm_m = w.cm_L[i] * L;
      s.velocity_m_s = w.velocity_L_per_s[i] * L;
      s.heading_rad = w.heading_rad[i];
      s.method = "smoothed kinematics at the onset";
      s.frames = 1;
      return s;
    }
  throw FitError(r.source + ": no tracked frame at or after the burst onset");
}

json start_state_json(const StartState& s) {
  return {{"cm_m", {s.cm_m.x(), s.cm_m.y()}}, {"velocity_m_s", {s.velocity_m_s.x(), s.velocity_m_s.y()}},
          {"heading_deg", s.heading_rad * 180.0 / std::numbers::pi}, {"method", s.method}, {"frames", s.frames}};
}

StartState read_start_state(const std::string& path) {
  const std::string text = read_file(path);
  try {
    json j = json::parse(text);
    StartState s;
    s.cm_m = Vec2(j.at("cm_m").at(0).get<double>(), j.at("cm_m").at(1).get<double>());
    s.velocity_m_s = Vec2(j.at("velocity_m_s").at(0).get<double>(), j.at("velocity_m_s").at(1).get<double>());
    s.heading_rad = j.at("heading_deg").get<double>() * std::numbers::pi / 180.0;
    s.method = j.value("method", "");
    s.frames = j.value("frames", 0);
    return s;
  } catch (const std::exception& e) {
    throw FitError(path + ": malformed initial state (" + e.what() + ")");
  }
}

}  // namespace koi::fit
