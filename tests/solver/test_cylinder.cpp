// Flow past a fixed circular cylinder at Re = 100, coarse: 16 cells per diameter on the
// validation window (35D × 20D, inflow 15D upstream), 60 convective times, statistics over the
// whole shedding periods of the last 30. The published comparison (C_D 1.33–1.38, C_L ±0.25–0.339,
// St 0.160–0.175, the spread of solver/src/validation_references.cpp; docs/validation.md) is
// `koi validate cylinder-re100` at 32 cells per diameter; this is the regression test of the same
// case at the coarse grid.
//
// Accepted ranges, from the measured values on this window (docs/validation.md, 2026-12-13):
//   16 cells/D: C_D 1.324, C_L 0.3046, St 0.1628;  32 cells/D: C_D 1.336, C_L 0.3229, St 0.1644.
// A coarse result is accepted between its 16 and 32 cells/D values, widened on each side by their
// difference (the discretisation error still left at 16): C_D 1.312–1.348, C_L 0.286–0.341,
// St 0.1612–0.1660. The two force definitions agreed to 0.7 % at 16 cells/D (surface C_D 1.333);
// they must agree to 8 %.
#include <gtest/gtest.h>

#include "koi/validation.hpp"

using namespace koi::solver;

namespace {
const Quantity& find(const ValidationResult& r, const std::string& key) {
  for (const auto& q : r.quantities)
    if (q.key == key) return q;
  throw std::runtime_error("no quantity " + key);
}
}  // namespace

TEST(Cylinder, Re100CoarseShedding) {
  ValidationOptions o;
  o.resolution = 16;
  // One thread: on a shared CI machine OpenMP's spin-waiting threads cost more than they gain
  // for 180 000 cells.
  o.threads = 1;
  const ValidationResult r = run_validation("cylinder-re100", o);
  std::printf("%s", to_text(r).c_str());
  EXPECT_GE(find(r, "periods_averaged").computed, 4);
  EXPECT_GT(find(r, "Cd_mean").computed, 1.312);
  EXPECT_LT(find(r, "Cd_mean").computed, 1.348);
  EXPECT_GT(find(r, "Cl_amplitude").computed, 0.286);
  EXPECT_LT(find(r, "Cl_amplitude").computed, 0.341);
  EXPECT_GT(find(r, "St").computed, 0.1612);
  EXPECT_LT(find(r, "St").computed, 0.1660);
  EXPECT_NEAR(find(r, "Cd_mean_surface").computed, find(r, "Cd_mean").computed,
              0.08 * find(r, "Cd_mean").computed);
}
