// The `koi simulate` run, in the order it happens: check the inputs, build the body, start the
// solver in a window around the fish, step (recording, guarding, checkpointing), average the
// cycles and write the outputs of docs/swimmer.md. Everything written is atomic. The checkpoint
// is one file (run_checkpoint.hpp) and the outputs are rewritten from what it holds, so a run
// killed at any moment and resumed writes what the uninterrupted run writes.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <numbers>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "koi/solver_output.hpp"
#include "koi/swimmer.hpp"
#include "run_checkpoint.hpp"
#include "run_outputs.hpp"

namespace koi::swimmer {
namespace fs = std::filesystem;
using json = nlohmann::json;
using namespace detail;

namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;

// The options resolved against the case (the options win, then the case, then the defaults).
struct Setup {
  int cells = 0, cycles = 0, max_cycles = 0;
  double domain_L = 0, domain_h_L = 0, reynolds = 0, cycle_T = 0, onset_T = 0, end_T = 0, report_T = 0;
  double periodic_tolerance = 0;
  FarField far_field = FarField::open;
  std::string fingerprint;
};

// ---- check the inputs ----------------------------------------------------------------------

Setup resolve_settings(const Case& c, const std::string& case_path, const SimulateOptions& o) {
  Setup s;
  s.cells = o.cells_per_length > 0 ? o.cells_per_length
                                   : (c.simulation.cells_per_length > 0 ? c.simulation.cells_per_length
                                                                         : kDefaultCellsPerLength);
  s.cycles = o.cycles > 0 ? o.cycles : (c.simulation.cycles > 0 ? c.simulation.cycles : 3);
  s.domain_L = o.domain_length_L > 0 ? o.domain_length_L : (c.simulation.domain_L > 0 ? c.simulation.domain_L : 4.0);
  {
    // The height: given, else the case's aspect ratio at the length used (default 2:1).
    const double case_L = c.simulation.domain_L > 0 ? c.simulation.domain_L : 4.0;
    const double case_h = c.simulation.domain_height_L > 0 ? c.simulation.domain_height_L : 0.5 * case_L;
    s.domain_h_L = o.domain_height_L > 0 ? o.domain_height_L : s.domain_L * case_h / case_L;
  }
  s.reynolds = c.reynolds();
  s.cycle_T = c.kinematics.burst_envelope.cycle_T();
  s.max_cycles = s.cycles;
  s.periodic_tolerance = o.periodic_tolerance >= 0 ? o.periodic_tolerance : c.simulation.periodic_tolerance;
  if (!(s.periodic_tolerance < 0.5))
    throw std::runtime_error(case_path + ": the periodic tolerance must be a fraction below 0.5");
  s.far_field = o.far_field.value_or(far_field_from_name(c.simulation.far_field).value_or(FarField::open));
  s.onset_T = c.kinematics.burst_envelope.onset_T;
  s.end_T = s.onset_T + s.cycles * s.cycle_T;
  s.report_T = s.end_T - s.cycle_T;
  if (s.cells < 16 || s.cells > 4096) throw std::runtime_error(case_path + ": cells per length must lie in 16..4096");
  if (s.domain_L < 2.0) throw std::runtime_error(case_path + ": the domain must be at least 2 L long");
  if (s.domain_h_L < 1.0 || s.domain_h_L > s.domain_L)
    throw std::runtime_error(case_path + ": the domain height must lie between 1 L and the domain length");
  if (!(o.cfl > 0 && o.cfl <= 1.0)) throw std::runtime_error(case_path + ": CFL number must lie in (0, 1]");
  if (!(o.edge_width_cells >= 0.25 && o.edge_width_cells <= 4.0))
    throw std::runtime_error(case_path + ": the edge width must lie in 0.25..4 cells");
  if (o.penalization_passes < 1 || o.penalization_passes > 16)
    throw std::runtime_error(case_path + ": the penalization passes must lie in 1..16");
  if (!std::isfinite(o.initial_speed_L_per_s) || std::abs(o.initial_speed_L_per_s * c.kinematics.T_s) > 5.0)
    throw std::runtime_error(case_path + ": initial speed must be finite and below 5 L/T");
  return s;
}

// What a checkpoint may only be resumed with: the case's physics and every setting that changes
// the numbers (not when to stop, like --cycles or the periodic tolerance), as a SHA-256.
std::string run_fingerprint(const Case& c, const SimulateOptions& o, const Setup& s) {
  json fp = case_to_json(c);
  fp.erase("provenance");
  fp["simulation"].erase("periodic_tolerance");
  fp["simulation"].erase("cycles");
  fp["koi_simulate"] = {{"cells_per_length", s.cells},
                        {"domain_L", s.domain_L},
                        {"domain_height_L", s.domain_h_L},
                        {"initial_speed_L_per_s", o.initial_speed_L_per_s},
                        {"initial_heading_deg", o.initial_heading_deg},
                        {"initial_cm_L", {o.initial_cm_L.x(), o.initial_cm_L.y()}},
                        {"cfl", o.cfl},
                        {"edge_width_cells", o.edge_width_cells},
                        {"penalization_passes", o.penalization_passes},
                        {"far_field", far_field_name(s.far_field)}};
  return sha256_hex(fp.dump());
}

// ---- start the solver ----------------------------------------------------------------------

// The window: domain_L along the initial swimming direction's nearer grid axis, domain_h_L
// across it, centred on the c.m. and following it by whole cells.
solver::SolverConfig window_config(const Case& c, const SimulateOptions& o, const Setup& s) {
  const double L = c.length_m, T = c.kinematics.T_s;
  solver::SolverConfig cfg;
  cfg.h_m = L / s.cells;
  const double heading0 = o.initial_heading_deg / kDeg;
  const Vec2 e0(std::cos(heading0), std::sin(heading0));
  const bool along_y = std::abs(e0.y()) > std::abs(e0.x());
  cfg.nx = 2 * static_cast<int>(std::lround(0.5 * (along_y ? s.domain_h_L : s.domain_L) * s.cells));
  cfg.ny = 2 * static_cast<int>(std::lround(0.5 * (along_y ? s.domain_L : s.domain_h_L) * s.cells));
  cfg.density_kg_m3 = c.fluid.density_kg_m3;
  cfg.kinematic_viscosity_m2_s = L * L / (s.reynolds * T);
  cfg.cfl = o.cfl;
  cfg.follow_body = 0;
  if (s.far_field == FarField::closed) cfg.sides.fill(solver::Side::inflow);  // free stream 0: at rest
  use_fish_penalization(cfg, o.edge_width_cells, o.penalization_passes);
  {
    // The solver's CFL bound sees the fluid and the rigid body motion only; a fish starting
    // from rest in still water would get the viscous step. Bound the step by the fastest
    // deformation velocity of a cycle as well.
    DeformingBody probe(c.kinematics, c.body, 200);
    double umax = 0.0;
    for (int q = 0; q <= 200; ++q) {
      const BodyState st = probe.at(c.kinematics.burst_envelope.onset_T + s.cycle_T * q / 200.0);
      for (const auto& v : st.deformation_velocity) umax = std::max(umax, v.norm());
    }
    umax = umax * L / T + std::abs(o.initial_speed_L_per_s) * L;
    if (umax > 0) cfg.max_dt_s = o.cfl * cfg.h_m / umax;
  }
  cfg.threads = o.threads;
  const Vec2 start_m = o.initial_cm_L * L;
  cfg.origin_m = start_m - 0.5 * cfg.h_m * Vec2(cfg.nx, cfg.ny);
  return cfg;
}

// ---- build the body ------------------------------------------------------------------------

FishOptions fish_options(const Case& c, const SimulateOptions& o) {
  const double L = c.length_m, heading0 = o.initial_heading_deg / kDeg;
  FishOptions fo;
  fo.length_m = L, fo.period_s = c.kinematics.T_s, fo.initial_cm_m = o.initial_cm_L * L;
  fo.initial_heading_rad = heading0;
  fo.initial_velocity_m_per_s = o.initial_speed_L_per_s * L * Vec2(std::cos(heading0), std::sin(heading0));
  return fo;
}

// The least distance, along the swimming direction, from the snout to the window's edge ahead
// and from the tail tip to the edge behind, in L.
constexpr double kMinClearance_L = 0.6;
double clearance_along_heading_L(const FishBody& fish, const Vec2& lo, const Vec2& hi) {
  const double L = fish.options().length_m, th = fish.pose().heading_rad;
  const Vec2 c = fish.pose().cm, e(std::cos(th), std::sin(th));
  double ahead = 0.0, behind = 0.0;  // snout and tail tip along ±ê from the c.m., L
  for (const Vec2& p : fish.body_state().cm_frame_L) ahead = std::max(ahead, p.x()), behind = std::max(behind, -p.x());
  auto to_edge = [&](const Vec2& d) {
    double t = std::numeric_limits<double>::infinity();
    for (int k = 0; k < 2; ++k) {
      if (d[k] > 1e-12) t = std::min(t, (hi[k] - c[k]) / d[k]);
      if (d[k] < -1e-12) t = std::min(t, (lo[k] - c[k]) / d[k]);
    }
    return t / L;
  };
  return std::min(to_edge(e) - ahead, to_edge(-e) - behind);
}

// One run of `koi simulate` into a folder: the solver with the fish in it, the records so far
// and the bookkeeping of what is due next (midline, snapshot, checkpoint).
class SwimmingRun {
 public:
  SwimmingRun(const Case& c, const std::string& case_path, const SimulateOptions& o, Setup s, const std::string& dir);
  // Continues from the folder's checkpoint; false when there is none (or with --restart).
  bool resume();
  // From rest, or with the initial speed given to the body and the fluid it carries.
  void start_from_rest();
  // Steps to the end of the last cycle; false when stopped by the user (checkpointed).
  bool step_to_end();
  // The cycle averages, the last checkpoint and result.json.
  void finish();
  const SimulateResult& result() const { return res_; }

