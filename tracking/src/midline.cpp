// Midline of one blob. A crude centre line comes from geodesic distance inside the coarse blob
// (robust to C-shaped bends, where straight-line distances fail); it is then refined on the
// full-resolution contrast image: each point moves to the middle of the chord cut by its normal
// (the renderer and the paper's body both define the outline as r(s) ± w(s) n(s), so this is
// the same construction backwards), and each end follows the ridge out to the sub-pixel tip.
#include "midline.hpp"

#include <algorithm>
#include <array>
#include <climits>
#include <cmath>

namespace koi::tracking::detail {
namespace {

inline double bilinear_u8(const cv::Mat& m, double x, double y) {
  int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  x0 = std::min(x0, m.cols - 2), y0 = std::min(y0, m.rows - 2);
  double fx = x - x0, fy = y - y0;
  const uchar* r0 = m.ptr<uchar>(y0) + x0;
  const uchar* r1 = m.ptr<uchar>(y0 + 1) + x0;
  return (1 - fy) * ((1 - fx) * r0[0] + fx * r0[1]) + fy * ((1 - fx) * r1[0] + fx * r1[1]);
}

inline double bilinear_f32(const cv::Mat& m, double x, double y) {
  x = std::clamp(x, 0.0, m.cols - 1.0), y = std::clamp(y, 0.0, m.rows - 1.0);
  int x0 = std::min(static_cast<int>(x), std::max(m.cols - 2, 0));
  int y0 = std::min(static_cast<int>(y), std::max(m.rows - 2, 0));
  int x1 = std::min(x0 + 1, m.cols - 1), y1 = std::min(y0 + 1, m.rows - 1);
  double fx = x - x0, fy = y - y0;
  const float* r0 = m.ptr<float>(y0);
  const float* r1 = m.ptr<float>(y1);
  return (1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x1]) + fy * ((1 - fx) * r1[x0] + fx * r1[x1]);
}

cv::Point2d unit(cv::Point2d v) {
  double n = std::hypot(v.x, v.y);
  return n > 1e-12 ? v / n : cv::Point2d(1, 0);
}

// Geodesic (chamfer 3-4, units of 1/3 px) distances inside `mask` from `seed` with Dial's
// bucket queue; returns the farthest pixel index. `mask` has a zero border.
int geodesic(const cv::Mat& mask, int seed, std::vector<int>& dist) {
  const int W = mask.cols;
  dist.assign(static_cast<std::size_t>(mask.total()), INT_MAX);
  std::array<std::vector<int>, 5> buckets;
  const uchar* m = mask.ptr<uchar>(0);
  const std::array<int, 8> step = {1, -1, W, -W, W + 1, W - 1, -W + 1, -W - 1};
  const std::array<int, 8> cost = {3, 3, 3, 3, 4, 4, 4, 4};
  dist[seed] = 0;
  buckets[0].push_back(seed);
  long pending = 1;
  int far = seed;
  for (int d = 0; pending > 0; ++d) {
    auto& b = buckets[d % 5];
    while (!b.empty()) {
      int idx = b.back();
      b.pop_back();
      --pending;
      if (dist[idx] != d) continue;
      far = idx;
      for (int k = 0; k < 8; ++k) {
        int n = idx + step[k];
        int nd = d + cost[k];
        if (m[n] && nd < dist[n]) {
          dist[n] = nd;
          buckets[nd % 5].push_back(n);
          ++pending;
        }
      }
    }
  }
  return far;
}

// Centre line from level sets of the geodesic distance from one end: the centroid of each band
// lies near the middle of the body; full-resolution pixel coordinates, end A first.
std::vector<cv::Point2d> crude_centre_line(const cv::Mat& blob, cv::Point origin, int factor) {
  cv::Mat mask;
  cv::copyMakeBorder(blob, mask, 1, 1, 1, 1, cv::BORDER_CONSTANT, 0);
  int seed = -1;
  for (int i = 0; i < static_cast<int>(mask.total()); ++i)
    if (mask.data[i]) { seed = i; break; }
  if (seed < 0) return {};
  std::vector<int> dist;
  int a = geodesic(mask, seed, dist);
  int b = geodesic(mask, a, dist);
  int dmax = dist[b];
  if (dmax <= 0) return {};
  int bands = std::clamp(dmax / 3 / 2, 2, 60);  // ~2 coarse px per band
  std::vector<cv::Point2d> sum(bands, {0, 0});
  std::vector<int> count(bands, 0);
  const int W = mask.cols;
  for (int i = 0; i < static_cast<int>(mask.total()); ++i) {
    if (dist[i] == INT_MAX) continue;
    int k = std::min(bands - 1, static_cast<int>(static_cast<long>(dist[i]) * bands / (dmax + 1)));
    sum[k] += cv::Point2d(i % W, i / W);
    ++count[k];
  }
  auto full = [&](cv::Point2d p) {
    return cv::Point2d(origin.x + factor * (p.x - 1) + 0.5 * (factor - 1),
                       origin.y + factor * (p.y - 1) + 0.5 * (factor - 1));
  };
  std::vector<cv::Point2d> line;
  line.push_back(full(cv::Point2d(a % W, a / W)));
  for (int k = 0; k < bands; ++k)
    if (count[k] > 0) line.push_back(full(sum[k] / count[k]));
  line.push_back(full(cv::Point2d(b % W, b / W)));
  return line;
}

// Distance along `dir` from `c` to where the contrast falls below `level`, searched from t0;
// negative when the ray finds no edge within t_max (or starts outside the fish).
double edge_distance(const ContrastSampler& f, cv::Point2d c, cv::Point2d dir, double level, double t0,
                     double t_max) {
  auto at = [&](double t) {
    cv::Point2d p = c + dir * t;
    return f.inside(p.x, p.y) ? f(p.x, p.y) : -1.0;
  };
  double t = std::max(t0, 0.0);
  double v = at(t);
  if (v < level) {  // start was outside: walk inwards to the last inside sample
    while (t > 0.0) {
      double t_in = std::max(t - 1.0, 0.0);
      double v_in = at(t_in);
      if (v_in >= level) return t_in + (v_in - level) / std::max(v_in - v, 1e-9) * (t - t_in);
      t = t_in, v = v_in;
    }
    return -1.0;
  }
  while (t < t_max) {
    double t_out = t + 1.0;
    double v_out = at(t_out);
    if (v_out < level) {
      if (v_out < -0.5) return -2.0;  // left the image
      return t + (v - level) / std::max(v - v_out, 1e-9);
    }
    t = t_out, v = v_out;
  }
  return -1.0;
}

// The tip of a wide end is where the midline itself, continued with its curvature (a quadratic
// in arc length through the last refined points), meets the outline. A straight ray from a
// curved tail would meet a square fin end off-centre, at its most forward corner.
cv::Point2d extrapolate_tip(const ContrastSampler& f, const std::vector<cv::Point2d>& pts, double level,
                            double max_len, bool& left_image) {
  const int K = static_cast<int>(pts.size());  // pts[0] nearest the end
  std::vector<double> s(K, 0.0);
  for (int j = 1; j < K; ++j) s[j] = s[j - 1] - cv::norm(pts[j] - pts[j - 1]);
  cv::Mat A(K, 3, CV_64F), bx(K, 1, CV_64F), by(K, 1, CV_64F);
  for (int j = 0; j < K; ++j) {
    A.at<double>(j, 0) = 1, A.at<double>(j, 1) = s[j], A.at<double>(j, 2) = s[j] * s[j];
    bx.at<double>(j) = pts[j].x, by.at<double>(j) = pts[j].y;
  }
  cv::Mat cx, cy;
  cv::solve(A, bx, cx, cv::DECOMP_QR);
  cv::solve(A, by, cy, cv::DECOMP_QR);
  auto at = [&](double u) {
    return cv::Point2d(cx.at<double>(0) + u * (cx.at<double>(1) + u * cx.at<double>(2)),
                       cy.at<double>(0) + u * (cy.at<double>(1) + u * cy.at<double>(2)));
  };
  cv::Point2d prev = at(0.0);
  if (!f.inside(prev.x, prev.y)) return pts[0];
  double v_prev = f(prev.x, prev.y);
  for (double u = 0.5; u < max_len; u += 0.5) {
    cv::Point2d c = at(u);
    if (!f.inside(c.x, c.y)) {
      left_image = true;
      return prev;
    }
    double v = f(c.x, c.y);
    if (v < level) {
      double a = v_prev >= level ? (v_prev - level) / std::max(v_prev - v, 1e-9) : 0.0;
      return prev + (c - prev) * a;
    }
    prev = c, v_prev = v;
  }
  return prev;
}

// The tip of a wide end (square fin, round snout) is the middle of the end edge, not wherever a
// slightly tilted ray meets it: centre on a chord just inside the end, then cross the edge.
cv::Point2d centre_tip(const ContrastSampler& f, cv::Point2d p, cv::Point2d dir, double level, double half_width) {
  cv::Point2d n(-dir.y, dir.x);
  auto cross = [&](cv::Point2d from) {
    double t = edge_distance(f, from, dir, level, 0.0, 2.0 * half_width + 3.0);
    return t >= 0.0 ? from + dir * t : from;
  };
  cv::Point2d tip = cross(p);
  if (half_width < 2.0) return tip;
  for (int it = 0; it < 2; ++it) {
    cv::Point2d c = tip - dir * 1.5;
    if (!f.inside(c.x, c.y) || f(c.x, c.y) < level) break;
    double dp = edge_distance(f, c, n, level, 0.0, 2.0 * half_width + 3.0);
    double dm = edge_distance(f, c, -n, level, 0.0, 2.0 * half_width + 3.0);
    if (dp < 0.0 || dm < 0.0) break;
    tip = cross(c + n * (0.5 * (dp - dm)));
  }
  return tip;
}

// Walks from an inside point along the body towards an end, re-centring on each cross-section,
// and returns the sub-pixel tip where the contrast falls below the edge level.
cv::Point2d follow_to_tip(const ContrastSampler& f, cv::Point2d p, cv::Point2d dir, double level,
                          double half_width, double max_steps, bool& left_image) {
  for (int step = 0; step < max_steps; ++step) {
    cv::Point2d q = p + dir;
    if (!f.inside(q.x, q.y)) {
      left_image = true;
      return p;
    }
    cv::Point2d n(-dir.y, dir.x);
    if (f(q.x, q.y) < level) {
      // A thin tail may have bent sideways: look a little to either side before calling it a
      // tip. Not at a blunt end, where a sideways step stays inside and would walk around it.
      bool found = false;
      if (half_width < 2.5) {
        for (double side : {0.7, -0.7, 1.4, -1.4}) {
          cv::Point2d r = q + n * side;
          if (f.inside(r.x, r.y) && f(r.x, r.y) >= level) {
            q = r;
            found = true;
            break;
          }
        }
      }
      if (!found) return centre_tip(f, p, dir, level, half_width);
    }
    double lim = 2.0 * half_width + 3.0;
    double dp = edge_distance(f, q, n, level, 0.0, lim);
    double dm = edge_distance(f, q, -n, level, 0.0, lim);
    if (dp == -2.0 || dm == -2.0) left_image = true;
    if (dp >= 0.0 && dm >= 0.0) {
      // Only a thin tail is re-centred and allowed to turn. Across a wide end (blunt snout, a
      // cut caudal fin) chords near the end are cut short on one side, and following their
      // middle would walk into a corner or around the end; there the line goes straight.
      if (half_width < 3.0) {
        cv::Point2d moved = q + n * (0.5 * (dp - dm)) - p;
        if (moved.dot(dir) < 0.3) return p;  // no progress: the end is here
        q = p + moved;
        dir = unit(0.7 * dir + 0.3 * unit(moved));
      }
      half_width = 0.5 * (dp + dm);
    }
    p = q;
  }
  return p;
}

}  // namespace

