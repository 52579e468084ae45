// Bursts and coasts from tail activity: the tail's lateral speed in the rigid-head frame. A
// burst is a run of frames above a threshold; the short dips at each tail reversal are bridged,
// and the number of reversals inside a burst is its half-beat count.
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include <Eigen/Dense>
#include <cstdio>
#include <cstdlib>

#include "koi/fitting.hpp"

namespace koi::fit {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double interpolate(const std::vector<double>& t, const std::vector<double>& y, double at) {
  double best = kNaN, dist = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < t.size(); ++i)
    if (std::isfinite(y[i]) && std::abs(t[i] - at) < dist) dist = std::abs(t[i] - at), best = y[i];
  return best;
}

double percentile(std::vector<double> v, double q) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  if (v.empty()) return kNaN;
  std::size_t k = std::min(v.size() - 1, static_cast<std::size_t>(q * (v.size() - 1)));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

// Consecutive frames above the activity threshold with the tail moving one way.
struct Run { std::size_t a, b; double sign; };

// Tail signal: offset of the stations behind 0.85 L from the whole midline's axis (a line fit
// through every point), per frame (NaN where the frame shows too little). The head frame would do
// in principle, but its direction rests on a few head points, and their noise is amplified along
// the body onto the tail.
std::vector<double> tail_offsets(const Midlines& m) {
  const std::size_t frames = m.time_s.size(), n = m.X_L.size();
  std::vector<double> tail(frames, kNaN);
  for (std::size_t f = 0; f < frames; ++f) {
    const auto& p = m.points_L[f];
    Eigen::Vector2d mean(0, 0);
    int k = 0;
    for (const auto& q : p)
      if (std::isfinite(q.x())) mean += q, ++k;
    if (k < 3) continue;
    mean /= k;
    Eigen::Matrix2d C = Eigen::Matrix2d::Zero();
    Eigen::Vector2d front(0, 0), back(0, 0);
    int nf = 0, nb = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (!std::isfinite(p[i].x())) continue;
      Eigen::Vector2d q = p[i] - mean;
      C += q * q.transpose();
      if (m.X_L[i] < 0.5) front += q, ++nf; else back += q, ++nb;
    }
    if (nf == 0 || nb == 0) continue;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(C);
    Eigen::Vector2d dir = es.eigenvectors().col(1);
    if (dir.dot(front / nf - back / nb) < 0) dir = -dir;
    Eigen::Vector2d left(-dir.y(), dir.x());
    double sum = 0;
    int kt = 0;
    for (std::size_t i = 0; i < n; ++i)
      if (m.X_L[i] >= 0.85 && std::isfinite(p[i].x())) sum += -(p[i] - mean).dot(left), ++kt;
    if (kt > 0) tail[f] = sum / kt;
  }
  return tail;
}

// One group of bridged runs as a burst: its start and end, half beats and complete strokes;
// nothing when it is a blip (too short for a stroke, or too weak next to the strongest activity).
std::optional<Burst> burst_of(const std::vector<Run>& g, const std::vector<double>& tail, double baseline,
                              const std::vector<double>& activity, double threshold, double period,
                              const Midlines& m) {
  const std::size_t frames = m.time_s.size();
  Burst b;
  b.start_s = m.time_s[g.front().a];
  b.end_s = m.time_s[g.back().b];
  // Blips: too short for a stroke, or too weak next to the strongest activity.
  double top = 0.0;
  for (std::size_t f = g.front().a; f <= g.back().b; ++f) top = std::max(top, activity[f]);
  if (g.size() == 1 && (g.front().b - g.front().a < 2 || top < 2 * threshold)) return std::nullopt;
  if (std::isfinite(period) && b.end_s - b.start_s < 0.1 * period) return std::nullopt;
  // Half beats: tail reversals whose excursion is at least half the burst's largest, so that
  // the small overshoot as a ramped-down burst ends does not count as a beat.
  std::vector<double> extremes;
  for (std::size_t i = 0; i + 1 < g.size(); ++i)
    if (g[i].sign != g[i + 1].sign) {
      double e = 0.0;
      for (std::size_t f = g[i].b; f <= g[i + 1].a; ++f)
        if (std::isfinite(tail[f]) && std::abs(tail[f] - baseline) > std::abs(e)) e = tail[f] - baseline;
      extremes.push_back(e);
    }
  double largest = 0.0;
  for (double e : extremes) largest = std::max(largest, std::abs(e));
  int reversals = 0;
  for (double e : extremes) reversals += std::abs(e) >= 0.5 * largest;
  // A stroke out and back is one half beat (one tail extremum); each further reversal adds one.
  b.half_beats = std::max(1, reversals);
  // A stroke is seen whole when it starts and ends at a reversal or at rest inside the data.
  for (std::size_t i = 0; i < g.size(); ++i) {
    bool start = i > 0 ? g[i].sign != g[i - 1].sign : g[i].a >= 2;
    bool end = i + 1 < g.size() ? g[i].sign != g[i + 1].sign : g[i].b + 2 < frames;
    b.complete_strokes += start && end;
  }
  b.mode = std::string(b.half_beats >= 2 ? "MT" : "HT");
  return b;
}

