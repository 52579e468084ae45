// Cost of the swimmer's parts: the signed distance + deformation velocity over the body's box
// (what the solver asks every step) and one coupled solver step with the fish, at the window
// koi simulate uses (4 L x 2 L). Wall time per simulated T: see docs/benchmarks.md.
#include <benchmark/benchmark.h>

#include "koi/formats.hpp"
#include "koi/swimmer.hpp"

using namespace koi;
using namespace koi::swimmer;

namespace {

Case ht() { return read_case(std::string(KOI_CASES_DIR) + "/ht.json"); }

FishBody fish(const Case& c) {
  FishOptions o;
  o.length_m = c.length_m, o.period_s = c.kinematics.T_s;
  return FishBody(DeformingBody(c.kinematics, c.body, 200), o);
}

void BM_FishSampleBox(benchmark::State& st) {
  const Case c = ht();
  FishBody f = fish(c);
  f.set_time(0.3 * c.kinematics.T_s);
  const double h = c.length_m / st.range(0);
  const solver::Box b = f.bounds();
  std::vector<Vec2> pts;
  for (double y = b.lo_m.y() - 3 * h; y <= b.hi_m.y() + 3 * h; y += h)
    for (double x = b.lo_m.x() - 3 * h; x <= b.hi_m.x() + 3 * h; x += h) pts.emplace_back(x, y);
  std::vector<double> sd(pts.size());
  std::vector<Vec2> u(pts.size());
  for (auto _ : st) {
    f.sample(pts, sd, u);
    benchmark::DoNotOptimize(sd.data());
  }
  st.counters["points"] = static_cast<double>(pts.size());
  st.counters["ns_per_point"] = benchmark::Counter(static_cast<double>(pts.size()), benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_FishSampleBox)->Arg(64)->Arg(192)->Unit(benchmark::kMicrosecond);

void BM_CoupledStep(benchmark::State& st) {
  const Case c = ht();
  const int n = static_cast<int>(st.range(0));
  solver::SolverConfig cfg;
  cfg.h_m = c.length_m / n;
  cfg.nx = 4 * n, cfg.ny = 2 * n;
  cfg.origin_m = -0.5 * cfg.h_m * Vec2(cfg.nx, cfg.ny);
  cfg.density_kg_m3 = c.fluid.density_kg_m3;
  cfg.kinematic_viscosity_m2_s = c.length_m * c.length_m / (c.reynolds() * c.kinematics.T_s);
  use_fish_penalization(cfg);  // as koi simulate runs it, with st.range(2) passes
  cfg.penalization_passes = static_cast<int>(st.range(2));
  cfg.max_dt_s = 0.4 * cfg.h_m / (1.2 * c.length_m / c.kinematics.T_s);
  cfg.follow_body = 0;
  cfg.threads = static_cast<int>(st.range(1));
  solver::Simulation sim(cfg);
  sim.add_body(std::make_unique<FishBody>(fish(c)));
  for (int k = 0; k < 5; ++k) sim.step();
  for (auto _ : st) sim.step();
  st.counters["cells"] = static_cast<double>(cfg.nx) * cfg.ny;
  st.counters["steps_per_T"] = c.kinematics.T_s / sim.last_step().dt_s;
}
// Args: cells per L, threads, penalize-project passes (koi simulate: 2).
BENCHMARK(BM_CoupledStep)
    ->Args({64, 1, 2})->Args({128, 1, 1})->Args({128, 1, 2})->Args({192, 1, 2})->Args({192, 1, 4})
    ->Args({192, 2, 2})
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
