// Time to fit one bout (200 frames x 21 points, the paper's MT case with 1 % L noise) on one
// core, and a 200-bout batch on all cores. Goal (issue 4): under 0.2 s per bout on one core.
#include <benchmark/benchmark.h>

#include <thread>

#include "synth.hpp"

namespace {
using namespace koi;

test::Synth bout(const std::string& name, unsigned seed) {
  test::Synth s;
  s.c = test::paper_case(name);
  s.start_T = -0.3;
  s.end_T = name == "mt" ? 2.7 : 1.7;
  s.fps = 200 / ((s.end_T - s.start_T) * s.c.kinematics.T_s);  // 200 frames
  s.noise_L = 0.01;
  s.seed = seed;
  return s;
}

void BM_FitOneBout(benchmark::State& state, const std::string& name) {
  std::string dir = test::temp_dir("bench_" + name);
  write_midlines_csv(test::synth_midlines(bout(name, 1)), dir + "/bout.csv");
  auto rec = fit::read_recording(dir + "/bout.csv");
  int frames = 0;
  for (auto _ : state) {
    auto r = fit::fit_recording(rec);
    frames = r.frames;
    benchmark::DoNotOptimize(r.rms_residual_L);
  }
  state.counters["frames"] = frames;
  state.counters["points"] = rec.num_points();
  std::filesystem::remove_all(dir);
}
BENCHMARK_CAPTURE(BM_FitOneBout, mt, std::string("mt"))->Unit(benchmark::kMillisecond)->MinTime(3.0);
BENCHMARK_CAPTURE(BM_FitOneBout, ht, std::string("ht"))->Unit(benchmark::kMillisecond)->MinTime(3.0);

void BM_Batch200(benchmark::State& state) {
  std::string dir = test::temp_dir("bench_batch");
  std::vector<fit::BoutJob> jobs;
  for (int b = 0; b < 200; ++b) {
    std::string name = std::to_string(b);
    name.insert(0, 1, 'b');
    std::string path = (std::filesystem::path(dir) / "in" / (name + ".csv")).string();
    std::filesystem::create_directories(std::filesystem::path(dir) / "in");
    write_midlines_csv(test::synth_midlines(bout(b % 2 ? "ht" : "mt", b + 1)), path);
    fit::BoutJob job;
    job.bout = name;
    job.input = path;
    jobs.push_back(job);
  }
  for (auto _ : state) {
    fit::BatchOptions o;
    o.out_dir = dir + "/out";
    o.force = true;
    o.threads = static_cast<int>(state.range(0));
    auto rep = fit::run_batch(jobs, o);
    state.counters["fitted"] = rep.fitted;
  }
  state.counters["threads"] = static_cast<double>(state.range(0));
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_Batch200)->Arg(2)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