// Time the tail was seen between two frames (a NaN activity: not seen).
struct Seen {
  const std::vector<double>& t;
  std::vector<double> unseen_s;  // time up to each frame spent in unseen frames
  Seen(const std::vector<double>& time_s, const std::vector<double>& activity) : t(time_s), unseen_s(time_s.size(), 0.0) {
    for (std::size_t f = 1; f < t.size(); ++f)
      unseen_s[f] = unseen_s[f - 1] + (std::isfinite(activity[f]) ? 0.0 : t[f] - t[f - 1]);
  }
  double between(std::size_t a, std::size_t b) const { return (t[b] - t[a]) - (unseen_s[b] - unseen_s[a]); }
  std::size_t frame_at(double time) const {
    return std::min<std::size_t>(std::lower_bound(t.begin(), t.end(), time) - t.begin(), t.size() - 1);
  }
  double between_times(double ta, double tb) const { return between(frame_at(ta), frame_at(tb)); }
};

// Runs joined across gaps (seen time) up to `bridge`, or up to `reversal` where the tail turns.
std::vector<std::vector<Run>> group_runs(const std::vector<Run>& runs, const Seen& seen, double bridge, double reversal) {
  std::vector<std::vector<Run>> groups;
  for (const auto& r : runs) {
    if (!groups.empty() &&
        seen.between(groups.back().back().b, r.a) <= (r.sign != groups.back().back().sign ? reversal : bridge))
      groups.back().push_back(r);
    else
      groups.push_back({r});
  }
  return groups;
}

// The bursts of the groups: blips dropped, each with its coast and speeds, and only those at
// least 40 % as strong as the strongest (noise makes weak blips).
std::vector<Burst> bursts_of_groups(const std::vector<std::vector<Run>>& groups, const std::vector<double>& tail,
                                    const Segmentation& seg, double period, const Midlines& m, const WholeBody& body) {
  const std::size_t frames = m.time_s.size();
  // Tail position at rest: the median over the frames outside every burst.
  std::vector<bool> in_burst(frames, false);
  for (const auto& g : groups)
    for (std::size_t f = g.front().a; f <= g.back().b; ++f) in_burst[f] = true;
  std::vector<double> rest;
  for (std::size_t f = 0; f < frames; ++f)
    if (!in_burst[f] && std::isfinite(tail[f])) rest.push_back(tail[f]);
  double baseline = rest.size() >= 3 ? percentile(rest, 0.5) : percentile(tail, 0.5);
  std::vector<Burst> bursts;
  for (const auto& g : groups)
    if (const auto b = burst_of(g, tail, baseline, seg.activity_L, seg.threshold_L, period, m)) bursts.push_back(*b);
  for (Burst& b : bursts) {
    b.speed_start_L_per_s = interpolate(body.time_s, body.speed_L_per_s, b.start_s);
    b.speed_end_L_per_s = interpolate(body.time_s, body.speed_L_per_s, b.end_s);
  }
  std::vector<double> peaks;
  for (const auto& b : bursts) {
    double top = 0.0;
    for (std::size_t f = 0; f < frames; ++f)
      if (m.time_s[f] >= b.start_s && m.time_s[f] <= b.end_s) top = std::max(top, seg.activity_L[f]);
    peaks.push_back(top);
  }
  double strongest = peaks.empty() ? 0.0 : *std::max_element(peaks.begin(), peaks.end());
  std::vector<Burst> kept;
  for (std::size_t i = 0; i < bursts.size(); ++i)
    if (peaks[i] >= 0.4 * strongest) kept.push_back(bursts[i]);
  for (std::size_t i = 0; i < kept.size(); ++i) {
    Burst& b = kept[i];
    double next = i + 1 < kept.size() ? kept[i + 1].start_s : m.time_s.back();
    b.coast_s = std::max(0.0, next - b.end_s);
    b.speed_coast_end_L_per_s = interpolate(body.time_s, body.speed_L_per_s, next);
  }
  return kept;
}

