// The published benchmark cases. The reference values and where they were read are in
// validation_references.cpp (docs/validation.md, "Reference values"). Lengths are in diameters, velocities in free-stream units
// (D = U = ρ = 1), so forces are already coefficients up to the factor ½ρU²D = ½.
#include "koi/validation.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <stdexcept>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "koi/refined_grid.hpp"
#include "koi/solver.hpp"
#include "koi/solver_output.hpp"

namespace koi::solver {
namespace {

using std::numbers::pi;
using Clock = std::chrono::steady_clock;

Quantity range(std::string key, double computed, double reference, double lo, double hi) {
  return {std::move(key), computed, reference, lo, hi, true};
}
Quantity reported(std::string key, double computed) { return {std::move(key), computed, 0, 0, 0, false}; }

// Accepted: inside the spread of the published values of `key` (every source that gives one).
Quantity within_spread(std::string key, double computed, const std::vector<PublishedReference>& refs) {
  double lo = INFINITY, hi = -INFINITY;
  for (const auto& ref : refs)
    for (const auto& [k, v] : ref.values)
      if (k == key) lo = std::min(lo, v), hi = std::max(hi, v);
  if (lo > hi) throw std::logic_error("no published value of " + key);
  return range(std::move(key), computed, 0.5 * (lo + hi), lo, hi);
}

double published_value(const PublishedReference& ref, const std::string& key) {
  for (const auto& [k, v] : ref.values)
    if (k == key) return v;
  throw std::logic_error(ref.source + " gives no " + key);
}

// Steps sim to t_end, recording forces every step.
void run_until(Simulation& sim, double t_end, ForceLog& log, const ValidationOptions& opt, const char* label) {
  while (sim.time_s() < t_end - 1e-12) {
    sim.step();
    log.record(sim);
    if (opt.progress && sim.step_count() % 20 == 0) {
      char d[160];
      std::snprintf(d, sizeof d, "%s t = %.3f / %.3f, step %ld, CFL %.2f", label, sim.time_s(), t_end,
                    sim.step_count(), sim.last_step().cfl);
      opt.progress(sim.time_s() / t_end, d);
    }
  }
}

void write_outputs(const Simulation& sim, const ForceLog& log, const ValidationOptions& opt, double wmax) {
  if (opt.output_dir.empty()) return;
  std::filesystem::create_directories(opt.output_dir);
  log.write_csv(opt.output_dir + "/forces.csv");
  write_vtk(sim, opt.output_dir + "/fields.vtk");
  write_vorticity_png(sim, opt.output_dir + "/vorticity.png", wmax);
}

std::string grid_note(int per_d, const SolverConfig& c) {
  char s[160];
  std::snprintf(s, sizeof s, "%d cells per diameter, %d×%d cells", per_d, c.nx, c.ny);
  return s;
}

// ---- Taylor–Green ------------------------------------------------------------------------

double taylor_green_error(int n, double nu) {
  SolverConfig c;
  c.nx = c.ny = n;
  c.h_m = 2 * pi / n;
  c.kinematic_viscosity_m2_s = nu;
  c.sides = {Side::periodic, Side::periodic, Side::periodic, Side::periodic};
  const int steps = static_cast<int>(std::ceil(1.0 / (0.4 * c.h_m)));
  c.fixed_dt_s = 1.0 / steps;  // Δt ∝ h, so the error measures space and time together
  Simulation sim(c);
  sim.set_velocity([](const Vec2& x) { return Vec2(std::sin(x.x()) * std::cos(x.y()), -std::cos(x.x()) * std::sin(x.y())); });
  for (int s = 0; s < steps; ++s) sim.step();
  const double decay = std::exp(-2 * nu * sim.time_s());
  const auto vel = sim.velocity_cells();
  double e2 = 0;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const double x = (i + 0.5) * c.h_m, y = (j + 0.5) * c.h_m;
      e2 += (vel[j * n + i] - Vec2(std::sin(x) * std::cos(y), -std::cos(x) * std::sin(y)) * decay).squaredNorm();
    }
  return std::sqrt(e2 / (n * n));
}

ValidationResult taylor_green(const ValidationOptions& opt) {
  ValidationResult r;
  r.resolution = opt.resolution > 0 ? opt.resolution : 256;
  const int n = r.resolution;
  if (n < 32 || n % 4) throw std::invalid_argument("taylor-green: resolution must be a multiple of 4, at least 32");
  const double nu = 0.01;
  const double e1 = taylor_green_error(n / 4, nu), e2 = taylor_green_error(n / 2, nu), e3 = taylor_green_error(n, nu);
  r.resolution_note = "grids " + std::to_string(n / 4) + "², " + std::to_string(n / 2) + "², " + std::to_string(n) +
                      "² on the 2π box, ν = 0.01, Δt = 0.4 h, t = 1";
  r.quantities = {range("order_coarse", std::log2(e1 / e2), 2.0, 1.8, 3.2),
                  range("order_fine", std::log2(e2 / e3), 2.0, 1.8, 3.2), reported("L2_error_finest", e3)};
  r.reference_source = "Taylor & Green (1937) exact decaying vortex; second order expected from the scheme";
  return r;
}

// ---- cylinder in a uniform stream ----------------------------------------------------------

struct SheddingStats {
  double cd_mean = NAN, cd_amplitude = NAN, cd_surface_mean = NAN, cd_pressure_mean = NAN, cl_amplitude = NAN,
         st = NAN;
  int periods = 0;
};

SheddingStats shedding_stats(const ForceLog& log, double t_from) {
  std::vector<double> t, cd, cl, cds, cdp;
  for (const auto& row : log.rows()) {
    if (row.time_s < t_from) continue;
    const auto& f = row.forces;
    t.push_back(row.time_s);
    cd.push_back(2 * f.penalization_N_per_m.x());
    cl.push_back(2 * f.penalization_N_per_m.y());
    cds.push_back(2 * (f.pressure_N_per_m.x() + f.viscous_N_per_m.x()));
    cdp.push_back(2 * f.pressure_N_per_m.x());
  }
  SheddingStats s;
  if (t.size() < 10) return s;
  double mean_cl = 0;
  for (double x : cl) mean_cl += x;
  mean_cl /= cl.size();
  std::vector<double> up;  // upward crossings of the mean lift
  std::vector<size_t> up_index;
  for (size_t k = 1; k < t.size(); ++k)
    if (cl[k - 1] < mean_cl && cl[k] >= mean_cl) {
      const double a = (mean_cl - cl[k - 1]) / (cl[k] - cl[k - 1]);
      up.push_back(t[k - 1] + a * (t[k] - t[k - 1]));
      up_index.push_back(k);
    }
  if (up.size() < 3) return s;
  s.periods = static_cast<int>(up.size()) - 1;
  s.st = s.periods / (up.back() - up.front());
  // Averages over whole periods (trapezoidal in time).
  auto mean = [&](const std::vector<double>& f) {
    double acc = 0, span = 0;
    for (size_t k = up_index.front(); k < up_index.back(); ++k) {
      acc += 0.5 * (f[k] + f[k + 1]) * (t[k + 1] - t[k]);
      span += t[k + 1] - t[k];
    }
    return acc / span;
  };
  s.cd_mean = mean(cd), s.cd_surface_mean = mean(cds), s.cd_pressure_mean = mean(cdp);
  // Half peak-to-peak, as the published tables give C_L ± and C_D ± (the drag oscillates at twice
  // the shedding frequency; the same whole lift periods hold whole drag periods).
  auto half_range = [&](const std::vector<double>& f) {
    const auto [lo, hi] = std::minmax_element(f.begin() + up_index.front(), f.begin() + up_index.back());
    return 0.5 * (*hi - *lo);
  };
  s.cl_amplitude = half_range(cl);
  s.cd_amplitude = half_range(cd);
  return s;
}

SolverConfig cylinder_window(int n, double re, int threads) {
  SolverConfig c;
  c.h_m = 1.0 / n;
  // Inflow 15D upstream: with it 5D upstream C_D, C_L and St all came out ~5 % high at every
  // resolution (docs/validation.md).
  c.origin_m = Vec2(-15.0, -10.0);
  c.nx = 35 * n, c.ny = 20 * n;
  c.kinematic_viscosity_m2_s = 1.0 / re;
  c.threads = threads;
  c.free_stream_m_per_s = Vec2(1.0, 0.0);
  c.sides = {Side::inflow, Side::outflow, Side::outflow, Side::outflow};
  return c;
}

// A short spin of the cylinder breaks the symmetry, so shedding is established by t ≈ 20.
std::unique_ptr<Body> spun_cylinder() {
  return std::make_unique<Cylinder>(
      0.5, [](double) { return Vec2(0, 0); }, [](double) { return Vec2(0, 0); },
      [](double t) { return t < 4 ? 2.0 * std::sin(pi * t / 4) : 0.0; });
}

ValidationResult cylinder(const ValidationOptions& opt, double re, const std::vector<PublishedReference>& pub,
                          double t_end, double window) {
  ValidationResult r;
  r.resolution = opt.resolution > 0 ? opt.resolution : 32;
  const int n = r.resolution;
  if (n < 8) throw std::invalid_argument("cylinder: resolution must be at least 8 cells per diameter");
  const SolverConfig c = cylinder_window(n, re, opt.threads);
  Simulation sim(c);
  sim.add_body(spun_cylinder());
  ForceLog log;
  t_end *= opt.duration_scale;
  window *= opt.duration_scale;
  run_until(sim, t_end, log, opt, "cylinder");
  const SheddingStats s = shedding_stats(log, t_end - window);
  write_outputs(sim, log, opt, 5.0);
  r.resolution_note = grid_note(n, c) + ", domain 35D×20D, inflow 15D upstream";
  // C_D's fluctuation is reported beside its published values, not judged: only two sources give
  // it at each Re, and a factor two apart at Re = 100.
  r.quantities = {within_spread("Cd_mean", s.cd_mean, pub),
                  within_spread("Cl_amplitude", s.cl_amplitude, pub),
                  within_spread("St", s.st, pub),
                  reported("Cd_amplitude", s.cd_amplitude),
                  reported("Cd_mean_surface", s.cd_surface_mean),
                  reported("Cd_mean_surface_pressure", s.cd_pressure_mean),
                  reported("periods_averaged", s.periods)};
  r.steps = sim.step_count();
  return r;
}

// The same case on the refined grid: the window at finest / 2^(levels − 1) cells/D with nested
// patches about the cylinder and its near wake (3 levels: [−3, 12] × [−4, 4] D, then
// [−1.5, 6] × [−2, 2] D; 2 levels: the inner one), the finest at `finest` cells/D. Surface
// tractions are not computed on the refined grid, so only the momentum-exchange C_D is given.
ValidationResult refined_cylinder(const ValidationOptions& opt, double re, const std::vector<PublishedReference>& pub,
                                  double t_end, double window, int levels) {
  ValidationResult r;
  r.resolution = opt.resolution > 0 ? opt.resolution : 32;
  const int n = r.resolution, ratio = 1 << (levels - 1);
  if (levels < 2 || levels > 3 || n % ratio != 0 || n / ratio < 4)
    throw std::invalid_argument("refined cylinder: 2 or 3 levels, and the finest cells per diameter divisible by 2^(levels - 1) "
                                "into at least 4 at the base");
  RefinedConfig rc;
  rc.base = cylinder_window(n / ratio, re, opt.threads);
  std::vector<std::array<double, 4>> boxes = {{-3.0, 12.0, -4.0, 4.0}, {-1.5, 6.0, -2.0, 2.0}};
  if (levels == 2) boxes.erase(boxes.begin());
  Vec2 origin = rc.base.origin_m;
  double h = rc.base.h_m;
  for (const auto& [x0, x1, y0, y1] : boxes) {
    rc.patches.push_back({static_cast<int>(std::lround((x0 - origin.x()) / h)), static_cast<int>(std::lround((y0 - origin.y()) / h)),
                          static_cast<int>(std::lround((x1 - x0) / h)), static_cast<int>(std::lround((y1 - y0) / h))});
    origin = Vec2(x0, y0), h *= 0.5;
  }
  RefinedSimulation sim(rc);
  sim.add_body(spun_cylinder());
  ForceLog log;
  t_end *= opt.duration_scale;
  window *= opt.duration_scale;
  while (sim.time_s() < t_end - 1e-12) {
    const StepInfo info = sim.step();
    log.record(info, sim.forces());
    if (opt.progress && sim.step_count() % 20 == 0) {
      char d[160];
      std::snprintf(d, sizeof d, "refined cylinder t = %.3f / %.3f, step %ld, CFL %.2f", sim.time_s(), t_end,
                    sim.step_count(), info.cfl);
      opt.progress(sim.time_s() / t_end, d);
    }
  }
  if (!opt.output_dir.empty()) {
    std::filesystem::create_directories(opt.output_dir);
    log.write_csv(opt.output_dir + "/forces.csv");
  }
  const SheddingStats s = shedding_stats(log, t_end - window);
  char note[240];
  std::snprintf(note, sizeof note, "%d levels, %d cells per diameter at the cylinder, %d at the base (%d×%d), %zu cells",
                levels, n, n / ratio, rc.base.nx, rc.base.ny, sim.grid().cells().size());
  r.resolution_note = std::string(note) + ", domain 35D×20D, inflow 15D upstream";
  r.quantities = {within_spread("Cd_mean", s.cd_mean, pub), within_spread("Cl_amplitude", s.cl_amplitude, pub),
                  within_spread("St", s.st, pub), reported("Cd_amplitude", s.cd_amplitude),
                  reported("periods_averaged", s.periods)};
  r.steps = sim.step_count();
  return r;
}

// ---- impulsively started cylinder, Re = 550 -----------------------------------------------

// Koumoutsakos & Leonard (1995, J. Fluid Mech. 296) drag history at Re = 550, (T = U t / R, C_D),
// as digitized by cuIBM (barbagroup/cuIBM, validation-data/cylinderRe550-KL95.txt, commit
// 1c740f5e, MIT licence); the same numbers are in data/reference/koumoutsakos_leonard_1995_re550_cd.csv
// and a test keeps the two equal.
constexpr std::array<std::array<double, 2>, 32> kKoumoutsakosLeonardRe550 = {{
    {0.04675, 1.85679}, {0.06966, 1.62464}, {0.09292, 1.43892}, {0.11647, 1.29188}, {0.14031, 1.18352},
    {0.18055, 1.07127}, {0.22090, 0.97449}, {0.27781, 0.89316}, {0.34298, 0.81955}, {0.44930, 0.75361},
    {0.61327, 0.70691}, {0.79399, 0.70274}, {1.06549, 0.75258}, {1.30433, 0.82956}, {1.55155, 0.92973},
    {1.79054, 1.02604}, {2.01306, 1.11852}, {2.21895, 1.18394}, {2.44943, 1.24159}, {2.69616, 1.27599},
    {2.89343, 1.28727}, {3.09883, 1.28693}, {3.31232, 1.27110}, {3.60789, 1.24353}, {3.95273, 1.21201},
    {4.33858, 1.17269}, {4.80663, 1.13710}, {5.30756, 1.10532}, {5.84133, 1.06962}, {6.20271, 1.05354},
    {6.56410, 1.03747}, {6.98299, 1.02130}}};

// The comparison starts at T = 0.5: before it the published drag falls from its T^(-1/2)
// singularity at the start, which a grid method with a finite first step cannot follow.
constexpr double kImpulsiveCompareFromT = 0.5;
constexpr double kImpulsiveEndT = 7.0;  // the digitized points end at T = 6.98
// Pass criterion, fixed before the full-resolution run: RMS difference at most 0.05 and largest
// difference at most 0.10 over 0.5 ≤ T ≤ 7 (C_D is 0.7–1.3 there, so about 5 % and 10 % of it;
// a point read off a printed figure carries about ±0.01–0.02 of its own).
constexpr double kImpulsiveRmsLimit = 0.05, kImpulsiveMaxLimit = 0.10;

ValidationResult impulsive(const ValidationOptions& opt) {
  ValidationResult r;
  r.resolution = opt.resolution > 0 ? opt.resolution : 128;
  const int n = r.resolution;
  if (n < 8) throw std::invalid_argument("impulsive-cylinder-re550: resolution must be at least 8 cells per diameter");
  SolverConfig c;
  c.h_m = 1.0 / n;
  // 6D upstream, 10D downstream, 6D to each side. In a 9D × 6D window (3D upstream and to the
  // sides) C_D for T > 3 came out up to 0.12 higher at every resolution, the excess growing with
  // the wake; from 16D × 12D to 24D × 20D it changes by at most 0.011 (docs/validation.md).
  c.origin_m = Vec2(-6.0, -6.0);
  c.nx = 16 * n, c.ny = 12 * n;
  c.kinematic_viscosity_m2_s = 1.0 / 550.0;
  c.threads = opt.threads;
  c.free_stream_m_per_s = Vec2(1.0, 0.0);  // the whole stream starts at t = 0
  c.sides = {Side::inflow, Side::outflow, Side::outflow, Side::outflow};
  Simulation sim(c);
  sim.add_body(std::make_unique<Cylinder>(0.5, Vec2(0, 0)));
  // The initial field is the stream with the cylinder's fluid at rest: the first steps make the
  // impulsive start (the attached potential flow plus a vortex sheet).
  ForceLog log;
  const double t_end = 0.5 * kImpulsiveEndT * opt.duration_scale;  // t = T R / U with R = 1/2
  run_until(sim, t_end, log, opt, "impulsive cylinder");
  write_outputs(sim, log, opt, 20.0);
  // C_D at time t, linear between the logged steps.
  const auto& rows = log.rows();
  auto cd_at_t = [&](double t) {
    for (size_t k = 1; k < rows.size(); ++k)
      if (rows[k].time_s >= t) {
        const double a = (t - rows[k - 1].time_s) / (rows[k].time_s - rows[k - 1].time_s);
        return 2 * ((1 - a) * rows[k - 1].forces.penalization_N_per_m.x() + a * rows[k].forces.penalization_N_per_m.x());
      }
    return std::nan("");
  };
  double sum2 = 0, max_diff = 0, signed_sum = 0;
  int compared = 0;
  for (const auto& [T, cd_ref] : kKoumoutsakosLeonardRe550) {
    if (T < kImpulsiveCompareFromT || 0.5 * T > sim.time_s()) continue;
    const double d = cd_at_t(0.5 * T) - cd_ref;
    sum2 += d * d, signed_sum += d, max_diff = std::max(max_diff, std::abs(d));
    ++compared;
  }
  const double rms = compared ? std::sqrt(sum2 / compared) : NAN;
  char span[64];
  std::snprintf(span, sizeof span, ", domain 16D×12D, T = U t / R up to %.2f", 2 * t_end);
  r.resolution_note = grid_note(n, c) + span;
  r.quantities = {range("Cd_rms_difference", rms, 0.0, 0.0, kImpulsiveRmsLimit),
                  range("Cd_max_difference", compared ? max_diff : NAN, 0.0, 0.0, kImpulsiveMaxLimit),
                  reported("Cd_mean_difference", compared ? signed_sum / compared : NAN),
                  reported("points_compared", compared),
                  reported("Cd_T1", cd_at_t(0.5)), reported("Cd_T3", cd_at_t(1.5)), reported("Cd_T6", cd_at_t(3.0))};
  r.reference_source =
      "Koumoutsakos & Leonard (1995) J. Fluid Mech. 296, Re = 550 drag history, digitized by cuIBM "
      "(data/reference/koumoutsakos_leonard_1995_re550_cd.csv); compared at the digitized points with "
      "0.5 <= T = Ut/R <= 7, pass: RMS difference <= 0.05 and largest difference <= 0.10";
  r.steps = sim.step_count();
  return r;
}

// ---- cylinder oscillating in fluid at rest (Dütsch et al. 1998) ----------------------------

ValidationResult oscillating(const ValidationOptions& opt) {
  ValidationResult r;
  r.resolution = opt.resolution > 0 ? opt.resolution : 48;
  const int n = r.resolution;
  const double kc = 5.0, u_max = 1.0, period = kc / u_max, omega = 2 * pi / period, amp = u_max / omega;
  SolverConfig c;
  c.h_m = 1.0 / n;
  c.origin_m = Vec2(-8.0, -8.0);
  c.nx = 16 * n, c.ny = 16 * n;
  c.kinematic_viscosity_m2_s = u_max * 1.0 / 100.0;  // Re = U_max D / ν = 100
  c.threads = opt.threads;
  c.sides = {Side::outflow, Side::outflow, Side::outflow, Side::outflow};
  Simulation sim(c);
  sim.add_body(std::make_unique<Cylinder>(
      0.5, [=](double t) { return Vec2(-amp * std::sin(omega * t), 0); },
      [=](double t) { return Vec2(-u_max * std::cos(omega * t), 0); }));
  ForceLog log;
  const int periods = std::max(2, static_cast<int>(std::lround(5 * opt.duration_scale)));
  run_until(sim, periods * period, log, opt, "oscillating cylinder");
  write_outputs(sim, log, opt, 10.0);
  // Hydrodynamic force = penalization force + ρ A dU/dt (the displaced fluid's inertia); fit the
  // Morison form F = −½ρD C_d u|u| − ρ(πD²/4) C_i du/dt over the last two periods.
  Eigen::MatrixXd A(0, 2);
  std::vector<double> rows_b;
  std::vector<std::array<double, 2>> rows_a;
  double max_surface_gap = 0;
  for (const auto& row : log.rows()) {
    if (row.time_s < (periods - 2) * period) continue;
    const double t = row.time_s, u = -u_max * std::cos(omega * t), du = u_max * omega * std::sin(omega * t);
    const double f = row.forces.penalization_N_per_m.x() + row.forces.area_m2 * du;
    rows_a.push_back({-0.5 * u * std::abs(u), -0.25 * pi * du});
    rows_b.push_back(f);
    max_surface_gap = std::max(max_surface_gap, std::abs(f - row.forces.pressure_N_per_m.x() - row.forces.viscous_N_per_m.x()));
  }
  A.resize(static_cast<Eigen::Index>(rows_a.size()), 2);
  Eigen::VectorXd b(A.rows());
  for (Eigen::Index k = 0; k < A.rows(); ++k) A(k, 0) = rows_a[k][0], A(k, 1) = rows_a[k][1], b(k) = rows_b[k];
  const Eigen::Vector2d coef = A.colPivHouseholderQr().solve(b);
  r.resolution_note = grid_note(n, c) + ", domain 16D×16D, Re = 100, KC = 5, fit over the last 2 periods";
  // Accepted within ±10 % of Dütsch et al.'s finest grid (their own coarser grids moved C_d by up
  // to +3 % and C_i by -2 %).
  const PublishedReference finest = published_references("oscillating-cylinder").front();
  const double cd_ref = published_value(finest, "Cd"), ci_ref = published_value(finest, "Ci");
  r.quantities = {range("Cd", coef(0), cd_ref, cd_ref * 0.9, cd_ref * 1.1),
                  range("Ci", coef(1), ci_ref, ci_ref * 0.9, ci_ref * 1.1),
                  reported("max_gap_penalization_vs_surface_N_per_m", max_surface_gap)};
  r.reference_source = "Dütsch, Durst, Becker & Lienhart (1998) J. Fluid Mech. 360: Morison coefficients at "
                       "Re = 100, KC = 5 on their finest grid (C_d = 2.09, C_i = 1.45, from a transcription of "
                       "their Table 1); accepted within ±10 %";
  r.steps = sim.step_count();
  return r;
}

}  // namespace

