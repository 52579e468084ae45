// FishBody: the deforming body as the solver sees it, and its whole-body motion.
//
// Time stepping of the c.m. and heading (docs/swimmer.md): the solver places the body at t^{n+1}
// before it knows u_C^{n+1}, so the placement is predicted, x* = x^n + Δt u^n, and corrected to
// the trapezoid x^{n+1} = x^n + Δt (u^n + u^{n+1})/2 once the step is over (on the next
// set_time). u^{n+1} comes from couple(): the grid momentum under the body minus that of the
// deformation, divided by the grid area and polar moment (Gazzola et al. 2011, Eq. 12) — the
// discrete form of Eqs. (2a, 2b) for a neutrally buoyant body, with I_C(t) the grid's.
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "koi/swimmer.hpp"

namespace koi::swimmer {
namespace {

Vec2 rot(const Vec2& v, double a) {
  const double c = std::cos(a), s = std::sin(a);
  return {c * v.x() - s * v.y(), s * v.x() + c * v.y()};
}
double cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

}  // namespace

FishBody::FishBody(DeformingBody body, FishOptions options) : body_(std::move(body)), options_(options) {
  if (!(options_.length_m > 0) || !(options_.period_s > 0))
    throw std::invalid_argument("fish: length and period must be positive");
  committed_.time_s = 0.0;
  committed_.cm_m = options_.initial_cm_m;
  committed_.heading_rad = options_.initial_heading_rad;
  committed_.velocity_m_per_s = options_.initial_velocity_m_per_s;
  committed_.angular_velocity_rad_per_s = options_.initial_angular_velocity_rad_per_s;
  state_ = body_.at(0.0);
  const double L = options_.length_m;
  committed_.inertia_m4 = state_.inertia_L4 * L * L * L * L;  // until the first coupling
  now_ = committed_;
  angular_momentum_m4_per_s_ = committed_.inertia_m4 * committed_.angular_velocity_rad_per_s;
  update_geometry();
}

void FishBody::set_time(double t) {
  const double tiny = 1e-12 * std::max(1.0, options_.period_s);
  if (has_pending_ && t > pending_.time_s + tiny) {
    // The step that ended at pending_.time_s is over.
    committed_ = completed(pending_);
    has_pending_ = false;
  }
  if (std::abs(t - committed_.time_s) <= tiny) {
    now_ = committed_;
    has_pending_ = false;
  } else if (has_pending_ && std::abs(t - pending_.time_s) <= tiny) {
    now_ = pending_;
  } else {
    // Predicted placement at t (explicit in the velocities of the last completed step).
    const double dt = t - committed_.time_s;
    Kinematic k = committed_;
    k.time_s = t;
    k.cm_m += dt * committed_.velocity_m_per_s;
    k.heading_rad += dt * committed_.angular_velocity_rad_per_s;
    if (t > committed_.time_s) {
      pending_ = k;
      has_pending_ = true;
    }
    now_ = k;
  }
  state_ = body_.at(now_.time_s / options_.period_s);
  if (options_.coupling == Coupling::vacuum) {
    // I_C(t) ω = const (Eq. 2b without a moment); u_C = const (Eq. 2a without a force).
    const double L = options_.length_m, I = state_.inertia_L4 * L * L * L * L;
    now_.angular_velocity_rad_per_s = angular_momentum_m4_per_s_ / I;
    now_.inertia_m4 = I;
    if (has_pending_ && std::abs(t - pending_.time_s) <= tiny) pending_ = now_;
  }
  update_geometry();
}

// The trapezoid for position and heading over the step from committed_ to k.
FishBody::Kinematic FishBody::completed(const Kinematic& k) const {
  const double dt = k.time_s - committed_.time_s;
  Kinematic c = k;
  c.cm_m = committed_.cm_m + 0.5 * dt * (committed_.velocity_m_per_s + k.velocity_m_per_s);
  c.heading_rad = committed_.heading_rad + 0.5 * dt * (committed_.angular_velocity_rad_per_s + k.angular_velocity_rad_per_s);
  return c;
}

Pose FishBody::step_end_pose() const {
  const double tiny = 1e-12 * std::max(1.0, options_.period_s);
  if (!has_pending_ || std::abs(now_.time_s - pending_.time_s) > tiny) return pose();
  const Kinematic c = completed(pending_);
  return {c.cm_m, c.heading_rad};
}

void FishBody::update_geometry() {
  const double L = options_.length_m, T = options_.period_s, th = now_.heading_rad;
  const int n = static_cast<int>(state_.cm_frame_L.size()) - 1;
  mid_m_.resize(n + 1), tan_.resize(n + 1), udef_m_per_s_.resize(n + 1);
  w_m_.resize(n + 1), dw_ds_.resize(n + 1), turn_rate_rad_per_s_.resize(n + 1);
  w_max_m_ = 0.0;
  Vec2 lo = Vec2::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (int i = 0; i <= n; ++i) {
    mid_m_[i] = now_.cm_m + L * rot(state_.cm_frame_L[i], th);
    tan_[i] = rot(state_.tangent[i], th);
    udef_m_per_s_[i] = (L / T) * rot(state_.deformation_velocity[i], th);
    w_m_[i] = L * state_.half_width_L[i];
    w_max_m_ = std::max(w_max_m_, w_m_[i]);
    lo = lo.cwiseMin(mid_m_[i] - Vec2::Constant(w_m_[i]));
    hi = hi.cwiseMax(mid_m_[i] + Vec2::Constant(w_m_[i]));
  }
  // ∂w/∂s and the rotation rate of each cross-section: for an inextensible midline
  // ∂τ/∂t = ∂u/∂s, so β̇_s = τ × ∂u/∂s.
  for (int i = 0; i <= n; ++i) {
    const int a = std::max(0, i - 1), b = std::min(n, i + 1);
    const double ds = (state_.s_L[b] - state_.s_L[a]) * L;
    dw_ds_[i] = (w_m_[b] - w_m_[a]) / ds;
    turn_rate_rad_per_s_[i] = cross(tan_[i], (udef_m_per_s_[b] - udef_m_per_s_[a]) / ds);
  }
  box_ = {lo, hi};
}

solver::RigidMotion FishBody::rigid_motion() const {
  return {now_.cm_m, now_.velocity_m_per_s, now_.angular_velocity_rad_per_s};
}

// Signed distance ≈ (|x − m(s*)| − w(s*)) / √(1 + w'(s*)²), s* the closest midline point: its
// zero level set is exactly the outline m ± w n that the kinematics module draws, and the
// factor turns the distance across the midline into the distance normal to the outline.
// The closest point is found in two passes: coarse nodes give an upper bound, and only the
// blocks of segments whose lower bound beats it are searched.
void FishBody::sample(std::span<const Vec2> pts, std::span<double> sd, std::span<Vec2> vel) const {
  const int n = static_cast<int>(mid_m_.size()) - 1;
  constexpr int kBlock = 8;
  const int blocks = (n + kBlock - 1) / kBlock;
  const double block_half_arc = 0.5 * kBlock * options_.length_m / n;
  const long count = static_cast<long>(pts.size());
#pragma omp parallel
  {
    // Per thread, the distance to each block's first node and to the tail node: sized by the
    // body, whatever its number of intervals.
    std::vector<double> node_d(blocks + 1);
#pragma omp for schedule(static)
    for (long q = 0; q < count; ++q) {
      const Vec2 x = pts[q];
      double ub = std::numeric_limits<double>::infinity();
      for (int b = 0; b <= blocks; ++b) {
        const int i = std::min(n, b * kBlock);
        node_d[b] = (x - mid_m_[i]).norm();
        ub = std::min(ub, node_d[b]);
      }
      double best = std::numeric_limits<double>::infinity();
      int best_seg = 0;
      double best_u = 0.0;
      for (int b = 0; b < blocks; ++b) {
        if (std::min(node_d[b], node_d[b + 1]) - block_half_arc > std::min(ub, best)) continue;
        const int i1 = std::min(n, (b + 1) * kBlock);
        for (int i = b * kBlock; i < i1; ++i) {
          const Vec2 e = mid_m_[i + 1] - mid_m_[i];
          const double l2 = e.squaredNorm();
          double u = l2 > 0 ? std::clamp((x - mid_m_[i]).dot(e) / l2, 0.0, 1.0) : 0.0;
          const double d = (x - mid_m_[i] - u * e).norm();
          if (d < best) best = d, best_seg = i, best_u = u;
        }
      }
      const int i = best_seg;
      const double u = best_u;
      const Vec2 m = (1 - u) * mid_m_[i] + u * mid_m_[i + 1];
      const double w = (1 - u) * w_m_[i] + u * w_m_[i + 1];
      const double dw = (1 - u) * dw_ds_[i] + u * dw_ds_[i + 1];
      sd[q] = (best - w) / std::sqrt(1.0 + dw * dw);
      const Vec2 ud = (1 - u) * udef_m_per_s_[i] + u * udef_m_per_s_[i + 1];
      const double beta = (1 - u) * turn_rate_rad_per_s_[i] + u * turn_rate_rad_per_s_[i + 1];
      const Vec2 r = x - m;
      vel[q] = ud + beta * Vec2(-r.y(), r.x());
    }
  }
}

void FishBody::couple(const solver::FluidMomentum& f, double /*dt_s*/) {
  if (options_.coupling == Coupling::vacuum || !(f.area_m2 > 0) || !(f.area_y_m2 > 0)) return;
  // The rigid motion that makes the penalization exchange no momentum (solver::FluidMomentum).
  // About the grid centroid g the linear and angular parts separate; the body rotates about its
  // own c.m. c, whose velocity is then u_g − ω × (g − c).
  const Vec2 d = f.centroid_m - now_.cm_m;
  const Vec2 U_g = f.rigid_velocity_m_per_s();
  const double w = (f.angular_m4_per_s - f.deformation_angular_m4_per_s) / f.polar_m4;
  const Vec2 U = U_g - w * Vec2(-d.y(), d.x());
  now_.velocity_m_per_s = U;
  now_.angular_velocity_rad_per_s = w;
  now_.inertia_m4 = f.polar_m4;
  if (has_pending_) pending_.velocity_m_per_s = U, pending_.angular_velocity_rad_per_s = w, pending_.inertia_m4 = f.polar_m4;
}

std::vector<solver::SurfacePoint> FishBody::surface(double spacing_m) const {
  const std::vector<Vec2> poly = outline_world_m();
  // Arc length along the closed outline (counter-clockwise: left side snout→tail, right back).
  const size_t m = poly.size();
  std::vector<double> arc(m + 1, 0.0);
  for (size_t k = 0; k < m; ++k) arc[k + 1] = arc[k] + (poly[(k + 1) % m] - poly[k]).norm();
  const double total = arc[m];
  const int count = std::max(16, static_cast<int>(std::ceil(total / spacing_m)));
  const double ds = total / count;
  std::vector<solver::SurfacePoint> out;
  out.reserve(count);
  size_t k = 0;
  for (int q = 0; q < count; ++q) {
    const double s = (q + 0.5) * ds;
    while (k + 1 < m && arc[k + 1] < s) ++k;
    const Vec2 a = poly[k], b = poly[(k + 1) % m];
    const double seg = arc[k + 1] - arc[k];
    if (!(seg > 0)) continue;
    const double u = (s - arc[k]) / seg;
    const Vec2 e = (b - a) / seg;
    out.push_back({(1 - u) * a + u * b, Vec2(e.y(), -e.x()), ds});
  }
  return out;
}

std::vector<Vec2> FishBody::outline_world_m() const {
  const std::vector<Vec2> o = state_.outline_L();
  std::vector<Vec2> out;
  out.reserve(o.size());
  for (size_t k = 0; k < o.size(); ++k) {
    // The outline repeats the snout and tail tips (zero width); drop repeated points.
    const Vec2 p = now_.cm_m + options_.length_m * rot(o[k], now_.heading_rad);
    if (!out.empty() && (p - out.back()).norm() < 1e-12 * options_.length_m) continue;
    out.push_back(p);
  }
  if (out.size() > 1 && (out.front() - out.back()).norm() < 1e-12 * options_.length_m) out.pop_back();
  return out;
}

std::vector<Vec2> FishBody::midline_world_m(const std::vector<double>& s_L) const {
  return midline_world_m(s_L, pose());
}

std::vector<Vec2> FishBody::midline_world_m(const std::vector<double>& s_L, const Pose& at) const {
  std::vector<Vec2> p = DeformingBody::resample(state_, s_L);
  for (auto& v : p) v = at.cm + options_.length_m * rot(v, at.heading_rad);
  return p;
}

// Checkpoint body state: 3 × 7 kinematic values, the pending flag and the angular momentum (the
// original 23), then the three inertias appended later.
static constexpr size_t kStateValuesV1 = 23, kStateValues = 26;

std::vector<double> FishBody::state() const {
  auto put = [](std::vector<double>& v, const Kinematic& k) {
    v.insert(v.end(), {k.time_s, k.cm_m.x(), k.cm_m.y(), k.heading_rad, k.velocity_m_per_s.x(),
                       k.velocity_m_per_s.y(), k.angular_velocity_rad_per_s});
  };
  std::vector<double> v;
  v.reserve(kStateValues);  // also keeps GCC 12 from a false -Wstringop-overflow on the first insert
  put(v, committed_);
  put(v, pending_);
  put(v, now_);
  v.push_back(has_pending_ ? 1.0 : 0.0);
  v.push_back(angular_momentum_m4_per_s_);
  // Appended after the original 23 values, so older checkpoints still restore.
  v.insert(v.end(), {committed_.inertia_m4, pending_.inertia_m4, now_.inertia_m4});
  return v;
}

void FishBody::restore(std::span<const double> v) {
  if (v.size() != kStateValuesV1 && v.size() != kStateValues) throw std::invalid_argument("fish: checkpoint body state has the wrong size");
  auto get = [&](size_t o) {
    Kinematic k;
    k.time_s = v[o], k.cm_m = Vec2(v[o + 1], v[o + 2]), k.heading_rad = v[o + 3];
    k.velocity_m_per_s = Vec2(v[o + 4], v[o + 5]), k.angular_velocity_rad_per_s = v[o + 6];
    return k;
  };
  committed_ = get(0), pending_ = get(7), now_ = get(14);
  has_pending_ = v[21] != 0.0;
  angular_momentum_m4_per_s_ = v[22];
  state_ = body_.at(now_.time_s / options_.period_s);
  if (v.size() == kStateValues) {
    committed_.inertia_m4 = v[23], pending_.inertia_m4 = v[24], now_.inertia_m4 = v[25];
  } else {
    const double L = options_.length_m;
    committed_.inertia_m4 = pending_.inertia_m4 = now_.inertia_m4 = state_.inertia_L4 * L * L * L * L;
  }
  update_geometry();
}

}  // namespace koi::swimmer
