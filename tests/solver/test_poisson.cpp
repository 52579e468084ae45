// The direct Poisson solve: the discrete 5-point operator with the projection's boundary
// treatment applied to the solution must give back the right-hand side, on both solver paths
// (2D transform; transform in x with tridiagonal solves in y), for every kind of side.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <vector>

#include "poisson.hpp"

namespace koi::solver {
namespace {

// Value of φ one cell beyond the window: periodic wrap, −φ at an outflow (Dirichlet on the
// face), +φ at an inflow (Neumann) side.
double ghost(const std::vector<double>& phi, int nx, int ny, int i, int j, const std::array<Side, 4>& s) {
  double sign = 1.0;
  auto edge = [&](Side side, int& k, int wrap, int clamp) {
    if (side == Side::periodic) k = wrap;
    else {
      if (side == Side::outflow) sign = -sign;
      k = clamp;
    }
  };
  if (i < 0) edge(s[0], i, i + nx, 0);
  else if (i >= nx) edge(s[1], i, i - nx, nx - 1);
  if (j < 0) edge(s[2], j, j + ny, 0);
  else if (j >= ny) edge(s[3], j, j - ny, ny - 1);
  return sign * phi[static_cast<size_t>(j) * nx + i];
}

double max_residual(const std::vector<double>& phi, const std::vector<double>& rhs, int nx, int ny, double h,
                    const std::array<Side, 4>& s, bool singular) {
  // A singular problem is solved up to a constant: compare with the zero-mean right-hand side.
  double mean = 0.0;
  if (singular) {
    for (double r : rhs) mean += r;
    mean /= static_cast<double>(rhs.size());
  }
  double worst = 0.0;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const double c = phi[static_cast<size_t>(j) * nx + i];
      const double lap = (ghost(phi, nx, ny, i + 1, j, s) + ghost(phi, nx, ny, i - 1, j, s) +
                          ghost(phi, nx, ny, i, j + 1, s) + ghost(phi, nx, ny, i, j - 1, s) - 4.0 * c) /
                         (h * h);
      worst = std::max(worst, std::abs(lap - (rhs[static_cast<size_t>(j) * nx + i] - mean)));
    }
  return worst;
}

struct Sides {
  const char* name;
  std::array<Side, 4> s;  // left, right, bottom, top
};

TEST(SolverPoisson, BothPathsInvertTheDiscreteOperatorForEverySide) {
  const Side O = Side::outflow, I = Side::inflow, P = Side::periodic;
  const std::vector<Sides> cases = {
      {"outflow everywhere (the fish)", {O, O, O, O}},
      {"inflow left, outflow elsewhere (cylinder)", {I, O, O, O}},
      {"inflow left and bottom/top, outflow right", {I, O, I, I}},
      {"outflow left/right, inflow bottom/top", {O, O, I, I}},
      {"periodic x, outflow y", {P, P, O, I}},
      {"periodic everywhere (Taylor-Green)", {P, P, P, P}},
      {"inflow everywhere (singular; the fish in a closed window)", {I, I, I, I}},
      {"periodic x, inflow y (singular)", {P, P, I, I}},
  };
  const int nx = 48, ny = 36;
  const double h = 0.01;
  std::mt19937 rng(7);
  std::normal_distribution<double> n01;
  std::vector<double> rhs(static_cast<size_t>(nx) * ny);
  for (double& r : rhs) r = n01(rng);
  double scale = 0.0;
  for (double r : rhs) scale = std::max(scale, std::abs(r));
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    const bool singular = c.s[0] != O && c.s[1] != O && c.s[2] != O && c.s[3] != O;
    std::vector<double> by_path[2];
    for (int force_2d = 0; force_2d < 2; ++force_2d) {
      PoissonSolver ps(nx, ny, h, c.s[0], c.s[1], c.s[2], c.s[3], force_2d == 1);
      const bool expect_tridiagonal = !force_2d && c.s[2] != P;
      EXPECT_EQ(ps.tridiagonal_in_y(), expect_tridiagonal);
      std::copy(rhs.begin(), rhs.end(), ps.buffer());
      ps.solve(ps.buffer());
      std::vector<double> phi(ps.buffer(), ps.buffer() + rhs.size());
      EXPECT_LT(max_residual(phi, rhs, nx, ny, h, c.s, singular), 1e-10 * scale) << "force_2d " << force_2d;
      by_path[force_2d] = phi;
    }
    if (c.s[2] != P) {  // both paths ran: the same solution, the zero-mean one if singular
      double diff = 0.0, size = 0.0;
      for (size_t k = 0; k < rhs.size(); ++k) {
        diff = std::max(diff, std::abs(by_path[0][k] - by_path[1][k]));
        size = std::max(size, std::abs(by_path[1][k]));
      }
      EXPECT_LT(diff, 1e-12 * size);
    }
  }
}

}  // namespace
}  // namespace koi::solver
