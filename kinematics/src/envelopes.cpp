// Eq. (1) and its envelopes for koi::UndulationModel: the formulas are koi/eq1.hpp's (shared with
// the fit); here the case's burst schedule. The paper defers a1, a2, d0 to its ref. [10]; the
// choices made here are documented in docs/kinematics.md.
#include <cmath>

#include "koi/eq1.hpp"
#include "koi/kinematics.hpp"

namespace koi {

AmplitudeEnvelope AmplitudeEnvelope::rising_from(double X0) {
  return AmplitudeEnvelope{eq1::a1_coefficients_of_shape(X0, 0.0)};
}
AmplitudeEnvelope AmplitudeEnvelope::carangiform() { return AmplitudeEnvelope{{0.02, -0.08, 0.16}}; }
AmplitudeEnvelope AmplitudeEnvelope::anguilliform() { return AmplitudeEnvelope{{0.03125, 1.0, 0.0}}; }

double AmplitudeEnvelope::value(double X) const { return eq1::a1_value(coefficients, X); }
double AmplitudeEnvelope::derivative(double X) const { return eq1::a1_slope(coefficients, X); }

// Position inside the current burst (units of T), or a negative value while coasting.
static double time_in_burst(const BurstEnvelope& e, double t_T) {
  double tau = t_T - e.onset_T;
  if (tau < 0) return -1;
  double cycle = e.cycle_T();
  double k = cycle > 0 ? std::floor(tau / cycle) : 0.0;
  if (e.cycles > 0 && k >= e.cycles) return -1;
  double in = tau - k * cycle;
  return in <= e.burst_T ? in : -1;
}

// A cruise's optional start-up is the rising ramp alone.
double BurstEnvelope::value(double t_T) const {
  if (kind == Kind::cruise) return startup_ramp_T > 0 ? eq1::smootherstep(t_T, startup_ramp_T) : 1.0;
  return eq1::burst_a2(time_in_burst(*this, t_T), burst_T, ramp_T);
}
double BurstEnvelope::derivative(double t_T) const {
  if (kind == Kind::cruise) return startup_ramp_T > 0 ? eq1::smootherstep_rate(t_T, startup_ramp_T) : 0.0;
  return eq1::burst_a2_rate(time_in_burst(*this, t_T), burst_T, ramp_T);
}

double BendBias::value(double X, double X0) const { return eq1::d0_value(linear_L, quadratic_L, X0, X); }
double BendBias::derivative(double X, double X0) const { return eq1::d0_slope(linear_L, quadratic_L, X0, X); }

namespace {
eq1::Parameters<double> eq1_parameters(const UndulationModel& k) {
  return {k.A_max_L, k.lambda_L, k.phi0_rad, k.X0_L, k.amplitude_envelope.coefficients, k.bend.linear_L, k.bend.quadratic_L};
}
}  // namespace

double UndulationModel::lateral_offset_L(double X, double t_T) const {
  return eq1::terms(eq1_parameters(*this), X, t_T, burst_envelope.value(t_T)).d;
}
double UndulationModel::slope(double X, double t_T) const {
  return eq1::terms(eq1_parameters(*this), X, t_T, burst_envelope.value(t_T)).slope;
}
double UndulationModel::lateral_velocity(double X, double t_T) const {
  return eq1::rates(eq1_parameters(*this), X, t_T, burst_envelope.value(t_T), burst_envelope.derivative(t_T)).d_t;
}
double UndulationModel::slope_rate(double X, double t_T) const {
  return eq1::rates(eq1_parameters(*this), X, t_T, burst_envelope.value(t_T), burst_envelope.derivative(t_T)).slope_t;
}

double BodyShape::half_width_L(double s) const {
  if (s <= 0.0 || s >= 1.0) return 0.0;
  if (kind == Kind::naca) {
    // NACA 4-digit symmetric thickness with the closed trailing edge (−0.1036 x⁴), so the
    // tail tip has zero width.
    return 5.0 * naca_thickness *
           (0.2969 * std::sqrt(s) - 0.1260 * s - 0.3516 * s * s + 0.2843 * s * s * s -
            0.1036 * s * s * s * s);
  }
  const auto& xs = table_s_L;
  const auto& ws = table_w_L;
  if (xs.empty()) return 0.0;
  if (s <= xs.front()) return ws.front();
  for (std::size_t i = 1; i < xs.size(); ++i)
    if (s <= xs[i]) {
      double f = (s - xs[i - 1]) / (xs[i] - xs[i - 1]);
      return ws[i - 1] + f * (ws[i] - ws[i - 1]);
    }
  return ws.back();
}

}  // namespace koi
