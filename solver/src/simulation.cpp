// The time step. Velocities live on the faces of a MAC grid (u at x-faces, v at y-faces), the
// pressure at cell centres. One step is:
//   place bodies (χ, u_s at t^{n+1}) → [advect–diffuse → penalize → project] × 2 (Heun / SSP-RK2)
//   → surface forces → follow the body.
// See docs/solver.md for the reasoning behind each choice.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include <omp.h>

#include "koi/solver.hpp"
#include "mac_grid.hpp"
#include "penalization.hpp"
#include "poisson.hpp"

namespace koi::solver {

Simulation::Simulation(SolverConfig config)
    : cfg_(std::move(config)), scratch_(std::make_unique<detail::PlacementScratch>()) {
  const auto& c = cfg_;
  if (c.nx < 8 || c.ny < 8) throw std::invalid_argument("solver: the grid needs at least 8×8 cells");
  if (!(c.h_m > 0) || !(c.kinematic_viscosity_m2_s >= 0) || !(c.density_kg_m3 > 0))
    throw std::invalid_argument("solver: cell size and density must be positive, viscosity non-negative");
  bool px = c.sides[0] == Side::periodic, py = c.sides[2] == Side::periodic;
  if (px != (c.sides[1] == Side::periodic) || py != (c.sides[3] == Side::periodic))
    throw std::invalid_argument("solver: periodic must be set on both opposite sides");
  if (c.threads > 0) omp_set_num_threads(c.threads);
  const detail::MacLayout L = detail::window_layout(c.nx, c.ny, c.sides);
  stride_ = L.stride;
  rows_ = L.rows;
  const size_t n = static_cast<size_t>(stride_) * rows_;
  u_.assign(n, c.free_stream_m_per_s.x());
  v_.assign(n, c.free_stream_m_per_s.y());
  u0_ = u_, v0_ = v_, ru_.assign(n, 0.0), rv_.assign(n, 0.0);
  p_.assign(static_cast<size_t>(c.nx) * c.ny, 0.0);
  // Faces whose velocity the momentum equation updates; inflow faces stay at the free stream.
  ui0_ = L.u.i0, ui1_ = L.u.i1, uj0_ = L.u.j0, uj1_ = L.u.j1;
  vi0_ = L.v.i0, vi1_ = L.v.i1, vj0_ = L.v.j0, vj1_ = L.v.j1;
  poisson_ = std::make_unique<PoissonSolver>(c.nx, c.ny, c.h_m, c.sides[0], c.sides[1], c.sides[2],
                                             c.sides[3]);
}

Simulation::~Simulation() = default;

int Simulation::add_body(std::unique_ptr<Body> body) {
  if (bodies_.size() >= 100) throw std::invalid_argument("solver: too many bodies");
  body->set_time(time_s_);
  bodies_.push_back(std::move(body));
  faces_.emplace_back();
  forces_.emplace_back();
  return static_cast<int>(bodies_.size()) - 1;
}

void Simulation::set_velocity(const std::function<Vec2(const Vec2&)>& vel) {
  const double h = cfg_.h_m, x0 = cfg_.origin_m.x(), y0 = cfg_.origin_m.y();
  for (int j = uj0_; j <= uj1_; ++j)
    for (int i = ui0_; i <= ui1_; ++i) u_[idx(i, j)] = vel(Vec2(x0 + i * h, y0 + (j + 0.5) * h)).x();
  for (int j = vj0_; j <= vj1_; ++j)
    for (int i = vi0_; i <= vi1_; ++i) v_[idx(i, j)] = vel(Vec2(x0 + (i + 0.5) * h, y0 + j * h)).y();
  project(u_, v_, 0.0);
  fill_ghosts(u_, v_);
}

FluidMomentum Simulation::momentum_under_body(int b) {
  for (auto& body : bodies_) body->set_time(time_s_);
  place_bodies();
  return fluid_momentum(b, u_, v_);
}

// Ghost faces (and the fixed inflow faces) from the boundary conditions: periodic wrap, the
// free stream at inflow (tangential components reflected so the face value is the free stream),
// zero gradient at outflow.
void Simulation::fill_ghosts(std::vector<double>& u, std::vector<double>& v) const {
  detail::fill_boundary_ghosts(detail::window_layout(cfg_.nx, cfg_.ny, cfg_.sides), cfg_.sides, cfg_.free_stream_m_per_s, u, v);
}

// Advection (non-conservative, third-order upwind) plus diffusion (5-point Laplacian).
void Simulation::rhs(const std::vector<double>& u, const std::vector<double>& v,
                     std::vector<double>& ru, std::vector<double>& rv) const {
  detail::advect_diffuse(detail::window_layout(cfg_.nx, cfg_.ny, cfg_.sides), cfg_.h_m, cfg_.kinematic_viscosity_m2_s, u, v, ru, rv);
}

// χ and the deformation velocity on the faces near each body.
void Simulation::place_bodies() {
  const detail::MacLayout L = detail::window_layout(cfg_.nx, cfg_.ny, cfg_.sides);
  for (size_t b = 0; b < bodies_.size(); ++b)
    detail::place_body(*bodies_[b], {L, cfg_.h_m, cfg_.origin_m}, cfg_, faces_[b], *scratch_);
}

FluidMomentum Simulation::fluid_momentum(int b, const std::vector<double>& u,
                                         const std::vector<double>& v) const {
  return detail::fluid_momentum(faces_[b], cfg_.h_m, cfg_, u, v);
}

void Simulation::penalize(std::vector<double>& u, std::vector<double>& v, double dt, double weight) {
  for (size_t b = 0; b < bodies_.size(); ++b)
    detail::penalize_body(*bodies_[b], faces_[b], cfg_.h_m, cfg_, u, v, dt, weight, forces_[b]);
}

// Exact discrete projection: L φ = ∇·u with the FFT solver, u ← u − ∇φ. pressure_scale turns
// φ into the pressure (0: leave p alone).
void Simulation::project(std::vector<double>& u, std::vector<double>& v, double pressure_scale, bool accumulate) {
  fill_ghosts(u, v);
  const int nx = cfg_.nx, ny = cfg_.ny, s = stride_;
  const double ih = 1.0 / cfg_.h_m;
  double* phi = poisson_->buffer();
#pragma omp parallel for schedule(static)
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const int k = idx(i, j);
      phi[j * nx + i] = (u[k + 1] - u[k] + v[k + s] - v[k]) * ih;
    }
  for (const auto& f : faces_)
    for (const auto& [cell, div] : f.deformation_divergence) phi[cell] -= div;
  poisson_->solve(phi);
  const bool px = cfg_.sides[0] == Side::periodic, py = cfg_.sides[2] == Side::periodic;
  // φ outside the window: periodic wrap, or −φ (zero on the face) at an outflow side.
  auto phi_at = [&](int i, int j) -> double {
    double sign = 1.0;
    if (i < 0) i = px ? i + nx : (sign = -1.0, 0);
    else if (i >= nx) i = px ? i - nx : (sign = -1.0, nx - 1);
    if (j < 0) j = py ? j + ny : (sign = -sign, 0);
    else if (j >= ny) j = py ? j - ny : (sign = -sign, ny - 1);
    return sign * phi[j * nx + i];
  };
#pragma omp parallel for schedule(static)
  for (int j = uj0_; j <= uj1_; ++j)
    for (int i = ui0_; i <= ui1_; ++i) {
      const bool edge = i == 0 || i == nx;
      const double pr = edge ? phi_at(i, j) : phi[j * nx + i];
      const double pl = edge ? phi_at(i - 1, j) : phi[j * nx + i - 1];
      u[idx(i, j)] -= (pr - pl) * ih;
    }
#pragma omp parallel for schedule(static)
  for (int j = vj0_; j <= vj1_; ++j)
    for (int i = vi0_; i <= vi1_; ++i) {
      const bool edge = j == 0 || j == ny;
      const double pt = edge ? phi_at(i, j) : phi[j * nx + i];
      const double pb = edge ? phi_at(i, j - 1) : phi[(j - 1) * nx + i];
      v[idx(i, j)] -= (pt - pb) * ih;
    }
  if (pressure_scale != 0.0) {
    const size_t n = p_.size();
#pragma omp parallel for schedule(static)
    for (size_t k = 0; k < n; ++k) p_[k] = (accumulate ? p_[k] : 0.0) + pressure_scale * phi[k];
  }
  fill_ghosts(u, v);
}

