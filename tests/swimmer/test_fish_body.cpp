// FishBody: signed distance near the outline, the recoil transformation seen on the grid, and the
// whole-body motion without fluid (Eqs. 2 with F = M = 0).
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "koi/formats.hpp"
#include "koi/swimmer.hpp"

using namespace koi;
using namespace koi::swimmer;

namespace {

Case load(const std::string& name) { return read_case(std::string(KOI_CASES_DIR) + "/" + name); }

FishBody make_fish(const Case& c, Coupling coupling, double heading = 0.3) {
  FishOptions o;
  o.length_m = c.length_m;
  o.period_s = c.kinematics.T_s;
  o.initial_cm_m = Vec2(0.01, -0.02);
  o.initial_heading_rad = heading;
  o.coupling = coupling;
  return FishBody(DeformingBody(c.kinematics, c.body, 200), o);
}

// Grid moments of the body as the solver would see them (χ = 1 inside, mid-cell sampling).
struct GridMoments {
  double area = 0;
  Vec2 centroid{0, 0}, linear{0, 0};
  double angular = 0, polar = 0;
};
GridMoments grid_moments(const FishBody& f, double h) {
  const solver::Box b = f.bounds();
  std::vector<Vec2> pts;
  for (double y = b.lo_m.y() - 2 * h; y <= b.hi_m.y() + 2 * h; y += h)
    for (double x = b.lo_m.x() - 2 * h; x <= b.hi_m.x() + 2 * h; x += h) pts.emplace_back(x, y);
  std::vector<double> sd(pts.size());
  std::vector<Vec2> u(pts.size());
  f.sample(pts, sd, u);
  GridMoments m;
  for (size_t k = 0; k < pts.size(); ++k)
    if (sd[k] < 0) m.area += h * h, m.centroid += h * h * pts[k];
  m.centroid /= m.area;
  for (size_t k = 0; k < pts.size(); ++k)
    if (sd[k] < 0) {
      const Vec2 r = pts[k] - f.pose().cm;
      m.linear += h * h * u[k];
      m.angular += h * h * (r.x() * u[k].y() - r.y() * u[k].x());
      m.polar += h * h * r.squaredNorm();
    }
  return m;
}

// A window of nx × ny cells, `cells` per L, centred on centre_m and following the body, with the
// body edge koi simulate runs a fish with.
solver::SolverConfig fish_window(const Case& c, int nx, int ny, int cells, const Vec2& centre_m, double reynolds,
                                 double max_dt_T) {
  const double L = c.length_m, T = c.kinematics.T_s;
  solver::SolverConfig cfg;
  cfg.nx = nx, cfg.ny = ny;
  cfg.h_m = L / cells;
  use_fish_penalization(cfg);
  cfg.origin_m = centre_m - 0.5 * cfg.h_m * Vec2(nx, ny);
  cfg.kinematic_viscosity_m2_s = L * L / (reynolds * T);
  cfg.max_dt_s = max_dt_T * T;
  cfg.follow_body = 0;
  return cfg;
}

// The case's fish at the window's origin, at rest, heading +x.
const FishBody& add_fish_at_rest(solver::Simulation& sim, const Case& c) {
  FishOptions o;
  o.length_m = c.length_m, o.period_s = c.kinematics.T_s;
  return static_cast<const FishBody&>(
      sim.body(sim.add_body(std::make_unique<FishBody>(DeformingBody(c.kinematics, c.body, 200), o))));
}

}  // namespace

TEST(SwimmerFishBody, SignedDistanceMatchesOutlineOffsets) {
  const Case c = load("ht.json");
  FishBody f = make_fish(c, Coupling::fluid);
  f.set_time(0.3 * c.kinematics.T_s);  // tail near its largest offset
  const double L = c.length_m;
  const auto surf = f.surface(L / 400);
  int checked = 0;
  for (const auto& p : surf) {
    // Skip the snout and the tail tip, where the outline has corners.
    const double from_snout = (p.position_m - f.midline_world_m({0.0})[0]).norm();
    const double from_tail = (p.position_m - f.midline_world_m({1.0})[0]).norm();
    if (from_snout < 0.05 * L || from_tail < 0.05 * L) continue;
    for (double delta : {-0.004 * L, 0.004 * L, 0.01 * L}) {
      const Vec2 q = p.position_m + delta * p.normal;
      double sd;
      Vec2 v;
      f.sample(std::span<const Vec2>(&q, 1), std::span<double>(&sd, 1), std::span<Vec2>(&v, 1));
      // Inside, only where the body is thicker than the probe depth.
      EXPECT_NEAR(sd, delta, 0.15 * std::abs(delta) + 1e-4 * L) << "at " << p.position_m.transpose();
      ++checked;
    }
  }
  EXPECT_GT(checked, 300);
}