RidgeResult follow_ridge(const ContrastSampler& f, const cv::Mat& marks, cv::Point2d start, cv::Point2d dir,
                         double level, double max_len) {
  // A fin fold fades into noise over a few pixels and a compression artefact can cut it for
  // one or two: that much is bridged; a mark (a drawn dot, 2-5 px) a little more.
  constexpr double kFadeGap = 2.0, kMarkGap = 6.0;
  constexpr double kStep = 1.0, kSearch = 1.5, kSide = 3.0;
  RidgeResult r;
  auto marked = [&](cv::Point2d q) {
    if (marks.empty()) return false;
    int x = cvRound(q.x), y = cvRound(q.y);
    return x >= 0 && y >= 0 && x < marks.cols && y < marks.rows && marks.at<uchar>(y, x) != 0;
  };
  cv::Point2d p = start, d = unit(dir);
  std::vector<cv::Point2d> gap;  // points stepped since the last ridge point
  double gap_faded = 0, gap_hidden = 0;
  for (double travelled = 0; travelled < max_len; travelled += kStep) {
    cv::Point2d q = p + d * kStep;
    if (!f.inside(q.x, q.y)) break;
    cv::Point2d n(-d.y, d.x);
    bool ridge = false;
    if (!marked(q)) {
      // Sub-pixel peak of the cross-section: the best of samples half a pixel apart, refined
      // by the parabola through it and its neighbours.
      std::array<double, 7> v{};
      int best = 0;
      for (int j = 0; j < 7; ++j) {
        cv::Point2d c = q + n * (-kSearch + 0.5 * j);
        v[j] = f.inside(c.x, c.y) ? f(c.x, c.y) : -1.0;
        if (v[j] > v[best]) best = j;
      }
      double u = -kSearch + 0.5 * best;
      if (best > 0 && best < 6) {
        double den = v[best - 1] - 2 * v[best] + v[best + 1];
        if (den < 0) u += 0.5 * std::clamp(0.5 * (v[best - 1] - v[best + 1]) / den, -0.5, 0.5);
      }
      cv::Point2d c = q + n * u;
      cv::Point2d s1 = c + n * kSide, s2 = c - n * kSide;
      double side = std::max(f.inside(s1.x, s1.y) ? f(s1.x, s1.y) : 0.0, f.inside(s2.x, s2.y) ? f(s2.x, s2.y) : 0.0);
      double peak = f(c.x, c.y);
      // A ridge, not the edge of something broad (a wall, a stimulus): what lies beside it is
      // at most half as dark.
      if (peak >= level && side <= 0.5 * peak && !marked(c)) {
        ridge = true;
        q = c;
      }
    }
    if (ridge) {
      for (const cv::Point2d& g : gap) r.points.push_back(g), r.half_width_px.push_back(0.5);
      r.hidden_px += gap_hidden;
      r.seen_px += gap_faded + cv::norm(q - p);  // a faded step between ridge points: noise
      gap.clear(), gap_faded = gap_hidden = 0;
      double peak = f(q.x, q.y);
      double hp = edge_distance(f, q, n, 0.5 * peak, 0.0, 3.0), hm = edge_distance(f, q, -n, 0.5 * peak, 0.0, 3.0);
      r.points.push_back(q);
      r.half_width_px.push_back(hp >= 0 && hm >= 0 ? 0.5 * (hp + hm) : 0.5);
      d = unit(0.6 * d + 0.4 * unit(q - p));
    } else {
      (marked(q) ? gap_hidden : gap_faded) += kStep;
      if (gap_faded > kFadeGap || gap_hidden + gap_faded > kMarkGap) break;
      gap.push_back(q);
    }
    p = q;
  }
  return r;
}

