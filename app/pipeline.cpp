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

#include <Eigen/Dense>
#include <nlohmann/json.hpp>
#include <openssl/evp.h>

#include "cli_common.hpp"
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

// Tracked whole-body kinematics of one bout, in metres and degrees, turning from the bout start.
void write_tracked_csv(const fit::FitResult& r, double t0_s, double t1_s, const std::string& path) {
  const fit::WholeBody& w = r.body;
  const double L = r.length_m;
  std::string out = "t_s,x_m,y_m,u_m_s,v_m_s,speed_m_s,heading_deg,turning_deg\n";
  double heading0 = std::numeric_limits<double>::quiet_NaN();
  char row[256];
  for (std::size_t i = 0; i < w.time_s.size(); ++i) {
    if (!w.valid[i] || w.time_s[i] < t0_s - 1e-9 || w.time_s[i] > t1_s + 1e-9) continue;
    double h = w.heading_rad[i] * 180.0 / std::numbers::pi;
    if (std::isnan(heading0)) heading0 = h;
    std::snprintf(row, sizeof row, "%.6f,%.9g,%.9g,%.9g,%.9g,%.9g,%.6f,%.6f\n", w.time_s[i], w.cm_L[i].x() * L,
                  w.cm_L[i].y() * L, w.velocity_L_per_s[i].x() * L, w.velocity_L_per_s[i].y() * L,
                  w.speed_L_per_s[i] * L, h, h - heading0);
    out += row;
  }
  write_file_atomic(path, out);
}

// The state the simulation of a bout starts from: c.m. (m), velocity (m/s), heading (rad) at the
// burst onset t0 (docs/pipeline.md, "Initial state").
struct StartState {
  Vec2 cm_m{0, 0}, velocity_m_s{0, 0};
  double heading_rad = 0;
  std::string method;
  int frames = 0;
};

// Before a burst the fish coasts: no tail motion, a smooth c.m. path. A quadratic in time
// through the c.m. (and a line through the heading) of the frames in [t0 − T/2, t0], evaluated
// at t0, gives the onset state from ~T/2 of data instead of the few frames of the
// Savitzky–Golay window: in the closed loop at 100 fps the SG speed of a fish at rest was
// 0.004–0.035 L/s of pure pixel noise (docs/pipeline.md). Without such a coast (a recording
// that starts with the burst, a cruise) the smoothed kinematics at t0 are used.
StartState start_state(const fit::FitResult& r) {
  const fit::WholeBody& w = r.body;
  const double L = r.length_m, t0 = r.time_origin_s, T = r.model.T_s;
  std::vector<std::size_t> pre;
  for (std::size_t i = 0; i < w.time_s.size(); ++i)
    if (w.valid[i] && std::isfinite(w.heading_rad[i]) && w.time_s[i] <= t0 + 1e-9 && w.time_s[i] >= t0 - 0.5 * T - 1e-9)
      pre.push_back(i);
  StartState s;
  const bool coast = r.mode != "cruise" && pre.size() >= 8 && t0 - w.time_s[pre.front()] >= 0.35 * T;
  if (coast) {
    Eigen::MatrixXd A(pre.size(), 3);
    Eigen::MatrixXd b(pre.size(), 3);
    for (std::size_t k = 0; k < pre.size(); ++k) {
      const std::size_t i = pre[k];
      const double u = (w.time_s[i] - t0) / T;
      A.row(k) << 1.0, u, u * u;
      b.row(k) << w.cm_L[i].x(), w.cm_L[i].y(), w.heading_rad[i];
    }
    Eigen::MatrixXd c = A.colPivHouseholderQr().solve(b);
    // The heading of a coasting fish changes slowly: a line (the quadratic term dropped).
    Eigen::VectorXd h = A.leftCols(2).colPivHouseholderQr().solve(b.col(2));
    s.cm_m = Vec2(c(0, 0), c(0, 1)) * L;
    s.velocity_m_s = Vec2(c(1, 0), c(1, 1)) * L / T;
    s.heading_rad = h(0);
    s.method = "coast fit";
    s.frames = static_cast<int>(pre.size());
    return s;
  }
  // Nearest valid frame at or after t0.
  for (std::size_t i = 0; i < w.time_s.size(); ++i)
    if (w.valid[i] && std::isfinite(w.heading_rad[i]) && w.time_s[i] >= t0 - 1e-9) {
      s.cm_m = w.cm_L[i] * L;
      s.velocity_m_s = w.velocity_L_per_s[i] * L;
      s.heading_rad = w.heading_rad[i];
      s.method = "smoothed kinematics at the onset";
      s.frames = 1;
      return s;
    }
  throw Error(r.source + ": no tracked frame at or after the burst onset");
}

json start_state_json(const StartState& s) {
  return {{"cm_m", {s.cm_m.x(), s.cm_m.y()}}, {"velocity_m_s", {s.velocity_m_s.x(), s.velocity_m_s.y()}},
          {"heading_deg", s.heading_rad * 180.0 / std::numbers::pi}, {"method", s.method}, {"frames", s.frames}};
}

