// The composite-grid Poisson solve: a direct solve by the capacitance-matrix method, or
// restarted GMRES right-preconditioned by FFT solves level by level (docs/solver.md, "Refined
// grid": why these and not hypre).
#include <cmath>
#include <cstdio>
#include <ctime>
#include <map>
#include <stdexcept>

#include <Eigen/LU>

#include "koi/refined_grid.hpp"
#include "poisson.hpp"

namespace koi::solver {
namespace {

constexpr int kRestart = 20;

// Bilinear interpolation of a cell-centred level field: four cells and their weights.
struct Bilinear {
  int k[4];
  double w[4];
};

// One face on a patch's edge: the fine cell inside, and where its edge value comes from.
struct EdgeFace {
  int cell;  // j·nx + i on the patch
  Bilinear from_parent;
};

// An entry of the correction ΔM = M − B (below) in capacitance row `row`, at cell `idx`
// (j·nx + i) of level `level`.
struct DeltaEntry {
  int row, level, idx;
  double w;
};

double cpu_seconds() { return static_cast<double>(std::clock()) / CLOCKS_PER_SEC; }

}  // namespace

struct CompositePoisson::Impl {
  std::vector<std::unique_ptr<PoissonSolver>> level_solvers;
  std::vector<std::vector<EdgeFace>> edges;  // per level ≥ 1
  std::vector<Eigen::VectorXd> basis;        // GMRES's Krylov vectors
  Eigen::VectorXd area;
  // Capacitance method: the rows where M and B differ ((level, j·nx + i) each), ΔM's entries
  // in them grouped by the level of their column, and the factored capacitance matrix.
  std::vector<std::pair<int, int>> rows;
  std::vector<std::vector<DeltaEntry>> delta;
  Eigen::PartialPivLU<Eigen::MatrixXd> capacitance;
  // A singular base (no outflow side): B + α 1 1ᵀ/N on the base instead of B, so that the
  // extended operator is invertible (docs/solver.md); 0 otherwise.
  double alpha = 0.0;
  double setup_s = 0.0;
  // B̃⁻¹ on every level's buffer in place.
  void solve_levels() {
    for (size_t l = 0; l < level_solvers.size(); ++l) {
      PoissonSolver& ps = *level_solvers[l];
      if (l > 0 || alpha == 0.0) {
        ps.solve(ps.buffer());
        continue;
      }
      const size_t n = ps.size();
      double sum = 0.0;
      for (size_t k = 0; k < n; ++k) sum += ps.buffer()[k];
      ps.solve(ps.buffer());
      const double shift = sum / (alpha * static_cast<double>(n));
      for (size_t k = 0; k < n; ++k) ps.buffer()[k] += shift;
    }
  }
};

CompositePoisson::CompositePoisson(const CompositeGrid& grid, double relative_tolerance, int max_iterations,
                                   CompositeMethod method)
    : grid_(grid), impl_(std::make_unique<Impl>()), tolerance_(relative_tolerance), max_iterations_(max_iterations),
      method_(method) {
  const auto& sides = grid.sides();
  for (int l = 0; l < grid.levels(); ++l) {
    const LevelGeometry& g = grid.level(l);
    // A patch is solved with its edge value given (φ = edge value on the edge faces).
    const Side s = Side::outflow;
    impl_->level_solvers.push_back(l == 0 ? std::make_unique<PoissonSolver>(g.nx, g.ny, g.h_m, sides[0], sides[1], sides[2], sides[3])
                                          : std::make_unique<PoissonSolver>(g.nx, g.ny, g.h_m, s, s, s, s));
  }
  impl_->edges.resize(grid.levels());
  for (int l = 1; l < grid.levels(); ++l) {
    const LevelGeometry& g = grid.level(l);
    const LevelGeometry& p = grid.level(l - 1);
    auto add = [&](int i, int j, Vec2 at) {
      const double fx = (at.x() - p.origin_m.x()) / p.h_m - 0.5, fy = (at.y() - p.origin_m.y()) / p.h_m - 0.5;
      const int i0 = static_cast<int>(std::floor(fx)), j0 = static_cast<int>(std::floor(fy));
      const double a = fx - i0, b = fy - j0;
      EdgeFace e{j * g.nx + i, {{j0 * p.nx + i0, j0 * p.nx + i0 + 1, (j0 + 1) * p.nx + i0, (j0 + 1) * p.nx + i0 + 1},
                                {(1 - a) * (1 - b), a * (1 - b), (1 - a) * b, a * b}}};
      impl_->edges[l].push_back(e);
    };
    for (int j = 0; j < g.ny; ++j) {
      add(0, j, g.origin_m + g.h_m * Vec2(0, j + 0.5));
      add(g.nx - 1, j, g.origin_m + g.h_m * Vec2(g.nx, j + 0.5));
    }
    for (int i = 0; i < g.nx; ++i) {
      add(i, 0, g.origin_m + g.h_m * Vec2(i + 0.5, 0));
      add(i, g.ny - 1, g.origin_m + g.h_m * Vec2(i + 0.5, g.ny));
    }
  }
  const int n = static_cast<int>(grid.cells().size());
  impl_->area.resize(n);
  for (int c = 0; c < n; ++c) impl_->area[c] = grid.cell_area_m2(c);
  if (method_ == CompositeMethod::capacitance) build_capacitance();
}

CompositePoisson::~CompositePoisson() = default;

int CompositePoisson::capacitance_size() const { return static_cast<int>(impl_->rows.size()); }
double CompositePoisson::setup_cpu_s() const { return impl_->setup_s; }

void CompositePoisson::precondition(const Eigen::VectorXd& r, Eigen::VectorXd& z) {
  if (method_ == CompositeMethod::capacitance) direct(r, z);
  else sweep(r, z);
}

// z ≈ L⁻¹ r: the right-hand side of every level on its whole rectangle (a covered cell gets
// the mean of the four finer cells), then from the base up a direct solve of each level, a
// patch with the solution below it interpolated onto its edge (φ_ghost = 2 φ_edge − φ_inside).
void CompositePoisson::sweep(const Eigen::VectorXd& r, Eigen::VectorXd& z) {
  const int nl = grid_.levels();
  for (int l = nl - 1; l >= 0; --l) {
    const LevelGeometry& g = grid_.level(l);
    double* buf = impl_->level_solvers[l]->buffer();
    const double* finer = l + 1 < nl ? impl_->level_solvers[l + 1]->buffer() : nullptr;
    const int fnx = l + 1 < nl ? grid_.level(l + 1).nx : 0;
    const PatchBox b = l + 1 < nl ? grid_.level(l + 1).in_parent : PatchBox{};
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        const int c = grid_.cell_index(l, i, j);
        if (c >= 0) {
          buf[j * g.nx + i] = r[c];
          continue;
        }
        const int fi = 2 * (i - b.i0), fj = 2 * (j - b.j0);
        buf[j * g.nx + i] = 0.25 * (finer[fj * fnx + fi] + finer[fj * fnx + fi + 1] + finer[(fj + 1) * fnx + fi] +
                                    finer[(fj + 1) * fnx + fi + 1]);
      }
  }
  for (int l = 0; l < nl; ++l) {
    double* buf = impl_->level_solvers[l]->buffer();
    if (l > 0) {
      const double* below = impl_->level_solvers[l - 1]->buffer();
      const double h = grid_.level(l).h_m, k = 2.0 / (h * h);
      for (const EdgeFace& e : impl_->edges[l]) {
        double edge_value = 0.0;
        for (int q = 0; q < 4; ++q) edge_value += e.from_parent.w[q] * below[e.from_parent.k[q]];
        buf[e.cell] -= k * edge_value;
      }
    }
    impl_->level_solvers[l]->solve(buf);
  }
  const auto& cells = grid_.cells();
  z.resize(static_cast<Eigen::Index>(cells.size()));
  for (size_t c = 0; c < cells.size(); ++c) {
    const auto& k = cells[c];
    z[static_cast<Eigen::Index>(c)] = impl_->level_solvers[k.level]->buffer()[k.j * grid_.level(k.level).nx + k.i];
  }
}

