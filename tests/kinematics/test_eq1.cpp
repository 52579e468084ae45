// koi/eq1.hpp is generic over the scalar type: instantiated here with a minimal forward-mode dual
// number (no Ceres), whose sin and cos are found by argument-dependent lookup as a ceres::Jet's
// are, each hand-written derivative is checked against the dual number's exact derivative.
#include <gtest/gtest.h>

#include <cmath>

#include "koi/eq1.hpp"
#include "koi/kinematics.hpp"  // AmplitudeEnvelope::carangiform

namespace dual {
// a + v ε with ε² = 0: v carries the exact derivative through every operation.
struct Dual {
  double a = 0.0, v = 0.0;
  Dual() = default;
  explicit Dual(double value, double derivative = 0.0) : a(value), v(derivative) {}
};
inline Dual operator+(Dual x, Dual y) { return Dual(x.a + y.a, x.v + y.v); }
inline Dual operator-(Dual x, Dual y) { return Dual(x.a - y.a, x.v - y.v); }
inline Dual operator*(Dual x, Dual y) { return Dual(x.a * y.a, x.a * y.v + x.v * y.a); }
inline Dual operator/(Dual x, Dual y) { return Dual(x.a / y.a, (x.v * y.a - x.a * y.v) / (y.a * y.a)); }
inline Dual operator-(Dual x) { return Dual(-x.a, -x.v); }
inline Dual operator+(double s, Dual x) { return Dual(s) + x; }
inline Dual operator-(double s, Dual x) { return Dual(s) - x; }
inline Dual operator*(double s, Dual x) { return Dual(s) * x; }
inline Dual operator*(Dual x, double s) { return x * Dual(s); }
inline Dual operator/(Dual x, double s) { return x / Dual(s); }
inline bool operator<(Dual x, Dual y) { return x.a < y.a; }
inline bool operator<=(Dual x, Dual y) { return x.a <= y.a; }
inline bool operator>(Dual x, Dual y) { return x.a > y.a; }
inline bool operator>=(Dual x, Dual y) { return x.a >= y.a; }
inline bool operator!=(Dual x, Dual y) { return x.a != y.a; }
inline Dual sin(Dual x) { return Dual(std::sin(x.a), std::cos(x.a) * x.v); }
inline Dual cos(Dual x) { return Dual(std::cos(x.a), -std::sin(x.a) * x.v); }
}  // namespace dual

namespace {
using dual::Dual;
using namespace koi;

Dual var(double x) { return Dual(x, 1.0); }
Dual cst(double x) { return Dual(x); }

eq1::Parameters<Dual> lift(const eq1::Parameters<double>& m) {
  return {cst(m.A_max_L), cst(m.lambda_L), cst(m.phi0_rad), cst(m.X0_L),
          {cst(m.a1_coefficients[0]), cst(m.a1_coefficients[1]), cst(m.a1_coefficients[2])},
          cst(m.bend_linear_L), cst(m.bend_quadratic_L)};
}

TEST(Eq1, RampDerivativesAreTheExactDerivatives) {
  const double w = 0.3;
  for (double x : {0.01, 0.07, 0.15, 0.22, 0.29}) {
    EXPECT_NEAR(eq1::smootherstep(var(x), cst(w)).v, eq1::smootherstep_rate(x, w), 1e-13) << x;
    EXPECT_NEAR(eq1::smootherstep(cst(x), var(w)).v, eq1::smootherstep_width_rate(x, w), 1e-13) << x;
  }
  // Outside the ramp it is flat: 0 before, 1 after.
  EXPECT_EQ(eq1::smootherstep(-0.1, w), 0.0);
  EXPECT_EQ(eq1::smootherstep(0.4, w), 1.0);
  EXPECT_EQ(eq1::smootherstep_rate(0.4, w), 0.0);
  const double burst = 1.5, ramp = 0.25;
  for (double in : {0.05, 0.2, 0.8, 1.3, 1.45})
    EXPECT_NEAR(eq1::burst_a2(var(in), cst(burst), cst(ramp)).v, eq1::burst_a2_rate(in, burst, ramp), 1e-13) << in;
}

TEST(Eq1, SlopesAndRatesAreTheExactDerivativesOfD) {
  const eq1::Parameters<double> m{0.12, 0.9, 0.7, 0.3, eq1::a1_coefficients_of_shape(0.3, 0.4), 0.03, -0.05};
  const eq1::Parameters<Dual> md = lift(m);
  const double burst = 1.5, ramp = 0.3;
  for (double X : {0.1, 0.31, 0.45, 0.7, 0.95})
    for (double t : {0.05, 0.2, 0.9, 1.4}) {
      const double a2 = eq1::burst_a2(t, burst, ramp), da2 = eq1::burst_a2_rate(t, burst, ramp);
      EXPECT_NEAR(eq1::a1_value(md.a1_coefficients, var(X)).v, eq1::a1_slope(m.a1_coefficients, X), 1e-13);
      EXPECT_NEAR(eq1::d0_value(md.bend_linear_L, md.bend_quadratic_L, md.X0_L, var(X)).v,
                  eq1::d0_slope(m.bend_linear_L, m.bend_quadratic_L, m.X0_L, X), 1e-13);
      const eq1::Terms<double> v = eq1::terms(m, X, t, a2);
      EXPECT_NEAR(eq1::terms(md, var(X), cst(t), cst(a2)).d.v, v.slope, 1e-13) << X << " " << t;
      // In time a2 moves too: differentiate through the burst envelope.
      const Dual a2_t = eq1::burst_a2(var(t), cst(burst), cst(ramp));
      const eq1::Rates<double> r = eq1::rates(m, X, t, a2, da2);
      EXPECT_NEAR(eq1::terms(md, cst(X), var(t), a2_t).d.v, r.d_t, 1e-12);
      EXPECT_NEAR(eq1::terms(md, cst(X), var(t), a2_t).slope.v, r.slope_t, 1e-12);
    }
}

TEST(Eq1, FitShapeMapsToTheCaseEnvelopeAndBack) {
  for (double X0 : {0.0, 0.3, 0.45})
    for (double alpha : {0.0, 0.4, 2.0}) {
      const auto c = eq1::a1_coefficients_of_shape(X0, alpha);
      for (double X = X0; X <= 1.0; X += 0.05)
        EXPECT_NEAR(eq1::a1_value(c, X), (X - X0) * (X - X0 + alpha) / ((1 - X0) * (1 - X0 + alpha)), 1e-14);
      EXPECT_NEAR(eq1::a1_shape_of(c, X0), alpha, 1e-14);
    }
  EXPECT_TRUE(std::isnan(eq1::a1_shape_of(AmplitudeEnvelope::carangiform().coefficients, 0.0)));
  EXPECT_NEAR(eq1::ramp_fraction_of(eq1::ramp_T_of_fraction(0.6, 1.5), 1.5), 0.6, 1e-15);
}

}  // namespace
