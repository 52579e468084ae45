// Ceres cost functions of the fit (fit.cpp): the joint world fit and the cheap head-frame
// problem of the multi-start. They compute exactly what the templated model of model.hpp gives;
// only how the derivatives are obtained is chosen for speed (tests/fitting/test_costs.cpp checks
// them against plain automatic differentiation).
#pragma once

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include <ceres/ceres.h>

#include "koi/fitting.hpp"
#include "model.hpp"
#include "model_gradient.hpp"

namespace koi::fit::detail {

struct FramePoints {
  double t_s = 0.0;
  std::vector<double> X;
  std::vector<Vec2> w;  // world, L
  std::vector<double> d;  // head-frame offsets from the data (initial guesses)
  std::vector<int> station;     // index of each point's station
  std::vector<double> weight;   // per point: 1, or less at a station noisier than the rest
};

// Robust loss per point (Ceres' loss functions act on a whole residual block, here a frame):
// scale the point's 2-D residual by g so that |g e|² = ρ(|e|²).
template <typename T>
T robust_scale(const T& s, Loss loss, double k) {
  using std::log;
  using std::sqrt;
  double k2 = k * k;
  if (loss == Loss::huber) {
    if (s <= T(k2)) return T(1);
    return sqrt((T(2 * k) * sqrt(s) - T(k2)) / s);
  }
  if (loss == Loss::cauchy) {
    if (s < T(1e-12 * k2)) return T(1);
    return sqrt(T(k2) * log(T(1) + s / T(k2)) / s);
  }
  return T(1);
}

struct WorldCost {
  const FramePoints* f;
  bool cruise;
  Loss loss;
  double k;
  template <typename T>
  bool operator()(const T* p, const T* pose, T* r) const {
    T hx[64], hy[64];
    head_frame_points(p, f->X.data(), static_cast<int>(f->X.size()), f->t_s, cruise, hx, hy);
    place(p, pose, hx, hy, r);
    return true;
  }
  // The residuals of the head-frame midline (hx, hy) placed in the world by pose.
  template <typename T>
  void place(const T* p, const T* pose, const T* hx, const T* hy, T* r) const {
    using std::cos;
    using std::sin;
    const int n = static_cast<int>(f->X.size());
    T c = p[kScale] * cos(pose[2]), s = p[kScale] * sin(pose[2]);
    for (int i = 0; i < n; ++i) {
      T ex = pose[0] + c * hx[i] - s * hy[i] - T(f->w[i].x());
      T ey = pose[1] + s * hx[i] + c * hy[i] - T(f->w[i].y());
      ex *= T(f->weight[i]);
      ey *= T(f->weight[i]);
      T g = robust_scale(ex * ex + ey * ey, loss, k);
      r[2 * i] = g * ex;
      r[2 * i + 1] = g * ey;
    }
  }
};

// Lateral offsets only, on the data's head frame: cheap, for choosing among the starts.
// The templated form, kept as the reference the analytic HeadCostFunction is tested against.
struct HeadCost {
  const FramePoints* f;
  bool cruise;
  template <typename T>
  bool operator()(const T* p, T* r) const {
    const T tT = phase_time(p, f->t_s), a2 = burst_envelope(p, f->t_s, cruise);
    const eq1::Parameters<T> m = eq1_parameters(p);
    for (std::size_t i = 0; i < f->X.size(); ++i) {
      T d, s;
      lateral(m, T(f->X[i]), tT, a2, d, s);
      r[i] = d - T(f->d[i]);
    }
    return true;
  }
};

// HeadCost with its Jacobian in closed form (lateral_gradient): the multi-start spends most of
// its time differentiating these offsets, and forward-mode Jets of 12 cost several times the
// closed form. Residuals are bit-for-bit those of HeadCost<double>.
// With `free` given, the parameter block holds only the parameters p[free[j]]; the others are
// taken from `held` (which must outlive the cost). Same steps as a SubsetManifold on the whole
// vector, without Ceres multiplying every Jacobian by the manifold's.
class HeadCostFunction final : public ceres::CostFunction {
 public:
  HeadCostFunction(const FramePoints* f, bool cruise, const double* held = nullptr, std::vector<int> free = {})
      : f_(f), cruise_(cruise), held_(held), free_(std::move(free)) {
    set_num_residuals(static_cast<int>(f->X.size()));
    mutable_parameter_block_sizes()->push_back(held_ ? static_cast<int>(free_.size()) : kNumParams);
  }
  bool Evaluate(double const* const* parameters, double* r, double** jacobians) const override {
    double full[kNumParams];
    const double* p = parameters[0];
    if (held_) {
      std::copy(held_, held_ + kNumParams, full);
      for (std::size_t j = 0; j < free_.size(); ++j) full[free_[j]] = parameters[0][j];
      p = full;
    }
    if (jacobians == nullptr || jacobians[0] == nullptr) return HeadCost{f_, cruise_}(p, r);
    const double tT = phase_time(p, f_->t_s);
    const EnvelopeGradient e = burst_envelope_gradient(p, f_->t_s, cruise_);
    const eq1::Parameters<double> m = eq1_parameters(p);
    double grad[kNumParams];
    const std::size_t nj = held_ ? free_.size() : static_cast<std::size_t>(kNumParams);
    for (std::size_t i = 0; i < f_->X.size(); ++i) {
      r[i] = lateral_gradient(p, m, f_->X[i], tT, e, held_ ? grad : jacobians[0] + kNumParams * i) - f_->d[i];
      if (held_)
        for (std::size_t j = 0; j < nj; ++j) jacobians[0][nj * i + j] = grad[free_[j]];
    }
    return true;
  }

