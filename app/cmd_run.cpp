// koi run VIDEO -o DIR: track → segment → fit → simulate → report (docs/pipeline.md); koi run
// FOLDER -o DIR: the same on every video of a folder, with an index (video_folder.hpp).
#include <filesystem>

#include <CLI/CLI.hpp>

#include "cli_common.hpp"
#include "koi/fitting.hpp"
#include "pipeline.hpp"
#include "video_folder.hpp"

namespace koi::cli {

void register_run(CLI::App& app) {
  struct Args {
    RunOptions run;
    std::string polarity = "auto", background = "auto";
    std::vector<double> flow;
    std::string manifest, only;
    int jobs = 1;
    bool index = false, snakefile = false;
  };
  auto a = std::make_shared<Args>();
  auto* cmd = app.add_subcommand("run",
                                 "The whole pipeline: track, segment bouts, fit, simulate each bout, report.\n"
                                 "  koi run VIDEO -o DIR     one video (or an image folder / glob) into the run folder DIR\n"
                                 "  koi run FOLDER -o DIR    every video of FOLDER into DIR/<video name>/, then DIR/index.html\n"
                                 "                           and DIR/index.csv; finished runs are skipped on a rerun");
  cmd->add_option("video", a->run.video, "Video file, image folder/glob, or a folder of videos")->required();
  cmd->add_option("-o,--output", a->run.out_dir, "Run folder: every stage's output is kept here (a folder of videos: one run folder per video)")->required();
  cmd->add_option("--jobs", a->jobs, "A folder of videos: videos run at once (the cores split between them)")->capture_default_str()->check(CLI::Range(1, 256));
  cmd->add_option("--manifest", a->manifest, "A folder of videos: per-video options, JSON (default FOLDER/koi.videos.json if present)")->check(CLI::ExistingFile);
  cmd->add_option("--only", a->only, "A folder of videos: run only this video of it (its file name in FOLDER), as the batch would; exits 0 once its outcome is recorded")->option_text("VIDEO");
  cmd->add_flag("--index", a->index, "A folder of videos: only (re)build DIR/index.html and DIR/index.csv from the run folders");
  cmd->add_flag("--snakefile", a->snakefile, "A folder of videos: only write DIR/Snakefile, the batch as a Snakemake workflow (docs/pipeline.md)");
  cmd->add_option("--fps", a->run.track.fps, "Frame rate in frames per second (overrides the container's)")->check(CLI::PositiveNumber);
  cmd->add_option("--pixels-per-metre", a->run.track.pixels_per_metre, "Image scale in pixels per metre")->check(CLI::PositiveNumber);
  cmd->add_option("--body-length", a->run.track.body_length_m, "Body length in metres (scale from the median tracked length)")->check(CLI::PositiveNumber);
  cmd->add_option("--roi", a->run.track.roi_mask_path, "Region-of-interest mask image (non-zero where the fish may be)")->check(CLI::ExistingFile);
  cmd->add_option("--polarity", a->polarity, "dark (fish darker than background), light, or auto")->check(CLI::IsMember({"auto", "dark", "light"}))->capture_default_str();
  cmd->add_option("--background", a->background, "auto (flat or static, whichever tracks more sampled frames), flat (backlit/uniform, moving camera ok), median or static (static camera)")->check(CLI::IsMember({"auto", "flat", "median", "static"}))->capture_default_str();
  cmd->add_option("--points", a->run.track.points, "Midline points, snout to tail tip (count)")->check(CLI::Range(5, 64))->capture_default_str();
  cmd->add_option("--flow-velocity", a->flow, "Flume: water velocity VX VY in m/s, image axes (x right, y down); tracked velocities become relative to the water")->expected(2);
  cmd->add_option("--cells-per-length", a->run.cells_per_length, "Simulation grid cells per body length (default: the simulator's production value)")->check(CLI::Range(16, 4096));
  cmd->add_option("--domain-length", a->run.domain_length_L, "Simulation window width in body lengths (default: the simulator's)")->check(CLI::NonNegativeNumber);
  cmd->add_option("--body", a->run.body_profile, "Simulated body: NACA00xx (default NACA0012, the paper's model) or 'tracked' (half-widths measured from the video)")->capture_default_str();
  cmd->add_flag("--verify", a->run.verify, "Simulate each bout on three grids and report its discretization error (koi simulate --verify)");
  cmd->add_option("--ensemble", a->run.ensemble,
                  "Simulate each bout N more times with Eq. (1) drawn from its fit's covariance; the report shows the 95 % interval as \"± fit\" (16 is a usual N)")
      ->check(CLI::Range(2, 1000));
  cmd->add_flag("--force", a->run.force, "Redo every stage even if its inputs have not changed");
  cmd->callback([a, cmd] {
    if (std::filesystem::is_directory(a->run.video) && is_video_folder(a->run.video)) {
      VideoFolderOptions vo;
      vo.folder = a->run.video;
      vo.out_dir = a->run.out_dir;
      vo.manifest = a->manifest;
      vo.jobs = a->jobs;
      vo.force = a->run.force;
      vo.command_line = invocation;
      vo.only_video = a->only;
      vo.index_only = a->index;
      vo.snakefile = a->snakefile;
      if ((!a->only.empty()) + a->index + a->snakefile > 1) throw Error("--only, --index and --snakefile: choose one");
      // Every other flag given goes to each video's own koi run, as typed.
      for (const CLI::Option* opt : cmd->get_options()) {
        const std::string name = opt->get_name();
        if (opt->count() == 0 || name.empty() || name == "video" || name == "--output" || name == "--jobs" ||
            name == "--manifest" || name == "--help" || name == "--only" || name == "--index" || name == "--snakefile")
          continue;
        vo.flags.push_back({name, opt->get_items_expected() == 0 ? std::vector<std::string>{} : opt->results()});
      }
      run_video_folder(vo);
      return;
    }
    if (a->jobs != 1 || !a->manifest.empty() || !a->only.empty() || a->index || a->snakefile)
      throw Error(a->run.video + ": --jobs, --manifest, --only, --index and --snakefile are for a folder of videos, and this is not one");
    if (a->polarity == "dark") a->run.track.polarity = tracking::Polarity::dark_on_light;
    if (a->polarity == "light") a->run.track.polarity = tracking::Polarity::light_on_dark;
    a->run.track.background = tracking::parse_background(a->background);
    if (a->flow.size() == 2) {
      a->run.flow_velocity_m_s = Vec2(a->flow[0], -a->flow[1]);  // image y is down
      fit::check_flow_velocity(*a->run.flow_velocity_m_s, "--flow-velocity");  // before hours of tracking
    }
    a->run.command_line = invocation;
    const PathArg dir{"-o", a->run.out_dir};
    check_distinct_paths({{"the video", a->run.video}, {"--roi", a->run.track.roi_mask_path}},
                         outputs_in(dir, {"run.json", "report.html", "tracking", "tracking/midlines.json",
                                          "tracking/midlines.csv", "bouts", "report"}));
    check_output_folder(dir);
    std::string html = run_pipeline(a->run);
    std::printf("report: %s\n", html.c_str());
  });
}

}  // namespace koi::cli
