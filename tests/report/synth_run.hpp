// A synthetic run folder with known answers: the predicted c.m. track is the tracked one plus a
// fixed offset (0.03, −0.04) L (RMS distance 0.05 L), its speed is 1.1 × the tracked speed
// (mean-speed error +10 %) and its heading gains 5° linearly over the bout (final heading error
// 5°, turning error 5°). Bout b1 is HT with everything, b2 MT without snapshots or predicted
// midlines and with koi fit's key names, b3 a cruise bout that was fitted but whose simulation failed (failed.json).
#pragma once

#include <cmath>
#include <filesystem>
#include <numbers>
#include <string>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "koi/formats.hpp"

namespace synth {

namespace fs = std::filesystem;
using nlohmann::json;

inline constexpr double kLength_m = 0.0556, kT_s = 0.32, kFps = 100.0, kPpm = 4000.0;
inline constexpr double kOffsetX_L = 0.03, kOffsetY_L = -0.04;
inline constexpr double kSpeedFactor = 1.1, kHeadingGain_deg = 5.0, kBoutT = 2.0;
inline constexpr int kFiguresTotal = 6 + 5 + 1 + 2;  // b1, b2, b3, across bouts

// A smooth c.m. path in L: x = vx τ, y = c τ² (τ = t/T), heading along the velocity.
struct Path {
  double vx_L_per_T, c_L_per_T2, x0_L, y0_L;
  double x(double tau) const { return x0_L + vx_L_per_T * tau; }
  double y(double tau) const { return y0_L + c_L_per_T2 * tau * tau; }
  double u(double) const { return vx_L_per_T; }
  double v(double tau) const { return 2 * c_L_per_T2 * tau; }
  double speed(double tau) const { return std::hypot(u(tau), v(tau)); }
  double heading_deg(double tau) const { return std::atan2(v(tau), u(tau)) * 180 / std::numbers::pi; }
  double turning_deg(double tau) const { return heading_deg(tau) - heading_deg(0); }
};

inline const Path kPathB1{0.30, 0.08, 1.8, 0.9}, kPathB2{0.20, -0.03, 3.0, 2.0}, kPathB3{0.25, 0.0, 4.0, 1.0};
inline constexpr double kStartB1_s = 1.0, kStartB2_s = 2.5, kStartB3_s = 4.0;

inline koi::MidlineFrame straight_midline(int frame, double t_s, double x_L, double y_L, double heading_deg) {
  koi::MidlineFrame f;
  f.frame = frame;
  f.time_s = t_s;
  f.length_m = kLength_m;
  const double h = heading_deg * std::numbers::pi / 180;
  for (int k = 0; k <= 20; ++k) {
    const double s = 0.5 - k / 20.0;  // snout 0.5 L ahead of the c.m.
    const koi::Vec2 m((x_L + s * std::cos(h)) * kLength_m, (y_L + s * std::sin(h)) * kLength_m);
    f.points_m.push_back(m);
    f.points_px.emplace_back(m.x() * kPpm, -m.y() * kPpm);
    f.half_width_px.push_back(0.06 * kLength_m * kPpm * std::sin(std::numbers::pi * k / 20.0));
  }
  return f;
}

// koi_fit_keys: the bout window and residual as koi fit writes them (time_origin_s, window_s,
// residuals.rms_L) instead of t_start_s, t_end_s, rms_residual_L.
inline void write_fit(const fs::path& dir, const std::string& name, const std::string& mode, double t0_s,
                      bool koi_fit_keys = false) {
  koi::Case c;
  c.name = name;
  c.length_m = kLength_m;
  c.kinematics.A_max_L = 0.175;
  c.kinematics.lambda_L = 1.386;
  c.kinematics.T_s = kT_s;
  c.kinematics.phi0_rad = 4.5333;
  c.kinematics.X0_L = 0.3;
  c.extra["fit"] = {{"mode", mode},
                    {"parameters",
                     {{"A_max_L", {{"value", 0.175}, {"se", 0.004}}},
                      {"lambda_L", {{"value", 1.386}, {"se", 0.05}}},
                      {"T_s", {{"value", kT_s}, {"se", 0.002}}},
                      {"phi0_rad", {{"value", 4.5333}, {"se", 0.1}}},
                      {"X0_L", {{"value", 0.3}, {"se", 0.01}}},
                      {"ramp_T", {{"value", 0.3}, {"se", nullptr}, {"fitted", false}}}}},
                    {"rms_residual_L", 0.0042},
                    {"t_start_s", t0_s},
                    {"t_end_s", t0_s + kBoutT * kT_s}};
  if (koi_fit_keys) {
    nlohmann::json& f = c.extra["fit"];
    f.erase("rms_residual_L");
    f.erase("t_start_s");
    f.erase("t_end_s");
    f["time_origin_s"] = t0_s;
    f["window_s"] = {t0_s, t0_s + kBoutT * kT_s};
    f["residuals"] = {{"rms_L", 0.0042}, {"frame_rms_L", {0.004, 0.0044}}};
    f["status"] = "suspect";
    f["status_reasons"] = {"A_max_L on its bound", "T 0.35 s but the tail oscillates with period 0.3 s"};
  }
  koi::write_case(c, (dir / "fit.json").string());
}

inline void write_tracked(const fs::path& dir, const Path& p, double t0_s, koi::MidlineSet& tracking) {
  std::string csv = "t_s,x_m,y_m,u_m_s,v_m_s,speed_m_s,heading_deg,turning_deg\n";
  const int n = static_cast<int>(std::lround(kBoutT * kT_s * kFps));
  const double to_m_s = kLength_m / kT_s;
  char row[400];
  for (int i = 0; i <= n; ++i) {
    const double t_s = t0_s + i / kFps, tau = (t_s - t0_s) / kT_s;
    std::snprintf(row, sizeof row, "%.10g,%.10g,%.10g,%.10g,%.10g,%.10g,%.10g,%.10g\n", t_s, p.x(tau) * kLength_m,
                  p.y(tau) * kLength_m, p.u(tau) * to_m_s, p.v(tau) * to_m_s, p.speed(tau) * to_m_s, p.heading_deg(tau),
                  p.turning_deg(tau));
    csv += row;
    tracking.frames.push_back(
        straight_midline(static_cast<int>(tracking.frames.size()), t_s, p.x(tau), p.y(tau), p.heading_deg(tau)));
  }
  koi::write_file_atomic((dir / "tracked.csv").string(), csv);
}

// Predicted = tracked + the known differences; sampled on its own, finer grid and 10 % longer.
inline void write_sim(const fs::path& dir, const Path& p, bool with_extras) {
  fs::create_directories(dir / "sim");
  std::string csv = "t_T,x_L,y_L,u_L_per_T,v_L_per_T,speed_L_per_T,heading_deg,turning_deg,C_T,C_Tp,C_Tf,C_L,C_M,C_P\n";
  koi::MidlineSet mid;
  mid.source = "synthetic simulation";
  mid.fps = 1 / (0.02 * kT_s);
  mid.fps_source = "render";
  mid.pixels_per_metre = kPpm;
  char row[600];
  const double w = 2 * std::numbers::pi;
  for (int k = 0; k <= 110; ++k) {
    const double tau = 0.02 * k;
    const double heading = p.heading_deg(tau) + kHeadingGain_deg * tau / kBoutT;
    const double speed = kSpeedFactor * p.speed(tau), h = heading * std::numbers::pi / 180;
    const double ct = 0.05 * std::sin(w * tau), ctp = 0.07 * std::sin(w * tau), ctf = -0.02;
    std::snprintf(row, sizeof row, "%.10g,%.10g,%.10g,%.10g,%.10g,%.10g,%.10g,%.10g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g\n", tau,
                  p.x(tau) + kOffsetX_L, p.y(tau) + kOffsetY_L, speed * std::cos(h), speed * std::sin(h), speed, heading,
                  heading - p.heading_deg(0), ct, ctp, ctf, 0.3 * std::cos(w * tau), 0.02 * std::sin(2 * w * tau),
                  0.1 + 0.05 * std::sin(w * tau));
    csv += row;
    // Times from the bout start, as the simulator writes them.
    mid.frames.push_back(straight_midline(k, tau * kT_s, p.x(tau) + kOffsetX_L, p.y(tau) + kOffsetY_L, heading));
  }
  koi::write_file_atomic((dir / "sim" / "timeseries.csv").string(), csv);
  koi::write_file_atomic((dir / "sim" / "result.json").string(),
                         json{{"U_a_L_per_T", 0.33}, {"C_P_mean", 0.1}, {"froude_efficiency", 0.21},
                              {"turning_deg", p.turning_deg(2.2) + 5.5},
                              {"last_cycle", {{"C_P", 0.014}, {"U_a_L_per_T", 0.0918}}}}
                             .dump(2));
  if (!with_extras) return;
  koi::write_midlines(mid, (dir / "sim" / "midlines.json").string());
  fs::create_directories(dir / "sim" / "snapshots");
  // Both namings: "…t0.30T" and the simulator's "…phase_1.500" (phase of the cycle, T).
  for (const char* name : {"vorticity_t0.30T", "vorticity_t0.75T", "vorticity_phase_1.500"}) {
    cv::Mat im(120, 240, CV_8UC3, cv::Scalar(255, 255, 255));
    cv::circle(im, {80, 60}, 25, cv::Scalar(200, 60, 40), cv::FILLED);
    cv::circle(im, {160, 60}, 25, cv::Scalar(40, 60, 200), cv::FILLED);
    cv::imwrite((dir / "sim" / "snapshots" / (std::string(name) + ".png")).string(), im);
  }
}

inline void write_run(const std::string& root_dir) {
  const fs::path root(root_dir);
  fs::create_directories(root / "tracking");
  koi::write_file_atomic((root / "run.json").string(),
                         json{{"koi_version", "0.1.0"},
                              {"command", "koi run fish.avi --fps 100 -o run"},
                              {"inputs", {{{"path", "fish.avi"}, {"sha256", std::string(64, 'a')}}}},
                              {"wall_time_s", 12.5},
                              {"resolution_cells_per_length", 64},
                              {"flow_velocity_m_s", nullptr},
                              {"demo", true},
                              {"stages", {"track", "fit", "simulate"}}}
                             .dump(2));
  koi::MidlineSet tracking;
  tracking.source = "fish.avi";
  tracking.fps = kFps;
  tracking.fps_source = "flag";
  tracking.pixels_per_metre = kPpm;
  const struct {
    const char* name;
    const char* mode;
    Path path;
    double t0;
  } bouts[] = {{"b1", "HT", kPathB1, kStartB1_s}, {"b2", "MT", kPathB2, kStartB2_s}, {"b3", "cruise", kPathB3, kStartB3_s}};
  for (const auto& b : bouts) {
    const fs::path d = root / "bouts" / b.name;
    fs::create_directories(d);
    write_fit(d, b.name, b.mode, b.t0, std::string(b.name) == "b2");
    write_tracked(d, b.path, b.t0, tracking);
    if (std::string(b.name) != "b3") write_sim(d, b.path, std::string(b.name) == "b1");
    else koi::write_file_atomic((d / "failed.json").string(), R"({"stage": "simulate", "error": "solver diverged"})");
  }
  koi::write_midlines(tracking, (root / "tracking" / "midlines.json").string());
}

}  // namespace synth
