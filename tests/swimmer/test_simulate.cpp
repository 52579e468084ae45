// koi simulate end to end on coarse grids: the HT case's qualitative results that a coarse grid
// can show (paper Sec. III.A-B), resume from a checkpoint, and the error paths.
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <numbers>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "koi/formats.hpp"
#include "koi/swimmer.hpp"
#include "test_files.hpp"

using namespace koi;
using namespace koi::swimmer;
namespace fs = std::filesystem;

namespace {

Case load(const std::string& name) { return read_case(std::string(KOI_CASES_DIR) + "/" + name); }

using test_files::slurp;
using test_files::temp_dir;

struct Row {
  double cycle_t_T, speed, turning_deg, omega, C_M;
  int cycle;
  double u, v, heading_deg, C_T, C_Tp, C_Tf, area, dt, C_L, inertia, t_T, area_y, drift, a2;
  double C_T_surface, C_M_surface, x_L, y_L;
};
std::vector<Row> read_rows(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  std::vector<Row> rows;
  while (std::getline(in, line)) {
    std::vector<double> v;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) v.push_back(std::stod(cell));
    rows.push_back({v[15], v[5], v[7], v[16], v[12], static_cast<int>(v[14]), v[3], v[4], v[6], v[8], v[9],
                    v[10], v[19], v[21], v[11], v[27], v[0], v[29], v[28], v[18], v[22], v[25], v[1], v[2]});
  }
  return rows;
}

// The one-line message of the runtime_error f throws, or "no error".
std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace

