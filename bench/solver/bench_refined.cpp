// Cost of the refined grid (issue 23) in the HT window (ht_window_grid.hpp): one composite
// Poisson solve by either method (the uniform FFT solve at the same finest spacing is
// koi_solver_bench's BM_PoissonSolve/0/1536 and /0/3072), one time step split into its parts,
// per valid cell, and the uniform step at the same finest spacing, so that both are timed back
// to back. Results: docs/benchmarks.md, "Refined grid".
#include <cmath>
#include <random>

#include <benchmark/benchmark.h>

#include "ht_window_grid.hpp"

using namespace koi::solver;

namespace {

CompositeMethod method_of(int64_t arg) { return arg == 0 ? CompositeMethod::capacitance : CompositeMethod::gmres_sweep; }

// A composite solve of a random right-hand side (the hardest for the iteration: every
// wavelength at once) to the projection's tolerance, from a zero start. Arguments: levels,
// method (0 capacitance, 1 GMRES + FFT sweep).
void BM_CompositePoisson(benchmark::State& state) {
  const int levels = static_cast<int>(state.range(0));
  CompositeGrid grid(koi::bench::ht_window(), koi::bench::ht_patches(levels));
  CompositePoisson solver(grid, 1e-10, 200, method_of(state.range(1)));
  std::mt19937 rng(1);
  std::normal_distribution<double> n01;
  Eigen::VectorXd f(grid.cells().size());
  for (auto& x : f) x = n01(rng);
  for (auto _ : state) benchmark::DoNotOptimize(solver.solve(f)[0]);
  state.counters["cells"] = static_cast<double>(grid.cells().size());
  state.counters["iterations"] = solver.last_iterations();
  state.counters["capacitance_rows"] = solver.capacitance_size();
  state.counters["setup_cpu_s"] = solver.setup_cpu_s();
}
BENCHMARK(BM_CompositePoisson)->ArgsProduct({{2, 3}, {0, 1}})->Unit(benchmark::kMillisecond)->Iterations(5);

// A Lamb–Oseen dipole (cores 0.1 L) that crosses the patches' edges.
Vec2 dipole(const Vec2& x) {
  auto vortex = [&](const Vec2& c, double gamma) {
    const double rx = x.x() - c.x(), ry = x.y() - c.y(), r2 = rx * rx + ry * ry + 1e-12;
    const double k = gamma / (2 * M_PI * r2) * (1 - std::exp(-r2 / 0.01));
    return Vec2(-ry * k, rx * k);
  };
  return vortex(Vec2(0.3, 0.15), 0.2) + vortex(Vec2(0.3, -0.15), -0.2);
}

// Steps of the dipole; the counters are seconds per valid cell and
// step of each part (printed with an SI prefix: "120n" = 120 ns).
void BM_RefinedStep(benchmark::State& state) {
  const int levels = static_cast<int>(state.range(0));
  RefinedConfig rc;
  rc.base = koi::bench::ht_window();
  rc.patches = koi::bench::ht_patches(levels);
  rc.poisson_method = method_of(state.range(1));
  RefinedSimulation sim(rc);
  sim.set_velocity(dipole);
  sim.step();
  const RefinedTimings before = sim.timings();
  for (auto _ : state) sim.step();
  const RefinedTimings& t = sim.timings();
  const double cell_steps = static_cast<double>(sim.grid().cells().size()) * static_cast<double>(state.iterations());
  state.counters["advect_diffuse_s"] = (t.advect_diffuse_s - before.advect_diffuse_s) / cell_steps;
  state.counters["levels_s"] = (t.levels_s - before.levels_s) / cell_steps;
  state.counters["project_s"] = (t.project_s - before.project_s) / cell_steps;
  state.counters["iterations_per_projection"] =
      double(t.poisson_iterations - before.poisson_iterations) / double(t.projections - before.projections);
  state.counters["cells"] = static_cast<double>(sim.grid().cells().size());
}
BENCHMARK(BM_RefinedStep)
    ->ArgsProduct({{1, 2, 3}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(10);

// The uniform step with the same window, dipole and viscosity at the refined grid's finest
// spacing: argument 2 → 1536 × 768 (384 cells/L), 3 → 3072 × 1536 (768 cells/L).
void BM_UniformStepAtFinestSpacing(benchmark::State& state) {
  SolverConfig c = koi::bench::ht_window();
  const int ratio = 1 << (state.range(0) - 1);
  c.nx *= ratio, c.ny *= ratio, c.h_m /= ratio;
  Simulation sim(c);
  sim.set_velocity(dipole);
  sim.step();
  for (auto _ : state) sim.step();
  state.counters["cells"] = static_cast<double>(c.nx) * c.ny;
  state.counters["per_cell_step_s"] =
      benchmark::Counter(static_cast<double>(c.nx) * c.ny, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_UniformStepAtFinestSpacing)->Arg(2)->Arg(3)->Unit(benchmark::kMillisecond)->Iterations(10);

}  // namespace

BENCHMARK_MAIN();
