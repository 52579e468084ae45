// The tracked whole-body kinematics of one fitted bout as koi run keeps them in its run folder
// (docs/pipeline.md): the bout's tracked.csv and the state its simulation starts from
// (initial_state.json). Both come from the fit's WholeBody, in metres, seconds and degrees.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "koi/fitting.hpp"

namespace koi::fit {

inline constexpr const char* kTrackedCsvHeader = "t_s,x_m,y_m,u_m_s,v_m_s,speed_m_s,heading_deg,turning_deg";
// The valid frames of r.body in [t0_s, t1_s], one row each, turning counted from the first.
std::string tracked_csv(const FitResult& r, double t0_s, double t1_s);
void write_tracked_csv(const FitResult& r, double t0_s, double t1_s, const std::string& path);  // atomic

// The state the simulation of a bout starts from: c.m. (m), velocity (m/s), heading (rad) at the
// burst onset r.time_origin_s (docs/pipeline.md, "Initial state").
struct StartState {
  Vec2 cm_m{0, 0}, velocity_m_s{0, 0};
  double heading_rad = 0;
  std::string method;  // "coast fit" or "smoothed kinematics at the onset"
  int frames = 0;      // frames the state was taken from
};
// Throws FitError "<source>: ..." when no tracked frame lies at or after the onset.
StartState start_state(const FitResult& r);
// initial_state.json: cm_m, velocity_m_s, heading_deg, method, frames.
nlohmann::json start_state_json(const StartState& s);
// Throws FitError "<path>: malformed initial state (...)" (FormatError when unreadable).
StartState read_start_state(const std::string& path);

}  // namespace koi::fit