std::vector<std::pair<double, double>> koumoutsakos_leonard_re550_cd() {
  std::vector<std::pair<double, double>> out;
  for (const auto& [T, cd] : kKoumoutsakosLeonardRe550) out.emplace_back(T, cd);
  return out;
}

std::vector<std::string> validation_cases() {
  return {"taylor-green", "cylinder-re100", "cylinder-re200", "impulsive-cylinder-re550", "oscillating-cylinder"};
}

ValidationResult run_validation(const std::string& name, const ValidationOptions& opt) {
  const auto start = Clock::now();
  ValidationResult r;
  if (name == "taylor-green") {
    r = taylor_green(opt);
  } else if (name == "cylinder-re100") {
    r = cylinder(opt, 100.0, published_references(name), 60.0, 30.0);
    r.reference_source = "spread of Liu et al. 1998, Russell & Wang 2003, Calhoun 2002, Braza et al. 1986, Kim et al. "
                         "2001, Park et al. 1998, most read in secondary sources (see references)";
  } else if (name == "cylinder-re200") {
    r = cylinder(opt, 200.0, published_references(name), 50.0, 25.0);
    r.reference_source = "spread of Braza et al. 1986 and Liu et al. 1998, read in secondary sources (see references)";
  } else if (name == "impulsive-cylinder-re550") {
    r = impulsive(opt);
  } else if (name == "oscillating-cylinder") {
    r = oscillating(opt);
  } else {
    std::string known;
    for (const auto& c : validation_cases()) known += (known.empty() ? "" : ", ") + c;
    throw std::invalid_argument("unknown validation case '" + name + "' (known: " + known + ")");
  }
  r.case_name = name;
  r.references = published_references(name);
  bool any = false, ok = true;
  for (const auto& q : r.quantities)
    if (q.checked) any = true, ok = ok && std::isfinite(q.computed) && q.computed >= q.accept_lo && q.computed <= q.accept_hi;
  r.pass = any && ok;
  r.wall_s = std::chrono::duration<double>(Clock::now() - start).count();
  return r;
}