// The deformation velocity that the solver imposes must carry no net linear or angular
// momentum (Eqs. 3a, 3b) and its area must stay centred on the c.m.: otherwise the Gazzola
// coupling would read a spurious drift from the grid.
TEST(SwimmerFishBody, DeformationCarriesNoMomentumOnTheGrid) {
  for (const char* name : {"ht.json", "mt.json"}) {
    const Case c = load(name);
    FishBody f = make_fish(c, Coupling::vacuum);
    const double L = c.length_m, T = c.kinematics.T_s, h = L / 256;
    double worst_lin = 0, worst_ang = 0, worst_c = 0, worst_control = 0;
    for (double t = 0.05; t < c.kinematics.burst_envelope.burst_T; t += 0.1) {
      f.set_time(t * T);
      const GridMoments m = grid_moments(f, h);
      // Scale: the largest deformation speed times the area (polar moment for the angular part).
      double umax = 0;
      for (const auto& u : f.body_state().deformation_velocity) umax = std::max(umax, u.norm() * L / T);
      worst_lin = std::max(worst_lin, m.linear.norm() / (m.area * umax));
      worst_ang = std::max(worst_ang, std::abs(m.angular) / (std::sqrt(m.polar * m.area) * umax));
      worst_c = std::max(worst_c, (m.centroid - f.pose().cm).norm() / L);
      // A control: the head-frame velocity (no recoil correction) does carry momentum, so the
      // check above can fail.
      const BodyState& st = f.body_state();
      Vec2 p(0, 0);
      double a = 0, vmax = 0;
      for (size_t i = 0; i < st.head_frame_velocity.size(); ++i) {
        const double dm = 2 * st.half_width_L[i] * st.weight[i];
        p += dm * st.head_frame_velocity[i], a += dm;
        vmax = std::max(vmax, st.deformation_velocity[i].norm());
      }
      worst_control = std::max(worst_control, p.norm() / (a * vmax));
    }
    EXPECT_LT(worst_lin, 0.01) << name;
    EXPECT_LT(worst_ang, 0.01) << name;
    EXPECT_LT(worst_c, 0.002) << name;
    EXPECT_GT(worst_control, 0.03) << name << ": control without recoil should drift";
  }
}

// Without fluid, stepping the body through the solver's call sequence (set_time at t^n, at
// t^{n+1}, couple, commit) leaves the c.m. and the c.m.-frame heading where they started.
TEST(SwimmerFishBody, NoFluidNoMotion) {
  const Case c = load("ht.json");
  const double L = c.length_m, T = c.kinematics.T_s;
  solver::SolverConfig cfg = fish_window(c, 192, 128, 64, Vec2(0.01, -0.02), 500.0, 0.02);
  cfg.density_kg_m3 = 1.0;
  solver::Simulation sim(cfg);
  sim.add_body(std::make_unique<FishBody>(make_fish(c, Coupling::vacuum)));
  auto& f = static_cast<FishBody&>(sim.body(0));
  const Vec2 c0 = f.pose().cm;
  const double h0 = f.pose().heading_rad;
  double mask_drift = 0;
  while (sim.time_s() < c.kinematics.burst_envelope.cycle_T() * T) {
    sim.step();
    EXPECT_LT((f.pose().cm - c0).norm(), 1e-12);
    EXPECT_NEAR(f.pose().heading_rad, h0, 1e-12);
    // The body's χ on the grid stays centred on the c.m. (recoil: no translation).
    const auto mask = sim.mask_cells();
    double a = 0;
    Vec2 g(0, 0);
    for (int j = 0; j < cfg.ny; ++j)
      for (int i = 0; i < cfg.nx; ++i) {
        const double m = mask[j * cfg.nx + i];
        a += m, g += m * (sim.origin_m() + cfg.h_m * Vec2(i + 0.5, j + 0.5));
      }
    mask_drift = std::max(mask_drift, (g / a - c0).norm() / L);
  }
  EXPECT_LT(mask_drift, 0.01);  // 0.6 cell at 64 cells per L
}

TEST(SwimmerFishBody, CheckpointStateRoundTrips) {
  const Case c = load("mt.json");
  FishBody a = make_fish(c, Coupling::fluid);
  a.set_time(0.01);
  solver::FluidMomentum m;
  m.area_m2 = m.area_y_m2 = 1e-4, m.centroid_m = a.pose().cm, m.linear_m3_per_s = Vec2(2e-6, 1e-7), m.polar_m4 = 1e-9;
  m.angular_m4_per_s = 1e-12;
  a.couple(m, 0.01);
  EXPECT_NEAR(a.velocity_m_per_s().x(), 0.02, 1e-12);
  EXPECT_NEAR(a.angular_velocity_rad_per_s(), 1e-3, 1e-12);
  FishBody b = make_fish(c, Coupling::fluid);
  b.restore(a.state());
  b.set_time(0.02), a.set_time(0.02);
  EXPECT_EQ(a.pose().cm, b.pose().cm);
  EXPECT_EQ(a.pose().heading_rad, b.pose().heading_rad);
  EXPECT_THROW(b.restore(std::vector<double>(3, 0.0)), std::invalid_argument);
}

