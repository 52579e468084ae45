// The run folder's per-bout kinematics (koi/bout_kinematics.hpp): the simulation's start state
// from the coast before a burst, and tracked.csv. Each check compares with the analytic motion
// the synthetic WholeBody was built from, not with the code's own arithmetic.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>

#include "koi/bout_kinematics.hpp"
#include "synth.hpp"

namespace koi::fit {
namespace {

constexpr double kL = 0.25;     // body length, m
constexpr double kT = 0.4;      // tail-beat period, s
constexpr double kT0 = 0.5;     // burst onset, s
constexpr double kFps = 100.0;

// A coasting fish decelerating along a quadratic path (metres, seconds), turning at a constant
// rate: the exact state at the onset is x0, v0, h0.
const Vec2 kX0_m{0.10, -0.04}, kV0_m_s{0.06, 0.02}, kA_m_s2{-0.05, 0.01};
constexpr double kH0_rad = 0.3, kOmega_rad_s = 0.2;

Vec2 cm_m(double t) { const double u = t - kT0; return kX0_m + kV0_m_s * u + 0.5 * kA_m_s2 * u * u; }

// frames from t_first_s to t_last_s; the Savitzky–Golay fields hold a deliberately wrong value
// (the onset frame's state plus an offset) so that a check can tell which route produced a state.
FitResult synthetic_bout(double t_first_s, double t_last_s, const std::string& mode = "HT") {
  FitResult r;
  r.source = "synthetic.csv";
  r.mode = mode;
  r.length_m = kL;
  r.time_origin_s = kT0;
  r.model.T_s = kT;
  WholeBody& w = r.body;
  for (int f = 0; t_first_s + f / kFps <= t_last_s + 1e-12; ++f) {
    const double t = t_first_s + f / kFps;
    w.time_s.push_back(t);
    w.valid.push_back(true);
    w.cm_L.push_back(cm_m(t) / kL);
    w.heading_rad.push_back(kH0_rad + kOmega_rad_s * (t - kT0));
    w.velocity_L_per_s.push_back((kV0_m_s + kA_m_s2 * (t - kT0)) / kL + Vec2(0.5, 0.0));
    w.speed_L_per_s.push_back(w.velocity_L_per_s.back().norm());
    w.acceleration_L_per_s2.push_back(kA_m_s2 / kL);
  }
  return r;
}

TEST(BoutStartState, CoastFitRecoversTheOnsetStateOfAQuadraticPath) {
  // 0.3 s of coast before the onset: the frames of [t0 − T/2, t0] are 0.30..0.50 s, 21 frames.
  const FitResult r = synthetic_bout(0.2, 0.9);
  const StartState s = start_state(r);
  EXPECT_EQ(s.method, "coast fit");
  EXPECT_EQ(s.frames, 21);
  EXPECT_NEAR(s.cm_m.x(), kX0_m.x(), 1e-12);
  EXPECT_NEAR(s.cm_m.y(), kX0_m.y(), 1e-12);
  // The fit ignores the (offset) Savitzky–Golay velocity: the exact v0, not v0 + 0.5 L/s.
  EXPECT_NEAR(s.velocity_m_s.x(), kV0_m_s.x(), 1e-10);
  EXPECT_NEAR(s.velocity_m_s.y(), kV0_m_s.y(), 1e-10);
  EXPECT_NEAR(s.heading_rad, kH0_rad, 1e-12);
}

TEST(BoutStartState, WithoutACoastTheSmoothedKinematicsAtTheOnsetAreUsed) {
  // The recording starts 0.1 s (0.25 T, under the 0.35 T needed) before the onset.
  FitResult r = synthetic_bout(0.4, 0.9);
  r.body.valid[10] = false;  // the onset frame itself: the next valid one (0.51 s) is taken
  const StartState s = start_state(r);
  EXPECT_EQ(s.method, "smoothed kinematics at the onset");
  EXPECT_EQ(s.frames, 1);
  EXPECT_NEAR(s.cm_m.x(), cm_m(0.51).x(), 1e-12);
  EXPECT_NEAR(s.velocity_m_s.x(), kV0_m_s.x() + kA_m_s2.x() * 0.01 + 0.5 * kL, 1e-12);
  EXPECT_NEAR(s.heading_rad, kH0_rad + kOmega_rad_s * 0.01, 1e-12);
}

TEST(BoutStartState, ACruiseIsNeverCoastFitted) {
  const StartState s = start_state(synthetic_bout(0.2, 0.9, "cruise"));
  EXPECT_EQ(s.method, "smoothed kinematics at the onset");
  EXPECT_NEAR(s.velocity_m_s.x(), kV0_m_s.x() + 0.5 * kL, 1e-12);
}

TEST(BoutStartState, NoFrameAfterTheOnsetIsAnErrorNamingTheSource) {
  try {
    start_state(synthetic_bout(0.0, 0.45, "cruise"));  // a cruise: no coast fit to extrapolate
    FAIL() << "no error";
  } catch (const FitError& e) {
    EXPECT_EQ(std::string(e.what()), "synthetic.csv: no tracked frame at or after the burst onset");
  }
}

TEST(BoutStartState, InitialStateFileRoundTripsAndAMalformedOneNamesItself) {
  const std::string dir = test::temp_dir("start_state");
  const StartState s = start_state(synthetic_bout(0.2, 0.9));
  const std::string path = dir + "/initial_state.json";
  write_file_atomic(path, start_state_json(s).dump(2) + "\n");
  const StartState back = read_start_state(path);
  EXPECT_NEAR(back.heading_rad, s.heading_rad, 1e-15);
  EXPECT_EQ(back.cm_m, s.cm_m);
  EXPECT_EQ(back.velocity_m_s, s.velocity_m_s);
  EXPECT_EQ(back.method, "coast fit");
  EXPECT_EQ(back.frames, 21);
  write_file_atomic(path, "{\"cm_m\": [1]}\n");
  try {
    read_start_state(path);
    FAIL() << "no error";
  } catch (const FitError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(path + ": malformed initial state (", 0), 0u) << e.what();
  }
}

TEST(TrackedCsv, RowsOfTheBoutWindowInMetresAndDegreesTurningFromItsStart) {
  FitResult r = synthetic_bout(0.2, 0.9);
  r.body.valid[40] = false;  // 0.60 s: left out
  std::istringstream in(tracked_csv(r, kT0, 0.7));
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "t_s,x_m,y_m,u_m_s,v_m_s,speed_m_s,heading_deg,turning_deg");
  int rows = 0;
  double last_t = 0;
  while (std::getline(in, line)) {
    double t, x, y, u, v, speed, heading, turning;
    ASSERT_EQ(std::sscanf(line.c_str(), "%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf", &t, &x, &y, &u, &v, &speed, &heading, &turning), 8)
        << line;
    EXPECT_GE(t, kT0 - 1e-9);
    EXPECT_LE(t, 0.7 + 1e-9);
    EXPECT_GT(std::abs(t - 0.6), 1e-6) << "an invalid frame was written";
    // t is written to 1 µs: the analytic values at the printed t are 1e-7 m, m/s from the row's.
    EXPECT_NEAR(x, cm_m(t).x(), 1e-7);
    EXPECT_NEAR(y, cm_m(t).y(), 1e-7);
    EXPECT_NEAR(u, kV0_m_s.x() + kA_m_s2.x() * (t - kT0) + 0.5 * kL, 1e-7);
    EXPECT_NEAR(heading, (kH0_rad + kOmega_rad_s * (t - kT0)) * 180 / std::numbers::pi, 1e-5);
    EXPECT_NEAR(turning, kOmega_rad_s * (t - kT0) * 180 / std::numbers::pi, 1e-5);
    EXPECT_NEAR(speed, std::hypot(u, v), 1e-8);
    last_t = t;
    ++rows;
  }
  EXPECT_EQ(rows, 20);  // 0.50..0.70 s is 21 frames, one of them invalid
  EXPECT_NEAR(last_t, 0.7, 1e-9);
}

}  // namespace
}  // namespace koi::fit
