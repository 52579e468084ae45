// Eq. (1) (koi/eq1.hpp, shared with the kinematics library) in the fit's parameter vector, and
// the inextensible head-frame midline, templated so that Ceres can differentiate them. The
// midline's quadrature differs from DeformingBody's (Simpson on the stations, not Gauss on a
// fine grid); tests/fitting/test_model.cpp checks the two agree.
#pragma once

#include <algorithm>
#include <cmath>
#include <iterator>

#include "koi/eq1.hpp"

namespace koi::fit::detail {

// Global parameter vector of the fit.
// kScale: the body length in units of the median chord length of the data. Noise inflates chord
// lengths (E|Δp + ε| > |Δp|), so L is fitted rather than measured; otherwise A_max and λ, which
// are in units of L, would be biased low by the noise.
enum P : int { kA = 0, kLambda, kT, kPhi0, kAlpha, kOnset, kBurst, kRamp, kB1, kB2, kX0, kScale, kNumParams };

inline constexpr const auto& kParamNames = eq1::kFitParameterNames;
static_assert(std::size(kParamNames) == kNumParams);

// Eq. (1) in the fit's parameters: a1 from (X0, α), the bend, the wave (koi/eq1.hpp maps them).
template <typename T>
eq1::Parameters<T> eq1_parameters(const T* p) {
  return {p[kA], p[kLambda], p[kPhi0], p[kX0], eq1::a1_coefficients_of_shape(p[kX0], p[kAlpha]), p[kB1], p[kB2]};
}

// Phase time (t − onset)/T: the model's t/T.
template <typename T>
T phase_time(const T* p, double t_s) {
  return (T(t_s) - p[kOnset]) / p[kT];
}

// a2 at time t (s): a single burst starting at p[kOnset], or 1 when cruising.
template <typename T>
T burst_envelope(const T* p, double t_s, bool cruise) {
  if (cruise) return T(1);
  return eq1::burst_a2(phase_time(p, t_s), p[kBurst], eq1::ramp_T_of_fraction(p[kRamp], p[kBurst]));
}

// d(X, t) and ∂d/∂X. X0 itself counts as head here (both zero), unlike in Eq. (1)'s X < X0: the
// Simpson rule below takes the head's integrand 1 at the kink X0, and a station exactly at X0
// (the snout of a fit with X0 = 0) must give the same, or such fits would move.
template <typename T>
void lateral(const eq1::Parameters<T>& m, const T& X, const T& tT, const T& a2, T& d, T& slope) {
  if (X <= m.X0_L) {
    d = T(0);
    slope = T(0);
    return;
  }
  const eq1::Terms<T> e = eq1::terms(m, X, tT, a2);
  d = e.d;
  slope = e.slope;
}

// Head-frame positions (x, y) = (−ξ(X), −d(X)) at increasing stations X[0..n), with
// ξ = ∫ √(1 − (∂d/∂X)²) dX by Simpson's rule, one panel per station gap (at most 0.051 L), the
// integrand at each gap's end reused for the next gap and for d itself. The integral is split
// at X0, where the integrand has a kink; the head before X0 is straight (integrand 1).
template <typename T>
void head_frame_points(const T* p, const double* X, int n, double t_s, bool cruise, T* x, T* y) {
  using std::sqrt;
  const T tT = phase_time(p, t_s);
  const T a2 = burst_envelope(p, t_s, cruise);
  const eq1::Parameters<T> m = eq1_parameters(p);
  const T& X0 = p[kX0];
  auto rate_of = [](const T& slope) {
    T q = T(1) - slope * slope;
    // |slope| -> 1 is an impossible midline; keep the optimizer away smoothly instead of NaN.
    if (q < T(1e-4)) q = T(1e-4);
    return sqrt(q);
  };
  auto rate = [&](const T& at) {
    T d, s;
    lateral(m, at, tT, a2, d, s);
    return rate_of(s);
  };
  T xi(0), prev(0), f_prev(1);
  for (int i = 0; i < n; ++i) {
    T b(X[i]), d_b(0), f_b(1);
    lateral(m, b, tT, a2, d_b, f_b);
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