// HT (paper Sec. III.A, III.B): the fish turns clockwise, fastest in the up stroke
// (0 < t/T < 0.3), under a clockwise moment in the up stroke; it speeds up in the burst and
// slows down in the coast. 64 cells per L, two cycles, the second reported.
TEST(SwimmerSimulate, CoarseHalfTailBeatTurnsClockwise) {
  const Case c = load("ht.json");
  SimulateOptions o;
  o.cells_per_length = 64;
  o.cycles = 2;
  o.threads = 1;
  o.snapshot_phases_T = {0.3};
  const std::string dir = temp_dir("ht");
  const SimulateResult r = simulate(c, "ht.json", o, dir);
  ASSERT_TRUE(r.finished);
  const CycleAverages& a = r.last_cycle;
  // The paper: a clockwise turn of about 6°, close to its largest at the end of the up stroke.
  // Measured (docs/swimmer.md): the burst's clockwise turn is −3.6° to −4.4° at 96–192 cells/L;
  // the net turn over the whole cycle is not (the coast's slow rotation is not converged), so
  // the test holds the burst's turn to that band, widened by 0.5° either side for this coarser
  // grid (measured here: −3.74°). The band was −20°..−2° before, which no change of the turn's
  // physics would have left.
  EXPECT_LT(a.turning_min_deg, -3.1);
  EXPECT_GT(a.turning_min_deg, -4.9);
  EXPECT_LT(a.turning_min_t_T, 0.75);  // reached within the burst
  EXPECT_NEAR(a.burst_end_t_T, 0.75, 0.01);  // HT's burst is 0 < t/T < 0.75 (ht.json)
  EXPECT_LT(a.turning_burst_deg, 0.0);
  EXPECT_LT(a.max_turning_rate_t_T, 0.3);  // largest clockwise rate in the up stroke
  EXPECT_GT(a.C_P, 0.0);              // the fish works on the fluid
  const auto rows = read_rows(dir + "/timeseries.csv");
  double cm_up = 0, w_up = 0, v0 = -1, v_burst_end = -1, v_end = 0, v_max = 0;
  for (const auto& x : rows) {
    if (x.cycle != 1) continue;
    if (v0 < 0) v0 = x.speed;
    if (x.cycle_t_T < 0.3) cm_up += x.C_M, w_up += 1;
    if (v_burst_end < 0 && x.cycle_t_T >= 0.5) v_burst_end = x.speed;
    v_max = std::max(v_max, x.speed);
    v_end = x.speed;
  }
  EXPECT_LT(cm_up / w_up, 0.0) << "moment should be clockwise in the up stroke";
  // Two routes to the forces, one against the other: the body's momentum (from the recorded
  // velocities and grid areas, Eq. 2a) and the surface tractions the solver samples 2 cells out
  // (C_Tp, C_T_surface, C_M_surface). The momentum gained over the run, 2 Σ (A_x du, A_y dv)·ê
  // in units of ½ρL³/T, must lie below the traction thrust impulse, since the sampled shear
  // misses much of the friction in the burst's thin boundary layer, and that below the pressure
  // thrust's alone (the friction is a drag); docs/swimmer.md, "Why C_T and C_Tf come from the
  // body's momentum", measured the same ordering at 128–768 cells/L.
  double momentum = 0, traction_impulse = 0, pressure_impulse = 0;
  for (size_t k = 1; k < rows.size(); ++k) {
    const double th = rows[k].heading_deg * std::numbers::pi / 180.0;
    momentum += 2.0 * (rows[k].area * (rows[k].u - rows[k - 1].u) * std::cos(th) +
                       rows[k].area_y * (rows[k].v - rows[k - 1].v) * std::sin(th));
    traction_impulse += rows[k].C_T_surface * rows[k].dt;
    pressure_impulse += rows[k].C_Tp * rows[k].dt;
  }
  std::printf("momentum %.5g, traction impulse %.5g, pressure impulse %.5g, turning_min %.4g deg at %.3f\n", momentum,
              traction_impulse, pressure_impulse, a.turning_min_deg, a.turning_min_t_T);
  EXPECT_GT(momentum, 0.0);
  EXPECT_LT(momentum, traction_impulse);
  EXPECT_LT(traction_impulse, pressure_impulse);
  // The paper (Sec. III.B): the lateral force is positive (to the fish's right) through the
  // burst; it is the centripetal force of the clockwise turn.
  EXPECT_GT(a.C_L_burst, 0.0);
  // In the first cycles the window's fluid does not drift along with the fish (docs/swimmer.md:
  // it does in long runs of a turning fish).
  EXPECT_LT(std::abs(a.window_drift_L_per_T), 0.05 * a.U_a_L_per_T);
  EXPECT_GT(v_burst_end, 1.5 * v0) << "the burst accelerates";
  EXPECT_LT(v_end, 0.8 * v_max) << "the coast decelerates";
  // Outputs the rest of the pipeline reads.
  for (const char* f : {"timeseries.csv", "result.json", "midlines.json", "trajectory.csv",
                        "snapshots/vorticity_phase_0.300.png", "snapshots/vorticity_phase_0.300.vtk"})
    EXPECT_TRUE(fs::exists(fs::path(dir) / f)) << f;
  const MidlineSet m = read_midlines(dir + "/midlines.json");
  ASSERT_GT(m.frames.size(), 70u);
  EXPECT_NEAR(m.frames.back().time_s, 4.0 * c.kinematics.T_s, 0.06 * c.kinematics.T_s);
  // Each world midline is the body the kinematics module draws at that time, placed at the c.m.
  // and heading of the row with the same time (not at the solver's predicted placement, which
  // is up to Δt |Δu|/2 away): snout and tail tip to 1e-8 L (the CSV's 9 digits).
  {
    const DeformingBody body(c.kinematics, c.body, 200);
    const double L = c.length_m, T = c.kinematics.T_s;
    size_t row = 0, matched = 0;
    double worst = 0.0;
    for (const auto& f : m.frames) {
      while (row < rows.size() && rows[row].t_T * T < f.time_s * (1 - 1e-8)) ++row;
      if (row == rows.size() || std::abs(rows[row].t_T * T - f.time_s) > 1e-8 * T) continue;
      const double th = rows[row].heading_deg * std::numbers::pi / 180.0;
      const auto ends = DeformingBody::resample(body.at(f.time_s / T), {0.0, 1.0});
      for (size_t k : {size_t{0}, size_t{1}}) {
        const Vec2 p = ends[k];
        const Vec2 world = L * Vec2(rows[row].x_L + std::cos(th) * p.x() - std::sin(th) * p.y(),
                                    rows[row].y_L + std::sin(th) * p.x() + std::cos(th) * p.y());
        worst = std::max(worst, (world - f.points_m[k == 0 ? 0 : f.points_m.size() - 1]).norm() / L);
      }
      ++matched;
    }
    EXPECT_GT(matched, 70u);
    EXPECT_LT(worst, 1e-8) << "midlines " << worst << " L away from the recorded pose";
  }
  const auto j = nlohmann::json::parse(slurp(dir + "/result.json"));
  EXPECT_NEAR(j["last_cycle"]["turning_deg"].get<double>(), a.turning_deg, 1e-9);
  fs::remove_all(dir);
}

