// The `koi simulate` run: set up the window around the fish, step, record, checkpoint, and write
// the outputs of docs/swimmer.md. Everything written is atomic; a checkpoint is the solver's
// binary state plus the records so far (timeseries.csv, midlines.json) and checkpoint.json,
// which is written last and names the time they all agree on.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "koi/solver_output.hpp"
#include "koi/swimmer.hpp"

namespace koi::swimmer {
namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;
const char* kColumns =
    "t_T,x_L,y_L,u_L_per_T,v_L_per_T,speed_L_per_T,heading_deg,turning_deg,C_T,C_Tp,C_Tf,C_L,C_M,C_P,"
    "cycle,cycle_t_T,omega_rad_per_T,C_T_penalization,a2,area_L2,inertia_L4,dt_T,C_T_surface,C_Tf_surface,"
    "C_L_surface,C_M_surface,C_P_penalization,inertia_grid_L4,window_drift_L_per_T,area_y_L2";

struct Setup {
  int cells = 0, cycles = 0, max_cycles = 0;
  double domain_L = 0, domain_h_L = 0, reynolds = 0, cycle_T = 0, onset_T = 0, end_T = 0, report_T = 0;
  double periodic_tolerance = 0;
  FarField far_field = FarField::open;
  std::string fingerprint;
};

std::string fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.9g", v);
  return b;
}

double heading_at(const std::vector<StepRecord>& rec, double t_T, double fallback) {
  double h = fallback;
  for (const auto& r : rec) {
    if (r.t_T > t_T + 1e-12) break;
    h = r.heading_rad;
  }
  return h;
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

std::string timeseries_csv(const std::vector<StepRecord>& rec, const Setup& s, double heading0) {
  const double ref = heading_at(rec, s.report_T, heading0);
  std::string out = std::string(kColumns) + "\n";
  for (const auto& r : rec) {
    const int cycle = static_cast<int>(std::floor(r.t_T / s.cycle_T - 1e-9));
    const double fields[] = {r.t_T, r.x_L, r.y_L, r.u_L_per_T, r.v_L_per_T, r.speed_L_per_T,
                             r.heading_rad * kDeg, (r.heading_rad - ref) * kDeg, r.C_T, r.C_Tp, r.C_Tf,
                             r.C_L, r.C_M, r.C_P, static_cast<double>(cycle), r.t_T - s.report_T,
                             r.omega_rad_per_T, r.C_T_penalization, r.a2, r.area_L2, r.inertia_L4, r.dt_T,
                             r.C_T_surface, r.C_Tf_surface, r.C_L_surface, r.C_M_surface,
                             r.C_P_penalization, r.inertia_grid_L4, r.window_drift_L_per_T, r.area_y_L2};
    for (size_t k = 0; k < std::size(fields); ++k) {
      if (k) out.push_back(',');
      out.append(fmt(fields[k]));
    }
    out += "\n";
  }
  return out;
}

std::vector<StepRecord> read_timeseries(const std::string& path, double upto_T) {
  std::ifstream in(path);
  std::string line;
  std::vector<StepRecord> rec;
  if (!std::getline(in, line) || line != kColumns)
    throw std::runtime_error(path + ": not a timeseries written by this version of koi simulate");
  while (std::getline(in, line)) {
    std::vector<double> v;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) v.push_back(std::stod(cell));
    if (v.size() != 30) throw std::runtime_error(path + ": malformed row '" + line + "'");
    StepRecord r;
    r.t_T = v[0], r.x_L = v[1], r.y_L = v[2], r.u_L_per_T = v[3], r.v_L_per_T = v[4];
    r.speed_L_per_T = v[5], r.heading_rad = v[6] / kDeg, r.C_T = v[8], r.C_Tp = v[9], r.C_Tf = v[10];
    r.C_L = v[11], r.C_M = v[12], r.C_P = v[13], r.omega_rad_per_T = v[16], r.C_T_penalization = v[17];
    r.a2 = v[18], r.area_L2 = v[19], r.inertia_L4 = v[20], r.dt_T = v[21];
    r.C_T_surface = v[22], r.C_Tf_surface = v[23], r.C_L_surface = v[24], r.C_M_surface = v[25];
    r.C_P_penalization = v[26], r.inertia_grid_L4 = v[27], r.window_drift_L_per_T = v[28];
    r.area_y_L2 = v[29];
    r.C_Tp_thrust = std::max(r.C_Tp, 0.0);
    if (r.t_T > upto_T * (1 + 1e-7) + 1e-9) break;  // the CSV keeps 9 digits
    rec.push_back(r);
  }
  return rec;
}