 private:
  StepRecord step_once();
  void guard_window(const StepRecord& r) const;
  void check_periodic(double t_T);
  void write_due_snapshots(double t_T);
  void add_midline();
  void add_midline_frame(double time_s, std::vector<Vec2> points_m);
  void remove_leftovers() const;
  void write_records();
  void checkpoint();
  std::string kept() const;
  fs::path file(const char* name) const { return fs::path(dir_) / name; }

  const Case& c_;
  const std::string& case_path_;
  const SimulateOptions& o_;
  Setup s_;
  const std::string dir_;
  const double L_, T_, rho_, heading0_;
  const solver::SolverConfig cfg_;
  const FishOptions fo_;
  solver::Simulation sim_;
  FishBody& fish_;
  SimulateResult res_;
  std::vector<StepRecord> rec_;
  MidlineSet mids_;
  std::vector<double> s_pts_;  // arc lengths of the world midlines
  size_t next_snapshot_ = 0;
  double next_mid_T_ = 0.0, next_ckpt_T_;
  double last_ckpt_T_ = -1.0;
  int checked_cycles_ = 0;
};

SwimmingRun::SwimmingRun(const Case& c, const std::string& case_path, const SimulateOptions& o, Setup s,
                         const std::string& dir)
    : c_(c), case_path_(case_path), o_(o), s_(std::move(s)), dir_(dir), L_(c.length_m), T_(c.kinematics.T_s),
      rho_(c.fluid.density_kg_m3), heading0_(o.initial_heading_deg / kDeg), cfg_(window_config(c, o, s_)),
      fo_(fish_options(c, o)), sim_(cfg_),
      fish_(static_cast<FishBody&>(
          sim_.body(sim_.add_body(std::make_unique<FishBody>(DeformingBody(c.kinematics, c.body, 200), fo_))))),
      next_ckpt_T_(o.checkpoint_every_T) {
  res_.cells_per_length = s_.cells, res_.cycles = s_.cycles, res_.reynolds = s_.reynolds, res_.cycle_T = s_.cycle_T;
  mids_.source = case_path;
  mids_.fps = 1.0 / (o.midline_every_T * T_);
  mids_.fps_source = "simulate";
  mids_.pixels_per_metre = 1000.0 / L_;  // 1000 px per body length: only so the px columns exist
  mids_.world_coordinates = true;
  mids_.meta = {{"generator", "koi simulate"}, {"units", "points_m: world metres, c.m. starts at initial_cm_L"}};
  for (int k = 0; k <= 40; ++k) s_pts_.push_back(k / 40.0);
}

// ---- records, checkpoints ------------------------------------------------------------------

void SwimmingRun::add_midline() {
  add_midline_frame(fish_.time_s(), fish_.midline_world_m(s_pts_, fish_.step_end_pose()));  // where the records put the c.m.
}

void SwimmingRun::add_midline_frame(double time_s, std::vector<Vec2> points_m) {
  MidlineFrame f;
  f.frame = static_cast<int>(mids_.frames.size());
  f.time_s = time_s;
  f.points_m = std::move(points_m);
  for (size_t k = 0; k < s_pts_.size(); ++k) {
    f.points_px.emplace_back(f.points_m[k].x() * mids_.pixels_per_metre, -f.points_m[k].y() * mids_.pixels_per_metre);
    f.half_width_px.push_back(c_.body.half_width_L(s_pts_[k]) * L_ * mids_.pixels_per_metre);
  }
  f.length_m = L_;
  mids_.frames.push_back(std::move(f));
}

void SwimmingRun::write_records() {
  write_file_atomic(file("timeseries.csv").string(), timeseries_csv(rec_, s_.cycle_T, s_.report_T, heading0_));
  write_file_atomic(file("trajectory.csv").string(), trajectory_csv(rec_, L_, T_));
  write_midlines(mids_, file("midlines.json").string());
}

// The checkpoint is written first and alone decides what a resumed run starts from; the outputs
// are then rewritten from the same records (a kill between the two leaves outputs that the
// resumed run rewrites).
void SwimmingRun::checkpoint() {
  RunCheckpoint k;
  k.fingerprint = s_.fingerprint;
  k.t_T = sim_.time_s() / T_;
  k.next_snapshot = next_snapshot_, k.next_midline_T = next_mid_T_, k.next_checkpoint_T = next_ckpt_T_;
  k.wall_s = res_.wall_s;
  k.records = rec_;
  for (const auto& f : mids_.frames) k.midlines.push_back({f.time_s, f.points_m});
  k.solver_state = sim_.checkpoint_bytes();
  write_run_checkpoint(file("checkpoint.bin").string(), k);
  write_records();
}

// The end of an error message: where the last checkpoint is.
std::string SwimmingRun::kept() const {
  if (last_ckpt_T_ < 0) return std::string("; no checkpoint was written yet");
  char m[64];
  std::snprintf(m, sizeof m, " (t/T = %.4g)", last_ckpt_T_);
  return "; last checkpoint kept in " + file("checkpoint.bin").string() + m;
}

// Temporary files of writes a kill interrupted (write_file_atomic's <name>.tmp.<pid>, by the
// project's one rule; the solver's <name>.tmp, which has no pid since only this run writes it),
// and the checkpoint.json older versions wrote next to checkpoint.bin.
void SwimmingRun::remove_leftovers() const {
  std::error_code ec;
  std::vector<fs::path> stale;
  for (const fs::path& d : {fs::path(dir_), fs::path(dir_) / "snapshots"}) {
    remove_orphaned_temp_files(d.string());
    for (const auto& e : fs::directory_iterator(d, ec))
      if (e.path().filename().string().ends_with(".tmp")) stale.push_back(e.path());
  }
  for (const auto& p : stale) fs::remove(p, ec);
  fs::remove(file("checkpoint.json"), ec);
}

bool SwimmingRun::resume() {
  const std::string path = file("checkpoint.bin").string();
  if (o_.restart || !fs::exists(path)) return false;
  RunCheckpoint k = read_run_checkpoint(path, s_.fingerprint);
  sim_.restore_checkpoint_bytes(k.solver_state, path);
  rec_ = std::move(k.records);
  for (auto& m : k.midlines) add_midline_frame(m.time_s, std::move(m.points_m));
  next_snapshot_ = k.next_snapshot;
  next_mid_T_ = k.next_midline_T;
  next_ckpt_T_ = k.next_checkpoint_T;
  res_.resumed = true, res_.resumed_from_T = k.t_T;
  res_.wall_s = k.wall_s;
  last_ckpt_T_ = k.t_T;
  remove_leftovers();
  check_periodic(k.t_T);
  return true;
}

void SwimmingRun::start_from_rest() {
  if (o_.initial_speed_L_per_s != 0.0) {
    // Fluid inside the body moves with it; the projection shares that momentum with the
    // surrounding (added) mass, so scale the field until the body's velocity as the coupling
    // sees it (solver::FluidMomentum) is u_0.
    const Vec2 u0 = fo_.initial_velocity_m_per_s;
    auto inside = [&](const Vec2& x) {
      double d;
      Vec2 v;
      fish_.sample(std::span<const Vec2>(&x, 1), std::span<double>(&d, 1), std::span<Vec2>(&v, 1));
      return d < 0.0;
    };
    sim_.set_velocity([&](const Vec2& x) { return inside(x) ? u0 : Vec2(0, 0); });
    const solver::FluidMomentum m = sim_.momentum_under_body(0);
    const Vec2 e0(std::cos(heading0_), std::sin(heading0_));
    const double got = m.rigid_velocity_m_per_s().dot(e0);
    if (got > 1e-12 * u0.norm()) {
      const double k = u0.norm() / got;
      sim_.set_velocity([&](const Vec2& x) { return inside(x) ? Vec2(k * u0) : Vec2(0, 0); });
    }
  }
  add_midline();
  next_mid_T_ = o_.midline_every_T;
  for (const char* f : {"timeseries.csv", "trajectory.csv", "midlines.json", "result.json", "checkpoint.bin"})
    fs::remove(file(f));
  remove_leftovers();
}

// ---- the step loop -------------------------------------------------------------------------

// The periodic state: when U_a changed by less than the tolerance over each of the last two
// cycles, the cycle that just ended becomes the last one (checked once per cycle, right after
// its end; also on resuming a run that had already reached it).
void SwimmingRun::check_periodic(double t_T) {
  if (!(s_.periodic_tolerance > 0)) return;
  const int done = static_cast<int>(std::floor((t_T - s_.onset_T) / s_.cycle_T + 1e-9));
  if (done <= checked_cycles_) return;
  checked_cycles_ = done;
  if (done < 3 || done >= s_.cycles || t_T - (s_.onset_T + done * s_.cycle_T) > 0.5 * s_.cycle_T) return;
  double U[3];
  for (int k = 0; k < 3; ++k) {
    const double t0 = s_.onset_T + (done - 3 + k) * s_.cycle_T;
    U[k] = cycle_averages(rec_, t0, t0 + s_.cycle_T).U_a_L_per_T;
  }
  const double tol = s_.periodic_tolerance;
  if (std::abs(U[2] - U[1]) < tol * std::abs(U[2]) && std::abs(U[1] - U[0]) < tol * std::abs(U[1])) {
    s_.cycles = done;
    s_.end_T = s_.onset_T + done * s_.cycle_T;
    s_.report_T = s_.end_T - s_.cycle_T;
    res_.periodic = true;
  }
}

// One solver step and its record; a diverged solution or fish is an error.
StepRecord SwimmingRun::step_once() {
  try {
    sim_.step();
  } catch (const solver::DivergenceError& e) {
    throw std::runtime_error(case_path_ + ": " + e.what() + kept());
  }
  StepRecord r = make_record(sim_, fish_, rho_, Vec2(0.0, 0.0));
  if (!std::isfinite(r.speed_L_per_T) || r.speed_L_per_T > 20.0) {
    char m[200];
    std::snprintf(m, sizeof m, "the fish's speed diverged (%.3g L/T at t/T = %.4f)", r.speed_L_per_T, r.t_T);
    throw std::runtime_error(case_path_ + ": " + m + kept());
  }
  return r;
}

// The body must stay inside the window, with room along its heading.
void SwimmingRun::guard_window(const StepRecord& r) const {
  const solver::Box b = fish_.bounds();
  const Vec2 lo = sim_.origin_m(), hi = lo + cfg_.h_m * Vec2(cfg_.nx, cfg_.ny);
  const double margin_m = 4.0 * cfg_.h_m;
  if ((b.lo_m - lo).minCoeff() < margin_m || (hi - b.hi_m).minCoeff() < margin_m) {
    char m[240];
    std::snprintf(m, sizeof m,
                  "the body left the computational window at t/T = %.4f (window %.2f x %.2f L); "
                  "use a larger domain_L",
                  r.t_T, cfg_.nx * cfg_.h_m / L_, cfg_.ny * cfg_.h_m / L_);
    throw std::runtime_error(case_path_ + ": " + m + kept());
  }
  // A turning fish in an oblong window ends up heading for a near edge, where the outflow
  // condition sits in front of the snout or on its own wake: an HT run at 256 cells/L in the
  // 4 L × 2 L window sped up to twice its speed once the heading passed ≈ 70°
  // (docs/swimmer.md). Stop before that.
  const double clear_L = clearance_along_heading_L(fish_, lo, hi);
  if (clear_L < kMinClearance_L) {
    char m[300];
    std::snprintf(m, sizeof m,
                  "the fish turned towards the window's edge at t/T = %.4f (heading %.1f deg, %.2f L clear "
                  "ahead of the snout or behind the tail, window %.2f x %.2f L); use a longer window "
                  "(--domain-L) or, for a turning fish, a square one (--domain-height-L equal to --domain-L)",
                  r.t_T, r.heading_rad * kDeg, clear_L, cfg_.nx * cfg_.h_m / L_, cfg_.ny * cfg_.h_m / L_);
    throw std::runtime_error(case_path_ + ": " + m + kept());
  }
}

// Snapshots at the phases of each cycle that may be reported (the last, or with a periodic
// tolerance every one from the third on), so the files left are those of the reported cycle.
void SwimmingRun::write_due_snapshots(double t_T) {
  const size_t phases = o_.snapshot_phases_T.size();
  const size_t first_written =
      static_cast<size_t>(s_.periodic_tolerance > 0 ? std::min(2, s_.cycles - 1) : s_.cycles - 1);
  while (phases > 0 && next_snapshot_ < phases * s_.cycles) {
    const size_t cycle = next_snapshot_ / phases;
    const double phase = o_.snapshot_phases_T[next_snapshot_ % phases];
    if (t_T < s_.onset_T + cycle * s_.cycle_T + phase - 1e-9) break;
    if (cycle >= first_written) {
      char name[64];
      std::snprintf(name, sizeof name, "vorticity_phase_%.3f", phase);
      const auto base = (fs::path(dir_) / "snapshots" / name).string();
      solver::write_vorticity_png(sim_, base + ".png", 20.0 / T_);
      solver::write_vtk(sim_, base + ".vtk");
    }
    ++next_snapshot_;
  }
}

bool SwimmingRun::step_to_end() {
  const long steps0 = sim_.step_count();
  const auto loop0 = std::chrono::steady_clock::now();
  auto last_progress = loop0;
  const double wall_before = res_.wall_s;
  while (sim_.time_s() / T_ < s_.end_T - 1e-9) {
    if ((o_.stop && o_.stop->load()) || (o_.stop_after_steps > 0 && sim_.step_count() >= o_.stop_after_steps)) {
      checkpoint();
      res_.steps = sim_.step_count();
      return false;
    }
    const StepRecord r = step_once();
    guard_window(r);
    rec_.push_back(r);
    const double t_T = r.t_T;
    if (t_T >= next_mid_T_ - 1e-9) add_midline(), next_mid_T_ += o_.midline_every_T;
    check_periodic(t_T);
    write_due_snapshots(t_T);
    const auto now = std::chrono::steady_clock::now();
    res_.wall_s = wall_before + std::chrono::duration<double>(now - loop0).count();
    if (t_T >= next_ckpt_T_ - 1e-9) {
      next_ckpt_T_ += o_.checkpoint_every_T;
      checkpoint();
      last_ckpt_T_ = t_T;
    }
    if (o_.progress && std::chrono::duration<double>(now - last_progress).count() > 0.5) {
      last_progress = now;
      const double el = std::chrono::duration<double>(now - loop0).count();
      const double sps = (sim_.step_count() - steps0) / std::max(el, 1e-9);
      const double done_T = t_T - (res_.resumed ? res_.resumed_from_T : 0.0);
      const double eta = done_T > 0 ? el * (s_.end_T - t_T) / done_T : 0.0;
      o_.progress({t_T, s_.end_T, sps, eta});
    }
  }
  return true;
}

// ---- cycle averages and outputs ------------------------------------------------------------

void SwimmingRun::finish() {
  res_.finished = true;
  res_.cycles = s_.cycles;
  res_.steps = sim_.step_count();
  checkpoint();
  res_.last_cycle = cycle_averages(rec_, s_.report_T, s_.end_T);
  json cycles = json::array();
  for (int k = 0; k < s_.cycles; ++k) {
    const double t0 = s_.onset_T + k * s_.cycle_T;
    cycles.push_back(averages_json(cycle_averages(rec_, t0, t0 + s_.cycle_T)));
  }
  json periodic = nullptr;
  if (s_.periodic_tolerance > 0)
    periodic = {{"tolerance", s_.periodic_tolerance}, {"max_cycles", s_.max_cycles}, {"reached", res_.periodic}};
  json out = {{"format", "koi.simulate-result/1"},
              {"case", case_path_},
              {"name", c_.name},
              {"reynolds", s_.reynolds},
              {"cells_per_length", s_.cells},
              {"edge_width_cells", o_.edge_width_cells}, {"penalization_passes", o_.penalization_passes},
              {"far_field", far_field_name(s_.far_field)},
              {"grid", {cfg_.nx, cfg_.ny}},
              {"domain_L", {cfg_.nx * cfg_.h_m / L_, cfg_.ny * cfg_.h_m / L_}},
              {"cycles", s_.cycles},
              {"periodic_state", periodic},
              {"cycle_T", s_.cycle_T},
              {"reported_cycle", {{"t0_T", s_.report_T}, {"t1_T", s_.end_T}}},
              {"initial_speed_L_per_s", o_.initial_speed_L_per_s},
              {"initial_heading_deg", o_.initial_heading_deg},
              {"last_cycle", averages_json(res_.last_cycle)},
              {"all_cycles", cycles},
              {"steps", res_.steps},
              {"wall_s", res_.wall_s},
              {"wall_s_per_T", res_.wall_s / s_.end_T},
              {"definitions", "docs/swimmer.md"}};
  write_file_atomic(file("result.json").string(), out.dump(2));
}

}  // namespace

void use_fish_penalization(solver::SolverConfig& cfg, double edge_width_cells, int passes) {
  // With the sharp mask of a stiff implicit penalization the thin tail flickers as faces
  // switch, and with one pass the body slips by O(Δt); both kept the fish's speed from
  // converging with resolution (docs/swimmer.md).
  cfg.penalization_form = solver::PenalizationForm::blend;
  cfg.mollification_cells = edge_width_cells;
  cfg.interface_shift_cells = 0.0;
  cfg.penalization_passes = passes;
}

// The algorithm, top to bottom (each phase above).
SimulateResult simulate(const Case& c, const std::string& case_path, const SimulateOptions& o,
                        const std::string& dir) {
  check_run(c, case_path, o);
  Setup s = resolve_settings(c, case_path, o);
  s.fingerprint = run_fingerprint(c, o, s);
  fs::create_directories(fs::path(dir) / "snapshots");
  SwimmingRun run(c, case_path, o, std::move(s), dir);
  if (!run.resume()) run.start_from_rest();
  if (run.step_to_end()) run.finish();
  return run.result();
}

}  // namespace koi::swimmer
