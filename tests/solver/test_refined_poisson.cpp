// The composite grid's Poisson equation and projection (issue 23, stage 1; docs/validation.md,
// "Refined grid"): a manufactured solution across fixed level interfaces converges at second
// order in the max norm, the projection leaves every valid cell of every level divergence-free,
// and the flux through a coarse–fine edge is the same seen from both sides.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "koi/refined_grid.hpp"
#include "poisson.hpp"

using namespace koi::solver;

namespace {

constexpr double kPi = std::numbers::pi;

// φ = a + b, a = sin πx sin 2πy, b = ½ sin 3πx sin πy on the unit square: zero on its sides,
// ∇²φ = −5π² a − 10π² b.
double mode_a(const Vec2& x) { return std::sin(kPi * x.x()) * std::sin(2 * kPi * x.y()); }
double mode_b(const Vec2& x) { return 0.5 * std::sin(3 * kPi * x.x()) * std::sin(kPi * x.y()); }
double phi_exact(const Vec2& x) { return mode_a(x) + mode_b(x); }
double laplacian_exact(const Vec2& x) { return -5 * kPi * kPi * mode_a(x) - 10 * kPi * kPi * mode_b(x); }

SolverConfig unit_square(int n, Side side) {
  SolverConfig c;
  c.nx = c.ny = n;
  c.h_m = 1.0 / n;
  c.sides.fill(side);
  return c;
}

// One patch off the centre, and with three levels a second one inside it that straddles it
// unevenly, so that edges of both orientations and corners meet the solution's variation.
std::vector<PatchBox> patches(int n, int levels) {
  std::vector<PatchBox> p{{n / 4, 3 * n / 8, 3 * n / 8, 3 * n / 8}};
  if (levels == 3) p.push_back({3 * n / 16, n / 4, 3 * n / 8, n / 4});
  return p;
}

double composite_max_error(int n, int levels) {
  CompositeGrid grid(unit_square(n, Side::outflow), patches(n, levels));
  Eigen::VectorXd f(grid.cells().size());
  for (int c = 0; c < f.size(); ++c) f[c] = laplacian_exact(grid.cell_centre_m(c));
  CompositePoisson solver(grid, 1e-12);
  const Eigen::VectorXd phi = solver.solve(f);
  double e = 0.0;
  for (int c = 0; c < f.size(); ++c) e = std::max(e, std::abs(phi[c] - phi_exact(grid.cell_centre_m(c))));
  return e;
}

double uniform_max_error(int n) {
  PoissonSolver ps(n, n, 1.0 / n, Side::outflow, Side::outflow, Side::outflow, Side::outflow);
  const double h = 1.0 / n;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) ps.buffer()[j * n + i] = laplacian_exact(Vec2((i + 0.5) * h, (j + 0.5) * h));
  ps.solve(ps.buffer());
  double e = 0.0;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) e = std::max(e, std::abs(ps.buffer()[j * n + i] - phi_exact(Vec2((i + 0.5) * h, (j + 0.5) * h))));
  return e;
}

}  // namespace

TEST(RefinedPoisson, ManufacturedSolutionConvergesAtSecondOrderAcrossLevelInterfaces) {
  for (int levels : {2, 3}) {
    SCOPED_TRACE(levels);
    const double e32 = composite_max_error(32, levels), e64 = composite_max_error(64, levels),
                 e128 = composite_max_error(128, levels);
    const double o1 = std::log2(e32 / e64), o2 = std::log2(e64 / e128);
    // The uniform grid at the composite's coarsest and finest spacing, for scale.
    const int fine = 128 << (levels - 1);
    const double u_coarse = uniform_max_error(128), u_fine = uniform_max_error(fine);
    std::printf("composite Poisson, %d levels: max errors %.3e %.3e %.3e (base 32, 64, 128), orders %.2f %.2f; "
                "uniform at the base h %.3e, at the finest h %.3e\n",
                levels, e32, e64, e128, o1, o2, u_coarse, u_fine);
    EXPECT_GT(o1, 1.8);
    EXPECT_GT(o2, 1.8);
    // Refining part of the window cannot be worse than not refining it at all.
    EXPECT_LT(e128, u_coarse);
  }
}

TEST(RefinedPoisson, ProjectionLeavesEveryLevelDivergenceFree) {
  // A field with divergence everywhere, its largest gradients across the patch edges.
  auto field = [](const Vec2& x) {
    return Vec2(std::sin(3 * x.x()) * std::cos(2 * x.y()) + x.y(), std::exp(-4 * (x - Vec2(0.45, 0.55)).squaredNorm()));
  };
  for (Side side : {Side::outflow, Side::inflow, Side::periodic}) {
    SCOPED_TRACE(static_cast<int>(side));
    RefinedConfig rc;
    rc.base = unit_square(64, side);
    rc.patches = patches(64, 3);
    RefinedSimulation sim(rc);
    sim.set_velocity(field);
    // Before: the same field without projection would have |∇·u| ≈ 3; after, per level:
    for (int l = 0; l < sim.grid().levels(); ++l) {
      const double d = sim.max_divergence(l);
      std::printf("side %d level %d: max |div u| after projection %.2e 1/s\n", static_cast<int>(side), l, d);
      EXPECT_LT(d, 1e-7) << "level " << l;
    }
    // The composite divergence (the operator the projection inverts) agrees.
    const Eigen::VectorXd div = sim.grid().divergence() * sim.face_velocities();
    EXPECT_LT(div.lpNorm<Eigen::Infinity>(), 1e-7);
  }
}

