// Agreement between tracked and predicted whole-body motion.
#include <algorithm>
#include <cmath>
#include <string>

#include "koi/angles.hpp"
#include "koi/report.hpp"

namespace koi::report {

double wrap_deg(double a) {
  if (!std::isfinite(a)) return a;
  a = std::fmod(a, 360.0);
  if (a <= -180.0) a += 360.0;
  if (a > 180.0) a -= 360.0;
  return a;
}

std::vector<double> unwrap_deg(const std::vector<double>& a) {
  std::vector<double> out = a;
  unwrap_angles(out, 360.0);
  for (double& x : out)
    if (!std::isfinite(x)) x = kNaN;
  return out;
}

double noise_sigma(const std::vector<double>& y) {
  std::vector<double> v;
  for (double x : y)
    if (std::isfinite(x)) v.push_back(x);
  if (v.size() < 3) return kNaN;
  double s = 0;
  for (size_t i = 1; i + 1 < v.size(); ++i) {
    const double d = v[i + 1] - 2 * v[i] + v[i - 1];
    s += d * d;
  }
  return std::sqrt(s / (6.0 * double(v.size() - 2)));
}

double r_squared_identity(const std::vector<double>& x, const std::vector<double>& y) {
  std::vector<std::pair<double, double>> p;
  for (size_t i = 0; i < x.size() && i < y.size(); ++i)
    if (std::isfinite(x[i]) && std::isfinite(y[i])) p.emplace_back(x[i], y[i]);
  if (p.size() < 2) return kNaN;
  double mean = 0;
  for (const auto& [a, b] : p) mean += a;
  mean /= double(p.size());
  double ss_res = 0, ss_tot = 0;
  for (const auto& [a, b] : p) {
    ss_res += (b - a) * (b - a);
    ss_tot += (a - mean) * (a - mean);
  }
  if (!(ss_tot > 0)) return kNaN;
  return 1.0 - ss_res / ss_tot;
}

namespace {

// A column sampled at the finite times where it is finite, for linear interpolation.
struct Column {
  std::vector<double> t, v;
  Column() = default;
  Column(const std::vector<double>& time, const std::vector<double>& value) {
    for (size_t i = 0; i < time.size() && i < value.size(); ++i)
      if (std::isfinite(time[i]) && std::isfinite(value[i]) && (t.empty() || time[i] > t.back())) {
        t.push_back(time[i]);
        v.push_back(value[i]);
      }
  }
  bool usable() const { return t.size() >= 2; }
  double at(double tq) const {
    if (!usable() || tq < t.front() - 1e-9 || tq > t.back() + 1e-9) return kNaN;
    const auto it = std::upper_bound(t.begin(), t.end(), tq);
    const size_t j = std::clamp<size_t>(static_cast<size_t>(it - t.begin()), 1, t.size() - 1);
    const double f = (tq - t[j - 1]) / (t[j] - t[j - 1]);
    return v[j - 1] + std::clamp(f, 0.0, 1.0) * (v[j] - v[j - 1]);
  }
  int count_in(double lo, double hi) const {
    return static_cast<int>(std::count_if(t.begin(), t.end(), [&](double x) { return x >= lo && x <= hi; }));
  }
};

// Speed from positions by central differences where the file gives none.
std::vector<double> speed_of(const Track& k) {
  if (!k.speed_L_per_T.empty()) return k.speed_L_per_T;
  std::vector<double> s(k.t_T.size(), kNaN);
  for (size_t i = 0; i < k.t_T.size(); ++i) {
    const size_t a = i == 0 ? 0 : i - 1, b = std::min(i + 1, k.t_T.size() - 1);
    if (b > a) s[i] = std::hypot(k.x_L[b] - k.x_L[a], k.y_L[b] - k.y_L[a]) / (k.t_T[b] - k.t_T[a]);
  }
  return s;
}

Column turning_of(const Track& k) {
  if (!k.turning_deg.empty()) return Column(k.t_T, unwrap_deg(k.turning_deg));
  return Column(k.t_T, unwrap_deg(k.heading_deg));
}

double time_mean(const std::vector<double>& t, const std::vector<double>& v) {
  double area = 0, span = 0;
  for (size_t i = 1; i < t.size(); ++i) {
    if (!std::isfinite(v[i]) || !std::isfinite(v[i - 1])) continue;
    area += 0.5 * (v[i] + v[i - 1]) * (t[i] - t[i - 1]);
    span += t[i] - t[i - 1];
  }
  return span > 0 ? area / span : kNaN;
}

}  // namespace

TrajectoryMetrics compare_tracks(const Track& tracked, const Track& predicted) {
  const Column tx(tracked.t_T, tracked.x_L), ty(tracked.t_T, tracked.y_L);
  const Column px(predicted.t_T, predicted.x_L), py(predicted.t_T, predicted.y_L);
  if (!tx.usable() || !ty.usable()) throw ReportError("tracked c.m. track has fewer than two valid samples");
  if (!px.usable() || !py.usable()) throw ReportError("predicted c.m. track has fewer than two valid samples");
  TrajectoryMetrics m;
  const double lo = std::max({tx.t.front(), ty.t.front(), px.t.front(), py.t.front()});
  const double hi = std::min({tx.t.back(), ty.t.back(), px.t.back(), py.t.back()});
  if (!(hi > lo))
    throw ReportError("tracked and predicted tracks do not overlap in time (tracked " + std::to_string(tx.t.front()) +
                      ".." + std::to_string(tx.t.back()) + " T, predicted " + std::to_string(px.t.front()) + ".." +
                      std::to_string(px.t.back()) + " T)");
  const int n = std::max({tx.count_in(lo, hi), px.count_in(lo, hi), 2});
  std::vector<double> t(n);
  for (int k = 0; k < n; ++k) t[k] = lo + (hi - lo) * k / (n - 1);
  m.samples = n;
  m.window_start_T = lo;
  m.window_end_T = hi;

  std::vector<double> d2(n);
  double path = 0;
  for (int k = 0; k < n; ++k) {
    d2[k] = std::pow(px.at(t[k]) - tx.at(t[k]), 2) + std::pow(py.at(t[k]) - ty.at(t[k]), 2);
    if (k > 0) path += std::hypot(tx.at(t[k]) - tx.at(t[k - 1]), ty.at(t[k]) - ty.at(t[k - 1]));
  }
  m.rms_distance_L = std::sqrt(time_mean(t, d2));
  m.final_distance_L = std::sqrt(d2.back());
  m.path_length_L = path;
  m.rms_distance_per_path = path > 0 ? m.rms_distance_L / path : kNaN;

  const Column ts(tracked.t_T, speed_of(tracked)), ps(predicted.t_T, speed_of(predicted));
  if (ts.usable() && ps.usable()) {
    std::vector<double> a(n), b(n);
    for (int k = 0; k < n; ++k) a[k] = ts.at(t[k]), b[k] = ps.at(t[k]);
    m.mean_speed_tracked_L_per_T = time_mean(t, a);
    m.mean_speed_predicted_L_per_T = time_mean(t, b);
    if (m.mean_speed_tracked_L_per_T > 0)
      m.mean_speed_error_pct =
          100.0 * (m.mean_speed_predicted_L_per_T - m.mean_speed_tracked_L_per_T) / m.mean_speed_tracked_L_per_T;
  }
  const Column th(tracked.t_T, unwrap_deg(tracked.heading_deg)), ph(predicted.t_T, unwrap_deg(predicted.heading_deg));
  if (th.usable() && ph.usable()) m.final_heading_error_deg = wrap_deg(ph.at(hi) - th.at(hi));
  const Column tt = turning_of(tracked), pt = turning_of(predicted);
  if (tt.usable() && pt.usable()) {
    m.turning_tracked_deg = tt.at(hi) - tt.at(lo);
    m.turning_predicted_deg = pt.at(hi) - pt.at(lo);
    m.turning_error_deg = m.turning_predicted_deg - m.turning_tracked_deg;
  }
  return m;
}

}  // namespace koi::report
