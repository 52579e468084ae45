// Heavy (CTest label `heavy`): the self-propelled swimmer's mean speed U_a pinned at stated grids,
// as a regression, and its grid convergence. No published value exists for these cases (the
// carling swimmer's CubismUP-2D speed was not found, and nothing koi-comparable for HT:
// docs/validation.md, "Self-propelled fish"), so what is pinned is the value this code gives at
// each grid. The convergence tables there, and the values this test measured (2026-12-18, the
// sources of commit 584b747, one thread; 4.5 min wall for both tests at load 7):
//  * carling (data/cases/carling.json, Re 7143, six periods, the sixth reported): the row "With
//    the half-cell edge and the staggered-area fix", 0.383 / 0.431 / 0.457 L/T at 64 / 96 / 128
//    cells/L; measured 0.38293 / 0.43130 / 0.45723;
//  * HT (data/cases/ht.json, Re 9622, three cycles from rest): the "current numerics" table,
//    U_a 1 / 2 / 3 = 0.0651 / 0.1097 / 0.1437 L/T at 128 cells/L (the sensitivity ensemble's
//    nominal run: 0.14369 for cycle 3), and 0.0569 for the one cycle at 96 cells/L; measured
//    0.06513 / 0.10965 / 0.14369 and 0.05693.
// Command behind each value: `koi simulate data/cases/<case>.json -o DIR --cells-per-length N
// --threads 1` (HT 96: `--cycles 1`).
//
// Tolerance: 0.3 % of the value. The flow's own spread at a grid is far below it (perturbing the
// start by 1e-6 moves HT's U_a 3 by 0.007 % at 128 cells/L, the sensitivity ensemble), while the
// grid moves U_a by 6 % from 96 to 128 cells/L (carling) and 10 % from 128 to 192 (HT cycle 3):
// a change of the numerics that shifts U_a by a twentieth of one refinement step fails here.
// The pins are the measured values; the tables' three digits agree with them to their rounding.
#include <cmath>
#include <filesystem>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "koi/formats.hpp"
#include "koi/swimmer.hpp"
#include "test_files.hpp"

using namespace koi;
using namespace koi::swimmer;
namespace fs = std::filesystem;

namespace {

constexpr double kRegressionTolerance = 0.003;  // relative; see the header comment

// U_a of every cycle of the case run at `cells` cells per length (the case's own cycles unless
// cycles > 0), one thread, no snapshots.
std::vector<double> speeds_per_cycle(const std::string& case_name, int cells, int cycles = 0) {
  const Case c = read_case(std::string(KOI_CASES_DIR) + "/" + case_name + ".json");
  SimulateOptions o;
  o.cells_per_length = cells;
  o.cycles = cycles;
  o.threads = 1;
  o.snapshot_phases_T = {};
  const std::string dir = test_files::temp_dir("speed_" + case_name + "_" + std::to_string(cells));
  const SimulateResult r = simulate(c, case_name + ".json", o, dir);
  EXPECT_TRUE(r.finished);
  const auto j = nlohmann::json::parse(test_files::slurp(fs::path(dir) / "result.json"));
  std::vector<double> U;
  for (const auto& a : j["all_cycles"]) U.push_back(a["U_a_L_per_T"].get<double>());
  EXPECT_NEAR(U.back(), r.last_cycle.U_a_L_per_T, 1e-12);
  std::printf("%s at %d cells/L:", case_name.c_str(), cells);
  for (double u : U) std::printf(" %.5f", u);
  std::printf(" L/T (wall %.0f s)\n", r.wall_s);
  fs::remove_all(dir);
  return U;
}

}  // namespace

TEST(SwimmerSpeedRegression, CarlingAtThreeGrids) {
  const std::vector<int> cells = {64, 96, 128};
  const std::vector<double> pinned = {0.38293, 0.43130, 0.45723};  // docs/validation.md: 0.383, 0.431, 0.457
  std::vector<double> U;
  for (size_t k = 0; k < cells.size(); ++k) {
    const std::vector<double> per_period = speeds_per_cycle("carling", cells[k]);
    ASSERT_EQ(per_period.size(), 6u) << "carling.json asks for six periods";
    U.push_back(per_period.back());
    EXPECT_NEAR(U.back(), pinned[k], kRegressionTolerance * pinned[k]) << cells[k] << " cells/L";
  }
  // Convergence, apart from the pinned values: the speed rises with resolution and the rise
  // shrinks. For a first-order error (the under-resolved boundary layer and the penalization's
  // splitting, docs/validation.md) the 96 → 128 rise is (1/96 − 1/128)/(1/64 − 1/96) = 0.5 of the
  // 64 → 96 one; measured 0.02593 / 0.04837 = 0.536. Second order would give 0.30, no convergence
  // ≥ 1: the bounds 0.35..0.75 hold first order and reject both.
  EXPECT_GT(U[1], U[0]);
  EXPECT_GT(U[2], U[1]);
  const double ratio = (U[2] - U[1]) / (U[1] - U[0]);
  EXPECT_GT(ratio, 0.35) << "rises " << U[1] - U[0] << ", " << U[2] - U[1];
  EXPECT_LT(ratio, 0.75) << "rises " << U[1] - U[0] << ", " << U[2] - U[1];
}

TEST(SwimmerSpeedRegression, HalfTailBeatAt96And128CellsPerLength) {
  const std::vector<double> coarse = speeds_per_cycle("ht", 96, 1);
  ASSERT_EQ(coarse.size(), 1u);
  EXPECT_NEAR(coarse[0], 0.05693, kRegressionTolerance * 0.05693);  // docs/validation.md: 0.0569
  const std::vector<double> U = speeds_per_cycle("ht", 128);
  ASSERT_EQ(U.size(), 3u) << "ht.json asks for three cycles";
  const std::vector<double> pinned = {0.06513, 0.10965, 0.14369};  // docs/validation.md: 0.0651, 0.1097, 0.1437
  for (size_t k = 0; k < 3; ++k)
    EXPECT_NEAR(U[k], pinned[k], kRegressionTolerance * pinned[k]) << "cycle " << k + 1;
  // The first cycle is converging from below (docs/validation.md: 0.0569, 0.0651, 0.0713 … 0.0819
  // at 96, 128, 192 … 768 cells/L): the finer grid is faster.
  EXPECT_GT(U[0], coarse[0]);
}