// Net flux of G φ into each patch: from the fine side, the patch's edge faces (outward normal,
// length h_fine); from the coarse side, the net outflow of the valid cells outside the patch,
// Σ area·Lφ over them (the window is periodic, so nothing leaves through its sides). Also the velocity's
// mass flux after a projection: the stored coarse faces on an edge against the fine faces.
TEST(RefinedPoisson, CoarseFineFluxIsTheSameFromBothSides) {
  SolverConfig base = unit_square(48, Side::periodic);
  CompositeGrid grid(base, patches(48, 3));
  std::mt19937 rng(3);
  std::normal_distribution<double> n01;
  Eigen::VectorXd phi(grid.cells().size());
  for (auto& p : phi) p = n01(rng);
  const Eigen::VectorXd grad = grid.gradient() * phi, lap = grid.laplacian() * phi;
  for (int l = 1; l < grid.levels(); ++l) {
    const LevelGeometry& g = grid.level(l);
    double fine_side = 0.0, coarse_side = 0.0, scale = 0.0;
    for (size_t f = 0; f < grid.faces().size(); ++f) {
      const auto& k = grid.faces()[f];
      if (k.level != l || !k.coarse_fine) continue;
      const int n = k.component == 0 ? k.i : k.j, nmax = k.component == 0 ? g.nx : g.ny;
      const double outward = n == 0 ? -1.0 : (n == nmax ? 1.0 : 0.0);
      fine_side -= outward * grad[static_cast<Eigen::Index>(f)] * g.h_m;  // into the patch
      scale += std::abs(grad[static_cast<Eigen::Index>(f)]) * g.h_m;
    }
    for (size_t c = 0; c < grid.cells().size(); ++c)
      if (grid.cells()[c].level < l) coarse_side += grid.cell_area_m2(static_cast<int>(c)) * lap[static_cast<Eigen::Index>(c)];
    std::printf("level %d edge: flux in from the fine side %.15e, from the coarse side %.15e\n", l, fine_side, coarse_side);
    EXPECT_GT(std::abs(fine_side), 1e-3 * scale);  // a real, nonzero net flux is compared
    EXPECT_NEAR(fine_side, coarse_side, 1e-12 * scale);
  }
  // Mass through the edges after a projection: coarse faces (stored, averaged down) vs fine.
  RefinedConfig rc;
  rc.base = base;
  rc.patches = patches(48, 3);
  RefinedSimulation sim(rc);
  sim.set_velocity([](const Vec2& x) { return Vec2(std::sin(7 * x.y()) + 0.3, std::cos(5 * x.x()) * x.y()); });
  for (int l = 1; l < sim.grid().levels(); ++l) {
    const PatchBox& b = sim.grid().level(l).in_parent;
    double coarse = 0.0, fine = 0.0;
    const double H = sim.grid().level(l - 1).h_m, h = sim.grid().level(l).h_m;
    for (int J = b.j0; J < b.j0 + b.ny; ++J)  // left edge
      coarse += sim.face_velocity(l - 1, 0, b.i0, J) * H;
    for (int j = 0; j < 2 * b.ny; ++j) fine += sim.face_velocity(l, 0, 0, j) * h;
    EXPECT_NEAR(coarse, fine, 1e-14);
  }
}

// The direct (capacitance-matrix) solve against stage 1's GMRES with the FFT sweep, an
// iteration that only ever applies the composite operator: the same φ for every kind of side
// (outflow: B invertible; closed and periodic: the regularized singular base), 2 and 3 levels,
// and the direct solve meets the tolerance without a GMRES iteration.
TEST(RefinedPoisson, CapacitanceSolveAgreesWithGmres) {
  for (Side side : {Side::outflow, Side::inflow, Side::periodic})
    for (int levels : {2, 3}) {
      SCOPED_TRACE(testing::Message() << "side " << static_cast<int>(side) << ", levels " << levels);
      CompositeGrid grid(unit_square(48, side), patches(48, levels));
      std::mt19937 rng(7);
      std::normal_distribution<double> n01;
      Eigen::VectorXd f(grid.cells().size());
      for (auto& x : f) x = n01(rng);
      CompositePoisson direct(grid, 1e-12, 200, CompositeMethod::capacitance);
      CompositePoisson iterative(grid, 1e-12, 400, CompositeMethod::gmres_sweep);
      const Eigen::VectorXd a = direct.solve(f), b = iterative.solve(f);
      const double diff = (a - b).lpNorm<Eigen::Infinity>() / b.lpNorm<Eigen::Infinity>();
      std::printf("side %d, %d levels: capacitance %d rows, residual %.2e, %d GMRES iterations; GMRES %d "
                  "iterations; max |difference| / max |phi| %.2e\n",
                  static_cast<int>(side), levels, direct.capacitance_size(), direct.last_relative_residual(),
                  direct.last_iterations(), iterative.last_iterations(), diff);
      EXPECT_GT(direct.capacitance_size(), 0);
      EXPECT_EQ(direct.last_iterations(), 0);
      EXPECT_LT(direct.last_relative_residual(), 1e-12);
      EXPECT_LT(diff, 1e-9);
    }
}

TEST(RefinedPoisson, PatchesThatAreNotNestedAndBadFluidsAreRefused) {
  SolverConfig base = unit_square(32, Side::outflow);
  try {
    CompositeGrid grid(base, {{1, 8, 8, 8}});
    FAIL() << "a patch 1 cell from the edge was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("level 1"), std::string::npos) << e.what();
  }
  EXPECT_THROW(CompositeGrid(base, {{8, 8, 8, 8}, {0, 0, 16, 16}}), std::invalid_argument);
  RefinedConfig rc;
  rc.base = base;
  rc.base.density_kg_m3 = 0.0;
  EXPECT_THROW(RefinedSimulation{rc}, std::invalid_argument);
}