ValidationResult run_refined_validation(const std::string& name, int levels, const ValidationOptions& opt) {
  const auto start = Clock::now();
  ValidationResult r;
  if (name == "cylinder-re100") r = refined_cylinder(opt, 100.0, published_references(name), 60.0, 30.0, levels);
  else if (name == "cylinder-re200") r = refined_cylinder(opt, 200.0, published_references(name), 50.0, 25.0, levels);
  else throw std::invalid_argument("no refined-grid version of validation case '" + name + "' (known: cylinder-re100, cylinder-re200)");
  r.case_name = name;
  r.references = published_references(name);
  r.reference_source = "the published spread of the uniform case (docs/validation.md)";
  bool ok = true;
  for (const auto& q : r.quantities)
    if (q.checked) ok = ok && std::isfinite(q.computed) && q.computed >= q.accept_lo && q.computed <= q.accept_hi;
  r.pass = ok;
  r.wall_s = std::chrono::duration<double>(Clock::now() - start).count();
  return r;
}

std::string to_json(const ValidationResult& r) {
  nlohmann::ordered_json j;
  j["case"] = r.case_name;
  j["resolution"] = r.resolution;
  j["resolution_note"] = r.resolution_note;
  auto num = [](double x) { return std::isfinite(x) ? nlohmann::ordered_json(x) : nlohmann::ordered_json(nullptr); };
  nlohmann::ordered_json computed = nlohmann::ordered_json::object(), reference = nlohmann::ordered_json::object(),
                         accepted = nlohmann::ordered_json::object();
  for (const auto& q : r.quantities) {
    computed[q.key] = num(q.computed);
    if (q.checked) {
      reference[q.key] = q.reference;
      accepted[q.key] = {q.accept_lo, q.accept_hi};
    }
  }
  j["computed"] = computed;
  j["reference"] = reference;
  j["accepted_range"] = accepted;
  j["reference_source"] = r.reference_source;
  nlohmann::ordered_json refs = nlohmann::ordered_json::array();
  for (const auto& ref : r.references) {
    nlohmann::ordered_json values = nlohmann::ordered_json::object();
    for (const auto& [key, v] : ref.values) values[key] = v;
    refs.push_back({{"source", ref.source}, {"found_in", ref.found_in}, {"values", values}});
  }
  j["references"] = refs;
  j["pass"] = r.pass;
  j["steps"] = r.steps;
  j["wall_s"] = r.wall_s;
  return j.dump();
}