Eigen::VectorXd CompositePoisson::solve(const Eigen::VectorXd& f_in, const Eigen::VectorXd* initial_guess) {
  const Eigen::VectorXd& area = impl_->area;
  Eigen::VectorXd f = f_in;
  // A singular operator's range is orthogonal to the areas (Σ area·Lφ telescopes to the held
  // sides' fluxes, zero): remove the part of f it cannot reach.
  if (grid_.singular()) f.array() -= f.dot(area) / area.sum();
  iterations_ = 0;
  residual_ = 0.0;
  if (f.norm() == 0.0) return Eigen::VectorXd::Zero(f.size());
  Eigen::VectorXd x;
  if (method_ == CompositeMethod::capacitance) {
    direct(f, x);
    residual_ = (f - grid_.laplacian() * x).norm() / f.norm();
    if (residual_ > tolerance_) x = gmres(f, std::move(x));
  } else {
    const bool warm = initial_guess && initial_guess->size() == f.size();
    x = gmres(f, warm ? *initial_guess : Eigen::VectorXd::Zero(f.size()));
  }
  if (grid_.singular()) x.array() -= x.dot(area) / area.sum();
  return x;
}

Eigen::VectorXd CompositePoisson::gmres(const Eigen::VectorXd& f, Eigen::VectorXd x) {
  const auto& A = grid_.laplacian();
  const double fnorm = f.norm();
  const double target = tolerance_ * fnorm;
  auto& V = impl_->basis;
  V.resize(kRestart + 1);
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(kRestart + 1, kRestart);
  Eigen::VectorXd cs(kRestart), sn(kRestart), g(kRestart + 1), z, w;
  Eigen::VectorXd r = f - A * x;
  double beta = r.norm();
  residual_ = beta / fnorm;
  while (beta > target) {
    V[0] = r / beta;
    g.setZero();
    g[0] = beta;
    int k = 0;
    for (; k < kRestart && iterations_ < max_iterations_; ++k) {
      precondition(V[k], z);
      w = A * z;
      for (int i = 0; i <= k; ++i) {  // modified Gram–Schmidt
        H(i, k) = w.dot(V[i]);
        w -= H(i, k) * V[i];
      }
      H(k + 1, k) = w.norm();
      if (H(k + 1, k) > 0) V[k + 1] = w / H(k + 1, k);
      for (int i = 0; i < k; ++i) {  // earlier rotations
        const double a = cs[i] * H(i, k) + sn[i] * H(i + 1, k);
        H(i + 1, k) = -sn[i] * H(i, k) + cs[i] * H(i + 1, k);
        H(i, k) = a;
      }
      const double d = std::hypot(H(k, k), H(k + 1, k));
      cs[k] = H(k, k) / d, sn[k] = H(k + 1, k) / d;
      H(k, k) = d, H(k + 1, k) = 0.0;
      g[k + 1] = -sn[k] * g[k];
      g[k] = cs[k] * g[k];
      ++iterations_;
      if (std::abs(g[k + 1]) <= target || H(k + 1, k) == 0.0) {
        ++k;
        break;
      }
    }
    // x += M (V y), H y = g on the k columns built.
    const Eigen::VectorXd y = H.topLeftCorner(k, k).triangularView<Eigen::Upper>().solve(g.head(k));
    Eigen::VectorXd Vy = Eigen::VectorXd::Zero(f.size());
    for (int i = 0; i < k; ++i) Vy += y[i] * V[i];
    precondition(Vy, z);
    x += z;
    r = f - A * x;
    beta = r.norm();
    residual_ = beta / fnorm;
    if (beta > target && iterations_ >= max_iterations_) {
      char msg[200];
      std::snprintf(msg, sizeof msg, "composite Poisson solve did not converge: relative residual %.3g after %d iterations (tolerance %.3g)",
                    residual_, iterations_, tolerance_);
      throw std::runtime_error(msg);
    }
  }
  return x;
}

