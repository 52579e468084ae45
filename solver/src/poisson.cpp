#include "poisson.hpp"

#include <algorithm>
#include <cmath>
#include <mutex>
#include <numbers>
#include <stdexcept>

#include <fftw3.h>
#include <omp.h>

namespace koi::solver {
namespace {

// Only one thread may plan at a time (FFTW's planner is not thread safe).
std::mutex& planner_mutex() {
  static std::mutex m;
  return m;
}

struct Axis {
  fftw_r2r_kind forward, backward;
  double normalization;
  std::vector<double> eigenvalue;  // of the 1D second difference times h²
};

bool is_dirichlet(Side s) { return s == Side::outflow; }

Axis make_axis(int n, Side lo, Side hi) {
  using std::numbers::pi;
  Axis a;
  a.eigenvalue.resize(n);
  if (lo == Side::periodic || hi == Side::periodic) {
    if (lo != hi) throw std::invalid_argument("solver: periodic must be set on both opposite sides");
    a.forward = FFTW_R2HC;
    a.backward = FFTW_HC2R;
    a.normalization = n;
    // Half-complex index k holds frequency min(k, n − k); both parts share the eigenvalue.
    for (int k = 0; k < n; ++k) {
      int m = k <= n / 2 ? k : n - k;
      a.eigenvalue[k] = 2.0 * std::cos(2.0 * pi * m / n) - 2.0;
    }
    return a;
  }
  bool dlo = is_dirichlet(lo), dhi = is_dirichlet(hi);
  a.normalization = 2.0 * n;
  double shift = 0.0;
  if (!dlo && !dhi) {
    a.forward = FFTW_REDFT10, a.backward = FFTW_REDFT01, shift = 0.0;
  } else if (dlo && dhi) {
    a.forward = FFTW_RODFT10, a.backward = FFTW_RODFT01, shift = 1.0;
  } else if (!dlo && dhi) {
    a.forward = a.backward = FFTW_REDFT11, shift = 0.5;
  } else {
    a.forward = a.backward = FFTW_RODFT11, shift = 0.5;
  }
  for (int k = 0; k < n; ++k) a.eigenvalue[k] = 2.0 * std::cos(pi * (k + shift) / n) - 2.0;
  return a;
}

}  // namespace

PoissonSolver::PoissonSolver(int nx, int ny, double h, Side left, Side right, Side bottom, Side top,
                             bool force_2d)
    : nx_(nx), ny_(ny) {
  Axis ax = make_axis(nx, left, right), ay = make_axis(ny, bottom, top);
  const bool y_periodic = bottom == Side::periodic;
  const bool singular = !is_dirichlet(left) && !is_dirichlet(right) && !is_dirichlet(bottom) && !is_dirichlet(top);
  const bool tridiagonal = !force_2d && !y_periodic;
  if (tridiagonal) {
    // Mode k: φ_{j+1} + (λ_k − 2) φ_j + φ_{j−1} = h² f̂_j, with the ghost φ_{−1} = ∓φ_0 of a
    // Dirichlet (−) or Neumann (+) end. Every row is diagonally dominant, strictly at a
    // Dirichlet end or where λ_k < 0, so elimination without pivoting is stable. The one
    // exception is mode 0 of a singular problem (λ_0 = 0, Neumann at both ends in y): its last
    // pivot is zero, so solve() removes that mode's mean, pins φ_{ny−1} and removes the mean
    // again, which gives the zero-mean solution the 2D transform gives.
    singular_ = singular;
    thomas_.resize(static_cast<size_t>(nx) * ny);
    rhs_scale_ = h * h / ax.normalization;
    for (int i = 0; i < nx; ++i) {
      double c_prev = 0.0;  // c'_{j−1}
      for (int j = 0; j < ny; ++j) {
        double b = ax.eigenvalue[i] - 2.0;
        if (j == 0) b += is_dirichlet(bottom) ? -1.0 : 1.0;
        if (j == ny - 1) b += is_dirichlet(top) ? -1.0 : 1.0;
        const double m = singular && i == 0 && j == ny - 1 ? 0.0 : 1.0 / (b - c_prev);
        thomas_[static_cast<size_t>(j) * nx + i] = m;
        c_prev = m;  // off-diagonals are 1: c'_j = 1 · m_j
      }
    }
  } else {
    inv_eig_.resize(static_cast<size_t>(nx) * ny);
    double norm = ax.normalization * ay.normalization;
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        double lam = (ax.eigenvalue[i] + ay.eigenvalue[j]) / (h * h);
        // The only zero eigenvalue is the constant mode of a singular problem: pin it to zero.
        inv_eig_[static_cast<size_t>(j) * nx + i] = std::abs(lam) < 1e-12 / (h * h) ? 0.0 : 1.0 / (lam * norm);
      }
  }
  std::lock_guard lock(planner_mutex());
  static bool threads_ready = [] { return fftw_init_threads() != 0; }();
  if (threads_ready) fftw_plan_with_nthreads(omp_get_max_threads());
  buffer_ = fftw_alloc_real(static_cast<size_t>(nx) * ny);
  // FFTW_ESTIMATE: the plan (and so the round-off) is the same in every process, which a
  // bit-identical restart needs; MEASURE may time its way to a different algorithm.
  if (tridiagonal) {
    const int n[1] = {nx};
    const fftw_r2r_kind kf[1] = {ax.forward}, kb[1] = {ax.backward};
    forward_ = fftw_plan_many_r2r(1, n, ny, buffer_, nullptr, 1, nx, buffer_, nullptr, 1, nx, kf, FFTW_ESTIMATE);
    backward_ = fftw_plan_many_r2r(1, n, ny, buffer_, nullptr, 1, nx, buffer_, nullptr, 1, nx, kb, FFTW_ESTIMATE);
  } else {
    forward_ = fftw_plan_r2r_2d(ny, nx, buffer_, buffer_, ay.forward, ax.forward, FFTW_ESTIMATE);
    backward_ = fftw_plan_r2r_2d(ny, nx, buffer_, buffer_, ay.backward, ax.backward, FFTW_ESTIMATE);
  }
  if (!forward_ || !backward_) throw std::runtime_error("solver: FFTW could not plan the Poisson solve");
}

