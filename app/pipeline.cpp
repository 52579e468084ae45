// koi run: the stages, their skip rules and the run folder (docs/pipeline.md).
#include "pipeline.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <optional>
#include <sstream>

#include <nlohmann/json.hpp>
#include <openssl/evp.h>

#include "cli_common.hpp"
#include "koi/bout_kinematics.hpp"
#include "koi/fitting.hpp"
#include "koi/formats.hpp"
#include "koi/report.hpp"
#include "koi/swimmer.hpp"

namespace koi::cli {

namespace fs = std::filesystem;
using nlohmann::json;

std::string sha256_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open file");
  EVP_MD_CTX* ctx = EVP_MD_CTX_new();
  EVP_DigestInit_ex(ctx, EVP_sha256(), nullptr);
  std::vector<char> buf(1 << 16);
  while (in) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    EVP_DigestUpdate(ctx, buf.data(), static_cast<std::size_t>(in.gcount()));
  }
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  EVP_DigestFinal_ex(ctx, md, &len);
  EVP_MD_CTX_free(ctx);
  std::string hex;
  char b[3];
  for (unsigned i = 0; i < len; ++i) std::snprintf(b, sizeof b, "%02x", md[i]), hex += b;
  return hex;
}

namespace {

// A stage is up to date when its stamp (inputs' checksums and options) matches and its outputs
// exist. The stamp is written last, so an interrupted stage is redone.
struct Stage {
  fs::path stamp_path;
  json stamp;
  bool up_to_date(const std::vector<fs::path>& outputs, bool force) const {
    if (force || !fs::exists(stamp_path)) return false;
    for (const auto& o : outputs)
      if (!fs::exists(o)) return false;
    try {
      return json::parse(read_file(stamp_path.string())) == stamp;
    } catch (const std::exception&) {
      return false;
    }
  }
  void done() const { write_file_atomic(stamp_path.string(), stamp.dump(2) + "\n"); }
};

json track_options_json(const tracking::TrackOptions& o) {
  return {{"points", o.points}, {"polarity", static_cast<int>(o.polarity)},
          {"background", static_cast<int>(o.background)}, {"threshold_contrast", o.threshold_contrast},
          {"edge_fraction", o.edge_fraction}, {"roi", o.roi_mask_path}, {"fps", o.fps},
          {"pixels_per_metre", o.pixels_per_metre}, {"body_length_m", o.body_length_m},
          {"camera_offsets", o.camera_offsets_path}, {"median_samples", o.median_samples}};
}

// The simulated body: empty for the tracked half-widths.
std::optional<BodyShape> simulated_body(const RunOptions& o) {
  if (o.body_profile == "tracked") return std::nullopt;
  json profile = {{"format", "koi.case/1"}, {"body", {{"length_m", 1.0}, {"profile", o.body_profile}}},
                  {"kinematics", {{"A_max_L", 0}, {"lambda_L", 1}, {"T_s", 1}}}};
  return case_from_json(profile, "--body").body;
}

// 1. Track: DIR/tracking/midlines.json (and its CSV), unless up to date.
fs::path track_phase(const RunOptions& o, const fs::path& dir, const std::string& video_sha) {
  const fs::path midlines = dir / "tracking" / "midlines.json";
  Stage track_stage{dir / "tracking" / "stamp.json",
                    {{"video_sha256", video_sha}, {"options", track_options_json(o.track)}}};
  if (track_stage.up_to_date({midlines}, o.force)) {
    std::fprintf(stderr, "koi run: tracking up to date (%s)\n", midlines.string().c_str());
    return midlines;
  }
  ProgressLine line("track");
  MidlineSet m = tracking::track(
      o.video, o.track, [&](int done, int total) { line.update(total > 0 ? double(done) / total : 0.0); },
      [] { return interrupted.load(); });
  line.finish(std::to_string(m.frames.size()) + " frames");
  write_midlines(m, midlines.string());
  write_midlines_csv(m, (dir / "tracking" / "midlines.csv").string());
  warn_if_truncated(m, o.video, midlines.string());
  if (interrupted) throw Interrupted("interrupted while tracking; rerun to continue");
  int good = 0;
  for (const auto& f : m.frames) good += f.ok();
  if (good == 0) throw Error(o.video + ": no fish was tracked in any frame (flags in " + midlines.string() + ")");
  track_stage.done();
  return midlines;
}

// The recording's bouts, as the fits of every bout need them.
struct Bouts {
  fit::Recording rec;
  fit::FitOptions fit_options;
  std::string midlines_sha;
  json flow;                             // the --flow-velocity, null without
  std::optional<fit::FitResult> first;  // bout 0's fit when it was computed for the segmentation
  std::vector<double> burst_start_s;
  bool cruise = false;
  int count = 0;