// A body drawn with many midline intervals samples the same outline as the usual 200: the
// search's per-block buffer once had room for 520 intervals and overflowed past them (here
// 1200 intervals, 150 blocks of 8).
TEST(SwimmerFishBody, FineMidlineSamplesTheSameOutline) {
  const Case c = load("ht.json");
  FishOptions o;
  o.length_m = c.length_m, o.period_s = c.kinematics.T_s, o.initial_heading_rad = 0.3;
  FishBody usual(DeformingBody(c.kinematics, c.body, 200), o);
  FishBody fine(DeformingBody(c.kinematics, c.body, 1200), o);
  const double L = c.length_m;
  usual.set_time(0.3 * c.kinematics.T_s), fine.set_time(0.3 * c.kinematics.T_s);
  std::vector<Vec2> pts;
  const solver::Box b = usual.bounds();
  for (double y = b.lo_m.y() - 0.05 * L; y <= b.hi_m.y() + 0.05 * L; y += L / 97)
    for (double x = b.lo_m.x() - 0.05 * L; x <= b.hi_m.x() + 0.05 * L; x += L / 97) pts.emplace_back(x, y);
  std::vector<double> sd_usual(pts.size()), sd_fine(pts.size());
  std::vector<Vec2> v_usual(pts.size()), v_fine(pts.size());
  usual.sample(pts, sd_usual, v_usual);
  fine.sample(pts, sd_fine, v_fine);
  const Vec2 snout = usual.midline_world_m({0.0})[0], tail = usual.midline_world_m({1.0})[0];
  int inside = 0, compared = 0;
  double worst = 0.0;
  for (size_t k = 0; k < pts.size(); ++k) {
    // Near the outline (the solver reads sd over a few cells around it) and away from the snout
    // (where w ∝ √s makes the first node's finite-difference w', and so the 1/√(1 + w'²)
    // factor, depend on the node spacing), both are the outline m ± w n resolved at 200 or 1200
    // midline nodes: equal up to the 200-node chords' error, (L/200)² κ / 8 ≈ 3e-5 L where the
    // tail bends most, and that of interpolating w linearly (measured: at most 6e-5 L).
    if (std::abs(sd_usual[k]) > 0.02 * L || (pts[k] - snout).norm() < 0.15 * L || (pts[k] - tail).norm() < 0.05 * L)
      continue;
    worst = std::max(worst, std::abs(sd_fine[k] - sd_usual[k]) / L);
    inside += sd_fine[k] < 0, ++compared;
  }
  EXPECT_LT(worst, 1e-4);
  EXPECT_GT(inside, 100);
  EXPECT_GT(compared, 200);
  std::printf("compared %d points (%d inside), largest difference %.2g L\n", compared, inside, worst);
}

// The records report the pose at the end of each step: the trapezoid in the recorded c.m.
// velocities and angular velocities (docs/swimmer.md, "Time stepping"), not the placement the
// solver predicted before it knew u^{n+1} (x^n + Δt u^n), which differs by Δt (u^{n+1} − u^n)/2.
TEST(SwimmerFishBody, RecordsHoldTheCompletedStep) {
  const Case c = load("ht.json");
  const double L = c.length_m;
  solver::SolverConfig cfg = fish_window(c, 96, 64, 32, Vec2(0, 0), c.reynolds(), 0.005);
  cfg.density_kg_m3 = c.fluid.density_kg_m3;
  cfg.threads = 1;
  solver::Simulation sim(cfg);
  const FishBody& f = add_fish_at_rest(sim, c);
  double x = 0, y = 0, heading = 0, u = 0, v = 0, omega = 0, largest_gap = 0, moved = 0;
  for (int k = 0; k < 60; ++k) {
    sim.step();
    const StepRecord r = make_record(sim, f, c.fluid.density_kg_m3, Vec2(0, 0));
    x += 0.5 * r.dt_T * (u + r.u_L_per_T), y += 0.5 * r.dt_T * (v + r.v_L_per_T);
    heading += 0.5 * r.dt_T * (omega + r.omega_rad_per_T);
    u = r.u_L_per_T, v = r.v_L_per_T, omega = r.omega_rad_per_T;
    EXPECT_NEAR(r.x_L, x, 1e-13) << "step " << k;
    EXPECT_NEAR(r.y_L, y, 1e-13) << "step " << k;
    EXPECT_NEAR(r.heading_rad, heading, 1e-13) << "step " << k;
    largest_gap = std::max(largest_gap, std::abs(f.pose().cm.x() / L - x));
    moved = std::max(moved, std::abs(x));
  }
  // The control: the solver's placement does differ, so the check above can fail.
  EXPECT_GT(largest_gap, 1e-9) << "moved " << moved;
}

