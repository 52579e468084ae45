#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "koi/swimmer.hpp"

using namespace koi::swimmer;

namespace {

// One cycle of 2 T in steps of 0.01 T: a burst (a2 = 1) up to 0.75 T, then a coast (a2 = 0).
// The heading turns clockwise at 8°/T during the burst and counter-clockwise at 2°/T after it.
std::vector<StepRecord> burst_then_coast(bool coast) {
  std::vector<StepRecord> rec;
  const double dt = 0.01, deg = std::numbers::pi / 180.0;
  for (int k = 0; k <= 200; ++k) {
    StepRecord r;
    r.t_T = k * dt;
    r.dt_T = dt;
    const bool burst = !coast || r.t_T < 0.75 - 1e-9;
    r.a2 = burst ? 1.0 : 0.0;
    const double turn = r.t_T < 0.75 ? -8.0 * r.t_T : -6.0 + 2.0 * (r.t_T - 0.75);
    r.heading_rad = turn * deg;
    r.speed_L_per_T = 0.1;
    rec.push_back(r);
  }
  return rec;
}

}  // namespace

// The burst's turn is read where the burst ends, apart from the coast's drift that follows.
TEST(SwimmerCycleAverages, BurstTurnIsTheHeadingChangeAtTheEndOfTheBurst) {
  const CycleAverages a = cycle_averages(burst_then_coast(true), 0.0, 2.0);
  EXPECT_NEAR(a.burst_end_t_T, 0.75, 1e-9);
  EXPECT_NEAR(a.turning_burst_deg, -6.0, 1e-9);
  EXPECT_NEAR(a.turning_deg, -6.0 + 2.0 * 1.25, 1e-9);
  EXPECT_NEAR(a.turning_min_deg, -6.0, 1e-9);
}

TEST(SwimmerCycleAverages, CruisingHasNoBurstTurn) {
  const CycleAverages a = cycle_averages(burst_then_coast(false), 0.0, 2.0);
  EXPECT_TRUE(std::isnan(a.turning_burst_deg));
  EXPECT_TRUE(std::isnan(a.burst_end_t_T));
}
