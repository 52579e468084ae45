// koi track VIDEO -o midlines.json [--csv out.csv] [--overlay out.mp4]: fish midlines from video.
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "cli_common.hpp"
#include "koi/formats.hpp"
#include "koi/tracking.hpp"

namespace koi::cli {

namespace {

struct TrackArgs {
  std::string input, output, csv, overlay, polarity = "auto", background = "auto";
  std::vector<double> arena;
  tracking::TrackOptions opt;
};

void run_track(const TrackArgs& a) {
  check_distinct_paths({{"the video", a.input}, {"--roi", a.opt.roi_mask_path}, {"--camera-offsets", a.opt.camera_offsets_path}},
                       {{"-o", a.output}, {"--csv", a.csv}, {"--overlay", a.overlay}});
  tracking::TrackOptions opt = a.opt;
  if (a.polarity == "dark") opt.polarity = tracking::Polarity::dark_on_light;
  else if (a.polarity == "light") opt.polarity = tracking::Polarity::light_on_dark;
  else opt.polarity = tracking::Polarity::automatic;
  opt.background = tracking::parse_background(a.background);
  if (!a.arena.empty()) {
    if (a.arena.size() != 3 || !(a.arena[2] > 0)) throw Error("--arena: expected x,y,r in pixels with r > 0");
    opt.arena_x_px = a.arena[0], opt.arena_y_px = a.arena[1], opt.arena_radius_px = a.arena[2];
  }

  MidlineSet result;
  {
    ProgressLine line("track");
    int last_total = 0;
    result = tracking::track(
        a.input, opt,
        [&](int done, int total) {
          last_total = total;
          line.update(total > 0 ? std::min(1.0, static_cast<double>(done) / total) : 0.0,
                      std::to_string(done) + " frames");
        },
        [] { return interrupted.load(); });
    line.finish(std::to_string(result.frames.size()) + " frames" +
                (last_total > 0 ? " of " + std::to_string(last_total) : ""));
  }
  // Write what was computed before judging it, so nothing is lost.
  write_midlines(result, a.output);
  if (!a.csv.empty()) write_midlines_csv(result, a.csv);
  warn_if_truncated(result, a.input, a.output);
  int good = 0;
  for (const auto& f : result.frames) good += f.ok() ? 1 : 0;
  std::fprintf(stderr, "koi track: %d of %zu frames tracked (fps %.6g from %s, %.6g px/m) -> %s\n", good,
               result.frames.size(), result.fps, result.fps_source.c_str(), result.pixels_per_metre,
               a.output.c_str());
  std::fprintf(stderr, "koi track: background %s\n",
               result.meta.value("background_choice", result.meta.value("background", std::string("?"))).c_str());
  if (!a.overlay.empty() && !interrupted) {
    ProgressLine line("overlay");
    tracking::write_overlay(
        a.input, result, a.overlay,
        [&](int done, int total) { line.update(total > 0 ? static_cast<double>(done) / total : 0.0); },
        [] { return interrupted.load(); });
    line.finish(a.overlay);
  }
  if (interrupted) throw Interrupted("interrupted; the frames tracked so far are in " + a.output);
  if (good == 0) throw Error(a.input + ": no fish was tracked in any frame (see the flags in " + a.output + ")");
}

}  // namespace

void register_track(CLI::App& app) {
  auto args = std::make_shared<TrackArgs>();
  CLI::App* cmd = app.add_subcommand("track", "Track the fish's midline in a video or image sequence");
  cmd->add_option("input", args->input, "Video file (AVI, MP4, MOV, ...), image folder, or glob such as 'shots/*.png'")
      ->required();
  cmd->add_option("-o,--output", args->output, "Midlines out (koi.midlines/1 JSON)")->required();
  cmd->add_option("--csv", args->csv,
                  "Also write one row per point: frame,time_s,point,x_px,y_px,x_m,y_m,half_width_px,quality,flag");
  cmd->add_option("--overlay", args->overlay, "Also write the video with the midline drawn on (.mp4, .avi)");
  cmd->add_option("--fps", args->opt.fps, "Frame rate in frames per second (overrides the container's)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--pixels-per-metre", args->opt.pixels_per_metre, "Image scale in pixels per metre")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--body-length", args->opt.body_length_m,
                  "Fish body length in metres; the scale becomes median tracked length / this")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--points", args->opt.points, "Midline points, snout to tail tip (count, default 21)")
      ->check(CLI::Range(2, 1000));
  cmd->add_option("--polarity", args->polarity, "dark (fish darker than background), light, or auto")
      ->check(CLI::IsMember({"auto", "dark", "light"}));
  cmd->add_option("--background", args->background,
                  "auto (default: flat or static, whichever tracks more sampled frames; says which), flat "
                  "(uniform/backlit, also with a moving camera), median (static camera: median of sampled frames) or "
                  "static (static camera; robust to a resting fish, changing light and moving stimuli)")
      ->check(CLI::IsMember({"auto", "flat", "median", "static"}));
  cmd->add_option("--threshold", args->opt.threshold_contrast,
                  "Segmentation threshold as a fraction of the background brightness, 0..1 (default: automatic)")
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--edge-fraction", args->opt.edge_fraction,
                  "Outline where the contrast is this fraction of the fish's own contrast, 0..1 (default 0.5)")
      ->check(CLI::Range(0.01, 0.99));
  cmd->add_option("--roi", args->opt.roi_mask_path,
                  "Region-of-interest mask image, same size as the video (white pixels: search here)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--arena", args->arena,
                  "Round arena (dish, well) as x,y,r in pixels: search only inside it; a fish touching its edge is flagged")
      ->delimiter(',')
      ->expected(3);
  cmd->add_option("--camera-offsets", args->opt.camera_offsets_path,
                  "CSV frame,x_m,y_m: world position in metres of image point (0,0) (top-left pixel centre), per frame")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--head-fixed", args->opt.head_fixed,
                "Head-fixed preparation (head pinned, tail free): the head is the end that stays put; the output says "
                "it has no free-swimming trajectory (meta head_fixed)");
  cmd->add_option("--median-samples", args->opt.median_samples, "Frames sampled for --background auto, median or static (count, default 25)")
      ->check(CLI::Range(3, 1000));
  cmd->callback([args] { run_track(*args); });
}

}  // namespace koi::cli
