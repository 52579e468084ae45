// Eq. (1) and the inextensible head-frame midline, templated so that Ceres can differentiate
// them (koi::UndulationModel is double-only). Must agree with kinematics/src/envelopes.cpp and
// deforming_body.cpp; tests/fitting checks that it does.
#pragma once

#include <algorithm>
#include <cmath>
#include <numbers>

namespace koi::fit::detail {

// Global parameter vector of the fit.
// kScale: the body length in units of the median chord length of the data. Noise inflates chord
// lengths (E|Δp + ε| > |Δp|), so L is fitted rather than measured; otherwise A_max and λ, which
// are in units of L, would be biased low by the noise.
enum P : int { kA = 0, kLambda, kT, kPhi0, kAlpha, kOnset, kBurst, kRamp, kB1, kB2, kX0, kScale, kNumParams };

inline constexpr const char* kParamNames[kNumParams] = {
    "A_max_L", "lambda_L", "T_s", "phi0_rad", "a1_shape", "onset_s",
    "burst_T", "ramp_fraction", "bend_linear_L", "bend_quadratic_L", "X0_L", "length_scale"};

// a1 = (X − X0)(X − X0 + α) / ((1 − X0)(1 − X0 + α)): α = 0 is koi's "rising" envelope, α > 0
// adds a linear part (d continuous at X0, slope not). Written as c0 + c1 X + c2 X² for the case.
inline void a1_coefficients(double X0, double alpha, double c[3]) {
  c[0] = X0 * X0 - alpha * X0;
  c[1] = alpha - 2.0 * X0;
  c[2] = 1.0;
}

// The kinematics library's C2 "smootherstep" ramp 0 -> 1 over [0, w].
template <typename T>
T ramp(const T& x, const T& w) {
  if (x <= T(0)) return T(0);
  if (x >= w) return T(1);
  T u = x / w;
  return u * u * u * (T(10) + u * (T(-15) + T(6) * u));
}

// a2 at time t (s): a single burst starting at p[kOnset], or 1 when cruising.
template <typename T>
T burst_envelope(const T* p, double t_s, bool cruise) {
  if (cruise) return T(1);
  T in = (T(t_s) - p[kOnset]) / p[kT];
  if (in < T(0) || in > p[kBurst]) return T(0);
  // p[kRamp] is the ramp width as a fraction of half the burst: the two ramps never overlap,
  // which keeps burst duration and ramp width separately identifiable.
  T w = p[kRamp] * p[kBurst] * T(0.5);
  return ramp(in, w) * ramp(p[kBurst] - in, w);
}

// Phase time (t − onset)/T: the model's t/T.
template <typename T>
T phase_time(const T* p, double t_s) {
  return (T(t_s) - p[kOnset]) / p[kT];
}

// d(X, t) and ∂d/∂X.
template <typename T>
void lateral(const T* p, const T& X, const T& tT, const T& a2, T& d, T& slope) {
  using std::cos;
  using std::sin;
  const T& X0 = p[kX0];
  if (X <= X0) {
    d = T(0);
    slope = T(0);
    return;
  }
  T x = X - X0, one = T(1) - X0;
  T norm = one * (one + p[kAlpha]);
  T a1 = x * (x + p[kAlpha]) / norm;
  T da1 = (T(2) * x + p[kAlpha]) / norm;
  T k = T(2 * std::numbers::pi) / p[kLambda];
  T phase = T(2 * std::numbers::pi) * (tT - X / p[kLambda]) + p[kPhi0];
  T s = sin(phase), c = cos(phase);
  d = p[kA] * a1 * a2 * s + p[kB1] * x + p[kB2] * x * x;
  slope = p[kA] * a2 * (da1 * s - a1 * k * c) + p[kB1] + T(2) * p[kB2] * x;
}

// Head-frame positions (x, y) = (−ξ(X), −d(X)) at increasing stations X[0..n), with
// ξ = ∫ √(1 − (∂d/∂X)²) dX by Simpson's rule, one panel per station gap (at most 0.051 L), the
// integrand at each gap's end reused for the next gap and for d itself. The integral is split
// at X0, where the integrand has a kink; the head before X0 is straight (integrand 1).
template <typename T>
void head_frame_points(const T* p, const double* X, int n, double t_s, bool cruise, T* x, T* y) {
  using std::sqrt;
  T tT = phase_time(p, t_s);
  T a2 = burst_envelope(p, t_s, cruise);
  const T& X0 = p[kX0];
  auto rate_of = [](const T& slope) {
    T q = T(1) - slope * slope;
    // |slope| -> 1 is an impossible midline; keep the optimizer away smoothly instead of NaN.
    if (q < T(1e-4)) q = T(1e-4);
    return sqrt(q);
  };
  auto rate = [&](const T& at) {
    T d, s;
    lateral(p, at, tT, a2, d, s);
    return rate_of(s);
  };
  T xi(0), prev(0), f_prev(1);
  for (int i = 0; i < n; ++i) {
    T b(X[i]), d_b(0), f_b(1);
    lateral(p, b, tT, a2, d_b, f_b);
    f_b = rate_of(f_b);
    // Long gaps (missing stations) get more panels.
    int pieces = std::max(1, static_cast<int>(std::ceil((X[i] - (i ? X[i - 1] : 0.0)) / 0.051)));
    for (int q = 0; q < pieces; ++q) {
      T a = prev + (b - prev) * T(static_cast<double>(q) / pieces);
      T e = prev + (b - prev) * T(static_cast<double>(q + 1) / pieces);
      bool last = q + 1 == pieces;
      if (e <= X0) {
        xi += e - a;
        f_prev = T(1);
        continue;
      }
      T lo = a, f_lo = f_prev;
      if (a < X0) {
        xi += X0 - a;
        lo = X0;
        f_lo = T(1);
      }
      T h = (e - lo) / T(2);
      T f_e = last ? f_b : rate(e);
      xi += h / T(3) * (f_lo + T(4) * rate(lo + h) + f_e);
      f_prev = f_e;
    }
    prev = b;
    x[i] = -xi;
    y[i] = -d_b;
  }
}

}  // namespace koi::fit::detail