// The work of the first HT burst two ways, per unit density (m⁴/s²): from the output power C_P
// (the surface tractions' work on the deforming surface, −∮ t·u_def ds), and from the energy the
// fluid holds, found without the tractions: in a closed, fixed window (fluid held at rest on the
// sides, so no energy leaves) the growth of the kinetic energy of the fluid and of the body's
// rigid motion plus what viscosity dissipates outside the body, ν ∫(1 − χ) ω² dA. The
// deformation's own kinetic energy inside the body (½ ∫_body |u_def|², sampled on the grid) is
// not output work and is taken off.
struct BurstWork {
  double from_output_power = 0, from_energy = 0;
};
BurstWork first_burst_work(const Case& c, int cells) {
  const double L = c.length_m, T = c.kinematics.T_s, rho = c.fluid.density_kg_m3;
  solver::SolverConfig cfg = fish_window(c, 3 * cells, 2 * cells, cells, Vec2(0, 0), c.reynolds(), 0.005);
  cfg.density_kg_m3 = rho;
  cfg.sides.fill(solver::Side::inflow);
  cfg.follow_body = -1;
  cfg.threads = 1;
  solver::Simulation sim(cfg);
  const FishBody& f = add_fish_at_rest(sim, c);
  const double h = cfg.h_m, nu = cfg.kinematic_viscosity_m2_s;
  auto deformation_energy = [&]() {
    std::vector<Vec2> pts;
    for (int j = 0; j < cfg.ny; ++j)
      for (int i = 0; i < cfg.nx; ++i) pts.push_back(sim.origin_m() + h * Vec2(i + 0.5, j + 0.5));
    std::vector<double> sd(pts.size());
    std::vector<Vec2> u(pts.size());
    f.sample(pts, sd, u);
    double e = 0;
    for (size_t k = 0; k < pts.size(); ++k)
      if (sd[k] < 0) e += 0.5 * h * h * u[k].squaredNorm();
    return e;
  };
  const double e0 = sim.kinetic_energy() - deformation_energy();
  const double p0_per_rho = 0.5 * L * L * L * L / (T * T * T);
  BurstWork w;
  double dissipated = 0;
  while (sim.time_s() < c.kinematics.burst_envelope.burst_T * T) {
    sim.step();
    const double dt = sim.last_step().dt_s;
    w.from_output_power += make_record(sim, f, rho, Vec2(0, 0)).C_P * p0_per_rho * dt;
    const auto omega = sim.vorticity_cells();
    const auto chi = sim.mask_cells();
    double eps = 0;
    for (size_t k = 0; k < omega.size(); ++k) eps += (1.0 - chi[k]) * omega[k] * omega[k];
    dissipated += nu * eps * h * h * dt;
  }
  w.from_energy = sim.kinetic_energy() - deformation_energy() - e0 + dissipated;
  return w;
}

// The energy route misses whatever the grid dissipates beyond ν ω² (the upwind advection, the
// blended edge's re-imposing of the body velocity), so it is a lower bound on the work that
// closes on C_P's as the grid is refined. Measured (work from C_P / from the energy, ×1e-7
// m⁴/s²): 32 cells/L 10.95 / 3.08, 48: 12.54 / 3.86, 64: 13.21 / 4.13, 96: 14.53 / 5.59,
// 128: 14.53 / 6.33 (ratio 3.6, 3.2, 3.2, 2.6, 2.3; C_P's work is settled by 96). The test
// holds the ordering and the closing gap at 48 and 96 cells/L; it does not show that the two
// agree, which these grids cannot.
TEST(SwimmerFishBody, OutputPowerBoundsTheEnergyGivenToTheFluid) {
  const Case c = load("ht.json");
  const BurstWork coarse = first_burst_work(c, 48), fine = first_burst_work(c, 96);
  std::printf("burst work (m^4/s^2): 48 cells/L C_P %.4g energy %.4g; 96 cells/L C_P %.4g energy %.4g\n",
              coarse.from_output_power, coarse.from_energy, fine.from_output_power, fine.from_energy);
  for (const BurstWork& w : {coarse, fine}) {
    EXPECT_GT(w.from_energy, 0.0);
    EXPECT_LT(w.from_energy, w.from_output_power);
  }
  const double gap_coarse = coarse.from_output_power / coarse.from_energy;
  const double gap_fine = fine.from_output_power / fine.from_energy;
  EXPECT_LT(gap_fine, 0.9 * gap_coarse) << "the two routes should close with resolution";
}