// Stopping (as Ctrl-C does) at a known step and running again continues from the checkpoint
// and writes what the uninterrupted run writes, digit for digit: the rows already written are
// not rebuilt from their 9 printed digits (the checkpoint keeps them at full precision).
TEST(SwimmerSimulate, ResumeReproducesTheUninterruptedRun) {
  const auto setup = test_files::one_t_cycle_case();  // a one-T cycle keeps the test short
  const Case c = setup.first;
  SimulateOptions o = setup.second;
  const std::string a = temp_dir("resume_a"), b = temp_dir("resume_b");
  const SimulateResult whole = simulate(c, "ht.json", o, a);
  ASSERT_TRUE(whole.finished);
  o.stop_after_steps = whole.steps / 3;  // between two checkpoints, not on one
  const SimulateResult first = simulate(c, "ht.json", o, b);
  ASSERT_FALSE(first.finished) << "the run was to stop at step " << o.stop_after_steps;
  EXPECT_EQ(first.steps, o.stop_after_steps);
  o.stop_after_steps = 0;
  const SimulateResult second = simulate(c, "ht.json", o, b);
  ASSERT_TRUE(second.resumed) << "the second run started over instead of resuming";
  ASSERT_TRUE(second.finished);
  EXPECT_GT(second.resumed_from_T, 0.0);
  EXPECT_EQ(second.steps, whole.steps);
  for (const char* f : {"timeseries.csv", "trajectory.csv", "midlines.json", "snapshots/vorticity_phase_0.500.vtk"})
    EXPECT_TRUE(slurp(a + "/" + f) == slurp(b + "/" + f)) << f;
  auto without_wall_time = [](const std::string& dir) {
    auto j = nlohmann::json::parse(slurp(dir + "/result.json"));
    j.erase("wall_s"), j.erase("wall_s_per_T");
    return j.dump();
  };
  EXPECT_EQ(without_wall_time(a), without_wall_time(b));
  // A different setting in the same folder is refused rather than mixed in.
  fs::remove(fs::path(b) / "result.json");
  auto refusal = [&](const SimulateOptions& other) { return error_of([&] { simulate(c, "ht.json", other, b); }); };
  SimulateOptions finer = o, more_passes = o;
  finer.cells_per_length = 48;
  more_passes.penalization_passes = 3;
  EXPECT_NE(refusal(finer).find("--restart"), std::string::npos);
  EXPECT_NE(refusal(more_passes).find("--restart"), std::string::npos);
  // A folder checkpointed by an older koi simulate (the solver's file alone, with a
  // checkpoint.json beside it) is refused with a message that says so, and left as it was.
  const std::string old_bin = std::string("KOICKPT1") + std::string(64, '\0');
  std::ofstream(b + "/checkpoint.bin", std::ios::binary) << old_bin;
  std::ofstream(b + "/checkpoint.json") << "{}";
  const std::string m = refusal(o);
  EXPECT_NE(m.find("older koi simulate"), std::string::npos) << m;
  EXPECT_NE(m.find("--restart"), std::string::npos) << m;
  EXPECT_EQ(slurp(b + "/checkpoint.bin"), old_bin);
  fs::remove_all(a), fs::remove_all(b);
}

// With a periodic tolerance the run stops after the first cycle at which U_a has changed by
// less than the tolerance over each of the last two cycles, reports that cycle, and leaves the
// snapshots of that cycle. Short one-T cycles on a coarse grid at Re = 500 (where the speed
// settles within about ten cycles; at the paper's Re it takes longer) keep it fast.
// HT with one-T cycles at Re = 500, 40 cells/L in a 3 L square window (it turns by ≈ 2–3° per
// cycle, too far for an oblong window by the time it settles): a fish whose speed settles in a
// few seconds of CPU.
static std::pair<Case, SimulateOptions> short_cycles() {
  Case c = load("ht.json");
  c.kinematics.burst_envelope.coast_T = 0.25;
  c.simulation.reynolds = 500.0;
  SimulateOptions o;
  o.cells_per_length = 40;
  o.domain_length_L = o.domain_height_L = 3.0;
  o.threads = 1;
  return {c, o};
}