namespace {

// Row (i, j) of B, the 5-point Laplacian of one level's whole rectangle as its FFT solver
// inverts it: the base with the window's sides, a patch with φ = 0 on its edge faces. Entries
// are (j·nx + i, value).
void fft_operator_row(const CompositeGrid& grid, int l, int i, int j, std::vector<std::pair<int, double>>& out) {
  const LevelGeometry& g = grid.level(l);
  const double ih2 = 1.0 / (g.h_m * g.h_m);
  double centre = 0.0;
  const int di[4] = {-1, 1, 0, 0}, dj[4] = {0, 0, -1, 1};
  for (int q = 0; q < 4; ++q) {
    int ni = i + di[q], nj = j + dj[q];
    if (ni >= 0 && nj >= 0 && ni < g.nx && nj < g.ny) {
      out.emplace_back(nj * g.nx + ni, ih2);
      centre -= ih2;
      continue;
    }
    const Side s = l == 0 ? grid.sides()[q] : Side::outflow;
    if (s == Side::periodic) {
      ni = (ni + g.nx) % g.nx, nj = (nj + g.ny) % g.ny;
      out.emplace_back(nj * g.nx + ni, ih2);
      centre -= ih2;
    } else if (s == Side::outflow) {
      centre -= 2.0 * ih2;  // ghost −φ: φ = 0 on the face
    }  // inflow: ghost φ, no flux
  }
  out.emplace_back(j * g.nx + i, centre);
}

}  // namespace

