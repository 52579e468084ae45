// timeseries.csv, trajectory.csv and the cycle averages of result.json, from the records of
// `koi simulate` (columns and definitions: docs/swimmer.md).
#include "run_outputs.hpp"

#include <cmath>
#include <cstdio>
#include <numbers>

namespace koi::swimmer::detail {
using json = nlohmann::json;

namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;
const char* kColumns =
    "t_T,x_L,y_L,u_L_per_T,v_L_per_T,speed_L_per_T,heading_deg,turning_deg,C_T,C_Tp,C_Tf,C_L,C_M,C_P,"
    "cycle,cycle_t_T,omega_rad_per_T,C_T_penalization,a2,area_L2,inertia_L4,dt_T,C_T_surface,C_Tf_surface,"
    "C_L_surface,C_M_surface,C_P_penalization,inertia_grid_L4,window_drift_L_per_T,area_y_L2";

std::string fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.9g", v);
  return b;
}

double heading_at(const std::vector<StepRecord>& rec, double t_T, double fallback) {
  double h = fallback;
  for (const auto& r : rec) {
    if (r.t_T > t_T + 1e-12) break;
    h = r.heading_rad;
  }
  return h;
}

}  // namespace

std::string timeseries_csv(const std::vector<StepRecord>& rec, double cycle_T, double report_T, double heading0) {
  const double ref = heading_at(rec, report_T, heading0);
  std::string out = std::string(kColumns) + "\n";
  for (const auto& r : rec) {
    const int cycle = static_cast<int>(std::floor(r.t_T / cycle_T - 1e-9));
    const double fields[] = {r.t_T, r.x_L, r.y_L, r.u_L_per_T, r.v_L_per_T, r.speed_L_per_T,
                             r.heading_rad * kDeg, (r.heading_rad - ref) * kDeg, r.C_T, r.C_Tp, r.C_Tf,
                             r.C_L, r.C_M, r.C_P, static_cast<double>(cycle), r.t_T - report_T,
                             r.omega_rad_per_T, r.C_T_penalization, r.a2, r.area_L2, r.inertia_L4, r.dt_T,
                             r.C_T_surface, r.C_Tf_surface, r.C_L_surface, r.C_M_surface,
                             r.C_P_penalization, r.inertia_grid_L4, r.window_drift_L_per_T, r.area_y_L2};
    for (size_t k = 0; k < std::size(fields); ++k) {
      if (k) out.push_back(',');
      out.append(fmt(fields[k]));
    }
    out += "\n";
  }
  return out;
}

std::string trajectory_csv(const std::vector<StepRecord>& rec, double L, double T) {
  std::string traj = "t_s,x_m,y_m,heading_deg\n";
  for (const auto& r : rec) {
    for (double v : {r.t_T * T, r.x_L * L, r.y_L * L}) traj.append(fmt(v)).push_back(',');
    traj.append(fmt(r.heading_rad * kDeg)).push_back('\n');
  }
  return traj;
}

json averages_json(const CycleAverages& a) {
  auto num = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  return {{"t0_T", a.t0_T}, {"t1_T", a.t1_T}, {"U_a_L_per_T", num(a.U_a_L_per_T)},
          {"net_speed_L_per_T", num(a.net_speed_L_per_T)}, {"C_P", num(a.C_P)},
          {"froude_efficiency", num(a.froude_efficiency)}, {"turning_deg", num(a.turning_deg)},
          {"turning_min_deg", num(a.turning_min_deg)}, {"turning_min_t_T", num(a.turning_min_t_T)},
          {"turning_max_deg", num(a.turning_max_deg)}, {"turning_burst_deg", num(a.turning_burst_deg)},
          {"burst_end_t_T", num(a.burst_end_t_T)},
          {"max_clockwise_turning_rate_t_T", num(a.max_turning_rate_t_T)}, {"C_T", num(a.C_T)},
          {"C_L", num(a.C_L)}, {"C_M", num(a.C_M)}, {"C_Df_burst", num(a.C_Df_burst)},
          {"C_Df_coast", num(a.C_Df_coast)}, {"C_L_burst", num(a.C_L_burst)},
          {"speed_min_L_per_T", num(a.speed_min_L_per_T)}, {"speed_max_L_per_T", num(a.speed_max_L_per_T)},
          {"window_drift_L_per_T", num(a.window_drift_L_per_T)}};
}

}  // namespace koi::swimmer::detail
