// Closed-form parameter gradients of the templated model (model.hpp), for the fit's hand-made
// Ceres cost functions (costs.hpp). The values (a1, a2, the phase, d, ∂d/∂X) come from the same
// pieces of koi/eq1.hpp that the model evaluates, so the residuals are the model's to the bit;
// only the derivatives are written out here. tests/fitting/test_costs.cpp checks them against
// Ceres' automatic differentiation of model.hpp.
#pragma once

#include <algorithm>
#include <cmath>

#include "model.hpp"

namespace koi::fit::detail {

// a2 and its partial derivatives with respect to the phase time (t − onset)/T, burst_T and
// ramp_fraction, for the analytic Jacobian of the head-frame offsets.
struct EnvelopeGradient {
  double a2 = 1.0, d_in = 0.0, d_burst = 0.0, d_ramp = 0.0;
};

inline EnvelopeGradient burst_envelope_gradient(const double* p, double t_s, bool cruise) {
  EnvelopeGradient g;
  if (cruise) return g;
  g.a2 = 0.0;
  const double in = phase_time(p, t_s);
  if (in < 0.0 || in > p[kBurst]) return g;
  const double w = eq1::ramp_T_of_fraction(p[kRamp], p[kBurst]);
  const double up = in, down = p[kBurst] - in;  // the two ramps' arguments
  const double r1 = eq1::smootherstep(up, w), r2 = eq1::smootherstep(down, w);
  const double r1x = eq1::smootherstep_rate(up, w), r2x = eq1::smootherstep_rate(down, w);
  g.a2 = r1 * r2;
  g.d_in = r1x * r2 - r1 * r2x;
  const double d_w = eq1::smootherstep_width_rate(up, w) * r2 + r1 * eq1::smootherstep_width_rate(down, w);
  g.d_burst = r1 * r2x + d_w * p[kRamp] * 0.5;
  g.d_ramp = d_w * p[kBurst] * 0.5;
  return g;
}

// d(X, t) as lateral<double> computes it, and its gradient grad[kNumParams] with respect to the
// parameters; m = eq1_parameters(p), tT = phase_time(p, t), e = burst_envelope_gradient(p, t, cruise).
inline double lateral_gradient(const double* p, const eq1::Parameters<double>& m, double X, double tT,
                               const EnvelopeGradient& e, double* grad) {
  std::fill(grad, grad + kNumParams, 0.0);
  const double X0 = p[kX0];
  if (X <= X0) return 0.0;
  const eq1::Terms<double> v = eq1::terms(m, X, tT, e.a2);
  const double x = X - X0, one = 1.0 - X0;
  const double norm = one * (one + p[kAlpha]);
  const double a1 = v.a1, s = v.sin_phase;
  const double d_phase = p[kA] * a1 * e.a2 * v.cos_phase;
  const double d_tT = d_phase * eq1::kTwoPi + p[kA] * a1 * s * e.d_in;
  const double d_a1 = p[kA] * e.a2 * s;
  grad[kA] = a1 * e.a2 * s;
  grad[kLambda] = d_phase * eq1::kTwoPi * X / (p[kLambda] * p[kLambda]);
  grad[kT] = -d_tT * tT / p[kT];
  grad[kPhi0] = d_phase;
  grad[kAlpha] = d_a1 * (x - a1 * one) / norm;
  grad[kOnset] = -d_tT / p[kT];
  grad[kBurst] = p[kA] * a1 * s * e.d_burst;
  grad[kRamp] = p[kA] * a1 * s * e.d_ramp;
  grad[kB1] = x;
  grad[kB2] = x * x;
  grad[kX0] = d_a1 * (a1 * (2.0 * one + p[kAlpha]) - (2.0 * x + p[kAlpha])) / norm - p[kB1] - 2.0 * p[kB2] * x;
  return v.d;
}

// d, ∂d/∂X (slope) and ∂²d/∂X² at X, with the gradients of d and of the slope with respect to
// the parameters.
struct LateralGradient {
  double d = 0.0, slope = 0.0, slope_X = 0.0;
  double gd[kNumParams], gs[kNumParams];
};

inline void lateral_full_gradient(const double* p, const eq1::Parameters<double>& m, double X, double tT,
                                  const EnvelopeGradient& e, LateralGradient& o) {
  std::fill(o.gd, o.gd + kNumParams, 0.0);
  std::fill(o.gs, o.gs + kNumParams, 0.0);
  o.d = o.slope = o.slope_X = 0.0;
  const double X0 = p[kX0];
  if (X <= X0) return;
  const eq1::Terms<double> v = eq1::terms(m, X, tT, e.a2);
  const double x = X - X0, one = 1.0 - X0, al = p[kAlpha], A = p[kA], a2 = e.a2, lam = p[kLambda];
  const double norm = one * (one + al);
  const double a1 = v.a1, da1 = v.a1_X, s = v.sin_phase, c = v.cos_phase;
  const double k = eq1::kTwoPi / lam;
  const double G = da1 * s - a1 * k * c;  // slope = A a2 G + b1 + 2 b2 x
  o.d = v.d;
  o.slope = v.slope;
  o.slope_X = A * a2 * (2.0 / norm * s - 2.0 * k * c * da1 - k * k * a1 * s) + 2.0 * p[kB2];
  // Partials through the phase, the phase time (t − onset)/T (also a2's argument), a1 and a1'.
  const double ph_d = A * a1 * a2 * c, ph_s = A * a2 * (da1 * c + a1 * k * s);
  const double tT_d = ph_d * eq1::kTwoPi + A * a1 * s * e.d_in, tT_s = ph_s * eq1::kTwoPi + A * G * e.d_in;
  const double a1_d = A * a2 * s, a1_s = -A * a2 * k * c, da1_s = A * a2 * s;
  const double a1_al = (x - a1 * one) / norm, da1_al = (1.0 - da1 * one) / norm;
  const double a1_X0 = (a1 * (2.0 * one + al) - (2.0 * x + al)) / norm;
  const double da1_X0 = (da1 * (2.0 * one + al) - 2.0) / norm;
  const double ph_lam = eq1::kTwoPi * X / (lam * lam);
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
  const eq1::Parameters<double> m = eq1_parameters(p);
  const double X0 = p[kX0];
  LateralGradient L;
  // √(1 − slope²) as head_frame_points clamps it, its gradient and (when asked) ∂/∂X.
  auto rate = [&](double at, double* g, double* f_X) {
    lateral_full_gradient(p, m, at, tT, env, L);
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