TEST(SwimmerSimulate, StopsAtThePeriodicState) {
  auto [c, o] = short_cycles();
  o.cycles = 16;
  o.periodic_tolerance = 0.03;
  o.snapshot_phases_T = {0.0, 0.5};
  const std::string dir = temp_dir("periodic");
  const SimulateResult r = simulate(c, "ht.json", o, dir);
  ASSERT_TRUE(r.finished);
  ASSERT_TRUE(r.periodic) << "not periodic within " << o.cycles << " cycles";
  EXPECT_LT(r.cycles, o.cycles);
  const auto j = nlohmann::json::parse(slurp(dir + "/result.json"));
  EXPECT_EQ(j["cycles"].get<int>(), r.cycles);
  EXPECT_TRUE(j["periodic_state"]["reached"].get<bool>());
  const auto& cycles = j["all_cycles"];
  ASSERT_EQ(static_cast<int>(cycles.size()), r.cycles);
  std::vector<double> U;
  for (const auto& a : cycles) U.push_back(a["U_a_L_per_T"].get<double>());
  auto settled = [&](size_t k) {  // the criterion after cycle k (1-based)
    return std::abs(U[k - 1] - U[k - 2]) < 0.03 * U[k - 1] && std::abs(U[k - 2] - U[k - 3]) < 0.03 * U[k - 2];
  };
  EXPECT_TRUE(settled(U.size()));
  for (size_t k = 3; k < U.size(); ++k) EXPECT_FALSE(settled(k)) << "settled already after cycle " << k;
  EXPECT_GT(U.back(), 1.1 * U.front()) << "the state reported is not the first cycle's";
  EXPECT_NEAR(j["last_cycle"]["U_a_L_per_T"].get<double>(), U.back(), 1e-12);
  EXPECT_NEAR(j["reported_cycle"]["t1_T"].get<double>(), r.cycles * 1.0, 1e-9);
  for (const char* f : {"snapshots/vorticity_phase_0.000.png", "snapshots/vorticity_phase_0.500.vtk"})
    EXPECT_TRUE(fs::exists(fs::path(dir) / f)) << f;
  // Running the same command again finds the run finished at the same cycle.
  const SimulateResult again = simulate(c, "ht.json", o, dir);
  EXPECT_TRUE(again.resumed);
  EXPECT_EQ(again.cycles, r.cycles);
  fs::remove_all(dir);
}

// A closed window (fluid held at rest at all four sides) holds no net momentum: whatever the
// fish does, the fluid carries exactly the opposite of the body's momentum (docs/swimmer.md,
// "The far field"). In the coast the body is rigid and its momentum is (A_x u, A_y v), so the
// window's drift must be the displacement flow −(A_x u, A_y v)·ê / (window − A). (In the burst the
// deformation's share of the momentum on the grid is not exactly zero, so the test reads the
// coast.) The open window lets momentum leave; there the two differ.
TEST(SwimmerSimulate, ClosedFarFieldHoldsNoNetMomentum) {
  auto [c, o] = short_cycles();
  o.cycles = 3;
  o.snapshot_phases_T = {};
  double open_gap = 0.0;
  for (FarField far : {FarField::closed, FarField::open}) {
    o.far_field = far;
    const std::string dir = temp_dir(far == FarField::closed ? "closed" : "open");
    ASSERT_TRUE(simulate(c, "ht.json", o, dir).finished);
    const auto rows = read_rows(dir + "/timeseries.csv");
    const double window_L2 = o.domain_length_L * o.domain_height_L;
    double worst = 0.0, body = 0.0;
    for (const auto& x : rows) {
      if (x.a2 != 0.0) continue;
      const double th = x.heading_deg * std::numbers::pi / 180.0;
      const double p_body = x.area * x.u * std::cos(th) + x.area_y * x.v * std::sin(th);
      const double p_fluid = x.drift * (window_L2 - x.area);
      worst = std::max(worst, std::abs(p_fluid + p_body));
      body = std::max(body, std::abs(p_body));
    }
    ASSERT_GT(body, 1e-4);
    if (far == FarField::closed) {
      EXPECT_LT(worst, 1e-6 * body) << worst / body;  // timeseries.csv holds 9 digits
      // Resuming this folder with the other far field would mix two problems: refused.
      SimulateOptions other = o;
      other.far_field = FarField::open;
      EXPECT_NE(error_of([&] { simulate(c, "ht.json", other, dir); }).find("checkpoint"), std::string::npos);
    } else {
      open_gap = worst / body;
    }
    fs::remove_all(dir);
  }
  EXPECT_GT(open_gap, 1e-3) << "the open window should not be bound to zero momentum";
}

