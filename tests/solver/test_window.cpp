// The window that follows a body: shifting by whole cells keeps the flow where it was in space,
// and a cylinder towed through fluid at rest feels the same drag whether the window follows it
// or stays put around its whole path.
#include <algorithm>
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "koi/solver.hpp"

using namespace koi::solver;

namespace {

SolverConfig open_box(int nx, int ny, double h, Vec2 origin) {
  SolverConfig c;
  c.nx = nx, c.ny = ny, c.h_m = h, c.origin_m = origin;
  c.kinematic_viscosity_m2_s = 0.025;  // Re = U D / ν = 40
  return c;  // all sides outflow: fluid at rest far away
}

std::unique_ptr<Body> towed(double x0) {
  return std::make_unique<Cylinder>(
      0.5, [x0](double t) { return Vec2(x0 + t, 0); }, [](double) { return Vec2(1, 0); });
}

}  // namespace

TEST(Window, ShiftKeepsTheFlowInPlace) {
  Simulation sim(open_box(64, 64, 1.0 / 8, Vec2(-4, -4)));
  // Lamb–Oseen-like vortex, negligible at the window edges.
  auto vortex = [](const Vec2& x) -> Vec2 {
    const double r2 = x.squaredNorm() + 1e-12, f = (1 - std::exp(-r2)) / r2;
    return Vec2(-x.y() * f, x.x() * f) * std::exp(-0.05 * r2);
  };
  sim.set_velocity(vortex);
  const Vec2 probe(0.3, -0.7);
  const Vec2 before = sim.velocity_at(probe);
  sim.shift_window(3, -2);
  EXPECT_NEAR(sim.origin_m().x(), -4 + 3.0 / 8, 1e-12);
  EXPECT_NEAR(sim.origin_m().y(), -4 - 2.0 / 8, 1e-12);
  EXPECT_NEAR((sim.velocity_at(probe) - before).norm(), 0.0, 2e-3 * before.norm());
  EXPECT_LT(sim.max_divergence(), 1e-9);
}

TEST(Window, FollowingWindowGivesTheSameDragAsAFixedOne) {
  const double h = 1.0 / 16;
  SolverConfig follow = open_box(112, 96, h, Vec2(-3.5, -3));
  follow.follow_body = 0;
  Simulation a(follow);
  a.add_body(towed(0.0));
  Simulation b(open_box(160, 96, h, Vec2(-3.5, -3)));  // long enough for the whole tow
  b.add_body(towed(0.0));
  while (a.time_s() < 3.0) a.step();
  while (b.time_s() < a.time_s() - 1e-12) b.step();
  // The window kept the cylinder within a cell of its centre...
  const Vec2 mid = a.origin_m() + 0.5 * h * Vec2(112, 96);
  EXPECT_LT(std::abs(a.body(0).rigid_motion().centre_m.x() - mid.x()), h);
  EXPECT_GT(a.origin_m().x(), -3.5 + 2.5);
  // ...and the drag agrees with the fixed window's to 2 %.
  const double cd_a = -2 * a.forces()[0].penalization_N_per_m.x(), cd_b = -2 * b.forces()[0].penalization_N_per_m.x();
  EXPECT_GT(cd_b, 1.0);
  EXPECT_NEAR(cd_a, cd_b, 0.02 * cd_b);
}

// The window's total momentum: a uniform stream carries U times the area, a vortex none.
TEST(Window, TotalMomentum) {
  Simulation sim(open_box(64, 32, 1.0 / 8, Vec2(-4, -2)));
  sim.set_velocity([](const Vec2&) { return Vec2(0.3, -0.1); });
  const Vec2 m = sim.total_momentum_m3_per_s();
  EXPECT_NEAR(m.x(), 0.3 * 8 * 4, 1e-9);
  EXPECT_NEAR(m.y(), -0.1 * 8 * 4, 1e-9);
  sim.set_velocity([](const Vec2& x) -> Vec2 {  // -> Vec2: an Eigen expression returned by value would hold a dead temporary
    const double r2 = x.squaredNorm();
    return Vec2(-x.y(), x.x()) * std::exp(-2.0 * r2);
  });
  EXPECT_LT(sim.total_momentum_m3_per_s().norm(), 1e-3 * 0.3 * 32);
}

// A window with inflow sides at zero free stream (fluid held at rest: koi simulate's closed far
// field) holds exactly zero net momentum, ∑u dA over the faces, because the field is
// divergence-free with no flow through the sides; following the towed cylinder keeps it so.
// With outflow sides the wake's momentum is not bound.
TEST(Window, ClosedWindowHoldsNoNetMomentum) {
  const double h = 1.0 / 16;
  const double scale = std::numbers::pi * 0.25;  // the cylinder's own momentum: area × 1 m/s
  double open_momentum = 0.0, closed_worst = 0.0;
  for (Side side : {Side::inflow, Side::outflow}) {
    SolverConfig c = open_box(96, 96, h, Vec2(-3, -3));
    c.sides.fill(side);
    c.follow_body = 0;
    Simulation sim(c);
    sim.add_body(towed(0.0));
    while (sim.time_s() < 2.0) {
      sim.step();
      const double p = sim.total_momentum_m3_per_s().norm();
      if (side == Side::inflow) closed_worst = std::max(closed_worst, p);
      else open_momentum = p;
    }
    if (side == Side::inflow) {
      EXPECT_GT(sim.origin_m().x(), -3 + 1.5) << "the window should have followed";
    }
  }
  EXPECT_LT(closed_worst, 1e-10 * scale);  // measured 6e-14 m³/s
  // Measured 3.6 m³/s with outflow sides, 4.6 times the cylinder's own.
  EXPECT_GT(open_momentum, 1e-2 * scale);
}
