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

// WorldCost with the head-frame midline differentiated in closed form
// (head_frame_points_gradient): forward-mode Jets of 15 through the Simpson integral were most
// of the joint fit's time. Only the rigid placement (and the robust scaling) runs on Jets, whose
// placement derivatives are the frame's own.
class WorldCostFunction final : public ceres::CostFunction {
 public:
  explicit WorldCostFunction(const WorldCost& c) : c_(c) {
    set_num_residuals(2 * static_cast<int>(c.f->X.size()));
    mutable_parameter_block_sizes()->push_back(kNumParams);
    mutable_parameter_block_sizes()->push_back(3);
  }
  bool Evaluate(double const* const* parameters, double* r, double** jacobians) const override {
    if (jacobians == nullptr) return c_(parameters[0], parameters[1], r);
    using J = ceres::Jet<double, kNumParams + 3>;
    const int n = static_cast<int>(c_.f->X.size());
    double x[64], y[64], gx[64 * kNumParams], gy[64 * kNumParams];
    head_frame_points_gradient(parameters[0], c_.f->X.data(), n, c_.f->t_s, c_.cruise, x, y, gx, gy);
    J p[kNumParams], pose[3], hx[64], hy[64], res[128];
    for (int j = 0; j < kNumParams; ++j) p[j] = J(parameters[0][j], j);
    for (int j = 0; j < 3; ++j) pose[j] = J(parameters[1][j], kNumParams + j);
    for (int i = 0; i < n; ++i) {
      hx[i] = J(x[i]);
      hy[i] = J(y[i]);
      for (int j = 0; j < kNumParams; ++j) hx[i].v[j] = gx[kNumParams * i + j], hy[i].v[j] = gy[kNumParams * i + j];
    }
    c_.place(p, pose, hx, hy, res);
    for (int i = 0; i < 2 * n; ++i) {
      r[i] = res[i].a;
      if (jacobians[0])
        for (int j = 0; j < kNumParams; ++j) jacobians[0][kNumParams * i + j] = res[i].v[j];
      if (jacobians[1])
        for (int j = 0; j < 3; ++j) jacobians[1][3 * i + j] = res[i].v[kNumParams + j];
    }
    return true;
  }

 private:
  WorldCost c_;
};

}  // namespace koi::fit::detail
