// Heavy validation (CTest label `heavy`, not in the default preset): the full cases behind
// `koi validate`, each must pass its published comparison (docs/validation.md).
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "koi/validation.hpp"

using namespace koi::solver;

namespace {
void expect_pass(const std::string& name) {
  const ValidationResult r = run_validation(name);
  std::printf("%s", to_text(r).c_str());
  EXPECT_TRUE(r.pass) << to_json(r);
}
}  // namespace

TEST(HeavyValidation, TaylorGreen) { expect_pass("taylor-green"); }
TEST(HeavyValidation, CylinderRe100) { expect_pass("cylinder-re100"); }
TEST(HeavyValidation, CylinderRe200) { expect_pass("cylinder-re200"); }
TEST(HeavyValidation, OscillatingCylinder) { expect_pass("oscillating-cylinder"); }
TEST(HeavyValidation, ImpulsiveCylinderRe550) { expect_pass("impulsive-cylinder-re550"); }

// The Re 100 cylinder on the refined grid (3 levels, a base of a quarter the cylinder's
// resolution) against the uniform grid at the finest spacing everywhere: issue 23 asks for C_D
// and St within 1 % (docs/validation.md, "Refined grid"). C_L is printed beside them.
namespace {
double value(const ValidationResult& r, const std::string& key) {
  for (const auto& q : r.quantities)
    if (q.key == key) return q.computed;
  return NAN;
}
void expect_refined_matches_uniform(int cells_per_d) {
  ValidationOptions opt;
  opt.resolution = cells_per_d;
  const ValidationResult refined = run_refined_validation("cylinder-re100", 3, opt);
  const ValidationResult uniform = run_validation("cylinder-re100", opt);
  std::printf("%s%s", to_text(refined).c_str(), to_text(uniform).c_str());
  for (const char* key : {"Cd_mean", "St", "Cl_amplitude"})
    std::printf("%s: refined %.4f (%s, %.0f s), uniform %.4f (%.0f s), difference %+.2f %%\n", key, value(refined, key),
                refined.resolution_note.c_str(), refined.wall_s, value(uniform, key), uniform.wall_s,
                100.0 * (value(refined, key) / value(uniform, key) - 1.0));
  EXPECT_NEAR(value(refined, "Cd_mean"), value(uniform, "Cd_mean"), 0.01 * value(uniform, "Cd_mean"));
  EXPECT_NEAR(value(refined, "St"), value(uniform, "St"), 0.01 * value(uniform, "St"));
}
}  // namespace

TEST(HeavyRefined, CylinderRe100At32CellsPerDiameterMatchesTheUniformGrid) { expect_refined_matches_uniform(32); }
TEST(HeavyRefined, CylinderRe100At64CellsPerDiameterMatchesTheUniformGrid) { expect_refined_matches_uniform(64); }