  json fit_stamp(int b, const std::string& body_profile) const {
    return json{{"midlines_sha256", midlines_sha}, {"bout", b}, {"flow_velocity_m_s", flow}, {"body", body_profile}};
  }
  // The bout's end: the next burst's onset, or the end of the recording.
  double end_s(int b) const { return cruise || b + 1 >= count ? rec.time_s.back() : burst_start_s[b + 1]; }
};

// 2a. Segment into bouts, on positions relative to the water in a flume.
Bouts segment_phase(const RunOptions& o, const fs::path& dir, const fs::path& midlines,
                    const std::optional<BodyShape>& sim_body) {
  Bouts bouts;
  bouts.midlines_sha = sha256_file(midlines.string());
  bouts.rec = fit::read_recording(midlines.string());
  fit::Recording& rec = bouts.rec;
  if (o.flow_velocity_m_s && !(rec.metres_per_unit > 0)) throw Error(midlines.string() + ": --flow-velocity needs a scale in metres");
  bouts.fit_options.flow_velocity_m_s = o.flow_velocity_m_s;  // the fit takes positions relative to the water
  if (sim_body) {
    // The tracked c.m. the prediction starts from and is compared with is that of the body
    // the simulation swims, not of the noisy measured widths.
    bouts.fit_options.body.shape = *sim_body;
    bouts.fit_options.body.recording_widths = false;
  }
  bouts.flow = o.flow_velocity_m_s ? json::array({o.flow_velocity_m_s->x(), o.flow_velocity_m_s->y()}) : json(nullptr);
  // The bouts come from the segmentation, which every fit of this recording computes. On a rerun
  // whose bout-0 fit is up to date, read it from that fit instead of fitting again.
  const fs::path fit0 = dir / "bouts" / "bout00" / "fit.json";
  bool have_segmentation = false;
  if (Stage{dir / "bouts" / "bout00" / "fit.stamp.json", bouts.fit_stamp(0, o.body_profile)}.up_to_date({fit0}, o.force)) {
    try {
      json f = json::parse(read_file(fit0.string())).at("fit");
      bouts.cruise = f.at("mode") == "cruise";
      for (const auto& b : f.at("segmentation").at("bursts")) bouts.burst_start_s.push_back(b.at("start_s").get<double>());
      have_segmentation = true;
    } catch (const std::exception&) {  // edited or unreadable: fit again
      bouts.burst_start_s.clear();
    }
  }
  if (!have_segmentation) {
    bouts.first = fit::fit_recording(rec, bouts.fit_options);  // bout 0
    bouts.cruise = bouts.first->mode == "cruise";
    for (const auto& b : bouts.first->segmentation.bursts) bouts.burst_start_s.push_back(b.start_s);
  }
  bouts.count = bouts.cruise ? 1 : static_cast<int>(bouts.burst_start_s.size());
  return bouts;
}

// failed.json of a bout (stage "fit" or "simulate") and the line on stderr ("fit" or "simulation" failed).
void record_failure(const fs::path& bdir, const char* stage, const char* what, const std::string& name,
                    const std::exception& e) {
  write_file_atomic((bdir / "failed.json").string(), json{{"stage", stage}, {"reason", e.what()}}.dump(2) + "\n");
  std::fprintf(stderr, "koi run: %s: %s failed: %s\n", name.c_str(), what, e.what());
}

// 2b. Fit bout b: fit.json, tracked.csv and the start state, unless up to date. False when the
// fit failed (its reason in failed.json; the other bouts go on).
bool fit_phase(const RunOptions& o, const Bouts& bouts, int b, const fs::path& bdir, const std::string& name) {
  const fs::path fit_path = bdir / "fit.json", tracked_path = bdir / "tracked.csv";
  const fs::path start_path = bdir / "initial_state.json";
  Stage fit_stage{bdir / "fit.stamp.json", bouts.fit_stamp(b, o.body_profile)};
  if (fit_stage.up_to_date({fit_path, tracked_path, start_path}, o.force)) return true;
  try {
    fit::FitOptions bo = bouts.fit_options;
    bo.bout = b;
    fit::FitResult r = b == 0 && bouts.first ? *bouts.first : fit::fit_recording(bouts.rec, bo);
    fit::write_fit(r, fit_path.string());
    // The tracked bout starts where the fitted Eq. (1) has t = 0, so the simulation's initial
    // state (first row) and its clock agree.
    fit::write_tracked_csv(r, r.time_origin_s, bouts.end_s(b), tracked_path.string());
    write_file_atomic(start_path.string(), fit::start_state_json(fit::start_state(r)).dump(2) + "\n");
    fs::remove(bdir / "failed.json");
    fit_stage.done();
    return true;
  } catch (const std::exception& e) {
    record_failure(bdir, "fit", "fit", name, e);
    return false;
  }
}

// 3a. Start state: the simulation of the bout starts from the tracked state at its onset.
swimmer::SimulateOptions start_state_phase(const RunOptions& o, const Case& c, const fs::path& bdir) {
  const fit::StartState s0 = fit::read_start_state((bdir / "initial_state.json").string());
  swimmer::SimulateOptions so;
  so.cells_per_length = o.cells_per_length;
  so.cycles = 1;
  so.periodic_tolerance = 0.0;  // the bout itself, from its tracked start
  so.domain_length_L = o.domain_length_L;
  so.initial_speed_L_per_s = s0.velocity_m_s.norm() / c.length_m;
  so.initial_heading_deg = s0.heading_rad * 180.0 / std::numbers::pi;
  so.initial_cm_L = s0.cm_m / c.length_m;
  so.stop = &interrupted;
  return so;
}

// 3b. Simulate the bout into sim/ (plain, --ensemble and/or --verify), unless up to date. False
// when the simulation failed (its reason in failed.json; the other bouts go on).
bool simulate_phase(const RunOptions& o, const Case& c, swimmer::SimulateOptions so, const fs::path& bdir,
                    const std::string& name) {
  const fs::path fit_path = bdir / "fit.json", sim_dir = bdir / "sim";
  Stage sim_stage{bdir / "sim.stamp.json",
                  {{"fit_sha256", sha256_file(fit_path.string())}, {"cells_per_length", o.cells_per_length},
                   {"body", o.body_profile},
                   {"domain_length_L", o.domain_length_L}, {"initial_cm_L", {so.initial_cm_L.x(), so.initial_cm_L.y()}},
                   {"initial_speed_L_per_s", so.initial_speed_L_per_s}, {"initial_heading_deg", so.initial_heading_deg}}};
  if (o.verify) sim_stage.stamp["verify"] = true;  // absent without it, so older stamps still match
  std::vector<fs::path> sim_outputs = {sim_dir / "timeseries.csv", sim_dir / "result.json"};
  if (o.verify) sim_outputs.push_back(sim_dir / "verification.json");
  if (o.ensemble > 0) sim_stage.stamp["ensemble"] = o.ensemble, sim_outputs.push_back(sim_dir / "ensemble.json");
  if (sim_stage.up_to_date(sim_outputs, o.force)) return true;
  // The inputs of the simulation in sim/ are recorded before it starts: a checkpoint left
  // by the same inputs (Ctrl-C) is resumed, one of other inputs (a refit) is discarded.
  const fs::path started = bdir / "sim.started.json";
  bool same_inputs = false;
  try {
    same_inputs = !o.force && fs::exists(started) && json::parse(read_file(started.string())) == sim_stage.stamp;
  } catch (const std::exception&) {
  }
  so.restart = !same_inputs;
  write_file_atomic(started.string(), sim_stage.stamp.dump(2) + "\n");
  ProgressLine line("simulate " + name);
  so.progress = [&](const swimmer::SimulateOptions::Progress& p) {
    char d[96];
    std::snprintf(d, sizeof d, "t = %.2f of %.2f T, %.0f steps/s", p.t_T, p.end_T, p.steps_per_s);
    line.update(p.end_T > 0 ? p.t_T / p.end_T : 0.0, d);
  };
  try {
    // With both, the ensemble runs first and --verify last: verify_simulation makes sim/ its
    // fine grid's folder (the nominal run's grid) and leaves ensemble.json in place.
    bool finished = true;
    if (o.ensemble > 0) {
      swimmer::EnsembleOptions eo;
      eo.members = o.ensemble;
      eo.member_done = [&](int done, int total, const std::string& what) {
        std::fprintf(stderr, "koi run: %s: ensemble %d/%d, %s\n", name.c_str(), done, total, what.c_str());
      };
      finished = swimmer::run_ensemble(c, fit_path.string(), so, eo, sim_dir.string()).finished;
    }
    if (finished && o.verify)
      finished = swimmer::verify_simulation(c, fit_path.string(), so, {}, sim_dir.string()).finished;
    else if (o.ensemble == 0)
      finished = swimmer::simulate(c, fit_path.string(), so, sim_dir.string()).finished;
    line.finish();
    if (!finished) throw Interrupted("interrupted while simulating " + name + "; rerun to resume");
    sim_stage.done();
    return true;
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    record_failure(bdir, "simulate", "simulation", name, e);
    return false;
  }
}

// 4. Provenance (run.json), then the report.
std::string report_phase(const RunOptions& o, const json& inputs, const Bouts& bouts, int simulated,
                         std::chrono::steady_clock::time_point wall0) {
  json run = {{"koi_version", KOI_VERSION},
              {"command", o.command_line},
              {"inputs", inputs},
              {"wall_time_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count()},
              {"resolution_cells_per_length", o.cells_per_length > 0 ? o.cells_per_length : swimmer::kDefaultCellsPerLength},
              {"flow_velocity_m_s", bouts.flow},
              {"demo", o.demo},
              {"ensemble_members", o.ensemble},
              {"bouts", bouts.count},
              {"bouts_simulated", simulated}};
  write_file_atomic((fs::path(o.out_dir) / "run.json").string(), run.dump(2) + "\n");
  ProgressLine line("report");
  report::ReportOptions ro;
  ro.progress = [&](double f, const std::string& what) { line.update(f, what); };
  report::ReportSummary rs = report::build_report(o.out_dir, ro);
  line.finish();
  return rs.html_path;
}

}  // namespace

std::string run_pipeline(const RunOptions& o) {
  const auto wall0 = std::chrono::steady_clock::now();
  const std::optional<BodyShape> sim_body = simulated_body(o);
  if (!fs::exists(o.video)) throw Error(o.video + ": no such file or folder");
  const fs::path dir(o.out_dir);
  // A killed run leaves the temporary file of the write it was in; every stage that is redone
  // rewrites its outputs anyway, and the leftover would otherwise stay in the folder for good.
  if (fs::is_directory(dir)) remove_orphaned_temp_files(dir.string(), true);
  fs::create_directories(dir / "tracking");
  fs::create_directories(dir / "bouts");
  json inputs = json::array();
  const std::string video_sha = fs::is_regular_file(o.video) ? sha256_file(o.video) : std::string("folder");
  inputs.push_back({{"path", o.video}, {"sha256", video_sha}});

  const fs::path midlines = track_phase(o, dir, video_sha);
  const Bouts bouts = segment_phase(o, dir, midlines, sim_body);
  int simulated = 0;
  for (int b = 0; b < bouts.count && !interrupted; ++b) {
    char name[32];
    std::snprintf(name, sizeof name, "bout%02d", b);
    const fs::path bdir = dir / "bouts" / name;
    fs::create_directories(bdir);
    if (!fit_phase(o, bouts, b, bdir, name)) continue;
    Case c = read_case((bdir / "fit.json").string());
    c.kinematics.burst_envelope.cycles = 1;
    if (sim_body) c.body = *sim_body;
    if (!simulate_phase(o, c, start_state_phase(o, c, bdir), bdir, name)) continue;
    ++simulated;
  }
  if (interrupted) throw Interrupted("interrupted; finished stages are kept in " + o.out_dir + ", rerun to continue");
  return report_phase(o, inputs, bouts, simulated, wall0);
}

}  // namespace koi::cli
