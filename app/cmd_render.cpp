// koi render: a silhouette video of a case with ground-truth midlines.
#include <cmath>
#include <filesystem>
#include <numbers>

#include <CLI/CLI.hpp>

#include "cli_common.hpp"
#include "koi/formats.hpp"
#include "koi/render.hpp"

namespace koi::cli {

void register_render(CLI::App& app) {
  struct Args {
    std::string case_path, output, truth, truth_csv, trajectory;
    RenderOptions o;
    double speed_L_per_s = 1.5, heading_deg = 0.0, turn_rate_deg_per_s = 0.0;
  };
  auto args = std::make_shared<Args>();
  auto* cmd = app.add_subcommand("render", "Render a top-view silhouette video of a case with ground-truth midlines");
  cmd->add_option("case", args->case_path, "Case file (koi.case/1 or koi.fit/1 JSON)")->required()->check(CLI::ExistingFile);
  cmd->add_option("-o,--output", args->output, "Output video (.avi MJPEG, .mp4) or a folder for PNG frames")->required();
  cmd->add_option("--truth", args->truth, "Truth midlines, koi.midlines/1 JSON (default: <output>_truth.json)");
  cmd->add_option("--truth-csv", args->truth_csv, "Truth midlines as CSV: frame,time_s,point,x_px,y_px,x_m,y_m,half_width_px,quality,flag");
  cmd->add_option("--trajectory", args->trajectory, "Whole-body path CSV with columns t_s,x_m,y_m,heading_deg (c.m. in metres, y up; heading in degrees ccw)");
  cmd->add_option("--speed", args->speed_L_per_s, "Speed of the default straight path, body lengths per second")->capture_default_str();
  cmd->add_option("--heading-deg", args->heading_deg, "Heading of the default path, degrees ccw from image +x")->capture_default_str();
  cmd->add_option("--turn-rate", args->turn_rate_deg_per_s, "Turn rate of the default path, degrees per second (ccw > 0)")->capture_default_str();
  cmd->add_option("--width", args->o.width_px, "Image width, pixels")->capture_default_str()->check(CLI::Range(16, 16384));
  cmd->add_option("--height", args->o.height_px, "Image height, pixels")->capture_default_str()->check(CLI::Range(16, 16384));
  cmd->add_option("--fps", args->o.fps, "Frames per second")->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--frames", args->o.frames, "Number of frames (default: one burst-and-coast cycle, or 1 s cruising)")->check(CLI::NonNegativeNumber);
  cmd->add_option("--start-T", args->o.start_T, "Kinematic time of the first frame, units of the period T")->capture_default_str();
  cmd->add_option("--pixels-per-metre", args->o.pixels_per_metre, "Image scale, pixels per metre")->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--points", args->o.midline_points, "Truth midline points, snout to tail tip")->capture_default_str()->check(CLI::Range(2, 1000));
  cmd->add_flag("--light-on-dark", args->o.light_on_dark, "Bright fish on a dark background (default: dark on light)");
  cmd->add_option("--contrast", args->o.contrast, "Fish/background intensity difference, fraction of full scale (0..0.8)")->capture_default_str()->check(CLI::Range(0.05, 0.8));
  cmd->add_option("--noise", args->o.noise_sigma, "Gaussian camera noise sigma, fraction of full scale")->capture_default_str()->check(CLI::Range(0.0, 0.5));
  cmd->add_option("--blur", args->o.blur_px, "Gaussian blur sigma, pixels")->capture_default_str()->check(CLI::Range(0.0, 20.0));
  cmd->add_option("--uneven-light", args->o.uneven_light, "Relative brightness variation across the image (0..1)")->capture_default_str()->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--specks", args->o.specks, "Number of dark specks of dirt on the background")->capture_default_str()->check(CLI::Range(0, 10000));
  cmd->add_option("--dark-corners", args->o.dark_corners, "Vignette strength in the corners (0..1)")->capture_default_str()->check(CLI::Range(0.0, 1.0));
  cmd->add_flag("!--no-fin", args->o.caudal_fin, "Do not draw the caudal fin");
  cmd->add_option("--seed", args->o.seed, "Random seed for noise and specks")->capture_default_str();
  cmd->callback([args] {
    std::filesystem::path out(args->output);
    const std::string truth = args->truth.empty()
                                  ? (out.parent_path() / (out.stem().string() + "_truth.json")).string()
                                  : args->truth;
    check_distinct_paths({{"the case", args->case_path}, {"--trajectory", args->trajectory}},
                         {{"-o", args->output}, {args->truth.empty() ? "the default --truth" : "--truth", truth},
                          {"--truth-csv", args->truth_csv}});
    Case c = read_case(args->case_path);
    RenderOptions& o = args->o;
    double duration_s = default_frame_count(c, o) / o.fps;
    Trajectory path = args->trajectory.empty()
                          ? default_trajectory(o, args->speed_L_per_s * c.length_m, duration_s,
                                               args->heading_deg * std::numbers::pi / 180,
                                               args->turn_rate_deg_per_s * std::numbers::pi / 180)
                          : Trajectory::read_csv(args->trajectory);
    ProgressLine progress("render " + args->output);
    RenderResult r = render_video(c, path, o, args->output, [&](double f) { progress.update(f); });
    progress.finish();
    write_midlines(r.truth, truth);
    if (!args->truth_csv.empty()) write_midlines_csv(r.truth, args->truth_csv);
    std::printf("wrote %s (%d frames, %dx%d, %.4g fps) and truth %s%s%s\n", args->output.c_str(), r.frames,
                o.width_px, o.height_px, o.fps, truth.c_str(), args->truth_csv.empty() ? "" : ", ",
                args->truth_csv.c_str());
  });
}

}  // namespace koi::cli
