// Head versus tail over the whole clip. A single frame's shape can mislead (a bent tail looks
// wide, a fin hides the peduncle); the ends barely move between frames. A two-state Viterbi pass
// ("end A is the head" or not) with shape as the per-frame evidence, end-to-end continuity as
// the transition cost and motion towards the head as a weak prior gives one consistent labelling.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "koi/tracking.hpp"

namespace koi::tracking {
namespace {

// Weights, in units of the head-shape log-width ratio (typically 0.5 .. 1.5 for a fish).
constexpr double kShapeWeight = 1.0;
constexpr double kContinuityWeight = 5.0;  // per body length of end displacement
constexpr double kMotionWeight = 2.0;      // per body length moved towards the head

cv::Point2d end_point(const Observation& o, bool a_is_head, bool head, cv::Point2d offset) {
  bool front = a_is_head == head;
  return (front ? o.points.front() : o.points.back()) + offset;
}

cv::Point2d mean_point(const Observation& o, cv::Point2d offset) {
  cv::Point2d m(0, 0);
  for (const auto& p : o.points) m += p;
  return m / static_cast<double>(o.points.size()) + offset;
}

}  // namespace

std::vector<bool> choose_heads(const std::vector<Observation>& obs, const std::vector<cv::Point2d>& offsets_px) {
  const int n = static_cast<int>(obs.size());
  std::vector<bool> a_is_head(n, true);
  auto offset = [&](int i) { return i < static_cast<int>(offsets_px.size()) ? offsets_px[i] : cv::Point2d(0, 0); };
  // A frame whose length is far from the clip's median holds some other object (or part of
  // one); chained in, it would cut the continuity between its neighbours and let them flip.
  // Such frames are flagged later (track.cpp) with the same 30 % rule.
  std::vector<double> lengths;
  for (const auto& o : obs)
    if (o.ok() && o.length_px > 0) lengths.push_back(o.length_px);
  double median = 0;
  if (!lengths.empty()) {
    std::nth_element(lengths.begin(), lengths.begin() + lengths.size() / 2, lengths.end());
    median = lengths[lengths.size() / 2];
  }
  std::vector<int> good;
  for (int i = 0; i < n; ++i)
    if (!obs[i].points.empty() && obs[i].length_px > 0 &&
        (median <= 0 || std::abs(obs[i].length_px / median - 1.0) <= 0.3))
      good.push_back(i);
  if (good.empty()) return a_is_head;

  const double inf = std::numeric_limits<double>::infinity();
  const int m = static_cast<int>(good.size());
  std::vector<std::array<double, 2>> cost(m, {inf, inf});
  std::vector<std::array<int, 2>> from(m, {0, 0});
  auto unary = [&](int i, int state) {
    double h = obs[i].head_score;
    // Frames touching the edge have a cut-off body: trust their shape less.
    double w = obs[i].ok() ? 1.0 : 0.3;
    return -kShapeWeight * w * (state == 0 ? h : -h);
  };
  for (int st = 0; st < 2; ++st) cost[0][st] = unary(good[0], st);
  for (int j = 1; j < m; ++j) {
    int i = good[j], p = good[j - 1];
    double length = 0.5 * (obs[i].length_px + obs[p].length_px);
    // A gap of untracked frames weakens the continuity argument.
    double gap = 1.0 + (i - p - 1) / 10.0;
    cv::Point2d moved = mean_point(obs[i], offset(i)) - mean_point(obs[p], offset(p));
    for (int st = 0; st < 2; ++st) {
      bool a = st == 0;
      cv::Point2d head = end_point(obs[i], a, true, offset(i));
      cv::Point2d tail = end_point(obs[i], a, false, offset(i));
      cv::Point2d dir = head - tail;
      double dn = std::hypot(dir.x, dir.y);
      double towards_head = dn > 0 ? (moved.x * dir.x + moved.y * dir.y) / dn / length : 0.0;
      double here = unary(i, st) - kMotionWeight * towards_head;
      for (int sp = 0; sp < 2; ++sp) {
        bool ap = sp == 0;
        double jump = (cv::norm(head - end_point(obs[p], ap, true, offset(p))) +
                       cv::norm(tail - end_point(obs[p], ap, false, offset(p)))) / length;
        double c = cost[j - 1][sp] + kContinuityWeight * jump / gap + here;
        if (c < cost[j][st]) cost[j][st] = c, from[j][st] = sp;
      }
    }
  }
  int st = cost[m - 1][0] <= cost[m - 1][1] ? 0 : 1;
  for (int j = m - 1; j >= 0; --j) {
    a_is_head[good[j]] = st == 0;
    st = from[j][st];
  }
  return a_is_head;
}

}  // namespace koi::tracking
