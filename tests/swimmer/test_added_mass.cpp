// Added mass of the free body on the grid. A neutrally buoyant body set moving in fluid at rest
// shares its momentum with the fluid it must push aside: in ideal flow m U = (m + m_a) U_after.
// For an ellipse of semi-axes a (along the body) and b, m = ρπab and the translational added
// masses are m_a = ρπb² along the axis and ρπa² across it (Lamb 1932, Hydrodynamics §71–72;
// Newman 1977, Marine Hydrodynamics, Table 4.2), so the body keeps
//   U_axial / u0 = a / (a + b),   U_lateral / u0 = b / (a + b).
// The solver's projection of a field that is u0 inside the body and 0 outside is exactly that
// impulsive start (the interior of an ellipse is left uniform), and the coupling reads the body's
// velocity from the fluid momentum under it, as in every step of a free swimmer. The lateral
// ratio (0.107 for a 12 % thick ellipse) is the one that sets how the fish's sideslip responds to
// the fluid in the coast, which is why it is measured here.
#include <cmath>
#include <cstdio>
#include <numbers>

#include <gtest/gtest.h>

#include "koi/formats.hpp"
#include "koi/swimmer.hpp"

using namespace koi;
using namespace koi::swimmer;

namespace {

constexpr double kL = 0.0556, kT = 0.32;

BodyShape ellipse(double b_L) {
  BodyShape s;
  s.kind = BodyShape::Kind::table;
  const int n = 4000;
  for (int i = 0; i <= n; ++i) {
    // Cosine spacing resolves the blunt ends, where w grows like √s.
    const double s_L = 0.5 * (1.0 - std::cos(std::numbers::pi * i / n));
    s.table_s_L.push_back(s_L);
    s.table_w_L.push_back(b_L * std::sqrt(std::max(0.0, 1.0 - std::pow(2.0 * s_L - 1.0, 2))));
  }
  return s;
}

struct Kept {
  double axial = 0, lateral = 0;  // U / u0 after the impulsive start
};

// The body's velocity after an impulsive start along and across its axis, at `cells` per L in a
// window_L × window_L box of outflow sides (the fish's boundary conditions).
Kept kept_velocity(const BodyShape& shape, int cells, double window_L, double heading_rad) {
  UndulationModel k;
  k.A_max_L = 0.0;  // rigid
  k.T_s = kT;
  const Vec2 e(std::cos(heading_rad), std::sin(heading_rad)), n(-e.y(), e.x());
  Kept out;
  for (int dir = 0; dir < 2; ++dir) {
    solver::SolverConfig cfg;
    cfg.h_m = kL / cells;
    cfg.nx = cfg.ny = 2 * static_cast<int>(std::lround(0.5 * window_L * cells));
    cfg.kinematic_viscosity_m2_s = 1e-6;
    cfg.threads = 1;
    use_fish_penalization(cfg);
    // Off the cell lattice by a fraction, so the result is not a special alignment.
    cfg.origin_m = Vec2(0.137, 0.291) * cfg.h_m - 0.5 * cfg.h_m * Vec2(cfg.nx, cfg.ny);
    FishOptions fo;
    fo.length_m = kL, fo.period_s = kT, fo.initial_heading_rad = heading_rad;
    solver::Simulation sim(cfg);
    sim.add_body(std::make_unique<FishBody>(DeformingBody(k, shape, 400), fo));
    auto& fish = static_cast<FishBody&>(sim.body(0));
    fish.set_time(0.0);
    const Vec2 u0 = 0.01 * (dir == 0 ? e : n);
    const solver::Box box = fish.bounds();
    sim.set_velocity([&](const Vec2& x) {
      if ((x - box.lo_m).minCoeff() < 0 || (box.hi_m - x).minCoeff() < 0) return Vec2(0, 0);
      double d;
      Vec2 v;
      fish.sample(std::span<const Vec2>(&x, 1), std::span<double>(&d, 1), std::span<Vec2>(&v, 1));
      return d < 0.0 ? u0 : Vec2(0, 0);
    });
    const Vec2 U = sim.momentum_under_body(0).rigid_velocity_m_per_s();
    (dir == 0 ? out.axial : out.lateral) = U.dot(u0) / u0.squaredNorm();
  }
  return out;
}

}  // namespace

// Measured (this helper, 12 % thick ellipse, 8 L window; exact 0.8929 / 0.1071):
//   cells/L   axial    lateral
//   32        0.8428   0.1121
//   64        0.8680   0.1103
//   128       0.8807   0.1080
//   256       0.8870   0.1084
// In a 4 L window the lateral value is 2 % higher (0.1104 at 128): the φ = 0 sides stand in for
// infinity. The axial error halves with h (the half-cell edge, first order); the lateral one is
// within 1.2 % from 128 cells/L on.
TEST(SwimmerAddedMass, ImpulsiveStartOfAnEllipseKeepsLambsShare) {
  const double a = 0.5, b = 0.06;
  const double axial = a / (a + b), lateral = b / (a + b);
  const Kept k64 = kept_velocity(ellipse(b), 64, 8.0, 0.0);
  const Kept k128 = kept_velocity(ellipse(b), 128, 8.0, 0.0);
  std::printf("64 cells/L: axial %.4f lateral %.4f; 128: %.4f %.4f (exact %.4f %.4f)\n", k64.axial, k64.lateral,
              k128.axial, k128.lateral, axial, lateral);
  EXPECT_NEAR(k128.axial, axial, 0.02 * axial);
  EXPECT_NEAR(k128.lateral, lateral, 0.02 * lateral);
  // First-order convergence of the axial share: the error at least 1.6 times smaller at 128.
  EXPECT_LT(std::abs(k128.axial - axial), std::abs(k64.axial - axial) / 1.6);
}

// The same start with the body turned off the grid axes: the shares are the body's, not the grid's.
TEST(SwimmerAddedMass, SharesDoNotDependOnTheHeading) {
  const double b = 0.06;
  const Kept straight = kept_velocity(ellipse(b), 128, 8.0, 0.0);
  const Kept turned = kept_velocity(ellipse(b), 128, 8.0, 0.3);
  EXPECT_NEAR(turned.axial, straight.axial, 0.01 * straight.axial);
  EXPECT_NEAR(turned.lateral, straight.lateral, 0.015 * straight.lateral);
}