PoissonSolver::~PoissonSolver() {
  std::lock_guard lock(planner_mutex());
  if (forward_) fftw_destroy_plan(forward_);
  if (backward_) fftw_destroy_plan(backward_);
  if (buffer_) fftw_free(buffer_);
}

void PoissonSolver::solve(double* data) {
  fftw_execute_r2r(forward_, data, data);
  if (thomas_.empty()) {
    const size_t n = inv_eig_.size();
#pragma omp parallel for schedule(static)
    for (size_t k = 0; k < n; ++k) data[k] *= inv_eig_[k];
  } else {
    // Rows are contiguous in i, so both sweeps run along j over blocks of columns.
    const int nx = nx_, ny = ny_;
    const double* m = thomas_.data();
    const double scale = rhs_scale_;
    // Mode 0 is column i = 0; its mean over j is the right-hand side's mean, which a singular
    // problem cannot satisfy and the 2D transform drops.
    auto remove_mode0_mean = [&] {
      double mean = 0.0;
      for (int j = 0; j < ny; ++j) mean += data[static_cast<size_t>(j) * nx];
      mean /= ny;
      for (int j = 0; j < ny; ++j) data[static_cast<size_t>(j) * nx] -= mean;
    };
    if (singular_) remove_mode0_mean();
    constexpr int kBlock = 64;
#pragma omp parallel for schedule(static)
    for (int i0 = 0; i0 < nx; i0 += kBlock) {
      const int i1 = std::min(nx, i0 + kBlock);
      for (int i = i0; i < i1; ++i) data[i] = scale * data[i] * m[i];
      for (int j = 1; j < ny; ++j) {
        double* row = data + static_cast<size_t>(j) * nx;
        const double* prev = row - nx;
        const double* mj = m + static_cast<size_t>(j) * nx;
        for (int i = i0; i < i1; ++i) row[i] = (scale * row[i] - prev[i]) * mj[i];
      }
      for (int j = ny - 2; j >= 0; --j) {
        double* row = data + static_cast<size_t>(j) * nx;
        const double* next = row + nx;
        const double* mj = m + static_cast<size_t>(j) * nx;
        for (int i = i0; i < i1; ++i) row[i] -= mj[i] * next[i];
      }
    }
    if (singular_) remove_mode0_mean();
  }
  fftw_execute_r2r(backward_, data, data);
}

}  // namespace koi::solver