std::string to_text(const ValidationResult& r) {
  std::string out = r.case_name + " (" + r.resolution_note + ")\n";
  char line[256];
  std::snprintf(line, sizeof line, "  %-40s %12s %12s %21s\n", "quantity", "computed", "published", "accepted");
  out += line;
  for (const auto& q : r.quantities) {
    if (q.checked)
      std::snprintf(line, sizeof line, "  %-40s %12.4g %12.4g   [%8.4g, %8.4g] %s\n", q.key.c_str(), q.computed,
                    q.reference, q.accept_lo, q.accept_hi,
                    q.computed >= q.accept_lo && q.computed <= q.accept_hi ? "ok" : "OUT");
    else
      std::snprintf(line, sizeof line, "  %-40s %12.4g %12s\n", q.key.c_str(), q.computed, "(reported)");
    out += line;
  }
  out += "  reference: " + r.reference_source + "\n";
  for (const auto& ref : r.references) {
    out += "    " + ref.source;
    for (const auto& [key, v] : ref.values) {
      std::snprintf(line, sizeof line, " %s %.4g", key.c_str(), v);
      out += line;
    }
    out += ref.found_in.empty() ? "\n" : "\n      found in: " + ref.found_in + "\n";
  }
  std::snprintf(line, sizeof line, "  %s after %ld steps, %.1f s\n", r.pass ? "PASS" : "FAIL", r.steps, r.wall_s);
  out += line;
  return out;
}

}  // namespace koi::solver
