// Midlines in units of L, the rigid-head frame of the paper's Fig. 1, and whole-body kinematics
// (c.m. weighted by the width profile, heading, Savitzky–Golay velocity and acceleration).
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>

#include <Eigen/Dense>

#include "koi/angles.hpp"
#include "koi/fitting.hpp"

namespace koi::fit {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
bool finite(const Vec2& p) { return std::isfinite(p.x()) && std::isfinite(p.y()); }

double median(std::vector<double> v) {
  if (v.empty()) return kNaN;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

}  // namespace

Midlines normalize(const Recording& rec, double length_m_override) {
  const int n = rec.num_points();
  if (n < 3) throw FitError(rec.source + ": midlines need at least 3 points per frame (got " + std::to_string(n) + ")");
  // Each segment's length is the median over the frames where both ends are present: robust to
  // missing points and to the odd mis-digitized frame.
  std::vector<double> seg(n - 1);
  for (int i = 0; i + 1 < n; ++i) {
    std::vector<double> ls;
    for (const auto& f : rec.points)
      if (finite(f[i]) && finite(f[i + 1])) ls.push_back((f[i + 1] - f[i]).norm());
    if (ls.empty())
      throw FitError(rec.source + ": points " + std::to_string(i) + " and " + std::to_string(i + 1) +
                     " are never present in the same frame");
    seg[i] = median(ls);
  }
  Midlines m;
  double L = 0.0;
  for (double s : seg) L += s;
  if (!(L > 0)) throw FitError(rec.source + ": midlines have zero length");
  m.length_units = L;
  m.length_m = length_m_override > 0 ? length_m_override : (rec.metres_per_unit > 0 ? L * rec.metres_per_unit : 0.0);
  // Stations: trackers and renderers space points equally in arc length; chords of a bent
  // midline are shorter than its arcs (most near the tail), so when the chords are all within
  // 5 % of equal the stations are taken as exactly equal rather than from the chords.
  double mean = L / seg.size(), worst = 0.0;
  for (double s : seg) worst = std::max(worst, std::abs(s / mean - 1.0));
  m.X_L.push_back(0.0);
  for (std::size_t i = 0; i < seg.size(); ++i)
    m.X_L.push_back(worst < 0.05 ? static_cast<double>(i + 1) / seg.size() : m.X_L.back() + seg[i] / L);
  m.X_L.back() = 1.0;
  m.time_s = rec.time_s;
  for (const auto& f : rec.points) {
    std::vector<Vec2> p(n);
    bool all = true;
    for (int i = 0; i < n; ++i) {
      p[i] = finite(f[i]) ? Vec2(f[i] / L) : Vec2(kNaN, kNaN);
      all = all && finite(f[i]);
    }
    m.points_L.push_back(std::move(p));
    m.complete.push_back(all);
  }
  return m;
}

HeadFrame head_frame(const Midlines& m, double head_end_L) {
  HeadFrame hf;
  const std::size_t n = m.X_L.size();
  // At least two stations, whatever the spacing.
  std::size_t head_n = 0;
  while (head_n < n && m.X_L[head_n] <= head_end_L + 1e-9) ++head_n;
  head_n = std::max<std::size_t>(head_n, 2);
  for (const auto& f : m.points_L) {
    Eigen::Vector2d mean(0, 0);
    double meanX = 0.0;
    int k = 0;
    for (std::size_t i = 0; i < head_n; ++i)
      if (finite(f[i])) mean += f[i], meanX += m.X_L[i], ++k;
    std::vector<double> d(n, kNaN);
    if (k < 2) {
      hf.d_L.push_back(d);
      hf.snout_L.emplace_back(kNaN, kNaN);
      hf.heading_rad.push_back(kNaN);
      continue;
    }
    mean /= k;
    meanX /= k;
    // Least-squares line through the head points, oriented towards the snout.
    Eigen::Matrix2d C = Eigen::Matrix2d::Zero();
    Eigen::Vector2d dir_guess(0, 0);
    for (std::size_t i = 0; i < head_n; ++i)
      if (finite(f[i])) {
        Eigen::Vector2d q = f[i] - mean;
        C += q * q.transpose();
        dir_guess -= (m.X_L[i] - meanX) * q;
      }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(C);
    Eigen::Vector2d dir = es.eigenvectors().col(1);
    if (dir.dot(dir_guess) < 0) dir = -dir;
    Vec2 snout = mean + meanX * dir;
    Vec2 left(-dir.y(), dir.x());
    for (std::size_t i = 0; i < n; ++i)
      if (finite(f[i])) d[i] = -(f[i] - snout).dot(left);
    hf.d_L.push_back(d);
    hf.snout_L.push_back(snout);
    hf.heading_rad.push_back(std::atan2(dir.y(), dir.x()));
  }
  unwrap_angles(hf.heading_rad, 2 * std::numbers::pi);
  return hf;
}

std::vector<double> savitzky_golay(const std::vector<double>& t, const std::vector<double>& y, int window,
                                   int order, int derivative) {
  const int n = static_cast<int>(t.size());
  std::vector<int> idx;
  for (int i = 0; i < n; ++i)
    if (std::isfinite(y[i]) && std::isfinite(t[i])) idx.push_back(i);
  std::vector<double> out(n, kNaN);
  const int v = static_cast<int>(idx.size());
  window = std::max(window, order + 1);
  if (v < order + 1) return out;
  window = std::min(window, v);
  const int half = window / 2;
  double fact = 1.0;
  for (int k = 2; k <= derivative; ++k) fact *= k;
  for (int j = 0; j < v; ++j) {
    // Centred window of valid samples, shifted inwards at the ends (asymmetric SG there).
    int lo = std::clamp(j - half, 0, v - window);
    Eigen::MatrixXd A(window, order + 1);
    Eigen::VectorXd b(window);
    double t0 = t[idx[j]];
    double scale = std::max(std::abs(t[idx[lo + window - 1]] - t[idx[lo]]), 1e-12);
    for (int r = 0; r < window; ++r) {
      double u = (t[idx[lo + r]] - t0) / scale;
      double p = 1.0;
      for (int c = 0; c <= order; ++c) A(r, c) = p, p *= u;
      b(r) = y[idx[lo + r]];
    }
    Eigen::VectorXd coef = A.colPivHouseholderQr().solve(b);
    out[idx[j]] = derivative <= order ? coef(derivative) * fact / std::pow(scale, derivative) : 0.0;
  }
  return out;
}

WholeBody whole_body(const Midlines& m, const WholeBodyOptions& opt) {
  WholeBody wb;
  const std::size_t n = m.X_L.size(), frames = m.time_s.size();
  wb.time_s = m.time_s;
  // Mass per unit length ∝ 2 w(s) (2-D body), integrated along the polyline through the
  // stations with kSub midpoints per segment: trapezoid weights on ~20 stations put the c.m. of
  // a NACA body (w ∝ √s at the snout) 0.4 % L off the simulated body's (measured in the closed
  // loop), enough to offset every predicted trajectory by that much from its start.
  // w[i][k]: weight of sub-point k of segment i, at fraction (k + 1/2) / kSub along it.
  constexpr int kSub = 32;
  std::vector<std::array<double, kSub>> w(n > 0 ? n - 1 : 0);
  for (std::size_t i = 0; i + 1 < n; ++i)
    for (int k = 0; k < kSub; ++k) {
      const double ds = (m.X_L[i + 1] - m.X_L[i]) / kSub;
      w[i][k] = opt.shape.half_width_L(std::clamp(m.X_L[i] + (k + 0.5) * ds, 0.0, 1.0)) * ds;
    }
  HeadFrame hf = head_frame(m, opt.head_end_L);
  wb.heading_rad = hf.heading_rad;
  for (std::size_t f = 0; f < frames; ++f) {
    const auto& p = m.points_L[f];
    std::size_t have = 0;
    for (const auto& q : p) have += finite(q);
    // Missing stations are filled by linear interpolation along X; a frame missing an end
    // or more than a fifth of its points has no c.m.
    bool ok = have * 5 >= 4 * n && finite(p.front()) && finite(p.back());
    Vec2 cm(0, 0);
    double mass = 0.0;
    if (ok) {
      std::vector<Vec2> q(p);
      std::size_t prev = 0;
      for (std::size_t i = 0; i < n; ++i) {
        if (!finite(q[i])) {
          std::size_t next = i + 1;
          while (!finite(p[next])) ++next;
          double u = (m.X_L[i] - m.X_L[prev]) / (m.X_L[next] - m.X_L[prev]);
          q[i] = (1 - u) * p[prev] + u * p[next];
        } else {
          prev = i;
        }
      }
      for (std::size_t i = 0; i + 1 < n; ++i)
        for (int k = 0; k < kSub; ++k) {
          const double u = (k + 0.5) / kSub;
          cm += w[i][k] * ((1 - u) * q[i] + u * q[i + 1]);
          mass += w[i][k];
        }
    }
    wb.valid.push_back(ok && mass > 0);
    wb.cm_L.push_back(ok && mass > 0 ? Vec2(cm / mass) : Vec2(kNaN, kNaN));
  }
  // Window: an odd number of frames spanning about 20 ms, at least order + 2 frames.
  double dt = frames > 1 ? (m.time_s.back() - m.time_s.front()) / (frames - 1) : 1.0;
  int window = opt.sg_window > 0 ? opt.sg_window : static_cast<int>(std::lround(0.02 / dt));
  window = std::max(window, opt.sg_order + 2);
  if (window % 2 == 0) ++window;
  wb.sg_window = window;
  wb.sg_order = opt.sg_order;
  std::vector<double> x(frames), y(frames);
  for (std::size_t f = 0; f < frames; ++f) x[f] = wb.cm_L[f].x(), y[f] = wb.cm_L[f].y();
  auto vx = savitzky_golay(m.time_s, x, window, opt.sg_order, 1);
  auto vy = savitzky_golay(m.time_s, y, window, opt.sg_order, 1);
  auto ax = savitzky_golay(m.time_s, x, window, opt.sg_order, 2);
  auto ay = savitzky_golay(m.time_s, y, window, opt.sg_order, 2);
  for (std::size_t f = 0; f < frames; ++f) {
    wb.velocity_L_per_s.emplace_back(vx[f], vy[f]);
    wb.acceleration_L_per_s2.emplace_back(ax[f], ay[f]);
    wb.speed_L_per_s.push_back(std::hypot(vx[f], vy[f]));
  }
  int first = -1, last = -1;
  for (std::size_t f = 0; f < frames; ++f)
    if (m.complete[f] && std::isfinite(wb.heading_rad[f])) {
      if (first < 0) first = static_cast<int>(f);
      last = static_cast<int>(f);
    }
  if (first >= 0) wb.turning_deg = (wb.heading_rad[last] - wb.heading_rad[first]) * 180.0 / std::numbers::pi;
  int a = -1, b = -1;
  double prev_t = 0, prev_s = kNaN, dur = 0.0;
  for (std::size_t f = 0; f < frames; ++f) {
    if (!std::isfinite(wb.speed_L_per_s[f])) continue;
    if (a < 0) a = static_cast<int>(f);
    b = static_cast<int>(f);
    if (std::isfinite(prev_s)) {
      wb.distance_L += 0.5 * (prev_s + wb.speed_L_per_s[f]) * (m.time_s[f] - prev_t);
      dur += m.time_s[f] - prev_t;
    }
    prev_t = m.time_s[f];
    prev_s = wb.speed_L_per_s[f];
  }
  if (a >= 0) wb.net_displacement_L = (wb.cm_L[b] - wb.cm_L[a]).norm();
  wb.mean_speed_L_per_s = dur > 0 ? wb.distance_L / dur : 0.0;
  return wb;
}

}  // namespace koi::fit