json averages_json(const CycleAverages& a) {
  auto num = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  return {{"t0_T", a.t0_T}, {"t1_T", a.t1_T}, {"U_a_L_per_T", num(a.U_a_L_per_T)},
          {"net_speed_L_per_T", num(a.net_speed_L_per_T)}, {"C_P", num(a.C_P)},
          {"froude_efficiency", num(a.froude_efficiency)}, {"turning_deg", num(a.turning_deg)},
          {"turning_min_deg", num(a.turning_min_deg)}, {"turning_min_t_T", num(a.turning_min_t_T)},
          {"turning_max_deg", num(a.turning_max_deg)}, {"turning_burst_deg", num(a.turning_burst_deg)},
          {"burst_end_t_T", num(a.burst_end_t_T)},
          {"max_clockwise_turning_rate_t_T", num(a.max_turning_rate_t_T)}, {"C_T", num(a.C_T)},
          {"C_L", num(a.C_L)}, {"C_M", num(a.C_M)}, {"C_Df_burst", num(a.C_Df_burst)},
          {"C_Df_coast", num(a.C_Df_coast)}, {"C_L_burst", num(a.C_L_burst)},
          {"speed_min_L_per_T", num(a.speed_min_L_per_T)}, {"speed_max_L_per_T", num(a.speed_max_L_per_T)},
          {"window_drift_L_per_T", num(a.window_drift_L_per_T)}};
}

}  // namespace

void check_case(const Case& c, const std::string& path) {
  const auto& k = c.kinematics;
  auto bad = [&](const std::string& what) { throw std::runtime_error(path + ": " + what); };
  if (!(c.length_m > 0)) bad("body length must be positive");
  if (!(k.T_s > 0)) bad("undulation period T_s must be positive");
  if (!(c.fluid.density_kg_m3 > 0)) bad("fluid density must be positive");
  if (!(c.reynolds() > 0) || !std::isfinite(c.reynolds())) bad("Reynolds number must be positive and finite");
  if (!(k.lambda_L > 0)) bad("wave length lambda_L must be positive");
  if (!(k.A_max_L >= 0) || k.A_max_L > 0.5) bad("A_max_L must lie in [0, 0.5]");
  if (!(k.burst_envelope.cycle_T() > 0)) bad("burst_T + coast_T must be positive");
  // The outline must not fold over itself: |curvature| · w < 1 everywhere over a cycle.
  const double cyc = k.burst_envelope.cycle_T();
  for (int q = 0; q <= 64; ++q) {
    const double t = k.burst_envelope.onset_T + cyc * q / 64.0;
    BodyState st;
    try {
      st = DeformingBody(k, c.body, 200).at(t);
    } catch (const std::exception& e) {
      bad(std::string("the body cannot make this deformation: ") + e.what());
    }
    const size_t n = st.tangent.size();
    for (size_t i = 1; i + 1 < n; ++i) {
      const Vec2 dt = st.tangent[i + 1] - st.tangent[i - 1];
      const double kappa = dt.norm() / (st.s_L[i + 1] - st.s_L[i - 1]);
      if (kappa * st.half_width_L[i] >= 0.95) {
        char m[200];
        std::snprintf(m, sizeof m,
                      "the body folds over itself at s = %.3f L, t/T = %.3f (curvature x half-width = %.2f >= 1); "
                      "reduce A_max_L or increase lambda_L",
                      st.s_L[i], t, kappa * st.half_width_L[i]);
        bad(m);
      }
    }
  }
}

void use_fish_penalization(solver::SolverConfig& cfg, double edge_width_cells, int passes) {
  // With the sharp mask of a stiff implicit penalization the thin tail flickers as faces
  // switch, and with one pass the body slips by O(Δt); both kept the fish's speed from
  // converging with resolution (docs/swimmer.md).
  cfg.penalization_form = solver::PenalizationForm::blend;
  cfg.mollification_cells = edge_width_cells;
  cfg.interface_shift_cells = 0.0;
  cfg.penalization_passes = passes;
}

