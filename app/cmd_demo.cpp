// koi demo: a realistic sample made on the fly — simulate the HT case, film the simulated swim
// with the renderer (camera noise, uneven light, specks), then `koi run` on that video.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <numbers>

#include <CLI/CLI.hpp>

#include "cli_common.hpp"
#include "koi/render.hpp"
#include "koi/swimmer.hpp"
#include "pipeline.hpp"

namespace koi::cli {

namespace fs = std::filesystem;

void register_demo(CLI::App& app) {
  struct Args {
    std::string out_dir = "koi-demo";
    std::string case_path = std::string(KOI_SOURCE_DIR) + "/data/cases/ht.json";
    int cells_per_length = 64;
    bool force = false;
  };
  auto a = std::make_shared<Args>();
  auto* cmd = app.add_subcommand("demo", "Build a sample (simulate HT, render its video) and run the whole pipeline on it");
  cmd->add_option("-o,--output", a->out_dir, "Demo folder")->capture_default_str();
  cmd->add_option("--case", a->case_path, "Case to film (koi.case/1)")->capture_default_str()->check(CLI::ExistingFile);
  cmd->add_option("--cells-per-length", a->cells_per_length, "Demo simulation resolution, cells per body length")->capture_default_str()->check(CLI::Range(16, 1024));
  cmd->add_flag("--force", a->force, "Redo every stage");
  cmd->callback([a] {
    check_distinct_paths({{"--case", a->case_path}}, outputs_in({"-o", a->out_dir}, {"sample", "run"}));
    check_output_folder({"-o", a->out_dir});
    const fs::path dir(a->out_dir), sample = dir / "sample";
    fs::create_directories(sample);
    Case c = read_case(a->case_path);
    const std::string video_stem = checked_file_name(c.name, a->case_path, "name");  // stays inside sample/
    c.kinematics.burst_envelope.cycles = 1;
    // The film starts half a period before the burst, as a recording would: the tracked state at
    // the burst onset is then an interior value of the smoothed kinematics, not an end value.
    c.kinematics.burst_envelope.onset_T = 0.5;
    // Eq. (1)'s phase runs on the film's clock; keep the case's phase at the burst onset, or the
    // half-period delay would mirror the stroke (HT would turn left instead of the paper's right).
    c.kinematics.phi0_rad -= 2.0 * std::numbers::pi * c.kinematics.burst_envelope.onset_T;

    // 1. The "experiment": the case swimming freely at demo resolution.
    const fs::path sim_dir = sample / "sim";
    if (a->force || !fs::exists(sim_dir / "trajectory.csv")) {
      swimmer::SimulateOptions so;
      so.cells_per_length = a->cells_per_length;
      so.cycles = 1;
      so.periodic_tolerance = 0.0;  // one cycle from rest is the demo's "experiment"
      so.domain_length_L = 4.0, so.domain_height_L = 2.0;  // it hardly turns in one cycle
      so.stop = &interrupted;
      ProgressLine line("demo: simulate " + c.name);
      so.progress = [&](const swimmer::SimulateOptions::Progress& p) {
        line.update(p.end_T > 0 ? p.t_T / p.end_T : 0.0, std::to_string(static_cast<int>(p.steps_per_s)) + " steps/s");
      };
      swimmer::SimulateResult r = swimmer::simulate(c, a->case_path, so, sim_dir.string());
      line.finish();
      if (!r.finished) throw Interrupted("interrupted; rerun koi demo to resume");
    }

    // 2. Film it: the simulated c.m. path and heading drive the renderer, centred in the image.
    const fs::path video = sample / (video_stem + "_demo.avi");
    const fs::path truth_path = sample / "truth_trajectory.csv";
    if (a->force || !fs::exists(video) || !fs::exists(truth_path)) {
      auto samples = Trajectory::read_samples_csv((sim_dir / "trajectory.csv").string());
      RenderOptions ro;
      ro.fps = 100;
      ro.pixels_per_metre = 4000;
      ro.noise_sigma = 0.02;
      ro.blur_px = 0.8;
      ro.uneven_light = 0.3;
      ro.specks = 25;
      ro.dark_corners = 0.35;
      // A caudal fin, as on a real fish and as the tracker is specified for (docs/tracking.md).
      // Without it the NACA tail tip thins below a pixel and the tracker ends the midline 2.2 % L
      // short of it, which biases the fit (docs/pipeline.md, "Closed loop"). The fin is
      // appearance only: koi run simulates the NACA0012 body and takes the tracked c.m. with its
      // mass distribution, not the filmed widths.
      ro.caudal_fin = true;
      ro.frames = static_cast<int>(samples.back().t_s * ro.fps);
      Vec2 lo = samples.front().cm_m, hi = lo;
      for (const auto& s : samples) lo = lo.cwiseMin(s.cm_m), hi = hi.cwiseMax(s.cm_m);
      Vec2 centre(ro.width_px / 2.0 / ro.pixels_per_metre, -ro.height_px / 2.0 / ro.pixels_per_metre);
      for (auto& s : samples) s.cm_m += centre - 0.5 * (lo + hi);
      // The first simulation's c.m. path and heading in the film's world frame (metres, y up,
      // the frame koi run's tracked positions are in): what the closed-loop test compares with.
      std::string truth = "t_s,x_m,y_m,heading_deg\n";
      char row[128];
      for (const auto& s : samples) {
        std::snprintf(row, sizeof row, "%.9g,%.9g,%.9g,%.9g\n", s.t_s, s.cm_m.x(), s.cm_m.y(), s.heading_rad * 180.0 / std::numbers::pi);
        truth += row;
      }
      write_file_atomic(truth_path.string(), truth);
      ProgressLine line("demo: render " + video.string());
      RenderResult rr = render_video(c, Trajectory::from_samples(samples), ro, video.string(),
                                     [&](double f) { line.update(f); });
      line.finish();
      write_midlines(rr.truth, (sample / "truth.json").string());
    }

    // 3. The pipeline on the video, as a user would run it.
    RunOptions run;
    run.video = video.string();
    run.out_dir = (dir / "run").string();
    run.track.fps = 100;
    run.track.pixels_per_metre = 4000;
    run.cells_per_length = a->cells_per_length;
    run.force = a->force;
    run.demo = true;
    run.command_line = invocation;
    std::string html = run_pipeline(run);
    std::printf("koi demo: sample video %s\nkoi demo: report %s\n", video.string().c_str(), html.c_str());
  });
}

}  // namespace koi::cli
