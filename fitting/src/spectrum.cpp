// The tail periodogram behind the fit's initial period and koi fit's checks: a least-squares
// sinusoid at each trial period (irregular samples and gaps allowed).
#include <cmath>
#include <utility>
#include <limits>
#include <numbers>
#include <vector>

#include <Eigen/Dense>

#include "koi/fitting.hpp"

namespace koi::fit {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kTwoPi = 2 * std::numbers::pi;

// Variance explained by the sinusoid beyond a constant: bounded even for periods much longer
// than the record, where the raw amplitude of a least-squares sinusoid blows up.
double residual_power(const std::vector<double>& t, const std::vector<double>& y, double T) {
  double w = kTwoPi / T, mean = 0.0;
  for (double v : y) mean += v;
  mean /= y.size();
  Eigen::MatrixXd A(t.size(), 3);
  Eigen::VectorXd b(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) A(i, 0) = 1, A(i, 1) = std::cos(w * t[i]), A(i, 2) = std::sin(w * t[i]), b(i) = y[i];
  Eigen::VectorXd c = A.colPivHouseholderQr().solve(b);
  double total = 0.0, rest = (A * c - b).squaredNorm();
  for (double v : y) total += (v - mean) * (v - mean);
  return total - rest;
}

// The period of the strongest sinusoid and the fraction of y's variance it explains.
std::pair<double, double> strongest_sinusoid(const std::vector<double>& t, const std::vector<double>& y, double min_T,
                                             double max_T) {
  std::vector<double> tt, yy;
  for (std::size_t i = 0; i < t.size(); ++i)
    if (std::isfinite(y[i])) tt.push_back(t[i]), yy.push_back(y[i]);
  if (tt.size() < 4) return {kNaN, 0.0};
  double best = kNaN, best_p = -1;
  // Log-spaced grid, then a golden refinement around the peak.
  const int steps = 400;
  for (int k = 0; k <= steps; ++k) {
    double T = min_T * std::pow(max_T / min_T, static_cast<double>(k) / steps);
    double pw = residual_power(tt, yy, T);
    if (pw > best_p) best_p = pw, best = T;
  }
  double a = best / std::pow(max_T / min_T, 1.0 / steps), b = best * std::pow(max_T / min_T, 1.0 / steps);
  for (int it = 0; it < 40; ++it) {
    double m1 = b - (b - a) * 0.618, m2 = a + (b - a) * 0.618;
    if (residual_power(tt, yy, m1) > residual_power(tt, yy, m2)) b = m2; else a = m1;
  }
  const double T = 0.5 * (a + b);
  double mean = 0.0, total = 0.0;
  for (double v : yy) mean += v;
  mean /= yy.size();
  for (double v : yy) total += (v - mean) * (v - mean);
  return {T, total > 0 ? residual_power(tt, yy, T) / total : 0.0};
}

}  // namespace

double tail_spectrum_period(const std::vector<double>& t, const std::vector<double>& y, double min_T, double max_T) {
  return strongest_sinusoid(t, y, min_T, max_T).first;
}

double tail_beat_period(const std::vector<double>& t, const std::vector<double>& y, double min_T, double max_T) {
  const double offset_T = tail_spectrum_period(t, y, min_T, max_T);
  // The periodogram of the offset's rate of change weights each frequency's power by f^2, so a
  // slow drift of posture or heading (a flume fish holding station: 2.3 s against its 0.18 s
  // beat) no longer outweighs the beat. Over a bout of one or two beats that tilt biases the
  // peak (an MT burst of 1.5 T reads 0.85 T), so it decides only when it finds a period less
  // than half the offset's: then the offset's peak is a drift, not the beat.
  // Differentiating also whitens nothing into a beat: noise amplified by it spreads over every
  // frequency, so the rate's peak counts only when one sinusoid carries a quarter of the rate's
  // variance (the flume fish's beat: 0.5; 1 % L noise on an HT bout: below 0.1).
  const auto [rate_T, share] = strongest_sinusoid(t, savitzky_golay(t, y, 5, 2, 1), min_T, max_T);
  return std::isfinite(rate_T) && std::isfinite(offset_T) && rate_T < 0.25 * offset_T && share >= 0.25 ? rate_T : offset_T;
}

}  // namespace koi::fit
