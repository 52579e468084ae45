// The time step on the composite grid: every level with the uniform solver's advection and
// diffusion (mac_grid.hpp), one Δt for all, Heun's two stages, each closed by the penalization
// of the bodies on the finest level (penalization.hpp) and the composite projection
// (docs/solver.md, "Refined grid").
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <limits>
#include <stdexcept>

#include <omp.h>

#include "koi/refined_grid.hpp"
#include "mac_grid.hpp"
#include "penalization.hpp"

namespace koi::solver {
namespace {

constexpr int G = detail::kGhost;

// CPU seconds of the process, all threads: the work a part costs, which a machine shared with
// other jobs does not inflate as it does the wall time.
double cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// A ghost face of a patch: biquadratic interpolation of the same component on the level
// below (3 × 3 faces; error O(H³), so the fine stencils that reach it stay second order).
struct GhostStencil {
  int index;
  std::array<int, 9> from;
  std::array<double, 9> weight;
};

std::array<double, 3> quadratic(double a) { return {0.5 * a * (a - 1.0), 1.0 - a * a, 0.5 * a * (a + 1.0)}; }

bool in_range(const detail::FaceRange& r, int i, int j) { return i >= r.i0 && i <= r.i1 && j >= r.j0 && j <= r.j1; }

}  // namespace

struct RefinedSimulation::Level {
  detail::MacLayout layout;
  std::vector<double> u, v, u0, v0, ru, rv;
  std::array<std::vector<GhostStencil>, 2> ghosts;  // u, v (levels ≥ 1)
  std::vector<double>& field(int comp) { return comp == 0 ? u : v; }
  const std::vector<double>& field(int comp) const { return comp == 0 ? u : v; }
};

RefinedSimulation::RefinedSimulation(RefinedConfig config)
    : cfg_(std::move(config)), grid_(cfg_.base, cfg_.patches), scratch_(std::make_unique<detail::PlacementScratch>()) {
  const SolverConfig& c = cfg_.base;
  if (!(c.kinematic_viscosity_m2_s >= 0) || !(c.density_kg_m3 > 0) || !(cfg_.poisson_tolerance > 0))
    throw std::invalid_argument("refined solver: density and Poisson tolerance must be positive, viscosity non-negative");
  if (c.follow_body >= 0) throw std::invalid_argument("refined solver: the window cannot follow a body on the refined grid yet");
  if (c.threads > 0) omp_set_num_threads(c.threads);
  levels_.resize(grid_.levels());
  for (int l = 0; l < grid_.levels(); ++l) {
    const LevelGeometry& g = grid_.level(l);
    Level& L = levels_[l];
    L.layout = l == 0 ? detail::window_layout(g.nx, g.ny, c.sides) : detail::patch_layout(g.nx, g.ny);
    L.u.assign(L.layout.size(), c.free_stream_m_per_s.x());
    L.v.assign(L.layout.size(), c.free_stream_m_per_s.y());
    L.u0 = L.u, L.v0 = L.v, L.ru.assign(L.layout.size(), 0.0), L.rv.assign(L.layout.size(), 0.0);
    if (l == 0) continue;
    const LevelGeometry& pg = grid_.level(l - 1);
    const detail::MacLayout& P = levels_[l - 1].layout;
    for (int comp = 0; comp < 2; ++comp) {
      const detail::FaceRange& own = comp == 0 ? L.layout.u : L.layout.v;
      for (int j = -G; j <= g.ny + G; ++j)
        for (int i = -G; i <= g.nx + G; ++i) {
          if (in_range(own, i, j)) continue;
          const Vec2 x = g.origin_m + g.h_m * (comp == 0 ? Vec2(i, j + 0.5) : Vec2(i + 0.5, j));
          // Position on the level below's lattice of this component's faces.
          const double s = (x.x() - pg.origin_m.x()) / pg.h_m - (comp == 0 ? 0.0 : 0.5);
          const double t = (x.y() - pg.origin_m.y()) / pg.h_m - (comp == 0 ? 0.5 : 0.0);
          const int I = static_cast<int>(std::lround(s)), J = static_cast<int>(std::lround(t));
          const auto wx = quadratic(s - I), wy = quadratic(t - J);
          GhostStencil gs{L.layout.idx(i, j), {}, {}};
          for (int dj = -1; dj <= 1; ++dj)
            for (int di = -1; di <= 1; ++di) {
              const int q = (dj + 1) * 3 + di + 1;
              gs.from[q] = P.idx(I + di, J + dj);
              gs.weight[q] = wx[di + 1] * wy[dj + 1];
            }
          L.ghosts[comp].push_back(gs);
        }
    }
  }
  poisson_ = std::make_unique<CompositePoisson>(grid_, cfg_.poisson_tolerance, 200, cfg_.poisson_method);
}

RefinedSimulation::~RefinedSimulation() = default;

// The faces a finer patch covers (its edges included) take the mean of the two fine faces
// that make each of them up: the coarse side of an edge then carries the fine side's flux.
void RefinedSimulation::average_down() {
  for (int l = grid_.levels() - 1; l >= 1; --l) {
    const PatchBox& b = grid_.level(l).in_parent;
    const Level& F = levels_[l];
    Level& C = levels_[l - 1];
#pragma omp parallel for schedule(static)
    for (int J = b.j0; J <= b.j0 + b.ny; ++J)
      for (int I = b.i0; I <= b.i0 + b.nx; ++I) {
        const int fi = 2 * (I - b.i0), fj = 2 * (J - b.j0);
        if (J < b.j0 + b.ny)
          C.u[C.layout.idx(I, J)] = 0.5 * (F.u[F.layout.idx(fi, fj)] + F.u[F.layout.idx(fi, fj + 1)]);
        if (I < b.i0 + b.nx)
          C.v[C.layout.idx(I, J)] = 0.5 * (F.v[F.layout.idx(fi, fj)] + F.v[F.layout.idx(fi + 1, fj)]);
      }
  }
}

void RefinedSimulation::fill_ghosts() {
  Level& B = levels_[0];
  detail::fill_boundary_ghosts(B.layout, cfg_.base.sides, cfg_.base.free_stream_m_per_s, B.u, B.v);
  for (int l = 1; l < grid_.levels(); ++l) {
    Level& L = levels_[l];
    const Level& P = levels_[l - 1];
    for (int comp = 0; comp < 2; ++comp) {
      std::vector<double>& f = L.field(comp);
      const std::vector<double>& p = P.field(comp);
      const auto& list = L.ghosts[comp];
#pragma omp parallel for schedule(static)
      for (size_t n = 0; n < list.size(); ++n) {
        const GhostStencil& gs = list[n];
        double a = 0.0;
        for (int q = 0; q < 9; ++q) a += gs.weight[q] * p[gs.from[q]];
        f[gs.index] = a;
      }
    }
  }
}

Eigen::VectorXd RefinedSimulation::face_velocities() const {
  const auto& faces = grid_.faces();
  Eigen::VectorXd out(static_cast<Eigen::Index>(faces.size()));
  for (size_t f = 0; f < faces.size(); ++f) {
    const auto& k = faces[f];
    const Level& L = levels_[k.level];
    out[static_cast<Eigen::Index>(f)] = L.field(k.component)[L.layout.idx(k.i, k.j)];
  }
  return out;
}

// L φ = D u, u ← u − G φ with the composite operators; D u is then zero on every valid cell of
// every level to the solve's tolerance, and the coarse faces on a patch's edge, averaged down
// after, carry what the fine faces carry.
// A body's deformation keeps its divergence χ∇·u_def inside it (as on the uniform grid).
void RefinedSimulation::project(double pressure_scale, int stage, bool accumulate) {
  Eigen::VectorXd U = face_velocities();
  const Eigen::VectorXd* guess = stage >= 0 ? &last_phi_[stage] : nullptr;
  Eigen::VectorXd rhs = grid_.divergence() * U;
  const int finest = grid_.levels() - 1;
  const int fnx = grid_.level(finest).nx;
  for (const auto& f : faces_)
    for (const auto& [cell, div] : f.deformation_divergence) rhs[grid_.cell_index(finest, cell % fnx, cell / fnx)] -= div;
  const Eigen::VectorXd phi = poisson_->solve(rhs, guess);
  if (stage >= 0) last_phi_[stage] = phi;
  U -= grid_.gradient() * phi;
  const auto& faces = grid_.faces();
  for (size_t f = 0; f < faces.size(); ++f) {
    const auto& k = faces[f];
    Level& L = levels_[k.level];
    L.field(k.component)[L.layout.idx(k.i, k.j)] = U[static_cast<Eigen::Index>(f)];
  }
  ++timings_.projections;
  timings_.poisson_iterations += poisson_->last_iterations();
  if (pressure_scale != 0.0) {
    if (accumulate && pressure_.size() == phi.size()) pressure_ += pressure_scale * phi;
    else pressure_ = pressure_scale * phi;
  }
}

void RefinedSimulation::set_velocity(const std::function<Vec2(const Vec2&)>& vel) {
  for (int l = 0; l < grid_.levels(); ++l) {
    const LevelGeometry& g = grid_.level(l);
    Level& L = levels_[l];
    for (int j = L.layout.u.j0; j <= L.layout.u.j1; ++j)
      for (int i = L.layout.u.i0; i <= L.layout.u.i1; ++i)
        L.u[L.layout.idx(i, j)] = vel(g.origin_m + g.h_m * Vec2(i, j + 0.5)).x();
    for (int j = L.layout.v.j0; j <= L.layout.v.j1; ++j)
      for (int i = L.layout.v.i0; i <= L.layout.v.i1; ++i)
        L.v[L.layout.idx(i, j)] = vel(g.origin_m + g.h_m * Vec2(i + 0.5, j)).y();
  }
  project(0.0);
  average_down();
  fill_ghosts();
}

// Penalize → project, repeated SolverConfig::penalization_passes times with bodies (the
// uniform solver's Simulation::constrain); the pressure is the sum of the passes' φ.
void RefinedSimulation::constrain(double dt, double force_weight, double pressure_scale, int stage) {
  const int passes = bodies_.empty() ? 1 : std::max(1, cfg_.base.penalization_passes);
  Level& F = levels_.back();
  const double h = grid_.level(grid_.levels() - 1).h_m;
  for (int k = 0; k < passes; ++k) {
    const double t0 = cpu_seconds();
    for (size_t b = 0; b < bodies_.size(); ++b)
      detail::penalize_body(*bodies_[b], faces_[b], h, cfg_.base, F.u, F.v, dt, force_weight, forces_[b]);
    const double t1 = cpu_seconds();
    timings_.bodies_s += t1 - t0;
    project(pressure_scale, stage, k > 0);
    timings_.project_s += cpu_seconds() - t1;
  }
}

// One Heun stage on every level: u₁ = uⁿ + Δt R(uⁿ), or uⁿ⁺¹ = ½uⁿ + ½(u₁ + Δt R(u₁)); then the
// penalization and the composite projection (its φ is ½Δt pⁿ⁺¹/ρ in the second stage).
void RefinedSimulation::stage(double dt, bool second) {
  double t0 = cpu_seconds();
  const double nu = cfg_.base.kinematic_viscosity_m2_s;
  for (int l = 0; l < grid_.levels(); ++l) {
    Level& L = levels_[l];
    detail::advect_diffuse(L.layout, grid_.level(l).h_m, nu, L.u, L.v, L.ru, L.rv);
    const size_t n = L.u.size();
    if (!second) {
#pragma omp parallel for schedule(static)
      for (size_t k = 0; k < n; ++k) L.u[k] += dt * L.ru[k], L.v[k] += dt * L.rv[k];
    } else {
#pragma omp parallel for schedule(static)
      for (size_t k = 0; k < n; ++k) {
        L.u[k] = 0.5 * L.u0[k] + 0.5 * (L.u[k] + dt * L.ru[k]);
        L.v[k] = 0.5 * L.v0[k] + 0.5 * (L.v[k] + dt * L.rv[k]);
      }
    }
  }
  timings_.advect_diffuse_s += cpu_seconds() - t0;
  constrain(dt, second ? 1.0 : 0.5, second ? 2.0 * cfg_.base.density_kg_m3 / dt : 0.0, second ? 1 : 0);
  const double t2 = cpu_seconds();
  average_down();
  fill_ghosts();
  timings_.levels_s += cpu_seconds() - t2;
}

double RefinedSimulation::compute_dt() const {
  const SolverConfig& c = cfg_.base;
  if (c.fixed_dt_s > 0) return c.fixed_dt_s;
  const double h = grid_.level(grid_.levels() - 1).h_m;
  double umax = std::max(c.free_stream_m_per_s.norm(), detail::body_speed_bound(bodies_));
  for (const Level& L : levels_)
    for (size_t k = 0; k < L.u.size(); ++k) umax = std::max({umax, std::abs(L.u[k]), std::abs(L.v[k])});
  double dt = c.max_dt_s;
  if (umax > 0) dt = std::min(dt, c.cfl * h / umax);
  if (c.kinematic_viscosity_m2_s > 0) dt = std::min(dt, c.fourier * h * h / c.kinematic_viscosity_m2_s);
  if (!(dt > 0) || !std::isfinite(dt)) {
    char msg[200];
    std::snprintf(msg, sizeof msg, "refined solver diverged before step %ld at t = %.6g s: no finite time step", step_ + 1, time_s_);
    throw DivergenceError(msg);
  }
  return dt;
}

StepInfo RefinedSimulation::step() {
  for (auto& b : bodies_) b->set_time(time_s_);
  const double dt = compute_dt();
  // The bodies at the time the stages produce, as on the uniform grid.
  for (auto& b : bodies_) b->set_time(time_s_ + dt);
  place_bodies();
  for (BodyForces& f : forces_) f = BodyForces{};
  for (Level& L : levels_) L.u0 = L.u, L.v0 = L.v;
  stage(dt, false);
  stage(dt, true);
  time_s_ += dt;
  ++step_;
  const double h2 = grid_.level(grid_.levels() - 1).h_m * grid_.level(grid_.levels() - 1).h_m;
  for (size_t b = 0; b < bodies_.size(); ++b) {
    forces_[b].motion = bodies_[b]->rigid_motion();
    double au = 0, av = 0;
    for (const auto& s : faces_[b].u) au += s.chi;
    for (const auto& s : faces_[b].v) av += s.chi;
    forces_[b].area_m2 = au * h2;
    forces_[b].area_y_m2 = av * h2;
  }
  double umax = 0.0;
  for (const Level& L : levels_)
    for (size_t k = 0; k < L.u.size(); ++k) umax = std::max({umax, std::abs(L.u[k]), std::abs(L.v[k])});
  info_.step = step_;
  info_.time_s = time_s_;
  info_.dt_s = dt;
  info_.cfl = umax * dt / grid_.level(grid_.levels() - 1).h_m;
  if (!std::isfinite(info_.cfl) || info_.cfl > cfg_.base.divergence_cfl) {
    char msg[240];
    std::snprintf(msg, sizeof msg, "refined solver diverged at step %ld, t = %.6g s (CFL %.3g, limit %.3g); reduce the CFL number",
                  step_, time_s_, info_.cfl, cfg_.base.divergence_cfl);
    throw DivergenceError(msg);
  }
  info_.max_divergence_per_s = max_divergence();
  return info_;
}

int RefinedSimulation::add_body(std::unique_ptr<Body> body) {
  if (bodies_.size() >= 100) throw std::invalid_argument("refined solver: too many bodies");
  body->set_time(time_s_);
  bodies_.push_back(std::move(body));
  faces_.emplace_back();
  forces_.emplace_back();
  return static_cast<int>(bodies_.size()) - 1;
}

// χ on the finest level's faces. A body whose mollified edge came within kBodyMargin fine cells
// of that level's edge would be penalized on faces the coarse level also carries (or not at
// all), so it is refused instead.
void RefinedSimulation::place_bodies() {
  const double t0 = cpu_seconds();
  const int finest = grid_.levels() - 1;
  const LevelGeometry& g = grid_.level(finest);
  const SolverConfig& c = cfg_.base;
  const double reach = (c.mollification_cells + 2.0 + kBodyMargin) * g.h_m;
  const Vec2 lo = g.origin_m, hi = g.origin_m + g.h_m * Vec2(g.nx, g.ny);
  for (size_t b = 0; b < bodies_.size(); ++b) {
    const Box box = bodies_[b]->bounds();
    if (finest > 0 && (box.lo_m.x() - reach < lo.x() || box.lo_m.y() - reach < lo.y() || box.hi_m.x() + reach > hi.x() ||
                       box.hi_m.y() + reach > hi.y())) {
      char msg[400];
      std::snprintf(msg, sizeof msg,
                    "refined solver: body %zu (%s) at t = %.6g s covers [%.4g, %.4g] × [%.4g, %.4g] m, which with its edge "
                    "and %d cells does not fit in the finest level's [%.4g, %.4g] × [%.4g, %.4g] m; enlarge the finest patch",
                    b, bodies_[b]->name().c_str(), time_s_, box.lo_m.x(), box.hi_m.x(), box.lo_m.y(),
                    box.hi_m.y(), kBodyMargin, lo.x(), hi.x(), lo.y(), hi.y());
      throw std::runtime_error(msg);
    }
    detail::place_body(*bodies_[b], {levels_.back().layout, g.h_m, g.origin_m}, c, faces_[b], *scratch_);
  }
  timings_.bodies_s += cpu_seconds() - t0;
}

Vec2 RefinedSimulation::total_momentum_m3_per_s() const {
  const LevelGeometry& g = grid_.level(0);
  const Level& B = levels_[0];
  // Row by row in a fixed order, as the uniform solver's sum: the same at any thread count.
  Vec2 m(0.0, 0.0);
  for (int j = 0; j < g.ny; ++j) {
    Vec2 row(0.0, 0.0);
    for (int i = 0; i < g.nx; ++i) row += Vec2(B.u[B.layout.idx(i, j)], B.v[B.layout.idx(i, j)]);
    m += row;
  }
  return m * g.h_m * g.h_m;
}

double RefinedSimulation::face_velocity(int level, int component, int i, int j) const {
  const Level& L = levels_.at(level);
  return L.field(component)[L.layout.idx(i, j)];
}

std::vector<Vec2> RefinedSimulation::velocity_cells() const {
  const auto& cells = grid_.cells();
  std::vector<Vec2> out(cells.size());
  for (size_t c = 0; c < cells.size(); ++c) {
    const auto& k = cells[c];
    const Level& L = levels_[k.level];
    const int a = L.layout.idx(k.i, k.j);
    out[c] = Vec2(0.5 * (L.u[a] + L.u[a + 1]), 0.5 * (L.v[a] + L.v[a + L.layout.stride]));
  }
  return out;
}

std::vector<double> RefinedSimulation::pressure_cells() const {
  if (pressure_.size() == 0) return std::vector<double>(grid_.cells().size(), 0.0);
  return {pressure_.data(), pressure_.data() + pressure_.size()};
}

double RefinedSimulation::max_divergence(int level) const {
  const Level& L = levels_.at(level);
  const LevelGeometry& g = grid_.level(level);
  double m = 0.0;
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) {
      if (grid_.cell_index(level, i, j) < 0) continue;
      const int a = L.layout.idx(i, j);
      m = std::max(m, std::abs(L.u[a + 1] - L.u[a] + L.v[a + L.layout.stride] - L.v[a]));
    }
  return m / g.h_m;
}

double RefinedSimulation::max_divergence() const {
  double m = 0.0;
  for (int l = 0; l < grid_.levels(); ++l) m = std::max(m, max_divergence(l));
  return m;
}

}  // namespace koi::solver