SimulateResult simulate(const Case& c, const std::string& case_path, const SimulateOptions& o,
                        const std::string& dir) {
  check_run(c, case_path, o);
  const double L = c.length_m, T = c.kinematics.T_s, rho = c.fluid.density_kg_m3;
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
  if (!std::isfinite(o.initial_speed_L_per_s) || std::abs(o.initial_speed_L_per_s * T) > 5.0)
    throw std::runtime_error(case_path + ": initial speed must be finite and below 5 L/T");
  {
    json fp = case_to_json(c);
    fp["koi_simulate"] = {s.cells, s.domain_L, o.initial_speed_L_per_s, o.initial_heading_deg, o.cfl,
                          o.initial_cm_L.x(), o.initial_cm_L.y()};
    fp.erase("provenance");
    fp["simulation"].erase("periodic_tolerance");  // when to stop, like --cycles: not the physics
    fp["simulation"].erase("domain_height_L");
    // Appended only when not the old fixed aspect ratio, so earlier run folders still resume.
    if (s.domain_h_L != 0.5 * s.domain_L) fp["koi_simulate"].push_back(s.domain_h_L);
    // Folders run before the edge width was an option had 1 cell; the width is always in now,
    // so they are refused rather than resumed with another edge.
    fp["koi_simulate"].push_back({"edge_width_cells", o.edge_width_cells});
    // Appended only when not the long-standing two, so earlier folders still resume.
    if (o.penalization_passes != 2) fp["koi_simulate"].push_back({"penalization_passes", o.penalization_passes});
    // The far field goes into the fingerprint only when closed, so earlier open folders still resume.
    fp["simulation"].erase("far_field");
    if (s.far_field == FarField::closed) fp["koi_simulate"].push_back({"far_field", far_field_name(s.far_field)});
    s.fingerprint = std::to_string(std::hash<std::string>{}(fp.dump()));
  }
  fs::create_directories(dir);
  fs::create_directories(fs::path(dir) / "snapshots");
  const std::string ckpt_bin = (fs::path(dir) / "checkpoint.bin").string();
  const std::string ckpt_json = (fs::path(dir) / "checkpoint.json").string();
  const std::string ts_path = (fs::path(dir) / "timeseries.csv").string();
  const std::string mid_path = (fs::path(dir) / "midlines.json").string();

  // The window: domain_L along the initial swimming direction's nearer grid axis, domain_h_L
  // across it, centred on the c.m. and following it by whole cells.
  solver::SolverConfig cfg;
  cfg.h_m = L / s.cells;
  const double heading0 = o.initial_heading_deg / kDeg;
  const Vec2 e0(std::cos(heading0), std::sin(heading0));
  const bool along_y = std::abs(e0.y()) > std::abs(e0.x());
  cfg.nx = 2 * static_cast<int>(std::lround(0.5 * (along_y ? s.domain_h_L : s.domain_L) * s.cells));
  cfg.ny = 2 * static_cast<int>(std::lround(0.5 * (along_y ? s.domain_L : s.domain_h_L) * s.cells));
  cfg.density_kg_m3 = rho;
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
  FishOptions fo;
  fo.length_m = L, fo.period_s = T, fo.initial_cm_m = start_m, fo.initial_heading_rad = heading0;
  fo.initial_velocity_m_per_s = o.initial_speed_L_per_s * L * e0;
  solver::Simulation sim(cfg);
  sim.add_body(std::make_unique<FishBody>(DeformingBody(c.kinematics, c.body, 200), fo));
  auto& fish = static_cast<FishBody&>(sim.body(0));

  SimulateResult res;
  res.cells_per_length = s.cells, res.cycles = s.cycles, res.reynolds = s.reynolds, res.cycle_T = s.cycle_T;
  std::vector<StepRecord> rec;
  MidlineSet mids;
  mids.source = case_path;
  mids.fps = 1.0 / (o.midline_every_T * T);
  mids.fps_source = "simulate";
  mids.pixels_per_metre = 1000.0 / L;  // 1000 px per body length: only so the px columns exist
  mids.world_coordinates = true;
  mids.meta = {{"generator", "koi simulate"}, {"units", "points_m: world metres, c.m. starts at initial_cm_L"}};
  size_t next_snapshot = 0;
  double next_mid_T = 0.0, next_ckpt_T = o.checkpoint_every_T;

  std::vector<double> s_pts;
  for (int k = 0; k <= 40; ++k) s_pts.push_back(k / 40.0);
  auto add_midline = [&]() {
    MidlineFrame f;
    f.frame = static_cast<int>(mids.frames.size());
    f.time_s = fish.time_s();
    f.points_m = fish.midline_world_m(s_pts);
    const BodyShape& shape = c.body;
    for (size_t k = 0; k < s_pts.size(); ++k) {
      f.points_px.emplace_back(f.points_m[k].x() * mids.pixels_per_metre, -f.points_m[k].y() * mids.pixels_per_metre);
      f.half_width_px.push_back(shape.half_width_L(s_pts[k]) * L * mids.pixels_per_metre);
    }
    f.length_m = L;
    mids.frames.push_back(std::move(f));
  };
  auto write_records = [&]() {
    write_file_atomic(ts_path, timeseries_csv(rec, s, heading0));
    std::string traj = "t_s,x_m,y_m,heading_deg\n";
    for (const auto& r : rec)
    {
      for (double v : {r.t_T * T, r.x_L * L, r.y_L * L}) traj.append(fmt(v)).push_back(',');
      traj.append(fmt(r.heading_rad * kDeg)).push_back('\n');
    }
    write_file_atomic((fs::path(dir) / "trajectory.csv").string(), traj);
    write_midlines(mids, mid_path);
  };
  auto checkpoint = [&]() {
    write_records();
    sim.save_checkpoint(ckpt_bin);
    json j = {{"format", "koi.simulate-checkpoint/1"}, {"fingerprint", s.fingerprint}, {"t_T", sim.time_s() / T},
              {"next_snapshot", next_snapshot}, {"next_midline_T", next_mid_T}, {"next_checkpoint_T", next_ckpt_T},
              {"wall_s", res.wall_s}};
    write_file_atomic(ckpt_json, j.dump(2));
  };

  // Resume, or start from rest (optionally with the initial speed).
  if (!o.restart && fs::exists(ckpt_json)) {
    json j;
    try {
      j = json::parse(read_file(ckpt_json));
    } catch (const std::exception& e) {
      throw std::runtime_error(ckpt_json + ": unreadable checkpoint (" + e.what() + "); use --restart");
    }
    if (j.value("fingerprint", "") != s.fingerprint)
      throw std::runtime_error(dir + ": holds a checkpoint of a different case or settings; use --restart or another -o");
    const double t_T = j.at("t_T").get<double>();
    sim.load_checkpoint(ckpt_bin);
    rec = read_timeseries(ts_path, t_T);
    MidlineSet old = read_midlines(mid_path);
    for (auto& f : old.frames)
      if (f.time_s <= t_T * T * (1 + 1e-7) + 1e-12) mids.frames.push_back(std::move(f));
    next_snapshot = j.at("next_snapshot").get<size_t>();
    next_mid_T = j.at("next_midline_T").get<double>();
    next_ckpt_T = j.at("next_checkpoint_T").get<double>();
    res.resumed = true, res.resumed_from_T = t_T;
    res.wall_s = j.value("wall_s", 0.0);
  } else {
    if (o.initial_speed_L_per_s != 0.0) {
      // Fluid inside the body moves with it; the projection shares that momentum with the
      // surrounding (added) mass, so scale the field until the body's velocity as the
      // coupling sees it (solver::FluidMomentum) is u_0.
      const Vec2 u0 = fo.initial_velocity_m_per_s;
      auto inside = [&](const Vec2& x) {
        double d;
        Vec2 v;
        fish.sample(std::span<const Vec2>(&x, 1), std::span<double>(&d, 1), std::span<Vec2>(&v, 1));
        return d < 0.0;
      };
      sim.set_velocity([&](const Vec2& x) { return inside(x) ? u0 : Vec2(0, 0); });
      const solver::FluidMomentum m = sim.momentum_under_body(0);
      const double got = m.rigid_velocity_m_per_s().dot(e0);
      if (got > 1e-12 * u0.norm()) {
        const double k = u0.norm() / got;
        sim.set_velocity([&](const Vec2& x) { return inside(x) ? Vec2(k * u0) : Vec2(0, 0); });
      }
    }
    add_midline();
    next_mid_T = o.midline_every_T;
    for (const char* f : {"timeseries.csv", "trajectory.csv", "midlines.json", "result.json"})
      fs::remove(fs::path(dir) / f);
  }

  double last_ckpt_T = res.resumed ? res.resumed_from_T : -1.0;
  auto kept = [&]() {
    if (last_ckpt_T < 0) return std::string("; no checkpoint was written yet");
    char m[64];
    std::snprintf(m, sizeof m, " (t/T = %.4g)", last_ckpt_T);
    return "; last checkpoint kept in " + ckpt_bin + m;
  };
  // The periodic state: when U_a changed by less than the tolerance over each of the last two
  // cycles, the cycle that just ended becomes the last one (checked once per cycle, right after
  // its end; also on resuming a run that had already reached it).
  int checked_cycles = 0;
  auto check_periodic = [&](double t_T) {
    if (!(s.periodic_tolerance > 0)) return;
    const int done = static_cast<int>(std::floor((t_T - s.onset_T) / s.cycle_T + 1e-9));
    if (done <= checked_cycles) return;
    checked_cycles = done;
    if (done < 3 || done >= s.cycles || t_T - (s.onset_T + done * s.cycle_T) > 0.5 * s.cycle_T) return;
    double U[3];
    for (int k = 0; k < 3; ++k) {
      const double t0 = s.onset_T + (done - 3 + k) * s.cycle_T;
      U[k] = cycle_averages(rec, t0, t0 + s.cycle_T).U_a_L_per_T;
    }
    const double tol = s.periodic_tolerance;
    if (std::abs(U[2] - U[1]) < tol * std::abs(U[2]) && std::abs(U[1] - U[0]) < tol * std::abs(U[1])) {
      s.cycles = done;
      s.end_T = s.onset_T + done * s.cycle_T;
      s.report_T = s.end_T - s.cycle_T;
      res.periodic = true;
    }
  };
  if (res.resumed) check_periodic(res.resumed_from_T);
  const long steps0 = sim.step_count();
  const auto loop0 = std::chrono::steady_clock::now();
  auto last_progress = loop0;
  const double wall_before = res.wall_s;
  const double margin_m = 4.0 * cfg.h_m;
  while (sim.time_s() / T < s.end_T - 1e-9) {
    if (o.stop && o.stop->load()) {
      checkpoint();
      res.steps = sim.step_count();
      return res;
    }
    try {
      sim.step();
    } catch (const solver::DivergenceError& e) {
      throw std::runtime_error(case_path + ": " + e.what() + kept());
    }
    StepRecord r = make_record(sim, fish, rho, Vec2(0.0, 0.0));
    if (!std::isfinite(r.speed_L_per_T) || r.speed_L_per_T > 20.0) {
      char m[200];
      std::snprintf(m, sizeof m, "the fish's speed diverged (%.3g L/T at t/T = %.4f)", r.speed_L_per_T, r.t_T);
      throw std::runtime_error(case_path + ": " + m + kept());
    }
    const solver::Box b = fish.bounds();
    const Vec2 lo = sim.origin_m(), hi = lo + cfg.h_m * Vec2(cfg.nx, cfg.ny);
    if ((b.lo_m - lo).minCoeff() < margin_m || (hi - b.hi_m).minCoeff() < margin_m) {
      char m[240];
      std::snprintf(m, sizeof m,
                    "the body left the computational window at t/T = %.4f (window %.2f x %.2f L); "
                    "use a larger domain_L",
                    r.t_T, cfg.nx * cfg.h_m / L, cfg.ny * cfg.h_m / L);
      throw std::runtime_error(case_path + ": " + m + kept());
    }
    // A turning fish in an oblong window ends up heading for a near edge, where the outflow
    // condition sits in front of the snout or on its own wake: an HT run at 256 cells/L in the
    // 4 L × 2 L window sped up to twice its speed once the heading passed ≈ 70°
    // (docs/swimmer.md). Stop before that.
    const double clear_L = clearance_along_heading_L(fish, lo, hi);
    if (clear_L < kMinClearance_L) {
      char m[300];
      std::snprintf(m, sizeof m,
                    "the fish turned towards the window's edge at t/T = %.4f (heading %.1f deg, %.2f L clear "
                    "ahead of the snout or behind the tail, window %.2f x %.2f L); use a longer window "
                    "(--domain-L) or, for a turning fish, a square one (--domain-height-L equal to --domain-L)",
                    r.t_T, r.heading_rad * kDeg, clear_L, cfg.nx * cfg.h_m / L, cfg.ny * cfg.h_m / L);
      throw std::runtime_error(case_path + ": " + m + kept());
    }
    rec.push_back(r);
    const double t_T = r.t_T;
    if (t_T >= next_mid_T - 1e-9) add_midline(), next_mid_T += o.midline_every_T;
    check_periodic(t_T);
    // Snapshots at the phases of each cycle that may be reported (the last, or with a periodic
    // tolerance every one from the third on), so the files left are those of the reported cycle.
    const size_t phases = o.snapshot_phases_T.size();
    const size_t first_written = static_cast<size_t>(s.periodic_tolerance > 0 ? std::min(2, s.cycles - 1) : s.cycles - 1);
    while (phases > 0 && next_snapshot < phases * s.cycles) {
      const size_t cycle = next_snapshot / phases;
      const double phase = o.snapshot_phases_T[next_snapshot % phases];
      if (t_T < s.onset_T + cycle * s.cycle_T + phase - 1e-9) break;
      if (cycle >= first_written) {
        char name[64];
        std::snprintf(name, sizeof name, "vorticity_phase_%.3f", phase);
        const auto base = (fs::path(dir) / "snapshots" / name).string();
        solver::write_vorticity_png(sim, base + ".png", 20.0 / T);
        solver::write_vtk(sim, base + ".vtk");
      }
      ++next_snapshot;
    }
    const auto now = std::chrono::steady_clock::now();
    res.wall_s = wall_before + std::chrono::duration<double>(now - loop0).count();
    if (t_T >= next_ckpt_T - 1e-9) {
      next_ckpt_T += o.checkpoint_every_T;
      checkpoint();
      last_ckpt_T = t_T;
    }
    if (o.progress && std::chrono::duration<double>(now - last_progress).count() > 0.5) {
      last_progress = now;
      const double el = std::chrono::duration<double>(now - loop0).count();
      const double sps = (sim.step_count() - steps0) / std::max(el, 1e-9);
      const double done_T = t_T - (res.resumed ? res.resumed_from_T : 0.0);
      const double eta = done_T > 0 ? el * (s.end_T - t_T) / done_T : 0.0;
      o.progress({t_T, s.end_T, sps, eta});
    }
  }
  res.finished = true;
  res.cycles = s.cycles;
  res.steps = sim.step_count();
  checkpoint();
  res.last_cycle = cycle_averages(rec, s.report_T, s.end_T);
  json cycles = json::array();
  for (int k = 0; k < s.cycles; ++k) {
    const double t0 = s.onset_T + k * s.cycle_T;
    cycles.push_back(averages_json(cycle_averages(rec, t0, t0 + s.cycle_T)));
  }
  json periodic = nullptr;
  if (s.periodic_tolerance > 0)
    periodic = {{"tolerance", s.periodic_tolerance}, {"max_cycles", s.max_cycles}, {"reached", res.periodic}};
  json out = {{"format", "koi.simulate-result/1"},
              {"case", case_path},
              {"name", c.name},
              {"reynolds", s.reynolds},
              {"cells_per_length", s.cells},
              {"edge_width_cells", o.edge_width_cells}, {"penalization_passes", o.penalization_passes},
              {"far_field", far_field_name(s.far_field)},
              {"grid", {cfg.nx, cfg.ny}},
              {"domain_L", {cfg.nx * cfg.h_m / L, cfg.ny * cfg.h_m / L}},
              {"cycles", s.cycles},
              {"periodic_state", periodic},
              {"cycle_T", s.cycle_T},
              {"reported_cycle", {{"t0_T", s.report_T}, {"t1_T", s.end_T}}},
              {"initial_speed_L_per_s", o.initial_speed_L_per_s},
              {"initial_heading_deg", o.initial_heading_deg},
              {"last_cycle", averages_json(res.last_cycle)},
              {"all_cycles", cycles},
              {"steps", res.steps},
              {"wall_s", res.wall_s},
              {"wall_s_per_T", res.wall_s / s.end_T},
              {"definitions", "docs/swimmer.md"}};
  write_file_atomic((fs::path(dir) / "result.json").string(), out.dump(2));
  return res;
}

}  // namespace koi::swimmer