double ContrastSampler::operator()(double x, double y) const {
  double i = bilinear_u8(*gray, x, y);
  double bx = x, by = y;
  if (bg_factor != 1.0) {
    bx = (x - 0.5 * (bg_factor - 1.0)) / bg_factor;
    by = (y - 0.5 * (bg_factor - 1.0)) / bg_factor;
  }
  double b = bilinear_f32(*background, bx, by);
  return dark ? (b - i) / std::max(b, 1.0) : (i - b) / std::max(255.0 - b, 1.0);
}

double resample(const std::vector<cv::Point2d>& in, const std::vector<double>* values, int n,
                std::vector<cv::Point2d>& out, std::vector<double>* out_values) {
  if (in.size() < 2) {
    out.assign(n, in.empty() ? cv::Point2d(0, 0) : in.front());
    if (out_values) out_values->assign(n, 0.0);
    return 0.0;
  }
  std::vector<double> s(in.size(), 0.0);
  for (std::size_t i = 1; i < in.size(); ++i) s[i] = s[i - 1] + cv::norm(in[i] - in[i - 1]);
  double total = s.back();
  out.assign(n, in.front());
  if (out_values) out_values->assign(n, values ? values->front() : 0.0);
  std::size_t j = 0;
  for (int k = 0; k < n; ++k) {
    double target = n > 1 ? total * k / (n - 1) : 0.0;
    while (j + 2 < in.size() && s[j + 1] < target) ++j;
    double seg = s[j + 1] - s[j];
    double u = seg > 1e-12 ? std::clamp((target - s[j]) / seg, 0.0, 1.0) : 0.0;
    out[k] = in[j] + (in[j + 1] - in[j]) * u;
    if (out_values && values) (*out_values)[k] = (*values)[j] + ((*values)[j + 1] - (*values)[j]) * u;
  }
  return total;
}