 private:
  const FramePoints* f_;
  bool cruise_;
  const double* held_;
  std::vector<int> free_;
};

// d robust_scale / ds at s (0 where the loss is quadratic), for the closed-form Jacobian.
inline double robust_scale_rate(double s, double g, Loss loss, double k) {
  const double k2 = k * k;
  if (loss == Loss::huber && s > k2) return (k2 - k * std::sqrt(s)) / (s * s) / (2 * g);
  if (loss == Loss::cauchy && s >= 1e-12 * k2) return (s / (1 + s / k2) - k2 * std::log1p(s / k2)) / (s * s) / (2 * g);
  return 0.0;
}

// WorldCost with its Jacobian in closed form: the head-frame midline's from
// head_frame_points_gradient, the rigid placement's and the robust scaling's written out below
// (forward-mode Jets of 15 for the placement were a tenth of the joint fit's time).
// tests/fitting/test_costs.cpp checks it against Ceres' automatic differentiation of WorldCost.
class WorldCostFunction final : public ceres::CostFunction {
 public:
  explicit WorldCostFunction(const WorldCost& c) : c_(c) {
    set_num_residuals(2 * static_cast<int>(c.f->X.size()));
    mutable_parameter_block_sizes()->push_back(kNumParams);
    mutable_parameter_block_sizes()->push_back(3);
  }
  bool Evaluate(double const* const* parameters, double* r, double** jacobians) const override {
    if (jacobians == nullptr) return c_(parameters[0], parameters[1], r);
    const FramePoints& f = *c_.f;
    const double* p = parameters[0];
    const double* pose = parameters[1];
    const int n = static_cast<int>(f.X.size());
    double hx[64], hy[64], gx[64 * kNumParams], gy[64 * kNumParams];
    head_frame_points_gradient(p, f.X.data(), n, f.t_s, c_.cruise, hx, hy, gx, gy);
    const double cos_h = std::cos(pose[2]), sin_h = std::sin(pose[2]);
    const double c = p[kScale] * cos_h, s = p[kScale] * sin_h;
    for (int i = 0; i < n; ++i) {
      const double w = f.weight[i];
      // e = w (placement + scale R(heading) h - data), and its derivatives before the loss.
      const double ex = w * (pose[0] + c * hx[i] - s * hy[i] - f.w[i].x());
      const double ey = w * (pose[1] + s * hx[i] + c * hy[i] - f.w[i].y());
      double dex[kNumParams + 3], dey[kNumParams + 3];
      for (int j = 0; j < kNumParams; ++j) {
        const double ax = gx[kNumParams * i + j], ay = gy[kNumParams * i + j];
        dex[j] = w * (c * ax - s * ay);
        dey[j] = w * (s * ax + c * ay);
      }
      dex[kScale] += w * (cos_h * hx[i] - sin_h * hy[i]);
      dey[kScale] += w * (sin_h * hx[i] + cos_h * hy[i]);
      dex[kNumParams] = w, dey[kNumParams] = 0.0;
      dex[kNumParams + 1] = 0.0, dey[kNumParams + 1] = w;
      dex[kNumParams + 2] = w * (-s * hx[i] - c * hy[i]);
      dey[kNumParams + 2] = w * (c * hx[i] - s * hy[i]);
      // The loss scales the point's residual by g(|e|^2): d(g e) = g de + e g' 2 (e . de).
      const double q = ex * ex + ey * ey;
      const double g = robust_scale(q, c_.loss, c_.k);
      const double g_q = robust_scale_rate(q, g, c_.loss, c_.k);
      r[2 * i] = g * ex;
      r[2 * i + 1] = g * ey;
      for (int j = 0; j < kNumParams + 3; ++j) {
        const double dq = 2 * (ex * dex[j] + ey * dey[j]);
        const double rx = g * dex[j] + ex * g_q * dq, ry = g * dey[j] + ey * g_q * dq;
        if (j < kNumParams) {
          if (jacobians[0]) jacobians[0][kNumParams * 2 * i + j] = rx, jacobians[0][kNumParams * (2 * i + 1) + j] = ry;
        } else if (jacobians[1]) {
          jacobians[1][3 * 2 * i + (j - kNumParams)] = rx, jacobians[1][3 * (2 * i + 1) + (j - kNumParams)] = ry;
        }
      }
    }
    return true;
  }

 private:
  WorldCost c_;
};

}  // namespace koi::fit::detail