// A quarter turn of the whole problem maps the staggered grid onto itself (u faces onto v
// faces), so a fish swimming along −y must do exactly what it does along +x. It did not while
// the coupling divided the y momentum (carried by the v faces) by the u faces' area: with the
// half-cell edge at 40 cells/L the speeds of the two parted by 5 % in the first cycle and the
// −y fish ran away (0.35 L/T) after a few.
TEST(SwimmerSimulate, SwimmingAlongYIsSwimmingAlongX) {
  auto [c, o] = short_cycles();
  o.cycles = 3;
  o.snapshot_phases_T = {};
  std::vector<nlohmann::json> runs;
  for (double heading : {0.0, -90.0}) {
    o.initial_heading_deg = heading;
    const std::string dir = temp_dir("quarter_turn");
    simulate(c, "ht.json", o, dir);
    runs.push_back(nlohmann::json::parse(slurp(dir + "/result.json")));
    fs::remove_all(dir);
  }
  for (int k = 0; k < 3; ++k) {
    const auto &a = runs[0]["all_cycles"][k], &b = runs[1]["all_cycles"][k];
    const double U = a["U_a_L_per_T"].get<double>();
    EXPECT_GT(U, 0.01);
    EXPECT_NEAR(b["U_a_L_per_T"].get<double>(), U, 1e-4 * U) << "cycle " << k + 1;
    EXPECT_NEAR(b["turning_deg"].get<double>(), a["turning_deg"].get<double>(), 1e-3) << "cycle " << k + 1;
    EXPECT_NEAR(b["C_L_burst"].get<double>(), a["C_L_burst"].get<double>(), 1e-4 * std::abs(a["C_L_burst"].get<double>()));
  }
}

TEST(SwimmerSimulate, ImpossibleParametersAreRefused) {
  Case c = load("ht.json");
  Case folded = c;
  folded.kinematics.A_max_L = 0.3;
  folded.kinematics.lambda_L = 0.4;
  const std::string m = error_of([&] { check_case(folded, "folded.json"); });
  EXPECT_EQ(m.rfind("folded.json: the body ", 0), 0u) << m;
  // Short waves of small amplitude keep the slope below 1 but bend the outline over itself
  // (|κ| w = 0.97 at s = 0.75 L): the message states the limit it applies.
  Case bent = c;
  bent.kinematics.lambda_L = 0.07;
  bent.kinematics.A_max_L = 0.011;
  const std::string mb = error_of([&] { check_case(bent, "bent.json"); });
  EXPECT_EQ(mb.rfind("bent.json: the body folds over itself", 0), 0u) << mb;
  EXPECT_NE(mb.find("at or above the limit 0.95; the outline folds at 1"), std::string::npos) << mb;
  Case no_period = c;
  no_period.kinematics.T_s = 0.0;
  EXPECT_NE(error_of([&] { check_case(no_period, "p.json"); }).find("p.json: undulation period"), std::string::npos);
  SimulateOptions o;
  o.cells_per_length = 8;
  EXPECT_NE(error_of([&] { simulate(c, "ht.json", o, temp_dir("cells")); }).find("cells per length"), std::string::npos);
  o.cells_per_length = 32;
  o.edge_width_cells = 0.1;  // a sharp edge would flicker as faces switch (docs/swimmer.md)
  EXPECT_NE(error_of([&] { simulate(c, "ht.json", o, temp_dir("edge")); }).find("ht.json: the edge width must lie in"),
            std::string::npos);
  o.edge_width_cells = kDefaultEdgeWidthCells;
  o.penalization_passes = 0;
  EXPECT_NE(error_of([&] { simulate(c, "ht.json", o, temp_dir("passes")); }).find("ht.json: the penalization passes must lie in"),
            std::string::npos);
}

// A window too small for the body (here 2.5 L × 1 L with the fish pointing diagonally, its tail
// 0.4 L off the centre line) is reported as the body leaving the domain, not as a silent wrong
// answer.
TEST(SwimmerSimulate, BodyLeavingTheWindowIsAnError) {
  const Case c = load("ht.json");
  SimulateOptions o;
  o.initial_heading_deg = 45.0;
  o.cells_per_length = 32;
  o.domain_length_L = 2.5;
  o.domain_height_L = 1.0;
  o.threads = 1;
  const std::string dir = temp_dir("leave");
  const std::string m = error_of([&] { simulate(c, "ht.json", o, dir); });
  EXPECT_NE(m.find("left the computational window"), std::string::npos) << m;
  fs::remove_all(dir);
}

