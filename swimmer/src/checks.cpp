// The checks `koi simulate` makes before it starts, and its up-front cost estimate: a case whose
// run would take years (T_s = 1e9 s makes the viscous time step tiny) or more memory than the
// machine has is refused with the numbers instead of running without end (docs/pipeline.md,
// "Errors and safety"). `koi simulate --check` runs exactly these.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <unistd.h>

#include "koi/swimmer.hpp"

namespace koi::swimmer {

namespace {

// Solver cost per cell and time step on one core at two penalize -> project passes (HT at 192
// cells/L: 29.3 ms for 768 x 384 cells, docs/benchmarks.md), and per extra pass.
constexpr double kCpuPerCellStep_s = 100e-9;
constexpr double kCpuPerCellStepPerExtraPass_s = 30e-9;
// Memory: the fields, their copies for the two Heun stages, the Poisson solver's work arrays and
// the body's masks per cell, above the program's own. Measured: maximum resident size of `koi
// simulate data/cases/ht.json --cells-per-length N` (4 L x 2 L) at N = 64, 256, 512: 77.6, 142.7,
// 356 MB, i.e. 139 bytes per cell above about 73 MB.
constexpr double kBytesPerCell = 140.0;
constexpr double kBaseBytes = 75e6;
// Beyond these a run is refused unless forced: ten million steps, or a month of one core.
constexpr double kMaxSteps = 1e7;
constexpr double kMaxCpu_s = 30 * 86400.0;
// Far from the origin the grid's cell positions lose their digits in double precision.
constexpr double kMaxPosition_L = 1e6;

std::string human_duration(double s) {
  char b[64];
  if (s < 120) std::snprintf(b, sizeof b, "%.0f s", s);
  else if (s < 7200) std::snprintf(b, sizeof b, "%.0f min", s / 60);
  else if (s < 2 * 86400) std::snprintf(b, sizeof b, "%.1f h", s / 3600);
  else if (s < 2 * 365 * 86400.0) std::snprintf(b, sizeof b, "%.0f days", s / 86400);
  else std::snprintf(b, sizeof b, "%.3g years", s / (365 * 86400.0));
  return b;
}

double physical_memory_bytes() {
  const long pages = sysconf(_SC_PHYS_PAGES), size = sysconf(_SC_PAGE_SIZE);
  return pages > 0 && size > 0 ? static_cast<double>(pages) * size : 0.0;
}

}  // namespace

// The case itself, apart from any grid: what koi simulate, koi study and the ensemble members
// check. Only kinematics/ is needed, so the study-spec fuzz target (tests/fuzz) links this file.
void check_case(const Case& c, const std::string& path) {
  const auto& k = c.kinematics;
  auto bad = [&](const std::string& what) { throw std::runtime_error(path + ": " + what); };
  if (!(c.length_m > 0)) bad("body length must be positive");
  if (!(k.T_s > 0)) bad("undulation period T_s must be positive");
  if (!(c.fluid.density_kg_m3 > 0)) bad("fluid density must be positive");
  if (!(c.reynolds() > 0) || !std::isfinite(c.reynolds())) bad("Reynolds number must be positive and finite");
  if (!(k.lambda_L > 0)) bad("wave length lambda_L must be positive");
  if (!(k.A_max_L >= 0) || k.A_max_L > 0.5) bad("A_max_L must lie in [0, 0.5]");
  if (!(k.burst_envelope.cycle_T() > 0)) bad("burst_T + coast_T must be positive");
  // The outline must not fold over itself: it does where |curvature| · w reaches 1. The limit
  // keeps a margin below that, which 65 instants of a cycle and 200 midline nodes could otherwise
  // just miss between them.
  constexpr double kFoldLimit = 0.95;
  const double cyc = k.burst_envelope.cycle_T();
  const DeformingBody body(k, c.body, 200);  // one body: its recoil-angle table grows with t
  for (int q = 0; q <= 64; ++q) {
    const double t = k.burst_envelope.onset_T + cyc * q / 64.0;
    BodyState st;
    try {
      st = body.at(t);
    } catch (const std::exception& e) {
      bad(std::string("the body cannot make this deformation: ") + e.what());
    }
    const size_t n = st.tangent.size();
    for (size_t i = 1; i + 1 < n; ++i) {
      const Vec2 dt = st.tangent[i + 1] - st.tangent[i - 1];
      const double kappa = dt.norm() / (st.s_L[i + 1] - st.s_L[i - 1]);
      if (kappa * st.half_width_L[i] >= kFoldLimit) {
        char m[240];
        std::snprintf(m, sizeof m,
                      "the body folds over itself at s = %.3f L, t/T = %.3f (curvature x half-width = %.2f, at or above "
                      "the limit %.2f; the outline folds at 1); reduce A_max_L or increase lambda_L",
                      st.s_L[i], t, kappa * st.half_width_L[i], kFoldLimit);
        bad(m);
      }
    }
  }
}

std::string RunEstimate::describe() const {
  char b[200];
  std::snprintf(b, sizeof b, "%ld x %ld cells, about %.3g time steps, %.3g GB, %s of one core", nx, ny, steps,
                memory_bytes / 1e9, human_duration(cpu_s).c_str());
  return b;
}

RunEstimate check_run(const Case& c, const std::string& path, const SimulateOptions& o) {
  auto bad = [&](const std::string& what) { throw std::runtime_error(path + ": " + what); };
  const auto& sim = c.simulation;
  RunEstimate e;
  e.cells_per_length = o.cells_per_length > 0 ? o.cells_per_length
                                              : (sim.cells_per_length > 0 ? sim.cells_per_length : kDefaultCellsPerLength);
  const int cycles = o.cycles > 0 ? o.cycles : (sim.cycles > 0 ? sim.cycles : 3);
  const double case_L = sim.domain_L > 0 ? sim.domain_L : 4.0;
  const double domain_L = o.domain_length_L > 0 ? o.domain_length_L : case_L;
  const double domain_h_L = o.domain_height_L > 0 ? o.domain_height_L
                                                  : domain_L * (sim.domain_height_L > 0 ? sim.domain_height_L : 0.5 * case_L) / case_L;
  if (e.cells_per_length < 16 || e.cells_per_length > 4096) bad("cells per length must lie in 16..4096");
  if (cycles > 10000) bad("cycles must lie in 1..10000");
  if (!(domain_L >= 2.0 && domain_L <= 100.0)) bad("the domain must be 2..100 L long");
  if (!(domain_h_L >= 1.0 && domain_h_L <= domain_L)) bad("the domain height must lie between 1 L and the domain length");
  if (!(o.cfl > 0 && o.cfl <= 1.0)) bad("CFL number must lie in (0, 1]");
  if (!(o.edge_width_cells >= 0.25 && o.edge_width_cells <= 4.0)) bad("the edge width must lie in 0.25..4 cells");
  if (o.penalization_passes < 1 || o.penalization_passes > 16) bad("the penalization passes must lie in 1..16");
  const double T = c.kinematics.T_s;
  if (!std::isfinite(o.initial_speed_L_per_s) || std::abs(o.initial_speed_L_per_s * T) > 5.0)
    bad("initial speed must be finite and below 5 L/T");
  if (!std::isfinite(o.initial_heading_deg)) bad("initial heading must be finite");
  if (!(o.initial_cm_L.allFinite() && o.initial_cm_L.cwiseAbs().maxCoeff() <= kMaxPosition_L)) {
    char m[200];
    std::snprintf(m, sizeof m, "the initial position (%.3g, %.3g) L lies beyond %.0e L from the origin, where the grid's "
                  "cells cannot be told apart in double precision", o.initial_cm_L.x(), o.initial_cm_L.y(), kMaxPosition_L);
    bad(m);
  }
  check_case(c, path);  // after the cheap checks: it deforms the body over a cycle

  e.nx = 2 * std::lround(0.5 * domain_L * e.cells_per_length);
  e.ny = 2 * std::lround(0.5 * domain_h_L * e.cells_per_length);
  const double cells = static_cast<double>(e.nx) * static_cast<double>(e.ny);
  // Time step bounds in units of T, as the solver applies them: CFL at the fastest deformation
  // velocity of a cycle (plus the initial speed), and explicit diffusion.
  const BurstEnvelope& be = c.kinematics.burst_envelope;
  const DeformingBody probe(c.kinematics, c.body, 200);
  double umax_L_per_T = std::abs(o.initial_speed_L_per_s) * T;
  for (int q = 0; q <= 50; ++q)
    for (const auto& v : probe.at(be.onset_T + be.cycle_T() * q / 50.0).deformation_velocity)
      umax_L_per_T = std::max(umax_L_per_T, v.norm());
  const double h_L = 1.0 / e.cells_per_length;
  const double dt_cfl_T = umax_L_per_T > 0 ? o.cfl * h_L / umax_L_per_T : INFINITY;
  const double dt_viscous_T = solver::SolverConfig{}.fourier * h_L * h_L * c.reynolds();
  const double end_T = std::max(0.0, be.onset_T + cycles * be.cycle_T());
  e.steps = end_T / std::min(dt_cfl_T, dt_viscous_T);
  e.memory_bytes = kBaseBytes + kBytesPerCell * cells;
  e.cpu_s = e.steps * cells * (kCpuPerCellStep_s + kCpuPerCellStepPerExtraPass_s * std::max(0, o.penalization_passes - 2));
  if (o.force) return e;
  const double ram = physical_memory_bytes();
  const bool too_long = !(e.steps <= kMaxSteps && e.cpu_s <= kMaxCpu_s);
  const bool too_big = ram > 0 && !(e.memory_bytes <= 0.8 * ram);
  if (too_long || too_big) {
    char why[200];
    if (too_big) std::snprintf(why, sizeof why, "more memory than this machine's %.3g GB", ram / 1e9);
    else if (dt_viscous_T < dt_cfl_T)
      std::snprintf(why, sizeof why, "the viscous limit at Re = %.3g makes the time step %.3g T", c.reynolds(), dt_viscous_T);
    else std::snprintf(why, sizeof why, "%.3g T to simulate in steps of %.3g T", end_T, dt_cfl_T);
    bad("refused before starting: the run would need " + e.describe() + " (" + why +
        "); check the case's values, or pass --force to koi simulate to run it anyway");
  }
  return e;
}

}  // namespace koi::swimmer
