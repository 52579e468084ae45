// Bodies on the refined grid (issue 23): a cylinder penalized on the finest level against the
// uniform solver at that level's spacing, a towed cylinder in a closed window (zero net
// momentum, as on the uniform grid), and a body outside the finest level refused
// (docs/validation.md, "Refined grid").
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>

#include <gtest/gtest.h>

#include "koi/refined_grid.hpp"

using namespace koi::solver;

namespace {

// The Re = 100 cylinder (D = U = ρ = 1) in a shortened window, 16D × 8D, 4D upstream, the
// stream started impulsively around it.
SolverConfig stream_window(int cells_per_d) {
  SolverConfig c;
  c.nx = 16 * cells_per_d, c.ny = 8 * cells_per_d;
  c.h_m = 1.0 / cells_per_d;
  c.origin_m = Vec2(-4.0, -4.0);
  c.kinematic_viscosity_m2_s = 0.01;
  c.free_stream_m_per_s = Vec2(1.0, 0.0);
  c.sides = {Side::inflow, Side::outflow, Side::outflow, Side::outflow};
  c.threads = 1;
  return c;
}

// Mean C_D (momentum exchange) over 2 ≤ t ≤ 3 of any solver.
template <class Sim>
double mean_drag(Sim& sim) {
  double acc = 0.0, span = 0.0;
  while (sim.time_s() < 3.0 - 1e-12) {
    const StepInfo s = sim.step();
    if (s.time_s > 2.0) acc += 2.0 * sim.forces()[0].penalization_N_per_m.x() * s.dt_s, span += s.dt_s;
  }
  return acc / span;
}

}  // namespace

// 16 cells/D at the cylinder: the uniform grid everywhere against a base of 8 cells/D with one
// patch over [−2, 6] × [−2, 2] D. The wake of t ≤ 3 stays inside the patch, so the coarse far
// field should change the drag by much less than the 1 % the issue allows.
TEST(RefinedBodies, CylinderDragMatchesTheUniformGridAtTheFinestSpacing) {
  Simulation uniform(stream_window(16));
  uniform.add_body(std::make_unique<Cylinder>(0.5, Vec2(0, 0)));
  RefinedConfig rc;
  rc.base = stream_window(8);
  rc.patches = {{16, 16, 64, 32}};
  RefinedSimulation refined(rc);
  refined.add_body(std::make_unique<Cylinder>(0.5, Vec2(0, 0)));
  const double cd_uniform = mean_drag(uniform), cd_refined = mean_drag(refined);
  const double cells = static_cast<double>(refined.grid().cells().size());
  std::printf("C_D over 2 <= t <= 3: uniform 16 cells/D %.5f (%d cells), refined 8 + 16 cells/D %.5f (%.0f cells), "
              "difference %+.3f %%; refined steps %ld, uniform %ld\n",
              cd_uniform, 256 * 128, cd_refined, cells, 100.0 * (cd_refined / cd_uniform - 1.0), refined.step_count(),
              uniform.step_count());
  EXPECT_GT(cd_uniform, 1.0);  // an impulsively started cylinder's drag, not a stalled run
  EXPECT_NEAR(cd_refined, cd_uniform, 0.01 * cd_uniform);
  EXPECT_LT(refined.max_divergence(), 1e-7);
}

// The uniform test Window.ClosedWindowHoldsNoNetMomentum on the refined grid (fixed window):
// inflow sides at zero free stream hold ∫u dA at zero to round-off, outflow sides do not.
TEST(RefinedBodies, TowedCylinderInAClosedWindowHoldsNoNetMomentum) {
  const double scale = std::numbers::pi * 0.25;  // the cylinder's own momentum: area × 1 m/s
  double closed_worst = 0.0, open_last = 0.0, uniform_worst = 0.0, drag = 0.0;
  for (Side side : {Side::inflow, Side::outflow}) {
    RefinedConfig rc;
    rc.base.nx = rc.base.ny = 48;
    rc.base.h_m = 1.0 / 8;
    rc.base.origin_m = Vec2(-3, -3);
    rc.base.kinematic_viscosity_m2_s = 0.025;  // Re = 40
    rc.base.sides.fill(side);
    rc.patches = {{6, 14, 36, 20}};  // [−2.25, 2.25] × [−1.25, 1.25] at 16 cells/D
    RefinedSimulation sim(rc);
    sim.add_body(std::make_unique<Cylinder>(0.5, [](double t) { return Vec2(-1.0 + t, 0); }, [](double) { return Vec2(1, 0); }));
    while (sim.time_s() < 2.0) {
      sim.step();
      const double p = sim.total_momentum_m3_per_s().norm();
      if (side == Side::inflow) closed_worst = std::max(closed_worst, p), drag = -2 * sim.forces()[0].penalization_N_per_m.x();
      else open_last = p;
    }
  }
  // The uniform solver at the finest spacing, same tow, closed: its round-off level.
  SolverConfig c;
  c.nx = c.ny = 96, c.h_m = 1.0 / 16, c.origin_m = Vec2(-3, -3), c.kinematic_viscosity_m2_s = 0.025;
  c.sides.fill(Side::inflow);
  Simulation uniform(c);
  uniform.add_body(std::make_unique<Cylinder>(0.5, [](double t) { return Vec2(-1.0 + t, 0); }, [](double) { return Vec2(1, 0); }));
  while (uniform.time_s() < 2.0) uniform.step(), uniform_worst = std::max(uniform_worst, uniform.total_momentum_m3_per_s().norm());
  std::printf("towed cylinder, closed window: worst |momentum| refined %.2e, uniform %.2e m3/s; outflow sides %.3f m3/s; "
              "C_D at t = 2 %.3f\n", closed_worst, uniform_worst, open_last, drag);
  EXPECT_GT(drag, 1.0);  // the tow did push fluid
  EXPECT_LT(closed_worst, 1e-10 * scale);
  EXPECT_LT(uniform_worst, 1e-10 * scale);
  EXPECT_GT(open_last, 1e-2 * scale);
}

TEST(RefinedBodies, ABodyOutsideTheFinestLevelIsRefused) {
  RefinedConfig rc;
  rc.base = stream_window(8);
  rc.patches = {{16, 16, 64, 32}};  // [−2, 6] × [−2, 2]
  RefinedSimulation sim(rc);
  sim.add_body(std::make_unique<Cylinder>(0.5, Vec2(0, 1.6)));  // its edge reaches y = 2.1
  try {
    sim.step();
    FAIL() << "a cylinder across the patch edge was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("finest level"), std::string::npos) << e.what();
  }
  rc.base.follow_body = 0;
  EXPECT_THROW(RefinedSimulation{rc}, std::invalid_argument);
}