// The capacitance-matrix method (Buzbee, Dorr, George & Golub 1971; Proskurowski & Widlund
// 1976) for the composite L. Extend the unknowns to every cell of every level's rectangle and
// let M be: L's row on a valid cell, B's row on a covered one. M is block lower triangular
// (valid rows see only valid cells; covered rows, a Dirichlet problem on the covered block,
// also see valid ones), so M x = (f, 0) gives x = L⁻¹ f on the valid cells. M − B = E ΔM is
// zero outside the r rows beside a coarse–fine edge (the coarse cells whose flux comes from
// fine faces, the fine cells whose ghost is interpolated), so
//   M⁻¹ = B⁻¹ − B⁻¹ E C⁻¹ ΔM B⁻¹,  C = I + ΔM B⁻¹ E  (r × r),
// C built once from r unit-vector solves of one level each and factored by LU. With no outflow
// side B's base block is singular (constants); B + α 1 1ᵀ/N_base then is not, M's valid block
// stays L, and for f with zero area-weighted mean (solve() removes it) M x = (f, 0) still holds
// exactly: the area weights are a left null vector of M, so they force 1ᵀ x_base = 0.
void CompositePoisson::build_capacitance() {
  const double t0 = cpu_seconds();
  Impl& m = *impl_;
  const int nl = grid_.levels();
  if (grid_.singular()) {
    const LevelGeometry& g = grid_.level(0);
    // The base's smallest nonzero eigenvalue's size: C stays as well conditioned as B.
    const int n = std::max(g.nx, g.ny);
    m.alpha = -(2.0 - 2.0 * std::cos(M_PI / n)) / (g.h_m * g.h_m);
  }
  const auto& L = grid_.laplacian();
  const auto& cells = grid_.cells();
  std::vector<std::pair<int, double>> brow;
  std::map<std::pair<int, int>, double> drow;  // (level, idx) → ΔM entry of this row
  std::vector<DeltaEntry> entries;
  for (int c = 0; c < static_cast<int>(cells.size()); ++c) {
    const auto& k = cells[c];
    drow.clear();
    for (CompositeGrid::Matrix::InnerIterator it(L, c); it; ++it) {
      const auto& kc = cells[it.col()];
      drow[{kc.level, kc.j * grid_.level(kc.level).nx + kc.i}] += it.value();
    }
    brow.clear();
    fft_operator_row(grid_, k.level, k.i, k.j, brow);
    for (const auto& [idx, w] : brow) drow[{k.level, idx}] -= w;
    const double h = grid_.level(k.level).h_m, negligible = 1e-11 / (h * h);
    const int row = static_cast<int>(m.rows.size());
    bool differs = false;
    for (const auto& [at, w] : drow)
      if (std::abs(w) > negligible) {
        entries.push_back({row, at.first, at.second, w});
        differs = true;
      }
    if (differs) m.rows.emplace_back(k.level, k.j * grid_.level(k.level).nx + k.i);
  }
  m.delta.assign(nl, {});
  for (const DeltaEntry& e : entries) m.delta[e.level].push_back(e);
  const int r = static_cast<int>(m.rows.size());
  if (r > 0) {
    Eigen::MatrixXd C = Eigen::MatrixXd::Identity(r, r);
    for (int col = 0; col < r; ++col) {
      const auto [l, idx] = m.rows[col];
      PoissonSolver& ps = *m.level_solvers[l];
      double* buf = ps.buffer();
      std::fill(buf, buf + ps.size(), 0.0);
      buf[idx] = 1.0;
      ps.solve(buf);
      const double shift = l == 0 && m.alpha != 0.0 ? 1.0 / (m.alpha * static_cast<double>(ps.size())) : 0.0;
      for (const DeltaEntry& e : m.delta[l]) C(e.row, col) += e.w * (buf[e.idx] + shift);
    }
    m.capacitance.compute(C);
  }
  m.setup_s = cpu_seconds() - t0;
}