double Simulation::max_speed(const std::vector<double>& u, const std::vector<double>& v) const {
  double m = 0.0;
  bool bad = false;
#pragma omp parallel for schedule(static) reduction(max : m) reduction(|| : bad)
  for (int j = 0; j <= cfg_.ny; ++j)
    for (int i = 0; i <= cfg_.nx; ++i) {
      const int k = idx(i, j);
      const double a = std::abs(u[k]), b = std::abs(v[k]);
      bad = bad || !std::isfinite(a) || !std::isfinite(b);
      m = std::max(m, std::max(a, b));
    }
  return bad ? std::numeric_limits<double>::infinity() : m;
}

double Simulation::compute_dt() const {
  if (cfg_.fixed_dt_s > 0) return cfg_.fixed_dt_s;
  const double h = cfg_.h_m;
  const double umax = std::max({max_speed(u_, v_), detail::body_speed_bound(bodies_), cfg_.free_stream_m_per_s.norm()});
  double dt = cfg_.max_dt_s;
  if (umax > 0) dt = std::min(dt, cfg_.cfl * h / umax);
  if (cfg_.kinematic_viscosity_m2_s > 0) dt = std::min(dt, cfg_.fourier * h * h / cfg_.kinematic_viscosity_m2_s);
  if (!(dt > 0) || !std::isfinite(dt)) {
    char msg[200];
    std::snprintf(msg, sizeof msg, "solver diverged before step %ld at t = %.6g s: no finite time step (velocity %.3g m/s)",
                  step_ + 1, time_s_, umax);
    throw DivergenceError(msg);
  }
  return dt;
}

