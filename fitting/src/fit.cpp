// The Ceres fit of Eq. (1). Each frame's midline is modelled in the world as a rigid placement
// (x, y, heading: nuisance parameters, one block per frame) of the inextensible head-frame
// midline of Eq. (1). Fitting in the world rather than on head-frame offsets keeps the residuals
// independent per point: a head frame estimated from noisy head points would tilt the whole
// midline and correlate the residuals of a frame, which biases the standard errors.
#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <numbers>

#include <ceres/ceres.h>

#include "koi/fitting.hpp"
#include "costs.hpp"
#include "status.hpp"

namespace koi::fit {
namespace {
using namespace detail;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kTwoPi = 2 * std::numbers::pi;

struct Bounds { double lo[kNumParams], hi[kNumParams]; };

void apply_bounds(ceres::Problem& pb, double* p, const Bounds& b, const std::vector<int>& fixed) {
  for (int i = 0; i < kNumParams; ++i) {
    if (std::find(fixed.begin(), fixed.end(), i) != fixed.end()) continue;
    p[i] = std::clamp(p[i], b.lo[i], b.hi[i]);
    if (std::isfinite(b.lo[i])) pb.SetParameterLowerBound(p, i, b.lo[i]);
    if (std::isfinite(b.hi[i])) pb.SetParameterUpperBound(p, i, b.hi[i]);
  }
}

// Least-squares sinusoid amplitude at period T (with a constant), for the phase guesses.
std::complex<double> sinusoid(const std::vector<double>& t, const std::vector<double>& y, double T) {
  double w = kTwoPi / T;
  Eigen::MatrixXd A(t.size(), 3);
  Eigen::VectorXd b(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) A(i, 0) = 1, A(i, 1) = std::cos(w * t[i]), A(i, 2) = std::sin(w * t[i]), b(i) = y[i];
  Eigen::Vector3d c = A.colPivHouseholderQr().solve(b);
  // y ≈ R sin(w t + ψ) = R sin ψ cos + R cos ψ sin.
  return {c(2), c(1)};
}

// The recording in units of L, its whole-body kinematics, head frame and bouts: what both the
// fit and the count of bouts start from.
struct BoutData {
  Midlines m;
  BodyShape shape;
  WholeBody body;
  HeadFrame hf;
  Segmentation seg;
};

BoutData bout_data(const Recording& rec, const FitOptions& opt) {
  BoutData d;
  d.m = normalize(rec, opt.length_m);
  if (d.m.X_L.size() > 64) throw FitError(rec.source + ": more than 64 points per midline");
  WholeBodyOptions bopt = opt.body;
  if (bopt.recording_widths && !rec.half_width_units.empty() && bopt.shape.kind == BodyShape::Kind::naca) {
    bopt.shape.kind = BodyShape::Kind::table;
    bopt.shape.table_s_L = d.m.X_L;
    for (double w : rec.half_width_units) bopt.shape.table_w_L.push_back(w / d.m.length_units);
  }
  d.shape = bopt.shape;
  d.body = whole_body(d.m, bopt);
  const double head_end = std::min(opt.X0_L.value_or(opt.X0_guess_L), 0.25);
  d.hf = head_frame(d.m, std::max(head_end, 0.1));
  d.seg = segment(d.m, d.hf, d.body);
  return d;
}

}  // namespace

int count_bouts(const Recording& rec, const FitOptions& opt) {
  const BoutData d = bout_data(rec, opt);
  const bool cruise = opt.mode == "cruise" || (opt.mode == "auto" && d.seg.mode == "cruise");
  return cruise ? 1 : static_cast<int>(d.seg.bursts.size());
}

FitResult fit_recording(const Recording& rec, const FitOptions& opt) {
  FitResult res;
  res.source = rec.source;
  res.warnings = rec.warnings;
  res.format = rec.format;
  res.parts = rec.part_names;
  res.parts_source = rec.parts_source;
  res.track = rec.track;
  BoutData data = bout_data(rec, opt);
  const Midlines& m = data.m;
  const HeadFrame& hf = data.hf;
  res.length_m = m.length_m;
  res.length_units = m.length_units;
  res.shape = data.shape;
  res.body = std::move(data.body);
  res.segmentation = std::move(data.seg);
  const Segmentation& seg = res.segmentation;
  if (m.time_s.size() < 8) throw FitError(rec.source + ": too few frames to fit (" + std::to_string(m.time_s.size()) + ")");
  refuse_non_swimmer(rec.source, m, hf);
  if (seg.bursts.empty()) throw FitError(rec.source + ": no tail movement found: nothing to fit");

  const bool cruise = opt.mode == "cruise" || (opt.mode == "auto" && seg.mode == "cruise");
  double win_a = m.time_s.front(), win_b = m.time_s.back();
  const Burst* burst = nullptr;
  if (!cruise) {
    if (opt.bout < 0 || opt.bout >= static_cast<int>(seg.bursts.size()))
      throw FitError(rec.source + ": bout " + std::to_string(opt.bout) + " does not exist (" +
                     std::to_string(seg.bursts.size()) + " bursts found)");
    burst = &seg.bursts[opt.bout];
    if (opt.bout > 0) win_a = seg.bursts[opt.bout - 1].end_s + 0.5 * (burst->start_s - seg.bursts[opt.bout - 1].end_s);
    if (opt.bout + 1 < static_cast<int>(seg.bursts.size())) win_b = burst->end_s + 0.5 * burst->coast_s;
  }
  int strokes = 0;
  for (const auto& b : seg.bursts)
    if (cruise || &b == burst) strokes += b.complete_strokes;
  if (strokes < 1)
    throw FitError(rec.source + ": bout too short to fit: no complete tail stroke (less than half a beat)");
  res.mode = cruise ? "cruise" : burst->mode;
  res.window_start_s = win_a;
  res.window_end_s = win_b;

  // Frames of the window with their valid points.
  std::vector<FramePoints> frames;
  std::vector<Vec2> pose_xy;
  std::vector<double> pose_heading;
  for (std::size_t f = 0; f < m.time_s.size(); ++f) {
    if (m.time_s[f] < win_a - 1e-12 || m.time_s[f] > win_b + 1e-12 || !std::isfinite(hf.heading_rad[f])) continue;
    FramePoints fp;
    fp.t_s = m.time_s[f];
    for (std::size_t i = 0; i < m.X_L.size(); ++i)
      if (std::isfinite(m.points_L[f][i].x()) && std::isfinite(hf.d_L[f][i])) {
        fp.X.push_back(m.X_L[i]);
        fp.w.push_back(m.points_L[f][i]);
        fp.d.push_back(hf.d_L[f][i]);
        fp.station.push_back(static_cast<int>(i));
        fp.weight.push_back(1.0);
      }
    if (fp.X.size() < 3) continue;
    frames.push_back(std::move(fp));
    pose_xy.push_back(hf.snout_L[f]);
    pose_heading.push_back(hf.heading_rad[f]);
  }
  if (frames.size() < 8) throw FitError(rec.source + ": too few usable frames in the bout (" + std::to_string(frames.size()) + ")");

  // --- Initial guesses: T from the tail spectrum, λ and φ0 from the phase along the body.
  std::vector<double> tt, tail;
  double act_a = cruise ? win_a : burst->start_s, act_b = cruise ? win_b : burst->end_s;
  for (const auto& f : frames)
    if (f.t_s >= act_a && f.t_s <= act_b && f.X.back() > 0.9) tt.push_back(f.t_s), tail.push_back(f.d.back());
  double dt = (m.time_s.back() - m.time_s.front()) / (m.time_s.size() - 1);
  double span = std::max(act_b - act_a, 4 * dt);
  // A burst holds a few beats at most (shorter trial periods would find noise); a cruise may hold
  // dozens (the flume zebrafish: 27 beats in 5 s).
  const double shortest_T = cruise ? 4 * dt : std::max(4 * dt, span / 20);
  double T0 = tail.size() >= 8 ? tail_beat_period(tt, tail, shortest_T, 2 * span)
              : tail.size() >= 4 ? tail_spectrum_period(tt, tail, shortest_T, 2 * span) : span;
  if (!cruise) {
    // A burst of h half beats lasts about 0.75 h T (paper: MT 1.5 T with 2, HT 0.75 T with 1).
    double T_beats = span / (0.75 * burst->half_beats);
    if (!std::isfinite(T0) || burst->half_beats <= 1) T0 = T_beats;
  }
  if (!std::isfinite(T0)) T0 = span;
  double X0g = opt.X0_L.value_or(opt.X0_guess_L);

  auto phase_guess = [&](double T, double p[kNumParams]) {
    // Complex amplitude per station over the active frames.
    std::vector<double> xs, psi, wts;
    for (std::size_t i = 0; i < m.X_L.size(); ++i) {
      if (m.X_L[i] < X0g + 0.05) continue;
      std::vector<double> t, y;
      for (const auto& f : frames) {
        if (f.t_s < act_a || f.t_s > act_b) continue;
        auto it = std::find(f.X.begin(), f.X.end(), m.X_L[i]);
        if (it != f.X.end()) t.push_back(f.t_s - p[kOnset]), y.push_back(f.d[it - f.X.begin()]);
      }
      if (t.size() < 4) continue;
      auto z = sinusoid(t, y, T);
      xs.push_back(m.X_L[i]);
      psi.push_back(std::arg(z));
      wts.push_back(std::abs(z));
    }
    if (xs.size() < 2) return;
    for (std::size_t i = 1; i < psi.size(); ++i)
      psi[i] -= kTwoPi * std::round((psi[i] - psi[i - 1]) / kTwoPi);
    // Weighted line ψ = ψ0 − k X.
    double sw = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (std::size_t i = 0; i < xs.size(); ++i) {
      sw += wts[i], sx += wts[i] * xs[i], sy += wts[i] * psi[i];
      sxx += wts[i] * xs[i] * xs[i], sxy += wts[i] * xs[i] * psi[i];
    }
    double slope = (sw * sxy - sx * sy) / (sw * sxx - sx * sx);
    double icpt = (sy - slope * sx) / sw;
    // No phase to read (stations without motion): keep the neutral start.
    if (!std::isfinite(slope) || !std::isfinite(icpt)) return;
    double k = -slope;
    p[kLambda] = k > kTwoPi / 10 ? kTwoPi / k : 1.0;
    p[kPhi0] = icpt;
    double tail_amp = wts.back();
    double a2_mean = cruise ? 1.0 : 0.7;
    double a1_tail = 1.0;
    p[kA] = std::clamp(tail_amp / (a2_mean * a1_tail), 0.01, 0.4);
  };

  Bounds bounds;
  const double inf = std::numeric_limits<double>::infinity();
  double lo[kNumParams] = {0.0, 0.2, 4 * dt, -inf, 0.0, win_a - 4 * span, 0.2, 0.1, -2, -2, 0.0, 0.5};
  double hi[kNumParams] = {0.5, 10.0, 8 * (win_b - win_a + span), inf, 5.0, win_b, 20.0, 1.0, 2, 2, 0.8, 1.5};
  std::copy(lo, lo + kNumParams, bounds.lo);
  std::copy(hi, hi + kNumParams, bounds.hi);
  std::vector<int> fixed;
  if (opt.X0_L) fixed.push_back(kX0);
  if (!opt.fit_a1_shape) fixed.push_back(kAlpha);
  if (!opt.fit_bend) fixed.push_back(kB1), fixed.push_back(kB2);
  if (cruise) fixed.push_back(kOnset), fixed.push_back(kBurst), fixed.push_back(kRamp);
  std::sort(fixed.begin(), fixed.end());

  auto make_start = [&](double T, double lambda_scale, double phase_shift) {
    std::array<double, kNumParams> p{};
    p[kT] = T;
    p[kX0] = X0g;
    p[kAlpha] = 0.0;
    p[kScale] = 1.0;
    p[kOnset] = cruise ? win_a : burst->start_s - 0.15 * T;
    p[kBurst] = cruise ? 1.0 : std::max(0.5, (burst->end_s - burst->start_s) / T + 0.3);
    p[kRamp] = 0.6;
    p[kLambda] = 1.0;
    p[kA] = 0.1;
    phase_guess(T, p.data());
    p[kLambda] *= lambda_scale;
    p[kPhi0] += phase_shift;
    return p;
  };

  // --- Multi-start on the cheap head-frame problem (every k-th frame).
  std::vector<std::array<double, kNumParams>> starts;
  const double Ts[] = {1.0, 0.8, 1.25, 0.65, 1.5};
  const double lams[] = {1.0, 0.6, 1.6};
  for (double ts : Ts)
    for (double ls : lams)
      for (double ph : {0.0, std::numbers::pi})
        if (static_cast<int>(starts.size()) < std::max(1, opt.starts * 4)) starts.push_back(make_start(T0 * ts, ls, ph));
  const std::size_t stride = std::max<std::size_t>(1, frames.size() / 60);
  double best_cost = inf;
  std::array<double, kNumParams> best = starts.front();
  std::vector<std::pair<double, std::array<double, kNumParams>>> ranked;
  int tried = 0;
  // The head-frame offsets do not depend on the length scale.
  std::vector<int> free_red;
  for (int i = 0; i < kNumParams; ++i)
    if (i != kScale && std::find(fixed.begin(), fixed.end(), i) == fixed.end()) free_red.push_back(i);
  for (std::size_t si = 0; si < starts.size() && tried < std::max(1, opt.starts); ++si) {
    auto p = starts[si];
    // Only the free parameters are a parameter block (q); the held ones stay in p.
    std::vector<double> q;
    for (int i : free_red) q.push_back(p[i] = std::clamp(p[i], bounds.lo[i], bounds.hi[i]));
    ceres::Problem pb;
    for (std::size_t f = 0; f < frames.size(); f += stride)
      pb.AddResidualBlock(new HeadCostFunction(&frames[f], cruise, p.data(), free_red), nullptr, q.data());
    for (std::size_t j = 0; j < free_red.size(); ++j) {
      if (std::isfinite(bounds.lo[free_red[j]])) pb.SetParameterLowerBound(q.data(), static_cast<int>(j), bounds.lo[free_red[j]]);
      if (std::isfinite(bounds.hi[free_red[j]])) pb.SetParameterUpperBound(q.data(), static_cast<int>(j), bounds.hi[free_red[j]]);
    }
    ceres::Solver::Options so;
    so.max_num_iterations = 40;
    so.linear_solver_type = ceres::DENSE_QR;
    so.num_threads = 1;
    ceres::Solver::Summary sum;
    ceres::Solve(so, &pb, &sum);
    for (std::size_t j = 0; j < free_red.size(); ++j) p[free_red[j]] = q[j];
    ++tried;
    ranked.emplace_back(sum.final_cost, p);
    if (sum.final_cost < best_cost) best_cost = sum.final_cost, best = p, res.start_used = static_cast<int>(si);
  }

  // --- Joint world fit: global parameters + one rigid placement per frame.
  std::array<double, kNumParams> p = best;
  std::vector<std::array<double, 3>> poses(frames.size());
  for (std::size_t f = 0; f < frames.size(); ++f) poses[f] = {pose_xy[f].x(), pose_xy[f].y(), pose_heading[f]};
  int n_res = 0;
  for (const auto& f : frames) n_res += 2 * static_cast<int>(f.X.size());
  const int n_free = kNumParams - static_cast<int>(fixed.size()) + 3 * static_cast<int>(frames.size());
  if (n_res <= n_free) throw FitError(rec.source + ": not enough points for the parameters");

  auto solve = [&](Loss loss, double k, ceres::Problem& pb, ceres::Solver::Summary& sum) {
    for (std::size_t f = 0; f < frames.size(); ++f) {
      pb.AddResidualBlock(new WorldCostFunction(WorldCost{&frames[f], cruise, loss, k}), nullptr, p.data(), poses[f].data());
    }
    if (!fixed.empty()) pb.SetManifold(p.data(), new ceres::SubsetManifold(kNumParams, fixed));
    apply_bounds(pb, p.data(), bounds, fixed);
    ceres::Solver::Options so;
    so.max_num_iterations = opt.max_iterations;
    so.linear_solver_type = ceres::DENSE_SCHUR;
    so.num_threads = 1;
    so.function_tolerance = 1e-8;
    so.parameter_tolerance = 1e-8;
    auto* order = new ceres::ParameterBlockOrdering;
    for (auto& q : poses) order->AddElementToGroup(q.data(), 0);
    order->AddElementToGroup(p.data(), 1);
    so.linear_solver_ordering.reset(order);
    ceres::Solve(so, &pb, &sum);
  };

  ceres::Solver::Summary sum;
  auto pb = std::make_unique<ceres::Problem>();
  solve(Loss::none, 0.0, *pb, sum);
  res.iterations = static_cast<int>(sum.iterations.size());
  // A free parameter on its bound usually means a local minimum (e.g. a vanishing ramp): try the
  // runner-up start too and keep the lower cost.
  // A fitted parameter other than α (whose bound 0 is a shape) on its lower or upper bound.
  auto free_on_lower = [&](int i) {
    return std::find(fixed.begin(), fixed.end(), i) == fixed.end() && i != kAlpha &&
           std::abs(p[i] - bounds.lo[i]) < 1e-6 * (1 + std::abs(bounds.lo[i]));
  };
  auto free_on_upper = [&](int i) {
    return std::find(fixed.begin(), fixed.end(), i) == fixed.end() && i != kAlpha &&
           std::abs(p[i] - bounds.hi[i]) < 1e-6 * (1 + std::abs(bounds.hi[i]));
  };
  auto on_bound = [&] {
    for (int i = 0; i < kNumParams; ++i)
      if (free_on_lower(i) || free_on_upper(i)) return true;
    return false;
  };
  std::sort(ranked.begin(), ranked.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  // Noise seen in the data alone: second differences in time of each point (the body moves
  // smoothly from frame to frame, the noise does not). A fit whose residual is clearly above it
  // has stopped in a local minimum.
  double sigma_data = inf;
  {
    std::vector<double> e;
    for (std::size_t f = 1; f + 1 < frames.size(); ++f)
      if (frames[f - 1].X == frames[f].X && frames[f + 1].X == frames[f].X)
        for (std::size_t i = 0; i < frames[f].X.size(); ++i) {
          Vec2 d2 = frames[f + 1].w[i] - 2 * frames[f].w[i] + frames[f - 1].w[i];
          e.push_back(std::abs(d2.x()));
          e.push_back(std::abs(d2.y()));
        }
    if (e.size() > 20) {
      std::nth_element(e.begin(), e.begin() + e.size() / 2, e.end());
      sigma_data = e[e.size() / 2] / 0.6745 / std::sqrt(6.0);
    }
  }
  auto fit_sigma = [&](const ceres::Solver::Summary& s) { return std::sqrt(2.0 * s.final_cost / (n_res - n_free)); };
  auto suspicious = [&](const ceres::Solver::Summary& s) { return on_bound() || fit_sigma(s) > 1.15 * sigma_data + 1e-4; };
  for (std::size_t alt = 1; alt < std::min<std::size_t>(ranked.size(), 4) && suspicious(sum); ++alt) {
    auto saved_p = p;
    auto saved_poses = poses;
    ceres::Solver::Summary sum_b;
    auto pb_b = std::make_unique<ceres::Problem>();
    p = ranked[alt].second;
    for (std::size_t f = 0; f < frames.size(); ++f) poses[f] = {pose_xy[f].x(), pose_xy[f].y(), pose_heading[f]};
    solve(Loss::none, 0.0, *pb_b, sum_b);
    res.iterations += static_cast<int>(sum_b.iterations.size());
    if (sum_b.final_cost < sum.final_cost) {
      // Both problems point at the same parameter arrays; keep the better one's values.
      pb = std::move(pb_b);
      sum = sum_b;
      res.start_used = -static_cast<int>(alt);
    } else {
      p = saved_p;
      poses = saved_poses;
    }
  }
  // Noise scale from the median absolute residual (robust to outliers), per coordinate.
  auto residuals = [&](std::vector<double>& out, bool weighted) {
    out.clear();
    for (std::size_t f = 0; f < frames.size(); ++f) {
      double hx[64], hy[64];
      head_frame_points(p.data(), frames[f].X.data(), static_cast<int>(frames[f].X.size()), frames[f].t_s, cruise, hx, hy);
      double c = p[kScale] * std::cos(poses[f][2]), s = p[kScale] * std::sin(poses[f][2]);
      for (std::size_t i = 0; i < frames[f].X.size(); ++i) {
        const double wt = weighted ? frames[f].weight[i] : 1.0;
        out.push_back(wt * (poses[f][0] + c * hx[i] - s * hy[i] - frames[f].w[i].x()));
        out.push_back(wt * (poses[f][1] + s * hx[i] + c * hy[i] - frames[f].w[i].y()));
      }
    }
  };
  std::vector<double> r;
  // Noise differs along the body: a tracker's end points (a tail tip extrapolated through a fin,
  // a blurred snout) are less accurate than its interior ones, and an unweighted fit lets a few
  // biased end points pull A_max and λ (the closed loop's tracked MT tail tip overshot the true
  // one by 4 % of its excursion, which put A_max 1.6 % high; docs/fitting.md). When an end
  // station's RMS residual is more than 3× the median station's, each end station noisier than
  // the median gets the weight median / its RMS and the fit is redone: weighted least squares
  // with the ends' noise estimated from the residuals.
  if (opt.station_weights) {
    const std::size_t n_st = m.X_L.size();
    std::vector<double> weight(n_st, 1.0);
    // Iterated: the first, unweighted fit is itself pulled by the noisy ends, which hides part
    // of their misfit; up to three passes settle the weights.
    for (int pass = 0; pass < 3; ++pass) {
      residuals(r, false);
      std::vector<double> ss(n_st, 0.0), cnt(n_st, 0.0);
      std::size_t q = 0;
      for (const auto& f : frames)
        for (std::size_t i = 0; i < f.X.size(); ++i, q += 2)
          ss[f.station[i]] += r[q] * r[q] + r[q + 1] * r[q + 1], cnt[f.station[i]] += 1;
      std::vector<double> rms(n_st, kNaN), have;
      for (std::size_t i = 0; i < n_st; ++i)
        if (cnt[i] >= 4) rms[i] = std::sqrt(ss[i] / cnt[i]), have.push_back(rms[i]);
      if (have.size() < 5) break;
      std::nth_element(have.begin(), have.begin() + have.size() / 2, have.end());
      const double med = have[have.size() / 2];
      // Only the two ends, which the tracker extrapolates, are reweighted: a misfit spread over
      // the interior means the model has not found the data yet, and down-weighting it would
      // let the fit run away from the data (seen on noisy synthetic MT bouts).
      auto is_end = [&](std::size_t i) { return i == 0 || i + 1 == n_st; };
      bool uneven = false;
      for (std::size_t i = 0; i < n_st; ++i) uneven = uneven || (is_end(i) && std::isfinite(rms[i]) && rms[i] > 3.0 * med);
      if (!(med > 0) || (pass == 0 && !uneven)) break;
      double change = 0.0;
      for (std::size_t i = 0; i < n_st; ++i) {
        const double w = is_end(i) && std::isfinite(rms[i]) && rms[i] > med ? med / rms[i] : 1.0;
        change = std::max(change, std::abs(w - weight[i]));
        weight[i] = w;
      }
      if (change < 0.05) break;
      // Kept to fall back on: a reweighted fit that does not converge is not an improvement.
      const auto saved_p = p;
      const auto saved_poses = poses;
      const auto saved_sum = sum;
      auto saved_pb = std::move(pb);
      std::vector<std::vector<double>> saved_w;
      for (auto& f : frames) {
        saved_w.push_back(f.weight);
        for (std::size_t i = 0; i < f.X.size(); ++i) f.weight[i] = weight[f.station[i]];
      }
      pb = std::make_unique<ceres::Problem>();
      solve(Loss::none, 0.0, *pb, sum);
      res.iterations += static_cast<int>(sum.iterations.size());
      if (sum.termination_type != ceres::CONVERGENCE && sum.termination_type != ceres::USER_SUCCESS) {
        p = saved_p, poses = saved_poses, sum = saved_sum, pb = std::move(saved_pb);
        for (std::size_t f = 0; f < frames.size(); ++f) frames[f].weight = saved_w[f];
        // The weights in force are those of the kept fit.
        std::fill(weight.begin(), weight.end(), 1.0);
        for (const auto& f : frames)
          for (std::size_t i = 0; i < f.X.size(); ++i) weight[f.station[i]] = f.weight[i];
        res.warnings.push_back("station weights: the reweighted fit did not converge; kept the previous weights");
        break;
      }
    }
    for (std::size_t i = 0; i < n_st; ++i)
      if (weight[i] < 1.0) res.station_weights.push_back({m.X_L[i], weight[i]});
  }
  residuals(r, true);
  std::vector<double> absr(r.size());
  for (std::size_t i = 0; i < r.size(); ++i) absr[i] = std::abs(r[i]);
  std::nth_element(absr.begin(), absr.begin() + absr.size() / 2, absr.end());
  double sigma_mad = absr[absr.size() / 2] / 0.6745;
  // The robust pass only matters when some point lies beyond the loss scale.
  const double loss_k = std::max(opt.loss_scale_sigma * sigma_mad * std::sqrt(2.0), 5e-4);
  bool outliers = false;
  for (std::size_t i = 0; i + 1 < r.size(); i += 2) outliers = outliers || std::hypot(r[i], r[i + 1]) > loss_k;
  if (opt.loss != Loss::none && outliers) {
    pb = std::make_unique<ceres::Problem>();
    // The loss acts on the point's 2-D residual norm: scale for the norm of two coordinates.
    // Floor: below 0.05 % of L the data are effectively noise-free and a tiny scale would turn
    // the fit into an ill-conditioned L1 problem.
    solve(opt.loss, loss_k, *pb, sum);
    res.iterations += static_cast<int>(sum.iterations.size());
  }
  res.cost = sum.final_cost;
  res.converged = sum.termination_type == ceres::CONVERGENCE || sum.termination_type == ceres::USER_SUCCESS;
  if (!res.converged) res.message = "Ceres did not converge: " + sum.message;
  res.sigma_L = std::sqrt(2.0 * sum.final_cost / (n_res - n_free));

  // --- Standard errors and correlations from ceres::Covariance, scaled by the noise estimate.
  Eigen::Matrix<double, kNumParams, kNumParams, Eigen::RowMajor> cov;
  cov.setConstant(kNaN);
  {
    ceres::Covariance::Options co;
    // Dense SVD (Eigen): with SPARSE_QR (SuiteSparseQR on BLAS) the last digits of the
    // covariance changed between a batch and its rerun after a kill (the cause not pinned down;
    // one OpenMP thread did not help), so a resumed batch differed from an uninterrupted one
    // (tests/fitting/test_batch_crash.cpp); the Jacobian has a dozen
    // columns, so the dense factorization costs little. Its rank test is SuiteSparseQR's default
    // tolerance, singular values below 20 (m + n) eps of the largest (Ceres takes the squared
    // ratio), so that the bouts SPARSE_QR gave standard errors keep them.
    co.algorithm_type = ceres::DENSE_SVD;
    co.num_threads = 1;
    const double rank_tolerance = 20.0 * (n_res + kNumParams) * std::numeric_limits<double>::epsilon();
    co.min_reciprocal_condition_number = rank_tolerance * rank_tolerance;
    ceres::Covariance covariance(co);
    std::vector<std::pair<const double*, const double*>> blocks = {{p.data(), p.data()}};
    if (covariance.Compute(blocks, pb.get())) {
      covariance.GetCovarianceBlock(p.data(), p.data(), cov.data());
      cov *= res.sigma_L * res.sigma_L;
    } else {
      res.warnings.push_back("covariance not computable (parameters not identifiable from this bout)");
    }
  }

  // --- Results. Everything measured in units of the median chord length is rescaled to the
  // fitted L.
  const double scale = p[kScale];
  res.length_units = m.length_units * scale;
  res.length_m = opt.length_m > 0 ? opt.length_m : m.length_m * scale;
  res.sigma_L /= scale;
  for (auto& v : res.body.cm_L) v /= scale;
  for (auto& v : res.body.velocity_L_per_s) v /= scale;
  for (auto& v : res.body.acceleration_L_per_s2) v /= scale;
  for (auto& v : res.body.speed_L_per_s) v /= scale;
  res.body.distance_L /= scale;
  res.body.net_displacement_L /= scale;
  res.body.mean_speed_L_per_s /= scale;
  for (auto& b : res.segmentation.bursts) {
    b.speed_start_L_per_s /= scale;
    b.speed_end_L_per_s /= scale;
    b.speed_coast_end_L_per_s /= scale;
  }
  residuals(r, false);
  for (double& v : r) v /= scale;
  double ss = 0.0;
  std::size_t idx = 0;
  for (const auto& f : frames) {
    double fs = 0.0;
    for (std::size_t i = 0; i < f.X.size(); ++i, idx += 2) fs += r[idx] * r[idx] + r[idx + 1] * r[idx + 1];
    ss += fs;
    res.frame_time_s.push_back(f.t_s);
    res.frame_rms_L.push_back(std::sqrt(fs / f.X.size()));
  }
  res.frames = static_cast<int>(frames.size());
  res.points = n_res / 2;
  res.rms_residual_L = std::sqrt(ss / res.points);
  double phi = std::fmod(p[kPhi0], kTwoPi);
  if (phi < 0) phi += kTwoPi;
  p[kPhi0] = phi;
  std::vector<int> free_idx;
  for (int i = 0; i < kNumParams; ++i) {
    bool is_fixed = std::find(fixed.begin(), fixed.end(), i) != fixed.end();
    Parameter par{kParamNames[i], p[i], is_fixed ? 0.0 : std::sqrt(std::max(0.0, cov(i, i))), !is_fixed};
    if (!is_fixed && !std::isfinite(cov(i, i))) par.se = kNaN;
    if (cruise && (i == kOnset || i == kBurst || i == kRamp)) continue;
    if (!is_fixed) free_idx.push_back(i);
    res.parameters.push_back(par);
  }
  if (!cruise) {
    // ramp_T = f burst / 2, its se by the delta method.
    double f = p[kRamp], b = p[kBurst];
    double var = 0.25 * (b * b * cov(kRamp, kRamp) + f * f * cov(kBurst, kBurst) + 2 * f * b * cov(kRamp, kBurst));
    res.parameters.push_back({"ramp_T", eq1::ramp_T_of_fraction(f, b), std::isfinite(var) ? std::sqrt(std::max(0.0, var)) : kNaN, false});
  }
  res.correlation.resize(free_idx.size(), free_idx.size());
  for (std::size_t a = 0; a < free_idx.size(); ++a)
    for (std::size_t b = 0; b < free_idx.size(); ++b)
      res.correlation(a, b) = cov(free_idx[a], free_idx[b]) / std::sqrt(cov(free_idx[a], free_idx[a]) * cov(free_idx[b], free_idx[b]));

  UndulationModel& mod = res.model;
  mod.A_max_L = p[kA];
  mod.lambda_L = p[kLambda];
  mod.T_s = p[kT];
  mod.phi0_rad = p[kPhi0];
  mod.X0_L = p[kX0];
  mod.amplitude_envelope.coefficients = eq1::a1_coefficients_of_shape(p[kX0], p[kAlpha]);
  mod.bend.linear_L = p[kB1];
  mod.bend.quadratic_L = p[kB2];
  res.time_origin_s = p[kOnset];
  if (cruise) {
    mod.burst_envelope.kind = BurstEnvelope::Kind::cruise;
  } else {
    auto& e = mod.burst_envelope;
    e.kind = BurstEnvelope::Kind::burst_and_coast;
    e.onset_T = 0.0;
    e.burst_T = p[kBurst];
    e.ramp_T = eq1::ramp_T_of_fraction(p[kRamp], p[kBurst]);
    double next = opt.bout + 1 < static_cast<int>(seg.bursts.size()) ? seg.bursts[opt.bout + 1].start_s : win_b;
    e.coast_T = std::max(0.0, (next - p[kOnset]) / p[kT] - p[kBurst]);
    e.tail_beats = 0.5 * burst->half_beats;
    e.cycles = 0;
  }
  // A fish that holds station (a flow tank) swims against water the video does not show: its
  // ground speed is not its swimming speed.
  if (cruise && res.frames > 1) {
    const double net_speed = res.body.net_displacement_L / std::max(win_b - win_a, 1e-12);
    const double wave_speed = mod.lambda_L / mod.T_s;
    if (net_speed < 0.1 * wave_speed)
      res.warnings.push_back("the fish holds station (net speed " + std::to_string(net_speed) + " L/s against a body wave of " +
                             std::to_string(wave_speed) + " L/s): in a flow tank its speed through the water is the flow's, which "
                             "the video does not show; whole-body speeds here are over the ground");
  }
  // --- Status: the evidence against taking the numbers at face value.
  FitEvidence ev;
  // α = 0 (a1 rising from X0) and X0 = 0 (no rigid head: an eel, a larva) are shapes, not
  // the edge of what the data allow.
  for (int i = 0; i < kNumParams; ++i)
    if ((i != kX0 && free_on_lower(i)) || free_on_upper(i)) ev.at_bound.push_back(kParamNames[i]);
  ev.noise_L = std::isfinite(sigma_data) ? sigma_data / scale : kNaN;
  ev.fit_sigma_L = res.sigma_L;
  // The tail's own period over the active frames, from periods of 2.5 frames up to the span (a
  // longer one is no oscillation the data can show).
  ev.spectrum_T_s = tail.size() >= 8 ? tail_beat_period(tt, tail, 2.5 * dt, act_b - act_a) : kNaN;
  res.spectrum_T_s = ev.spectrum_T_s;
  ev.active_s = act_b - act_a;
  ev.half_beats = 0;
  for (const auto& b : seg.bursts)
    if (cruise || &b == burst) ev.half_beats += b.half_beats;
  assess_status(res, ev);
  return res;
}

FitResult fit_file(const std::string& path, const ReadOptions& read, const FitOptions& fit) {
  return fit_recording(read_recording(path, read), fit);
}

const Parameter* FitResult::find(const std::string& name) const {
  for (const auto& p : parameters)
    if (p.name == name) return &p;
  return nullptr;
}

}  // namespace koi::fit
