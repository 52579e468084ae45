// Time to fit one bout (200 frames x 21 points, the paper's MT case with 1 % L noise) on one
// core, and a 200-bout batch on all cores. Goal (issue 4): under 0.2 s per bout on one core.
#include <benchmark/benchmark.h>

#include <chrono>
#include <ctime>
#include <filesystem>
#include <fstream>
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

// What a lab's folder holds (issue 22): every file of ../shared/data/real/trackers in its native
// format (DeepLabCut CSV and HDF5, SLEAP CSV, HDF5 and .slp), each with the settings a manifest
// gives it, fitted as one batch on two threads with every burst a bout. Skipped when the folder
// is absent. Counters: bouts (summary.csv rows), wall and CPU seconds per bout.
void BM_RealTrackerBatch(benchmark::State& state) {
  const std::string root = std::string(KOI_SHARED_DATA_DIR) + "/trackers/";
  if (!std::filesystem::exists(root + "prickleback_sleap.csv")) {
    state.SkipWithError((root + " not found (real data are not in the repository)").c_str());
    return;
  }
  const std::string dir = test::temp_dir("bench_trackers");
  const std::string flume_parts = R"("parts": ["snout", "hyoid", "pelvic_fin_base", "anus", "peduncle", "dorsal_caudal"])";
  std::string manifest = "[";
  for (const char* f : {"01101", "01105", "01108", "01109", "01110", "01128"})
    manifest += std::string(R"({"bout": "larva)") + f + R"(", "input": ")" + root + "deepdanio_larvae/" + f +
                R"(.csv", "fps": 1000, "px_per_m": 45400}, )";
  manifest += R"({"bout": "prickleback", "input": ")" + root + R"(prickleback_sleap.csv", "fps": 60, "length_m": 0.1}, )";
  manifest += R"({"bout": "flume060", "input": ")" + root + R"(zebrafish_flume_060rpm.analysis.csv", "fps": 50, "length_m": 0.03, )" +
              flume_parts + "}, ";
  manifest += R"({"bout": "flume030", "input": ")" + root +
              R"(zebrafish_flume_030rpm.analysis.csv", "fps": 50, "length_m": 0.03, "parts": ["snout", "hyoid", "pelvic_fin_base", "anus", "peduncle"]}, )";
  manifest += R"({"bout": "mouse_h5", "input": ")" + root + R"(mouse_openfield_CollectedData.h5", "fps": 30}, )";
  manifest += R"({"bout": "mouse_csv", "input": ")" + root + R"(mouse_openfield_CollectedData.csv", "fps": 30}, )";
  manifest += R"({"bout": "flies_h5", "input": ")" + root + R"(flies.analysis.h5", "fps": 30, "track": 0}, )";
  manifest += R"({"bout": "flies_slp", "input": ")" + root + R"(flies_clip.predictions.slp", "fps": 30, "track": 0}])";
  write_file_atomic(dir + "/bouts.json", manifest);
  const auto jobs = fit::read_manifest(dir + "/bouts.json");
  int bouts = 0;
  double wall_s = 0.0, cpu_s = 0.0;
  for (auto _ : state) {
    // Process CPU time, the pool's threads included (the benchmark's own CPU time is its thread's).
    const std::clock_t c0 = std::clock();
    const auto t0 = std::chrono::steady_clock::now();
    fit::BatchOptions o;
    o.out_dir = dir + "/out";
    o.force = true;
    o.threads = static_cast<int>(state.range(0));
    fit::run_batch(jobs, o);
    wall_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    cpu_s += static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
    bouts = -1;
    std::ifstream in(o.out_dir + "/summary.csv");
    for (std::string line; std::getline(in, line);) ++bouts;
  }
  state.counters["bouts"] = bouts;
  const double n = static_cast<double>(state.iterations()) * bouts;
  state.counters["wall_s_per_bout"] = wall_s / n;
  state.counters["cpu_s_per_bout"] = cpu_s / n;
  if (state.range(1)) std::filesystem::copy_file(dir + "/out/summary.csv", "real_trackers_summary.csv",
                                                 std::filesystem::copy_options::overwrite_existing);
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_RealTrackerBatch)->Args({2, 1})->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
