// The paper's Eq. (1), written once for any scalar type:
//
//   d(X, t) = A_max a1(X) a2(t) sin[2π(t/T − X/λ) + φ0] + d0(X),   d = 0 on the rigid head X < X0.
//
// double for the kinematics library (koi::UndulationModel, and through it the body, the renderer
// and the solver), ceres::Jet for the fit's automatic differentiation (fitting/src/model.hpp);
// the fit's closed-form Jacobian (fitting/src/model_gradient.hpp) takes its values from the same
// pieces. Templates, so that kinematics/ needs no Ceres: sin and cos are called unqualified after
// `using std::sin`, which lets a Jet find ceres::sin by argument-dependent lookup, and comparisons
// of a Jet look at its value only, so the branches are the same for both types.
//
// The fit and a case parameterise a1 and the ramps differently (docs/fitting.md, "The fit"); the
// mapping between the two is at the end of this file and nowhere else.
#pragma once

#include <array>
#include <cmath>
#include <numbers>

namespace koi::eq1 {

inline constexpr double kTwoPi = 2.0 * std::numbers::pi;

// The constants of Eq. (1) (lengths in L, angles in rad); a2 is supplied per instant, since the
// case repeats bursts on a schedule while the fit has one burst.
template <class S>
struct Parameters {
  S A_max_L, lambda_L, phi0_rad, X0_L;
  std::array<S, 3> a1_coefficients;  // a1 = c0 + c1 X + c2 X², before normalization
  S bend_linear_L, bend_quadratic_L;  // d0 = b1 (X − X0) + b2 (X − X0)²
};

// a1(X) normalized so that a1(1) = 1 (the tail's amplitude is A_max).
template <class S>
S a1_normalization(const std::array<S, 3>& c) {
  const S n = c[0] + c[1] + c[2];
  return n != S(0) ? S(1) / n : S(1);
}
template <class S>
S a1_value(const std::array<S, 3>& c, const S& X) {
  return (c[0] + c[1] * X + c[2] * X * X) * a1_normalization(c);
}
template <class S>
S a1_slope(const std::array<S, 3>& c, const S& X) {
  return (c[1] + 2.0 * c[2] * X) * a1_normalization(c);
}

// The ramp 0 → 1 over [0, w] of a2, the C2 "smootherstep" 6u⁵ − 15u⁴ + 10u³: the deformation's
// acceleration (and so the fluid force it induces) stays continuous at the ramp ends.
template <class S>
S smootherstep(const S& x, const S& w) {
  if (x <= S(0)) return S(0);
  if (x >= w) return S(1);
  const S u = x / w;
  return u * u * u * (10.0 + u * (-15.0 + 6.0 * u));
}
// ∂/∂x and ∂/∂w of smootherstep(x, w).
template <class S>
S smootherstep_rate(const S& x, const S& w) {
  if (x <= S(0) || x >= w) return S(0);
  const S u = x / w;
  return 30.0 * u * u * (1.0 - u) * (1.0 - u) / w;
}
template <class S>
S smootherstep_width_rate(const S& x, const S& w) {
  if (x <= S(0) || x >= w) return S(0);
  const S u = x / w;
  return -(30.0 * u * u * (1.0 - u) * (1.0 - u)) * u / w;
}

// a2 during one burst, `in` the time since it began (units of T): 0 outside [0, burst_T], ramps
// of width ramp_T at both ends (none when ramp_T ≤ 0). Its rate ∂a2/∂in.
template <class S>
S burst_a2(const S& in, const S& burst_T, const S& ramp_T) {
  if (in < S(0) || in > burst_T) return S(0);
  if (ramp_T <= S(0)) return S(1);
  return smootherstep(in, ramp_T) * smootherstep(burst_T - in, ramp_T);
}
template <class S>
S burst_a2_rate(const S& in, const S& burst_T, const S& ramp_T) {
  if (in < S(0) || in > burst_T || ramp_T <= S(0)) return S(0);
  return smootherstep_rate(in, ramp_T) * smootherstep(burst_T - in, ramp_T) -
         smootherstep(in, ramp_T) * smootherstep_rate(burst_T - in, ramp_T);
}

// d0(X) = b1 (X − X0) + b2 (X − X0)² and its slope; zero on the head.
template <class S>
S d0_value(const S& b1, const S& b2, const S& X0, const S& X) {
  const S x = X - X0;
  return x <= S(0) ? S(0) : b1 * x + b2 * x * x;
}
template <class S>
S d0_slope(const S& b1, const S& b2, const S& X0, const S& X) {
  const S x = X - X0;
  return x <= S(0) ? S(0) : b1 + 2.0 * b2 * x;
}

// The travelling wave's phase 2π(t/T − X/λ) + φ0.
template <class S>
S wave_phase(const Parameters<S>& m, const S& X, const S& t_T) {
  return kTwoPi * (t_T - X / m.lambda_L) + m.phi0_rad;
}

// Eq. (1) at one (X, t/T) with a2 = a2(t): d, ∂d/∂X and the factors they are made of (which the
// fit's closed-form Jacobian reuses). All zero on the rigid head X < X0.
template <class S>
struct Terms {
  S a1 = S(0), a1_X = S(0), sin_phase = S(0), cos_phase = S(0);
  S d = S(0), slope = S(0);
};
template <class S>
Terms<S> terms(const Parameters<S>& m, const S& X, const S& t_T, const S& a2) {
  using std::cos;
  using std::sin;
  Terms<S> o;
  if (X < m.X0_L) return o;
  const S phase = wave_phase(m, X, t_T);
  o.a1 = a1_value(m.a1_coefficients, X);
  o.a1_X = a1_slope(m.a1_coefficients, X);
  o.sin_phase = sin(phase);
  o.cos_phase = cos(phase);
  o.d = m.A_max_L * o.a1 * a2 * o.sin_phase + d0_value(m.bend_linear_L, m.bend_quadratic_L, m.X0_L, X);
  o.slope = m.A_max_L * a2 * (o.a1_X * o.sin_phase - o.a1 * kTwoPi / m.lambda_L * o.cos_phase) +
            d0_slope(m.bend_linear_L, m.bend_quadratic_L, m.X0_L, X);
  return o;
}

// ∂d/∂(t/T) and ∂²d/∂X∂(t/T) (L per T), with da2 = ∂a2/∂(t/T): the body's deformation velocity
// and the rate of its slope. Zero on the rigid head.
template <class S>
struct Rates {
  S d_t = S(0), slope_t = S(0);
};
template <class S>
Rates<S> rates(const Parameters<S>& m, const S& X, const S& t_T, const S& a2, const S& da2) {
  using std::cos;
  using std::sin;
  Rates<S> o;
  if (X < m.X0_L) return o;
  const S phase = wave_phase(m, X, t_T);
  const S a1 = a1_value(m.a1_coefficients, X), da1 = a1_slope(m.a1_coefficients, X);
  const S k = kTwoPi / m.lambda_L;
  const S s = sin(phase), c = cos(phase);
  o.d_t = m.A_max_L * a1 * (da2 * s + a2 * kTwoPi * c);
  // ∂/∂t of A a2 (a1' sin − a1 k cos)
  o.slope_t = m.A_max_L * (da2 * (da1 * s - a1 * k * c) + a2 * kTwoPi * (da1 * c + a1 * k * s));
  return o;
}

// --- The fit's parameterisation (koi fit's fit.parameters) in a case's terms.
// Its parameter names, in the order of the fit's parameter vector (fitting/src/model.hpp).
// length_scale is the body length in units of the data's median chord, not part of Eq. (1).
inline constexpr const char* kFitParameterNames[] = {
    "A_max_L", "lambda_L", "T_s", "phi0_rad", "a1_shape", "onset_s",
    "burst_T", "ramp_fraction", "bend_linear_L", "bend_quadratic_L", "X0_L", "length_scale"};

// a1 = (X − X0)(X − X0 + α) / ((1 − X0)(1 − X0 + α)), α = "a1_shape" ≥ 0: α = 0 rises from X0
// with zero slope (d and ∂d/∂X continuous at X0), α > 0 adds a linear part. As a case's
// coefficients: X² + (α − 2X0) X + X0² − αX0.
template <class S>
std::array<S, 3> a1_coefficients_of_shape(const S& X0, const S& alpha) {
  return {X0 * X0 - alpha * X0, alpha - 2.0 * X0, S(1)};
}
// The inverse: α of a case's coefficients, NaN when they are not of that form (a carangiform
// envelope, say).
inline double a1_shape_of(const std::array<double, 3>& c, double X0) {
  if (c[2] == 0.0) return std::nan("");
  const double alpha = c[1] / c[2] + 2.0 * X0;
  const double c0 = X0 * X0 - alpha * X0;
  return std::abs(c[0] / c[2] - c0) <= 1e-9 * (1.0 + std::abs(c0)) ? alpha : std::nan("");
}
// The fit's ramp is a fraction of half the burst ("ramp_fraction" in (0, 1]: the two ramps never
// overlap, which keeps duration and ramp width separately identifiable); a case's is ramp_T.
template <class S>
S ramp_T_of_fraction(const S& ramp_fraction, const S& burst_T) {
  return 0.5 * ramp_fraction * burst_T;
}
inline double ramp_fraction_of(double ramp_T, double burst_T) { return 2.0 * ramp_T / burst_T; }

}  // namespace koi::eq1