// z = M⁻¹ (r, 0) on the valid cells: B̃⁻¹ on every level, the capacitance correction, B̃⁻¹ again.
void CompositePoisson::direct(const Eigen::VectorXd& r, Eigen::VectorXd& z) {
  Impl& m = *impl_;
  const int nl = grid_.levels();
  const auto& cells = grid_.cells();
  for (int l = 0; l < nl; ++l) std::fill(m.level_solvers[l]->buffer(), m.level_solvers[l]->buffer() + m.level_solvers[l]->size(), 0.0);
  auto at = [&](int c) -> double& {
    const auto& k = cells[c];
    return m.level_solvers[k.level]->buffer()[k.j * grid_.level(k.level).nx + k.i];
  };
  for (int c = 0; c < static_cast<int>(cells.size()); ++c) at(c) = r[c];
  m.solve_levels();
  z.resize(r.size());
  for (int c = 0; c < static_cast<int>(cells.size()); ++c) z[c] = at(c);
  const int n = static_cast<int>(m.rows.size());
  if (n == 0) return;
  Eigen::VectorXd y = Eigen::VectorXd::Zero(n);
  for (int l = 0; l < nl; ++l) {
    const double* buf = m.level_solvers[l]->buffer();
    for (const DeltaEntry& e : m.delta[l]) y[e.row] += e.w * buf[e.idx];
  }
  const Eigen::VectorXd w = m.capacitance.solve(y);
  for (int l = 0; l < nl; ++l) std::fill(m.level_solvers[l]->buffer(), m.level_solvers[l]->buffer() + m.level_solvers[l]->size(), 0.0);
  for (int k = 0; k < n; ++k) m.level_solvers[m.rows[k].first]->buffer()[m.rows[k].second] = w[k];
  m.solve_levels();
  for (int c = 0; c < static_cast<int>(cells.size()); ++c) z[c] -= at(c);
}

}  // namespace koi::solver