// The window's long side follows the initial swimming direction's nearer grid axis, and a fish
// heading for a near edge of the window is stopped with a message saying what to change. In a
// 3 L × 1.2 L window a fish heading 100° (10° off the y axis) has ≈ 0.9 L clear ahead and behind
// once the window is turned, ≈ 0 if it were not; heading 40°, 0.35 L behind the tail.
TEST(SwimmerSimulate, WindowFollowsTheHeadingAndGuardsTheClearance) {
  const Case c = load("ht.json");
  SimulateOptions o;
  o.cells_per_length = 32;
  o.cycles = 1;
  o.domain_length_L = 3.0;
  o.domain_height_L = 1.2;
  o.threads = 1;
  o.snapshot_phases_T = {};
  const std::string dir = temp_dir("window");
  o.initial_heading_deg = 100.0;
  // A few steps show the turned window starts (the guard checks after every step); a stop on
  // the wall-clock progress callback could let the whole cycle run first.
  o.stop_after_steps = 3;
  SimulateResult turned;
  EXPECT_NO_THROW(turned = simulate(c, "ht.json", o, dir));
  EXPECT_EQ(turned.steps, 3);
  o.stop_after_steps = 0;
  o.initial_heading_deg = 40.0;
  o.restart = true;
  const std::string m = error_of([&] { simulate(c, "ht.json", o, dir); });
  EXPECT_EQ(m.rfind("ht.json: the fish turned towards the window's edge", 0), 0u) << m;
  EXPECT_NE(m.find("--domain-height-L"), std::string::npos) << m;
  EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  fs::remove_all(dir);
}

// The pipeline starts a bout from the tracked speed: the body's grid velocity right after the
// start is the requested one (the added mass of the surrounding fluid is accounted for).
TEST(SwimmerSimulate, InitialSpeedIsImposed) {
  Case c = load("ht.json");
  c.kinematics.A_max_L = 0.0;  // rigid: coasting from the initial speed
  SimulateOptions o;
  o.cells_per_length = 48;
  o.cycles = 1;
  o.threads = 1;
  o.initial_speed_L_per_s = 0.5 / c.kinematics.T_s;  // 0.5 L/T
  o.initial_heading_deg = 30.0;
  o.snapshot_phases_T = {};
  const std::string dir = temp_dir("speed");
  simulate(c, "ht.json", o, dir);
  std::ifstream in(dir + "/timeseries.csv");
  std::string header, row;
  std::getline(in, header), std::getline(in, row);
  std::vector<double> v;
  std::stringstream ss(row);
  std::string cell;
  while (std::getline(ss, cell, ',')) v.push_back(std::stod(cell));
  // speed_L_per_T after the first step (t = 0.0143 T): a rigid body coasting in still fluid can
  // only lose speed, and it loses what the skin friction of the impulsive start takes. Stokes'
  // first problem on both sides of a 2 L outline takes 4 ρ U L √(ν t/π) of momentum by then, 3.0 %
  // of the body's and its axial added mass's (0.082 L² × 1.12, SwimmerAddedMass); the grid, whose
  // first cell is 30 times that layer, takes more: measured 0.4721, 5.6 % down. The bar allows
  // 8 %. Without the added mass accounted for, the fluid's share alone would leave ≈ 0.5 × 0.87.
  EXPECT_LT(v[5], 0.5);
  EXPECT_GT(v[5], 0.5 * (1 - 0.08));
  // The heading at t = 0 is the one asked for: the rigid body's world midline (frame 0 of
  // midlines.json) points along it, snout ahead of the tail.
  const MidlineSet m = read_midlines(dir + "/midlines.json");
  ASSERT_FALSE(m.frames.empty());
  const Vec2 along = m.frames[0].points_m.front() - m.frames[0].points_m.back();
  EXPECT_EQ(m.frames[0].time_s, 0.0);
  EXPECT_NEAR(std::atan2(along.y(), along.x()) * 180.0 / std::numbers::pi, 30.0, 1e-9);
  // The first row is the end of the first step, by which the fluid has turned the body a little
  // (Δt ω/2: the grid is not symmetric about a 30° heading; measured 1.3e-3°).
  EXPECT_NEAR(v[6], 30.0, 0.01);  // heading_deg
  const auto rows = read_rows(dir + "/timeseries.csv");
  EXPECT_LT(rows.back().speed, 0.9 * rows.front().speed) << "a rigid coasting body slows down";
  fs::remove_all(dir);
}
