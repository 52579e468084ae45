// Force, moment and power coefficients of the fish and their cycle averages. Scales (per unit
// span, docs/swimmer.md): force ½ρL³/T², moment ½ρL⁴/T², power ½ρL⁴/T³, i.e. the usual
// ½ρU²L with the reference speed U = L/T; speeds are in L/T as in the paper's Figs. 5, 9–11.
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "koi/swimmer.hpp"

namespace koi::swimmer {

StepRecord make_record(const solver::Simulation& sim, const FishBody& fish, double rho, const Vec2& origin_m) {
  const auto& F = sim.forces().at(0);
  const FishOptions& o = fish.options();
  const double L = o.length_m, T = o.period_s;
  const double f0 = 0.5 * rho * L * L * L / (T * T), m0 = f0 * L, p0 = m0 / T;
  const Pose pose = fish.step_end_pose();
  const Vec2 e(std::cos(pose.heading_rad), std::sin(pose.heading_rad));
  const Vec2 right(e.y(), -e.x());  // the fish's right: heading turned clockwise by 90°
  const Vec2 U = fish.velocity_m_per_s();
  const double w = fish.angular_velocity_rad_per_s();
  const Vec2 Fsum = F.pressure_N_per_m + F.viscous_N_per_m;
  const double M = F.pressure_moment_N + F.viscous_moment_N;
  StepRecord r;
  r.t_T = sim.time_s() / T;
  r.dt_T = sim.last_step().dt_s / T;
  r.x_L = (pose.cm.x() - origin_m.x()) / L;
  r.y_L = (pose.cm.y() - origin_m.y()) / L;
  r.u_L_per_T = U.x() * T / L;
  r.v_L_per_T = U.y() * T / L;
  r.speed_L_per_T = U.norm() * T / L;
  r.heading_rad = pose.heading_rad;
  r.omega_rad_per_T = w * T;
  r.C_Tp = F.pressure_N_per_m.dot(e) / f0;
  r.C_Tf_surface = F.viscous_N_per_m.dot(e) / f0;
  r.C_T_surface = r.C_Tp + r.C_Tf_surface;
  // The net thrust is the rate of change of the body's momentum ρ A u_C (Eq. 2a; A the body's
  // area on the grid, the mass the coupling moves), exact for the simulated motion. The surface
  // tractions miss much of the friction in the burst, where the oscillating boundary layer is
  // thinner than the probe distance (docs/swimmer.md), so friction is what the pressure leaves.
  // Called after a step, so the step has a length.
  const double dt_step = fish.time_s() - fish.step_start_time_s();
  const Vec2 accel = (U - fish.step_start_velocity_m_per_s()) / dt_step;
  // Each component's momentum has its own faces' mass (solver::FluidMomentum).
  const Vec2 mass_accel(F.area_m2 * accel.x(), F.area_y_m2 * accel.y());
  r.C_T = rho * mass_accel.dot(e) / f0;
  r.C_Tf = r.C_T - r.C_Tp;
  // Likewise the lateral force and the moment: Eq. (2a) across the heading and Eq. (2b),
  // M = d(I_C ω)/dt with the I_C(t) the coupling divides by.
  r.C_L = rho * mass_accel.dot(right) / f0;
  r.C_M = rho * (fish.angular_momentum_m4_per_s() - fish.step_start_angular_momentum_m4_per_s()) / dt_step / m0;
  r.C_L_surface = Fsum.dot(right) / f0;
  r.C_M_surface = M / m0;
  // The solver reports the power the whole body motion gives the fluid; the rigid part of it,
  // −F·u_C − M ω, is kinetic energy the body itself gets back, so the swimmer's output power is
  // what the deformation alone gives (Kern & Koumoutsakos 2006, P_def).
  const double P_total = F.pressure_power_W_per_m + F.viscous_power_W_per_m;
  r.C_P = (P_total + Fsum.dot(U) + M * w) / p0;
  r.C_Tp_thrust = std::max(r.C_Tp, 0.0);
  r.C_T_penalization = F.penalization_N_per_m.dot(e) / f0;
  r.C_P_penalization = F.penalization_power_W_per_m / p0;
  r.a2 = fish.deforming_body().model().burst_envelope.value(r.t_T);
  r.area_L2 = F.area_m2 / (L * L);
  r.area_y_L2 = F.area_y_m2 / (L * L);
  r.inertia_L4 = fish.body_state().inertia_L4;
  r.inertia_grid_L4 = fish.grid_inertia_m4() / (L * L * L * L);
  const solver::SolverConfig& g = sim.config();
  const double window_m2 = g.nx * g.ny * g.h_m * g.h_m;
  const Vec2 fluid_m3_per_s = sim.total_momentum_m3_per_s() - Vec2(F.area_m2 * U.x(), F.area_y_m2 * U.y());
  r.window_drift_L_per_T = fluid_m3_per_s.dot(e) / (window_m2 - F.area_m2) * T / L;
  return r;
}

// The coast is where the burst envelope a2 has fallen to zero (it is exactly 0 there).
static bool coasting(const StepRecord& r) { return r.a2 < 1e-9; }

CycleAverages cycle_averages(const std::vector<StepRecord>& rec, double t0, double t1) {
  CycleAverages a;
  a.t0_T = t0, a.t1_T = t1;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  double wsum = 0, speed = 0, cp = 0, thrust_power = 0, ct = 0, cl = 0, cm = 0, drift = 0;
  double burst_w = 0, burst_df = 0, burst_cl = 0, coast_w = 0, coast_df = 0;
  double min_rate = std::numeric_limits<double>::infinity();
  a.speed_min_L_per_T = std::numeric_limits<double>::infinity();
  a.speed_max_L_per_T = -a.speed_min_L_per_T;
  const StepRecord* first = nullptr;  // last record at or before t0
  const StepRecord* last = nullptr;
  for (const auto& r : rec) {
    if (r.t_T <= t0 + 1e-12) first = &r;
    // A step covers (t − dt, t]; it belongs to the cycle if its midpoint does.
    const double mid = r.t_T - 0.5 * r.dt_T;
    if (mid < t0 || mid > t1) continue;
    last = &r;
    const double w = r.dt_T;
    wsum += w;
    speed += w * r.speed_L_per_T;
    cp += w * r.C_P;
    thrust_power += w * r.C_Tp_thrust * r.speed_L_per_T;
    ct += w * r.C_T, cl += w * r.C_L, cm += w * r.C_M, drift += w * r.window_drift_L_per_T;
    if (r.a2 > 0.5) burst_w += w, burst_df -= w * r.C_Tf, burst_cl += w * r.C_L;
    if (coasting(r)) coast_w += w, coast_df -= w * r.C_Tf;
    if (r.omega_rad_per_T < min_rate) min_rate = r.omega_rad_per_T, a.max_turning_rate_t_T = r.t_T - t0;
    a.speed_min_L_per_T = std::min(a.speed_min_L_per_T, r.speed_L_per_T);
    a.speed_max_L_per_T = std::max(a.speed_max_L_per_T, r.speed_L_per_T);
  }
  if (!(wsum > 0) || !last) {
    a.U_a_L_per_T = a.C_P = a.froude_efficiency = a.turning_deg = nan;
    return a;
  }
  a.U_a_L_per_T = speed / wsum;
  a.C_P = cp / wsum;
  a.froude_efficiency = a.C_P > 0 ? thrust_power / cp : nan;
  a.C_T = ct / wsum, a.C_L = cl / wsum, a.C_M = cm / wsum;
  a.window_drift_L_per_T = drift / wsum;
  a.C_Df_burst = burst_w > 0 ? burst_df / burst_w : nan;
  a.C_L_burst = burst_w > 0 ? burst_cl / burst_w : nan;
  a.C_Df_coast = coast_w > 0 ? coast_df / coast_w : nan;
  const StepRecord& s = first ? *first : rec.front();
  const double span = last->t_T - s.t_T;
  a.net_speed_L_per_T = span > 0 ? std::hypot(last->x_L - s.x_L, last->y_L - s.y_L) / span : nan;
  a.turning_deg = (last->heading_rad - s.heading_rad) * 180.0 / std::numbers::pi;
  a.turning_min_deg = a.turning_max_deg = 0.0;
  a.turning_burst_deg = a.burst_end_t_T = nan;
  bool bursting = false;
  for (const auto& r : rec) {
    const double mid = r.t_T - 0.5 * r.dt_T;
    if (mid < t0 || mid > t1) continue;
    const double turn = (r.heading_rad - s.heading_rad) * 180.0 / std::numbers::pi;
    if (!coasting(r)) bursting = true;
    else if (bursting && std::isnan(a.turning_burst_deg)) a.turning_burst_deg = turn, a.burst_end_t_T = r.t_T - t0;
    if (turn < a.turning_min_deg) a.turning_min_deg = turn, a.turning_min_t_T = r.t_T - t0;
    a.turning_max_deg = std::max(a.turning_max_deg, turn);
  }
  return a;
}

}  // namespace koi::swimmer
