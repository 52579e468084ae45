// koi/angles.hpp against the continuous angle a wrapped measurement came from.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "koi/angles.hpp"

TEST(UnwrapAngles, RecoversAContinuousTurnThroughSeveralRevolutionsAndGaps) {
  constexpr double kPi = std::numbers::pi;
  for (double rate : {7.5, -11.0}) {  // rad per unit time: almost two turns either way
    std::vector<double> truth, wrapped;
    for (int i = 0; i <= 200; ++i) {
      const double t = i / 200.0, a = 0.3 + rate * t + 0.4 * std::sin(9 * t);
      truth.push_back(a);
      wrapped.push_back(std::atan2(std::sin(a), std::cos(a)));  // in (−π, π]
    }
    wrapped[50] = wrapped[51] = std::nan("");  // a gap: the next finite angle still follows
    std::vector<double> deg = wrapped;
    for (double& d : deg) d *= 180.0 / kPi;
    koi::unwrap_angles(wrapped, 2 * kPi);
    koi::unwrap_angles(deg, 360.0);
    for (std::size_t i = 0; i < truth.size(); ++i) {
      if (i == 50 || i == 51) {
        EXPECT_TRUE(std::isnan(wrapped[i]));
        continue;
      }
      // The first angle is kept, so the truth is recovered up to its own whole turns (none here).
      EXPECT_NEAR(wrapped[i], truth[i], 1e-12) << rate << " " << i;
      EXPECT_NEAR(deg[i], truth[i] * 180.0 / kPi, 1e-10) << rate << " " << i;
    }
  }
}