// Penalize → project, repeated: the projection changes the velocity inside the bodies again
// (by −∇φ), so a single pass leaves them a first-order-in-Δt slip that the next step's
// penalization has to make up. Each repetition shrinks it (measured: the tethered HT fish's
// burst impulse at 128 cells/L and CFL 0.4 is 19 % below its Δt → 0 value after one pass,
// 6 % after two, 1 % after four; docs/solver.md). The pressure is the sum of the passes' φ.
void Simulation::constrain(double dt, double force_weight, double pressure_scale) {
  const int passes = bodies_.empty() ? 1 : std::max(1, cfg_.penalization_passes);
  for (int k = 0; k < passes; ++k) {
    penalize(u_, v_, dt, force_weight);
    project(u_, v_, pressure_scale, k > 0);
  }
}

StepInfo Simulation::step() {
  for (auto& b : bodies_) b->set_time(time_s_);
  const double dt = compute_dt();
  const double t1 = time_s_ + dt;
  // 1. Place bodies at the time the stages produce.
  for (auto& b : bodies_) b->set_time(t1);
  place_bodies();
  for (size_t b = 0; b < bodies_.size(); ++b) forces_[b] = BodyForces{};
  const size_t n = u_.size();
  u0_ = u_, v0_ = v_;
  // 2. Stage 1: u₁ = P(Pen(uⁿ + Δt L(uⁿ))).
  rhs(u_, v_, ru_, rv_);
#pragma omp parallel for schedule(static)
  for (size_t k = 0; k < n; ++k) u_[k] += dt * ru_[k], v_[k] += dt * rv_[k];
  fill_ghosts(u_, v_);
  constrain(dt, 0.5, 0.0);
  // 3. Stage 2: uⁿ⁺¹ = P(Pen(½uⁿ + ½(u₁ + Δt L(u₁)))); its φ is ½Δt pⁿ⁺¹/ρ.
  rhs(u_, v_, ru_, rv_);
#pragma omp parallel for schedule(static)
  for (size_t k = 0; k < n; ++k) {
    u_[k] = 0.5 * u0_[k] + 0.5 * (u_[k] + dt * ru_[k]);
    v_[k] = 0.5 * v0_[k] + 0.5 * (v_[k] + dt * rv_[k]);
  }
  fill_ghosts(u_, v_);
  constrain(dt, 1.0, 2.0 * cfg_.density_kg_m3 / dt);
  time_s_ = t1;
  ++step_;
  // 4. Forces from surface tractions; rigid motion and area for the record.
  surface_forces();
  for (size_t b = 0; b < bodies_.size(); ++b) {
    forces_[b].motion = bodies_[b]->rigid_motion();
    double au = 0, av = 0;
    for (const auto& s : faces_[b].u) au += s.chi;
    for (const auto& s : faces_[b].v) av += s.chi;
    forces_[b].area_m2 = au * cfg_.h_m * cfg_.h_m;
    forces_[b].area_y_m2 = av * cfg_.h_m * cfg_.h_m;
  }
  info_.step = step_;
  info_.time_s = time_s_;
  info_.dt_s = dt;
  info_.cfl = max_speed(u_, v_) * dt / cfg_.h_m;
  if (!std::isfinite(info_.cfl) || info_.cfl > cfg_.divergence_cfl) {
    char msg[240];
    std::snprintf(msg, sizeof msg,
                  "solver diverged at step %ld, t = %.6g s: %s (CFL %.3g, limit %.3g); "
                  "reduce the CFL number or refine the grid",
                  step_, time_s_, std::isfinite(info_.cfl) ? "velocity blew up" : "NaN or infinite velocity",
                  info_.cfl, cfg_.divergence_cfl);
    throw DivergenceError(msg);
  }
  info_.max_divergence_per_s = max_divergence();
  // 5. Keep the followed body near the window centre.
  follow();
  return info_;
}

