// check_run: the checks koi simulate makes before it starts and its up-front estimate
// (docs/pipeline.md, "Errors and safety").
#include <cstdio>
#include <filesystem>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "koi/formats.hpp"
#include "koi/swimmer.hpp"

using namespace koi;
using namespace koi::swimmer;
namespace fs = std::filesystem;

namespace {

Case ht() { return read_case(std::string(KOI_CASES_DIR) + "/ht.json"); }

std::string refusal(const Case& c, const SimulateOptions& o) {
  try {
    check_run(c, "case.json", o);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

// The estimate against a run: the step count of a coarse HT cycle, counted by the solver.
TEST(CheckRun, EstimatedStepsMatchARun) {
  Case c = ht();
  SimulateOptions o;
  o.cells_per_length = 32;
  o.cycles = 1;
  o.periodic_tolerance = 0.0;
  o.snapshot_phases_T.clear();
  o.threads = 1;
  const RunEstimate e = check_run(c, "ht.json", o);
  EXPECT_EQ(e.nx, 128);
  EXPECT_EQ(e.ny, 64);
  const fs::path dir = fs::temp_directory_path() / ("koi_check_run_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const SimulateResult r = simulate(c, "ht.json", o, dir.string());
  fs::remove_all(dir);
  ASSERT_TRUE(r.finished);
  // The estimate bounds the step by the body's deformation alone; the fluid the fish sets moving
  // and its own swimming speed make the real steps a little shorter.
  EXPECT_GT(static_cast<double>(r.steps), 0.8 * e.steps) << "estimate " << e.steps;
  std::printf("estimate %.0f steps, the run %ld\n", e.steps, r.steps);
  EXPECT_LT(static_cast<double>(r.steps), 1.5 * e.steps) << "estimate " << e.steps;
}

TEST(CheckRun, AstronomicalRunsAreRefusedUnlessForced) {
  Case c = ht();
  c.kinematics.T_s = 1e9;  // Re ~ 3e-6: the viscous time step becomes ~1e-11 T
  SimulateOptions o;
  const std::string m = refusal(c, o);
  EXPECT_EQ(m.rfind("case.json: refused before starting: the run would need 768 x 384 cells", 0), 0u) << m;
  EXPECT_NE(m.find("viscous limit"), std::string::npos) << m;
  EXPECT_NE(m.find("--force"), std::string::npos) << m;
  o.force = true;
  EXPECT_GT(check_run(c, "case.json", o).steps, 1e11);

  SimulateOptions huge;
  huge.cells_per_length = 4096;
  huge.domain_length_L = 100;
  huge.domain_height_L = 100;  // 1.7e11 cells: terabytes
  EXPECT_NE(refusal(ht(), huge).find("more memory than this machine's"), std::string::npos) << refusal(ht(), huge);
}

TEST(CheckRun, SettingsTheRunRejectsAreRejectedUpFront) {
  const Case c = ht();
  auto with = [](auto set) {
    SimulateOptions o;
    set(o);
    return o;
  };
  EXPECT_NE(refusal(c, with([](SimulateOptions& o) { o.cells_per_length = 8; })).find("cells per length"), std::string::npos);
  EXPECT_NE(refusal(c, with([](SimulateOptions& o) { o.domain_length_L = 1.5; })).find("2..100 L"), std::string::npos);
  EXPECT_NE(refusal(c, with([](SimulateOptions& o) { o.domain_height_L = 5; })).find("domain height"), std::string::npos);
  EXPECT_NE(refusal(c, with([](SimulateOptions& o) { o.initial_heading_deg = std::numeric_limits<double>::quiet_NaN(); }))
                .find("initial heading"),
            std::string::npos);
  EXPECT_NE(refusal(c, with([](SimulateOptions& o) { o.initial_cm_L = Vec2(1e300 / 0.0556, 0); }))
                .find("cannot be told apart in double precision"),
            std::string::npos);
  EXPECT_EQ(refusal(c, SimulateOptions{}), "");
}