// Cruising: tail activity over (nearly) the whole recording with no coast longer than a stroke,
// both in the time the tail was seen.
bool is_cruise(const std::vector<Burst>& bursts, const Seen& seen, double stroke, const Midlines& m) {
  const double seen_span = seen.between(0, m.time_s.size() - 1);
  double active = 0, longest_coast = seen.between_times(m.time_s.front(), bursts.front().start_s);
  for (std::size_t i = 0; i < bursts.size(); ++i) {
    active += seen.between_times(bursts[i].start_s, bursts[i].end_s);
    const double next = i + 1 < bursts.size() ? bursts[i + 1].start_s : m.time_s.back();
    longest_coast = std::max(longest_coast, seen.between_times(bursts[i].end_s, next));
  }
  return active >= 0.8 * seen_span && longest_coast <= std::max(2 * stroke, 0.1 * seen_span);
}

}  // namespace

Segmentation segment(const Midlines& m, const HeadFrame& hf, const WholeBody& body) {
  Segmentation seg;
  const std::size_t frames = m.time_s.size();
  // The head frame is not used: see tail_offsets.
  (void)hf;
  const std::vector<double> tail = tail_offsets(m);
  // Smooth over about a quarter of the dominant tail period so that tracking noise on the tail
  // does not read as activity.
  double dt = frames > 1 ? (m.time_s.back() - m.time_s.front()) / (frames - 1) : 0.0;
  double span = frames > 1 ? m.time_s.back() - m.time_s.front() : 0.0;
  double period = frames >= 8 ? tail_beat_period(m.time_s, tail, 4 * dt, span) : 0.0;
  // Not floored at the whole-body window (20 ms): a larva's tail beats in 12-20 ms, and a
  // 20 ms smoother at 1000 fps erases the beats it is meant to count.
  int window = std::isfinite(period) && dt > 0 ? static_cast<int>(std::lround(0.25 * period / dt)) : 0;
  window = std::max(window, 5);
  if (!std::isfinite(period)) window = std::max(window, body.sg_window);
  if (window % 2 == 0) ++window;
  auto vel = savitzky_golay(m.time_s, tail, window, 2, 1);
  seg.activity_L.resize(frames);
  for (std::size_t f = 0; f < frames; ++f) seg.activity_L[f] = std::abs(vel[f]);
  double peak = percentile(seg.activity_L, 0.98);
  if (!(peak > 0)) {
    seg.mode = "none";
    return seg;
  }
  seg.threshold_L = 0.2 * peak;
  std::vector<Run> runs;
  for (std::size_t f = 0; f < frames; ++f) {
    bool on = seg.activity_L[f] > seg.threshold_L;
    if (!on) continue;
    double sg = vel[f] > 0 ? 1.0 : -1.0;
    if (!runs.empty() && runs.back().b + 1 == f && runs.back().sign == sg) {
      runs.back().b = f;
    } else {
      runs.push_back({f, f, sg});
    }
  }
  if (runs.empty()) {
    seg.mode = "none";
    return seg;
  }
  // Frames where the tail is not seen (a tracker that lost the caudal fin, an animal out of view)
  // are no evidence of a coast: gaps and coasts count only the time the tail was seen.
  Seen seen(m.time_s, seg.activity_L);
  std::vector<double> lengths;
  for (const auto& r : runs) lengths.push_back(m.time_s[r.b] - m.time_s[r.a]);
  const double stroke = percentile(lengths, 0.5);
  // Bridge the dip as the tail reverses: gaps shorter than half the median stroke (or 0.2 periods).
  const double bridge = std::max({0.5 * stroke, 2.5 * dt, std::isfinite(period) ? 0.2 * period : 0.0});
  auto bursts = [&](double reversal) {
    return bursts_of_groups(group_runs(runs, seen, bridge, reversal), tail, seg, period, m, body);
  };
  seg.bursts = bursts(bridge);
  if (seg.bursts.empty()) {
    seg.mode = "none";
    return seg;
  }
  if (is_cruise(seg.bursts, seen, stroke, m)) {
    seg.mode = "cruise";
    return seg;
  }
  // A cruise of uneven amplitude: between two strokes of a beat that goes on, the tail must cross
  // over, so no reversal rests for half a period, and a glide shorter than that cannot be told
  // from a weak beat. Bridged up to half a period, the flume zebrafish's beat (dips of 3 frames,
  // 0.06 s of its 0.18 s period at 50 fps) is one activity instead of 9 bursts. Only for the
  // choice of a cruise: the bursts of a burst-and-coast bout keep the tighter bridge (bridging
  // their ramp-down reversals too moved the noisy MT bouts' windows and their coverage).
  if (std::isfinite(period)) {
    std::vector<Burst> bridged = bursts(std::max(bridge, 0.5 * period));
    if (!bridged.empty() && is_cruise(bridged, seen, stroke, m)) {
      seg.bursts = std::move(bridged);
      seg.mode = "cruise";
      return seg;
    }
  }
  seg.mode = seg.bursts.front().mode;
  return seg;
}

}  // namespace koi::fit
