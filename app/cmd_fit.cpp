// koi fit: Eq. (1) fitted to digitized midlines, one file or a batch (docs/fitting.md).
#include <cstdio>
#include <filesystem>

#include <CLI/CLI.hpp>

#include "cli_common.hpp"
#include "koi/fitting.hpp"

namespace koi::cli {

namespace {

struct FitArgs {
  std::string input, output, manifest, width_profile, loss = "huber", mode = "auto", bouts = "all";
  double X0 = -1.0, px_per_m = 0.0, units_per_m = 0.0;
  std::vector<double> flow;  // --flow-velocity VX VY, image axes
  int threads = 0, points = 0;
  bool force = false;
  fit::ReadOptions read;
  fit::FitOptions fit;
};

// One recording into one koi.fit/1, its summary line on stdout.
void fit_one(const FitArgs& a) {
  if (a.input.empty()) throw Error("give a midline file, a folder, or --manifest");
  check_distinct_paths({{"the midlines", a.input}, {"--width-profile", a.width_profile}}, {{"-o", a.output}});
  fit::Recording rec = fit::read_recording(a.input, a.read);
  if (a.points > 0 && rec.num_points() != a.points)
    throw Error(a.input + ": has " + std::to_string(rec.num_points()) + " points per midline, expected " +
                std::to_string(a.points));
  fit::FitResult r = fit::fit_recording(rec, a.fit);
  fit::write_fit(r, a.output);
  auto v = [&](const char* n) { const auto* p = r.find(n); return p ? p->value : 0.0; };
  auto se = [&](const char* n) { const auto* p = r.find(n); return p ? p->se : 0.0; };
  std::printf("%s: %s, %s, A_max %.4g ± %.2g L, lambda %.4g ± %.2g L, T %.4g ± %.2g s, phi0 %.4g ± %.2g rad, "
              "X0 %.3g L, RMS residual %.3g %% L, turning %.1f deg -> %s\n",
              a.input.c_str(), r.status.c_str(), r.mode.c_str(), v("A_max_L"),
              se("A_max_L"), v("lambda_L"), se("lambda_L"), v("T_s"), se("T_s"), v("phi0_rad"), se("phi0_rad"),
              v("X0_L"), 100 * r.rms_residual_L, r.body.turning_deg, a.output.c_str());
  for (const auto& w : r.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  if (r.status == "suspect")
    for (const auto& why : r.status_reasons) std::fprintf(stderr, "suspect: %s\n", why.c_str());
  if (!r.converged) throw Error(a.input + ": " + r.message + " (result written, flagged)");
}

// A folder or manifest of bouts into DIR (docs/fitting.md, "Batches").
void fit_batch(const FitArgs& a) {
  namespace fs = std::filesystem;
  std::vector<fit::BoutJob> jobs = a.manifest.empty() ? fit::scan_folder(a.input) : fit::read_manifest(a.manifest);
  if (jobs.empty()) throw Error((a.manifest.empty() ? a.input : a.manifest) + ": no bouts to fit");
  {
    const PathArg dir{"-o", a.output};
    std::vector<PathArg> inputs{{"--manifest", a.manifest}, {"--width-profile", a.width_profile}}, outputs{dir};
    for (const auto& j : jobs) {
      inputs.push_back({"the midlines of bout " + j.bout, j.input});
      for (const char* ext : {".fit.json", ".failed.json"}) outputs.push_back({"-o", (fs::path(a.output) / (j.bout + ext)).string()});
    }
    outputs.push_back({"-o", (fs::path(a.output) / "summary.csv").string()});
    check_distinct_paths(inputs, outputs);
    check_output_folder(dir);
  }
  fit::BatchOptions o;
  o.out_dir = a.output;
  o.threads = a.threads;
  o.force = a.force;
  o.every_bout = a.bouts == "all";
  o.read = a.read;
  o.fit = a.fit;
  o.stop = &interrupted;
  ProgressLine progress("fit " + std::to_string(jobs.size()) + " bouts");
  o.progress = [&](int done, int total, const std::string& bout) {
    progress.update(static_cast<double>(done) / total, std::to_string(done) + "/" + std::to_string(total) + " " + bout);
  };
  fit::BatchReport rep = fit::run_batch(jobs, o);
  progress.finish();
  std::printf("%d recordings: %d fitted, %d failed, %d already done, %d not started; %d later bouts of the same "
              "recordings -> %s/summary.csv\n",
              rep.total, rep.fitted, rep.failed, rep.skipped, rep.not_started, rep.later_bouts, a.output.c_str());
  if (rep.not_started > 0) throw Interrupted("interrupted: re-run the same command to fit the remaining bouts");
}

void run_fit(FitArgs& a) {
  if (a.X0 >= 0) a.fit.X0_L = a.X0;
  a.fit.loss = a.loss == "none" ? fit::Loss::none : a.loss == "cauchy" ? fit::Loss::cauchy : fit::Loss::huber;
  a.fit.mode = a.mode;
  if (a.px_per_m > 0) a.read.metres_per_unit = 1.0 / a.px_per_m;
  if (a.units_per_m > 0) a.read.metres_per_unit = 1.0 / a.units_per_m;
  if (!a.width_profile.empty()) a.fit.body.shape = fit::read_width_profile(a.width_profile);
  if (a.flow.size() == 2) {
    a.fit.flow_velocity_m_s = Vec2(a.flow[0], 0.0 - a.flow[1]);  // image y is down, the fit's world y up
    fit::check_flow_velocity(*a.fit.flow_velocity_m_s, "--flow-velocity");
  }
  const bool batch = !a.manifest.empty() || (!a.input.empty() && std::filesystem::is_directory(a.input));
  if (batch) fit_batch(a);
  else fit_one(a);
}

}  // namespace

// The option table is long because every flag carries its help text; what a fit does is in
// run_fit above.
void register_fit(CLI::App& app) {
  auto a = std::make_shared<FitArgs>();
  auto* cmd = app.add_subcommand(
      "fit",
      "Fit Eq. (1) to midlines (koi midlines JSON/CSV, tracking CSV, DeepLabCut CSV, SLEAP analysis CSV,\n"
      "long CSV with time or frame, point, x, y) and write koi.fit/1, the case the solver reads.\n"
      "  koi fit INPUT -o OUT.json               one recording\n"
      "  koi fit FOLDER -o DIR                   every .csv/.json in FOLDER, in parallel\n"
      "  koi fit --manifest bouts.json -o DIR    a JSON list of paths or {\"bout\", \"input\"}\n"
      "Batches write DIR/<bout>.fit.json (or <bout>.failed.json with the reason) as each fit\n"
      "finishes, then DIR/summary.csv; a re-run skips bouts already done unless --force.");
  cmd->add_option("input", a->input, "Midline file, or a folder of them for a batch");
  cmd->add_option("--manifest", a->manifest, "Batch manifest: JSON list of midline paths or {\"bout\": name, \"input\": path}")
      ->check(CLI::ExistingFile);
  cmd->add_option("-o,--output", a->output, "Output koi.fit/1 JSON (one input) or output folder (batch)")->required();
  cmd->add_option("--fps", a->read.fps, "Frame rate, frames per second, for files without a time column (DeepLabCut, SLEAP)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--time-column", a->read.time_column, "Name of the time column (seconds) in a long-format CSV");
  cmd->add_option("--length-m", a->fit.length_m, "Body length L in metres (default: fitted from the midlines and their unit)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--px-per-m", a->px_per_m, "Scale of pixel coordinates, pixels per metre")->check(CLI::PositiveNumber);
  cmd->add_option("--units-per-m", a->units_per_m, "Scale of unit-less x/y columns, units per metre")->check(CLI::PositiveNumber);
  cmd->add_option("--min-likelihood", a->read.min_likelihood, "DeepLabCut/SLEAP points below this score are missing (0..1)")
      ->capture_default_str()->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--parts", a->read.parts,
                  "DeepLabCut/SLEAP: the body parts that make the midline, snout to tail, comma-separated as the file\n"
                  "spells them; a+b is the midpoint of a and b (default: koi.parts.json beside the data, else the\n"
                  "chain the part names make clear, else an error listing the parts)")
      ->delimiter(',');
  cmd->add_option("--track", a->read.track, "Multi-animal files: the track / individual to fit, by name or index");
  cmd->add_option("--points", a->points, "Expected points per midline (error if the file has another number; 0 = any)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--X0", a->X0, "Hold the rigid-head length X0 fixed at this value, units of L (default: fitted)")
      ->check(CLI::Range(0.0, 0.8));
  cmd->add_option("--X0-guess", a->fit.X0_guess_L, "Starting value of a fitted X0, units of L")->capture_default_str()
      ->check(CLI::Range(0.0, 0.8));
  cmd->add_flag("!--no-a1-shape", a->fit.fit_a1_shape, "Hold the a1 shape coefficient at 0 (a1 rising from X0 as (X-X0)^2)");
  cmd->add_flag("!--no-bend", a->fit.fit_bend, "Hold the static bend d0 at zero");
  cmd->add_option("--mode", a->mode, "auto, cruise (a2 = 1) or burst (one burst envelope)")->capture_default_str()
      ->check(CLI::IsMember({"auto", "cruise", "burst"}));
  cmd->add_option("--bout", a->fit.bout, "Which burst of the recording to fit, counting from 0")->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--loss", a->loss, "Robust loss for tracking outliers: none, huber, cauchy")->capture_default_str()
      ->check(CLI::IsMember({"none", "huber", "cauchy"}));
  cmd->add_option("--loss-scale", a->fit.loss_scale_sigma, "Robust loss scale, in units of the estimated point noise")
      ->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--starts", a->fit.starts, "Multi-start candidates against local minima")->capture_default_str()
      ->check(CLI::Range(1, 30));
  cmd->add_option("--flow-velocity", a->flow,
                  "Flume: the water's velocity VX VY in m/s, image axes (x right, y down; where the water goes);\n"
                  "whole-body speeds become speeds through the water (needs a scale: --px-per-m or --length-m)")
      ->expected(2);
  cmd->add_option("--width-profile", a->width_profile,
                  "Body width CSV for the c.m. weighting: s_L,half_width_L rows, or one full width (L) per midline point")
      ->check(CLI::ExistingFile);
  cmd->add_option("--sg-window", a->fit.body.sg_window, "Savitzky-Golay window for velocity/acceleration, frames (odd; 0 = about 20 ms)")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  cmd->add_option("-j,--threads", a->threads, "Parallel fits in a batch (0 = all cores)")->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--force", a->force, "Batch: redo bouts that already have a result");
  cmd->add_option("--bouts", a->bouts, "Batch: fit every burst of a recording (all: burst k >= 1 is bout <name>~b<k>) "
                  "or only the first (first)")->capture_default_str()->check(CLI::IsMember({"all", "first"}));

  cmd->callback([a] { run_fit(*a); });
}

}  // namespace koi::cli
