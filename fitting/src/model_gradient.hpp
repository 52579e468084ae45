// Closed-form parameter gradients of the templated model (model.hpp), for the fit's hand-made
// Ceres cost functions (costs.hpp). Values are computed with the same expressions as the
// model's double evaluation; tests/fitting/test_costs.cpp checks the gradients against Ceres'
// automatic differentiation of model.hpp.
#pragma once

#include <algorithm>
#include <cmath>
#include <numbers>

#include "model.hpp"

namespace koi::fit::detail {

// a2 and its partial derivatives with respect to the phase time (t − onset)/T, burst_T and
// ramp_fraction, for the analytic Jacobian of the head-frame offsets. a2 is computed exactly as
// burst_envelope<double> computes it.
struct EnvelopeGradient {
  double a2 = 1.0, d_in = 0.0, d_burst = 0.0, d_ramp = 0.0;
};

inline EnvelopeGradient burst_envelope_gradient(const double* p, double t_s, bool cruise) {
  EnvelopeGradient g;
  if (cruise) return g;
  g.a2 = 0.0;
  const double in = (t_s - p[kOnset]) / p[kT];
  if (in < 0.0 || in > p[kBurst]) return g;
  const double w = p[kRamp] * p[kBurst] * 0.5;
  // ramp(x, w) with ∂/∂x and ∂/∂w.
  auto ramp_d = [w](double x, double& dx, double& dw) {
    dx = dw = 0.0;
    if (x <= 0.0) return 0.0;
    if (x >= w) return 1.0;
    const double u = x / w;
    const double du = 30.0 * u * u * (1.0 - u) * (1.0 - u);
    dx = du / w;
    dw = -du * u / w;
    return ramp(x, w);
  };
  double r1x, r1w, r2x, r2w;
  const double r1 = ramp_d(in, r1x, r1w), r2 = ramp_d(p[kBurst] - in, r2x, r2w);
  g.a2 = r1 * r2;
  g.d_in = r1x * r2 - r1 * r2x;
  const double d_w = r1w * r2 + r1 * r2w;
  g.d_burst = r1 * r2x + d_w * p[kRamp] * 0.5;
  g.d_ramp = d_w * p[kBurst] * 0.5;
  return g;
}

// d(X, t) as lateral<double> computes it, and its gradient grad[kNumParams] with respect to the
// parameters; tT = phase_time(p, t), e = burst_envelope_gradient(p, t, cruise).
inline double lateral_gradient(const double* p, double X, double tT, const EnvelopeGradient& e, double* grad) {
  std::fill(grad, grad + kNumParams, 0.0);
  const double X0 = p[kX0];
  if (X <= X0) return 0.0;
  const double x = X - X0, one = 1.0 - X0;
  const double norm = one * (one + p[kAlpha]);
  const double a1 = x * (x + p[kAlpha]) / norm;
  const double phase = 2 * std::numbers::pi * (tT - X / p[kLambda]) + p[kPhi0];
  const double s = std::sin(phase), c = std::cos(phase);
  const double d_phase = p[kA] * a1 * e.a2 * c;
  const double d_tT = d_phase * (2 * std::numbers::pi) + p[kA] * a1 * s * e.d_in;
  const double d_a1 = p[kA] * e.a2 * s;
  grad[kA] = a1 * e.a2 * s;
  grad[kLambda] = d_phase * (2 * std::numbers::pi) * X / (p[kLambda] * p[kLambda]);
  grad[kT] = -d_tT * tT / p[kT];
  grad[kPhi0] = d_phase;
  grad[kAlpha] = d_a1 * (x - a1 * one) / norm;
  grad[kOnset] = -d_tT / p[kT];
  grad[kBurst] = p[kA] * a1 * s * e.d_burst;
  grad[kRamp] = p[kA] * a1 * s * e.d_ramp;
  grad[kB1] = x;
  grad[kB2] = x * x;
  grad[kX0] = d_a1 * (a1 * (2.0 * one + p[kAlpha]) - (2.0 * x + p[kAlpha])) / norm - p[kB1] - 2.0 * p[kB2] * x;
  return p[kA] * a1 * e.a2 * s + p[kB1] * x + p[kB2] * x * x;
}

// d, ∂d/∂X (slope) and ∂²d/∂X² at X, with the gradients of d and of the slope with respect to
// the parameters.
struct LateralGradient {
  double d = 0.0, slope = 0.0, slope_X = 0.0;
  double gd[kNumParams], gs[kNumParams];
};

inline void lateral_full_gradient(const double* p, double X, double tT, const EnvelopeGradient& e, LateralGradient& o) {
  constexpr double kTwoPi = 2 * std::numbers::pi;
  std::fill(o.gd, o.gd + kNumParams, 0.0);
  std::fill(o.gs, o.gs + kNumParams, 0.0);
  o.d = o.slope = o.slope_X = 0.0;
  const double X0 = p[kX0];
  if (X <= X0) return;
  const double x = X - X0, one = 1.0 - X0, al = p[kAlpha], A = p[kA], a2 = e.a2, lam = p[kLambda];
  const double norm = one * (one + al);
  const double a1 = x * (x + al) / norm;
  const double da1 = (2.0 * x + al) / norm;
  const double k = kTwoPi / lam;
  const double phase = kTwoPi * (tT - X / lam) + p[kPhi0];
  const double s = std::sin(phase), c = std::cos(phase);
  const double G = da1 * s - a1 * k * c;  // slope = A a2 G + b1 + 2 b2 x
  o.d = A * a1 * a2 * s + p[kB1] * x + p[kB2] * x * x;
  o.slope = A * a2 * G + p[kB1] + 2.0 * p[kB2] * x;
  o.slope_X = A * a2 * (2.0 / norm * s - 2.0 * k * c * da1 - k * k * a1 * s) + 2.0 * p[kB2];
  // Partials through the phase, the phase time (t − onset)/T (also a2's argument), a1 and a1'.
  const double ph_d = A * a1 * a2 * c, ph_s = A * a2 * (da1 * c + a1 * k * s);
  const double tT_d = ph_d * kTwoPi + A * a1 * s * e.d_in, tT_s = ph_s * kTwoPi + A * G * e.d_in;
  const double a1_d = A * a2 * s, a1_s = -A * a2 * k * c, da1_s = A * a2 * s;
  const double a1_al = (x - a1 * one) / norm, da1_al = (1.0 - da1 * one) / norm;
  const double a1_X0 = (a1 * (2.0 * one + al) - (2.0 * x + al)) / norm;
  const double da1_X0 = (da1 * (2.0 * one + al) - 2.0) / norm;
  const double ph_lam = kTwoPi * X / (lam * lam);
  o.gd[kA] = a1 * a2 * s;
  o.gs[kA] = a2 * G;
  o.gd[kLambda] = ph_d * ph_lam;
  o.gs[kLambda] = ph_s * ph_lam + A * a2 * a1 * c * k / lam;
  o.gd[kT] = -tT_d * tT / p[kT];
  o.gs[kT] = -tT_s * tT / p[kT];
  o.gd[kPhi0] = ph_d;
  o.gs[kPhi0] = ph_s;
  o.gd[kAlpha] = a1_d * a1_al;
  o.gs[kAlpha] = a1_s * a1_al + da1_s * da1_al;
  o.gd[kOnset] = -tT_d / p[kT];
  o.gs[kOnset] = -tT_s / p[kT];
  o.gd[kBurst] = A * a1 * s * e.d_burst;
  o.gs[kBurst] = A * G * e.d_burst;
  o.gd[kRamp] = A * a1 * s * e.d_ramp;
  o.gs[kRamp] = A * G * e.d_ramp;
  o.gd[kB1] = x;
  o.gs[kB1] = 1.0;
  o.gd[kB2] = x * x;
  o.gs[kB2] = 2.0 * x;
  o.gd[kX0] = a1_d * a1_X0 - p[kB1] - 2.0 * p[kB2] * x;
  o.gs[kX0] = a1_s * a1_X0 + da1_s * da1_X0 - 2.0 * p[kB2];
}

// head_frame_points<double> with the gradients of x and y: gx[kNumParams * i + j] = ∂x_i/∂p_j.
// Same panels and branches; the split at X0 moves with X0 (the head part, the first panel's
// width and its midpoint).
inline void head_frame_points_gradient(const double* p, const double* X, int n, double t_s, bool cruise, double* x,
                                       double* y, double* gx, double* gy) {
  const double tT = phase_time(p, t_s);
  const EnvelopeGradient env = burst_envelope_gradient(p, t_s, cruise);
  const double X0 = p[kX0];
  LateralGradient L;
  // √(1 − slope²) as head_frame_points clamps it, its gradient and (when asked) ∂/∂X.
  auto rate = [&](double at, double* g, double* f_X) {
    lateral_full_gradient(p, at, tT, env, L);
    double q = 1.0 - L.slope * L.slope;
    const bool clamped = q < 1e-4;
    if (clamped) q = 1e-4;
    const double f = std::sqrt(q);
    for (int j = 0; j < kNumParams; ++j) g[j] = clamped ? 0.0 : -L.slope * L.gs[j] / f;
    if (f_X) *f_X = clamped ? 0.0 : -L.slope * L.slope_X / f;
    return f;
  };
  double xi = 0.0, prev = 0.0, f_prev = 1.0;
  double g_xi[kNumParams] = {}, g_prev[kNumParams] = {}, g_b[kNumParams], g_e[kNumParams], g_m[kNumParams];
  for (int i = 0; i < n; ++i) {
    const double b = X[i];
    const double f_b = rate(b, g_b, nullptr);
    y[i] = -L.d;
    for (int j = 0; j < kNumParams; ++j) gy[kNumParams * i + j] = -L.gd[j];
    int pieces = std::max(1, static_cast<int>(std::ceil((X[i] - (i ? X[i - 1] : 0.0)) / 0.051)));
    for (int q = 0; q < pieces; ++q) {
      const double a = prev + (b - prev) * (static_cast<double>(q) / pieces);
      const double e = prev + (b - prev) * (static_cast<double>(q + 1) / pieces);
      const bool last = q + 1 == pieces;
      if (e <= X0) {
        xi += e - a;
        f_prev = 1.0;
        std::fill(g_prev, g_prev + kNumParams, 0.0);
        continue;
      }
      double lo = a, f_lo = f_prev, lo_X0 = 0.0;  // lo_X0 = ∂lo/∂X0
      if (a < X0) {
        xi += X0 - a;
        g_xi[kX0] += 1.0;
        lo = X0;
        f_lo = 1.0;
        std::fill(g_prev, g_prev + kNumParams, 0.0);
        lo_X0 = 1.0;
      }
      const double h = (e - lo) / 2.0;
      double f_e;
      if (last) {
        f_e = f_b;
        std::copy(g_b, g_b + kNumParams, g_e);
      } else {
        f_e = rate(e, g_e, nullptr);
      }
      double f_mX = 0.0;
      const double f_m = rate(lo + h, g_m, &f_mX);
      g_m[kX0] += f_mX * 0.5 * lo_X0;
      const double sum = f_lo + 4.0 * f_m + f_e;
      xi += h / 3.0 * sum;
      for (int j = 0; j < kNumParams; ++j) g_xi[j] += h / 3.0 * (g_prev[j] + 4.0 * g_m[j] + g_e[j]);
      g_xi[kX0] += -0.5 * lo_X0 / 3.0 * sum;
      f_prev = f_e;
      std::copy(g_e, g_e + kNumParams, g_prev);
    }
    prev = b;
    x[i] = -xi;
    for (int j = 0; j < kNumParams; ++j) gx[kNumParams * i + j] = -g_xi[j];
  }
}

}  // namespace koi::fit::detail