void Simulation::follow() {
  if (cfg_.follow_body < 0 || cfg_.follow_body >= body_count()) return;
  const Vec2 c = bodies_[cfg_.follow_body]->rigid_motion().centre_m;
  const Vec2 mid = cfg_.origin_m + 0.5 * cfg_.h_m * Vec2(cfg_.nx, cfg_.ny);
  const Vec2 d = (c - mid) / cfg_.h_m;
  const int kx = std::abs(d.x()) >= 1.0 ? static_cast<int>(std::lround(d.x())) : 0;
  const int ky = std::abs(d.y()) >= 1.0 ? static_cast<int>(std::lround(d.y())) : 0;
  if (kx != 0 || ky != 0) shift_window(kx, ky);
}

void Simulation::shift_window(int kx, int ky) {
  if (kx == 0 && ky == 0) return;
  if (cfg_.sides[0] == Side::periodic || cfg_.sides[2] == Side::periodic)
    throw std::invalid_argument("solver: a periodic window cannot move");
  const int nx = cfg_.nx, ny = cfg_.ny;
  const double Ux = cfg_.free_stream_m_per_s.x(), Uy = cfg_.free_stream_m_per_s.y();
  auto shift = [&](std::vector<double>& f, double fill) {
    std::vector<double> g(f.size(), fill);
#pragma omp parallel for schedule(static)
    for (int j = 0; j <= ny; ++j)
      for (int i = 0; i <= nx; ++i) {
        const int si = i + kx, sj = j + ky;
        if (si >= 0 && si <= nx && sj >= 0 && sj <= ny) g[idx(i, j)] = f[idx(si, sj)];
      }
    f.swap(g);
  };
  shift(u_, Ux);
  shift(v_, Uy);
  std::vector<double> q(p_.size(), 0.0);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const int si = i + kx, sj = j + ky;
      if (si >= 0 && si < nx && sj >= 0 && sj < ny) q[j * nx + i] = p_[sj * nx + si];
    }
  p_.swap(q);
  cfg_.origin_m += cfg_.h_m * Vec2(kx, ky);
  // The face lists index the old window; the strip that came in is free stream. Re-place the
  // bodies and make the field consistent again.
  place_bodies();
  project(u_, v_, 0.0);
}

double Simulation::max_divergence() const {
  const int nx = cfg_.nx, ny = cfg_.ny, s = stride_;
  double m = 0;
#pragma omp parallel for schedule(static) reduction(max : m)
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const int k = idx(i, j);
      m = std::max(m, std::abs(u_[k + 1] - u_[k] + v_[k + s] - v_[k]));
    }
  return m / cfg_.h_m;
}

// Σ over the cells of f(u on the cell's low x face, v on its low y face), summed row by row in
// a fixed order, so the result is identical at any thread count. zero: T's zero (Eigen types
// are not zeroed by default construction).
template <class T, class F>
T Simulation::sum_over_cells(const T& zero, F f) const {
  const int nx = cfg_.nx, ny = cfg_.ny;
  std::vector<T> row(ny, zero);
#pragma omp parallel for schedule(static)
  for (int j = 0; j < ny; ++j) {
    T acc = zero;
    for (int i = 0; i < nx; ++i) {
      const int k = idx(i, j);
      acc += f(u_[k], v_[k]);
    }
    row[j] = acc;
  }
  T total = zero;
  for (const T& r : row) total += r;
  return total;
}

double Simulation::kinetic_energy() const {
  const double e = sum_over_cells(0.0, [](double u, double v) { return u * u + v * v; });
  return 0.5 * e * cfg_.h_m * cfg_.h_m;
}

Vec2 Simulation::total_momentum_m3_per_s() const {
  const Vec2 m = sum_over_cells(Vec2(Vec2::Zero()), [](double u, double v) { return Vec2(u, v); });
  return m * cfg_.h_m * cfg_.h_m;
}

}  // namespace koi::solver
