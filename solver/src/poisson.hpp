// Direct solve of the 5-point Poisson equation on cell centres with FFTW real-to-real
// transforms: each direction is periodic (R2HC), Neumann (DCT), Dirichlet at the faces (DST) or
// mixed (DCT-IV / DST-IV), which diagonalizes exactly the discrete operator the projection uses.
// When y is not periodic, only x is transformed and each x mode
// is a tridiagonal system in y, solved directly (Thomas): the same operator, about 3× faster
// than the 2D transform, whose strided y pass is cache-unfriendly (docs/benchmarks.md).
#pragma once

#include <vector>

#include <fftw3.h>

#include "koi/solver.hpp"

namespace koi::solver {

class PoissonSolver {
 public:
  // low/high: the boundary kind at the first/last face of each direction. force_2d: always use
  // the 2D transform (tests compare the two paths).
  PoissonSolver(int nx, int ny, double h, Side left, Side right, Side bottom, Side top,
                bool force_2d = false);
  ~PoissonSolver();
  PoissonSolver(const PoissonSolver&) = delete;
  PoissonSolver& operator=(const PoissonSolver&) = delete;
  // Solves L phi = rhs in place (row-major j * nx + i). A singular (all-Neumann or periodic)
  // problem gets the zero-mean solution.
  void solve(double* rhs_phi);
  // True if this solver uses the transform-in-x, tridiagonal-in-y path.
  bool tridiagonal_in_y() const { return !thomas_.empty(); }
  double* buffer() { return buffer_; }
  size_t size() const { return static_cast<size_t>(nx_) * ny_; }

 private:
  int nx_, ny_;
  double* buffer_ = nullptr;
  std::vector<double> inv_eig_;  // 2D transform: 1/eigenvalue, normalization included
  // Transform in x, tridiagonal in y: per mode k and row j the Thomas factor 1/(b_j − c'_{j−1}).
  std::vector<double> thomas_;
  double rhs_scale_ = 1.0;  // h² / normalization of the x transform
  bool singular_ = false;   // all sides Neumann or periodic: mode 0 is solved up to a constant
  fftw_plan forward_ = nullptr, backward_ = nullptr;
};

}  // namespace koi::solver