double fish_contrast(const cv::Mat& blob, cv::Point origin, int factor, const ContrastSampler& contrast) {
  std::vector<cv::Point2d> line = crude_centre_line(blob, origin, factor), even;
  if (line.size() < 2) return 0.0;
  resample(line, nullptr, 21, even, nullptr);
  std::vector<double> v;
  for (int k = 3; k <= 13; ++k)
    if (contrast.inside(even[k].x, even[k].y)) v.push_back(contrast(even[k].x, even[k].y));
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

bool extract_midline(const cv::Mat& blob, cv::Point origin, int factor, const ContrastSampler& f,
                     double level, int n_points, MidlineResult& out, std::string& why) {
  std::vector<cv::Point2d> line = crude_centre_line(blob, origin, factor);
  if (line.size() < 3) {
    why = "blob too small for a midline";
    return false;
  }
  const int M = std::max(41, 2 * n_points - 1);
  std::vector<cv::Point2d> P;
  double length = resample(line, nullptr, M, P, nullptr);
  if (length < 3.0 * factor) {
    why = "blob too short for a midline";
    return false;
  }
  std::vector<double> w(M, 0.0);
  bool left_image = false;
  int valid = 0;
  const int kIterations = 3;
  for (int it = 0; it < kIterations; ++it) {
    double t_max = std::max(0.35 * length, 4.0 * factor);
    std::vector<cv::Point2d> Q = P;
    valid = 0;
    for (int i = 1; i < M - 1; ++i) {
      cv::Point2d t = unit(P[i + 1] - P[i - 1]);
      cv::Point2d n(-t.y, t.x);
      double start = it > 0 ? std::max(w[i] - 1.5, 0.0) : 0.0;
      double dp = edge_distance(f, P[i], n, level, start, t_max);
      double dm = edge_distance(f, P[i], -n, level, start, t_max);
      if (dp == -2.0 || dm == -2.0) left_image = true;
      if (dp >= 0.0 && dm >= 0.0) {
        Q[i] = P[i] + n * (0.5 * (dp - dm));
        w[i] = 0.5 * (dp + dm);
        ++valid;
      }
    }
    if (valid < M / 3) {
      why = left_image ? "fish touches the image edge" : "outline not found along the body";
      return false;
    }
    // Wide ends: the midline continued with its curvature. Thin ends (a tapering tail, a fin
    // lobe): follow the ridge, re-centring on each cross-section.
    double max_steps = 0.3 * length + 4.0 * factor;
    auto tip = [&](bool end_a) {
      std::vector<cv::Point2d> last;
      for (int j = 0; j < 5; ++j) last.push_back(end_a ? Q[1 + j] : Q[M - 2 - j]);
      double hw = std::max(end_a ? w[1] : w[M - 2], 1.0);
      if (hw >= 3.0 && it > 0) return extrapolate_tip(f, last, level, max_steps, left_image);
      return follow_to_tip(f, last[0], unit(last[0] - last[2]), level, hw, max_steps, left_image);
    };
    cv::Point2d tip_a = tip(true), tip_b = tip(false);
    std::vector<cv::Point2d> chain;
    std::vector<double> wc;
    chain.reserve(M);
    chain.push_back(tip_a);
    wc.push_back(0.0);
    for (int i = 1; i < M - 1; ++i) {
      chain.push_back(Q[i]);
      wc.push_back(w[i]);
    }
    chain.push_back(tip_b);
    wc.push_back(0.0);
    std::vector<double> w_new;
    length = resample(chain, &wc, M, P, &w_new);
    w = w_new;
  }
  out.length_px = resample(P, &w, n_points, out.points, &out.half_width_px);
  out.half_width_px.front() = 0.0;
  out.half_width_px.back() = 0.0;
  out.valid_fraction = static_cast<double>(valid) / (M - 2);
  out.touches_edge = left_image;
  return true;
}

}  // namespace koi::tracking::detail