StartState read_start_state(const std::string& path) {
  try {
    json j = json::parse(read_file(path));
    StartState s;
    s.cm_m = Vec2(j.at("cm_m").at(0).get<double>(), j.at("cm_m").at(1).get<double>());
    s.velocity_m_s = Vec2(j.at("velocity_m_s").at(0).get<double>(), j.at("velocity_m_s").at(1).get<double>());
    s.heading_rad = j.at("heading_deg").get<double>() * std::numbers::pi / 180.0;
    return s;
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(path + ": malformed initial state (" + e.what() + ")");
  }
}

}  // namespace

std::string run_pipeline(const RunOptions& o) {
  const auto wall0 = std::chrono::steady_clock::now();
  std::optional<BodyShape> sim_body;  // empty: the tracked half-widths
  if (o.body_profile != "tracked") {
    json profile = {{"format", "koi.case/1"}, {"body", {{"length_m", 1.0}, {"profile", o.body_profile}}},
                    {"kinematics", {{"A_max_L", 0}, {"lambda_L", 1}, {"T_s", 1}}}};
    sim_body = case_from_json(profile, "--body").body;
  }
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

  // 1. Track.
  const fs::path midlines = dir / "tracking" / "midlines.json";
  Stage track_stage{dir / "tracking" / "stamp.json",
                    {{"video_sha256", video_sha}, {"options", track_options_json(o.track)}}};
  if (!track_stage.up_to_date({midlines}, o.force)) {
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
  } else {
    std::fprintf(stderr, "koi run: tracking up to date (%s)\n", midlines.string().c_str());
  }

  // 2. Segment and fit each bout, on positions relative to the water in a flume.
  const std::string midlines_sha = sha256_file(midlines.string());
  fit::Recording rec = fit::read_recording(midlines.string());
  if (o.flow_velocity_m_s) {
    if (!(rec.metres_per_unit > 0)) throw Error(midlines.string() + ": --flow-velocity needs a scale in metres");
    for (std::size_t f = 0; f < rec.points.size(); ++f) {
      Vec2 shift = -(*o.flow_velocity_m_s) * (rec.time_s[f] - rec.time_s.front()) / rec.metres_per_unit;
      for (auto& p : rec.points[f]) p += shift;
    }
  }
  fit::FitOptions fopt;
  if (sim_body) {
    // The tracked c.m. the prediction starts from and is compared with is that of the body
    // the simulation swims, not of the noisy measured widths.
    fopt.body.shape = *sim_body;
    fopt.body.recording_widths = false;
  }
  // The bouts come from the segmentation, which every fit of this recording computes. On a rerun
  // whose bout-0 fit is up to date, read it from that fit instead of fitting again.
  const fs::path fit0 = dir / "bouts" / "bout00" / "fit.json";
  json flow = o.flow_velocity_m_s ? json::array({o.flow_velocity_m_s->x(), o.flow_velocity_m_s->y()}) : json(nullptr);
  auto fit_stamp = [&](int b) {
    return json{{"midlines_sha256", midlines_sha}, {"bout", b}, {"flow_velocity_m_s", flow}, {"body", o.body_profile}};
  };
  std::optional<fit::FitResult> first;
  std::vector<double> burst_start_s;
  bool cruise = false;
  bool have_segmentation = false;
  if (Stage{dir / "bouts" / "bout00" / "fit.stamp.json", fit_stamp(0)}.up_to_date({fit0}, o.force)) {
    try {
      json f = json::parse(read_file(fit0.string())).at("fit");
      cruise = f.at("mode") == "cruise";
      for (const auto& b : f.at("segmentation").at("bursts")) burst_start_s.push_back(b.at("start_s").get<double>());
      have_segmentation = true;
    } catch (const std::exception&) {  // edited or unreadable: fit again
      burst_start_s.clear();
    }
  }
  if (!have_segmentation) {
    first = fit::fit_recording(rec, fopt);  // bout 0
    cruise = first->mode == "cruise";
    for (const auto& b : first->segmentation.bursts) burst_start_s.push_back(b.start_s);
  }
  const int n_bouts = cruise ? 1 : static_cast<int>(burst_start_s.size());

  int simulated = 0;
  for (int b = 0; b < n_bouts && !interrupted; ++b) {
    char name[32];
    std::snprintf(name, sizeof name, "bout%02d", b);
    const fs::path bdir = dir / "bouts" / name;
    fs::create_directories(bdir);
    const fs::path fit_path = bdir / "fit.json", tracked_path = bdir / "tracked.csv";
    const fs::path start_path = bdir / "initial_state.json";
    Stage fit_stage{bdir / "fit.stamp.json", fit_stamp(b)};
    double t1 = cruise || b + 1 >= n_bouts ? rec.time_s.back() : burst_start_s[b + 1];
    if (!fit_stage.up_to_date({fit_path, tracked_path, start_path}, o.force)) {
      try {
        fit::FitOptions bo = fopt;
        bo.bout = b;
        fit::FitResult r = b == 0 && first ? *first : fit::fit_recording(rec, bo);
        fit::write_fit(r, fit_path.string());
        // The tracked bout starts where the fitted Eq. (1) has t = 0, so the simulation's initial
        // state (first row) and its clock agree.
        write_tracked_csv(r, r.time_origin_s, t1, tracked_path.string());
        write_file_atomic(start_path.string(), start_state_json(start_state(r)).dump(2) + "\n");
        fs::remove(bdir / "failed.json");
        fit_stage.done();
      } catch (const std::exception& e) {
        write_file_atomic((bdir / "failed.json").string(), json{{"stage", "fit"}, {"reason", e.what()}}.dump(2) + "\n");
        std::fprintf(stderr, "koi run: %s: fit failed: %s\n", name, e.what());
        continue;
      }
    }

    // 3. Simulate the bout from the tracked state at its start.
    Case c = read_case(fit_path.string());
    c.kinematics.burst_envelope.cycles = 1;
    if (sim_body) c.body = *sim_body;
    StartState s0 = read_start_state(start_path.string());
    swimmer::SimulateOptions so;
    so.cells_per_length = o.cells_per_length;
    so.cycles = 1;
    so.periodic_tolerance = 0.0;  // the bout itself, from its tracked start
    so.domain_length_L = o.domain_length_L;
    so.initial_speed_L_per_s = s0.velocity_m_s.norm() / c.length_m;
    so.initial_heading_deg = s0.heading_rad * 180.0 / std::numbers::pi;
    so.initial_cm_L = s0.cm_m / c.length_m;
    so.stop = &interrupted;
    const fs::path sim_dir = bdir / "sim";
    Stage sim_stage{bdir / "sim.stamp.json",
                    {{"fit_sha256", sha256_file(fit_path.string())}, {"cells_per_length", o.cells_per_length},
                     {"body", o.body_profile},
                     {"domain_length_L", o.domain_length_L}, {"initial_cm_L", {so.initial_cm_L.x(), so.initial_cm_L.y()}},
                     {"initial_speed_L_per_s", so.initial_speed_L_per_s}, {"initial_heading_deg", so.initial_heading_deg}}};
    if (o.verify) sim_stage.stamp["verify"] = true;  // absent without it, so older stamps still match
    std::vector<fs::path> sim_outputs = {sim_dir / "timeseries.csv", sim_dir / "result.json"};
    if (o.verify) sim_outputs.push_back(sim_dir / "verification.json");
    if (o.ensemble > 0) sim_stage.stamp["ensemble"] = o.ensemble, sim_outputs.push_back(sim_dir / "ensemble.json");
    if (!sim_stage.up_to_date(sim_outputs, o.force)) {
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
      ProgressLine line(std::string("simulate ") + name);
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
            std::fprintf(stderr, "koi run: %s: ensemble %d/%d, %s\n", name, done, total, what.c_str());
          };
          finished = swimmer::run_ensemble(c, fit_path.string(), so, eo, sim_dir.string()).finished;
        }
        if (finished && o.verify)
          finished = swimmer::verify_simulation(c, fit_path.string(), so, {}, sim_dir.string()).finished;
        else if (o.ensemble == 0)
          finished = swimmer::simulate(c, fit_path.string(), so, sim_dir.string()).finished;
        line.finish();
        if (!finished) throw Interrupted("interrupted while simulating " + std::string(name) + "; rerun to resume");
        sim_stage.done();
      } catch (const Error&) {
        throw;
      } catch (const std::exception& e) {
        write_file_atomic((bdir / "failed.json").string(), json{{"stage", "simulate"}, {"reason", e.what()}}.dump(2) + "\n");
        std::fprintf(stderr, "koi run: %s: simulation failed: %s\n", name, e.what());
        continue;
      }
    }
    ++simulated;
  }
  if (interrupted) throw Interrupted("interrupted; finished stages are kept in " + o.out_dir + ", rerun to continue");

  // 4. Provenance, then the report.
  json run = {{"koi_version", KOI_VERSION},
              {"command", o.command_line},
              {"inputs", inputs},
              {"wall_time_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count()},
              {"resolution_cells_per_length", o.cells_per_length > 0 ? o.cells_per_length : swimmer::kDefaultCellsPerLength},
              {"flow_velocity_m_s", flow},
              {"demo", o.demo},
              {"ensemble_members", o.ensemble},
              {"bouts", n_bouts},
              {"bouts_simulated", simulated}};
  write_file_atomic((dir / "run.json").string(), run.dump(2) + "\n");
  ProgressLine line("report");
  report::ReportOptions ro;
  ro.progress = [&](double f, const std::string& what) { line.update(f, what); };
  report::ReportSummary rs = report::build_report(o.out_dir, ro);
  line.finish();
  return rs.html_path;
}

}  // namespace koi::cli
