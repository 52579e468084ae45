// The Ceres fit of Eq. (1). Each frame's midline is modelled in the world as a rigid placement
// (x, y, heading: nuisance parameters, one block per frame) of the inextensible head-frame
// midline of Eq. (1). Fitting in the world rather than on head-frame offsets keeps the residuals
// independent per point: a head frame estimated from noisy head points would tilt the whole
// midline and correlate the residuals of a frame, which biases the standard errors.
//
// fit_recording runs the phases of fit_phases.hpp from the top: the bout and its frames, the
// starting values from the tail's spectrum, the Ceres solves (fit_solve.cpp), then the result in
// the fitted body length, the case it describes and its status.
#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <numbers>

#include "fit_phases.hpp"
#include "status.hpp"

namespace koi::fit {
namespace {
using namespace detail;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kTwoPi = 2 * std::numbers::pi;
using Covariance = Eigen::Matrix<double, kNumParams, kNumParams, Eigen::RowMajor>;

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

// A flume: every position relative to the water, which moves by flow · (t - t0). Each frame's
// placement is free in the fit, so Eq. (1)'s parameters do not change; what changes is every
// whole-body velocity, speed and distance, and the burst speeds, now through the water.
void subtract_flow(const Recording& rec, const Vec2& flow_m_s, Midlines& m) {
  check_flow_velocity(flow_m_s, rec.source + ": --flow-velocity");
  if (!(m.length_m > 0))
    throw FitError(rec.source + ": --flow-velocity needs the body length in metres: give --px-per-m or --length-m");
  const Vec2 flow_L_per_s = flow_m_s / m.length_m;
  for (std::size_t f = 0; f < m.points_L.size(); ++f) {
    const Vec2 shift = -flow_L_per_s * (m.time_s[f] - m.time_s.front());
    for (auto& p : m.points_L[f]) p += shift;
  }
}

BoutData bout_data(const Recording& rec, const FitOptions& opt) {
  BoutData d;
  d.m = normalize(rec, opt.length_m);
  if (d.m.X_L.size() > 64) throw FitError(rec.source + ": more than 64 points per midline");
  if (opt.flow_velocity_m_s) subtract_flow(rec, *opt.flow_velocity_m_s, d.m);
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

// What the result says about its input whatever happens next.
void describe_recording(const Recording& rec, const BoutData& data, FitResult& res) {
  res.source = rec.source;
  res.warnings = rec.warnings;
  res.format = rec.format;
  res.parts = rec.part_names;
  res.parts_source = rec.parts_source;
  res.track = rec.track;
  res.length_m = data.m.length_m;
  res.length_units = data.m.length_units;
  res.shape = data.shape;
}

// A cruise in a flow tank: ask for the flow when the fish holds station over the ground, and
// question the one given when the fish still holds station, or swims tail first, through the water.
void flow_warnings(const Bout& b, const FitOptions& opt, FitResult& res) {
  const WholeBody& w = res.body;
  const double duration = b.win_b - b.win_a;
  res.holds_station = holds_station(w.net_displacement_L, duration, res.model.lambda_L / res.model.T_s);
  char line[400];
  const double net_speed = w.net_displacement_L / std::max(duration, 1e-12);
  if (res.holds_station) {
    std::snprintf(line, sizeof line,
                  "the fish holds station (net speed %.3g L/s against a body wave of %.3g L/s): %s",
                  net_speed, res.model.lambda_L / res.model.T_s,
                  opt.flow_velocity_m_s
                      ? "through the water too, with the flow velocity given: check its size and units (m/s)"
                      : "in a flow tank its speed through the water is the flow's, which the video does not show; "
                        "give the water's velocity with --flow-velocity VX VY (m/s, image axes: x right, y down); "
                        "whole-body speeds here are over the ground");
    res.warnings.push_back(line);
  }
  if (!opt.flow_velocity_m_s || res.holds_station) return;
  // Through the water a swimmer moves head first: the net displacement against the mean heading.
  int a = -1, z = -1;
  Vec2 heading(0, 0);
  for (std::size_t f = 0; f < w.time_s.size(); ++f) {
    if (!w.valid[f] || !std::isfinite(w.heading_rad[f]) || w.time_s[f] < b.win_a || w.time_s[f] > b.win_b) continue;
    if (a < 0) a = static_cast<int>(f);
    z = static_cast<int>(f);
    heading += Vec2(std::cos(w.heading_rad[f]), std::sin(w.heading_rad[f]));
  }
  if (a >= 0 && (w.cm_L[z] - w.cm_L[a]).dot(heading) < 0)
    res.warnings.push_back("through the water the fish moves tail first: is the sign of --flow-velocity right? "
                           "(VX VY is where the water goes, image axes: x right, y down)");
}

// A coast the tail was mostly not seen in (a tracker that lost the caudal fin) may be strokes
// out of view: the segmentation cannot tell such a recording from burst-and-coast swimming.
void warn_unseen_coasts(const Midlines& m, const Segmentation& seg, FitResult& res) {
  for (std::size_t i = 0; i < seg.bursts.size(); ++i) {
    const double from = seg.bursts[i].end_s, to = from + seg.bursts[i].coast_s;
    double unseen = 0.0;
    for (std::size_t f = 1; f < m.time_s.size(); ++f)
      if (m.time_s[f] > from && m.time_s[f] <= to && !std::isfinite(seg.activity_L[f])) unseen += m.time_s[f] - m.time_s[f - 1];
    if (unseen > 0.0 && unseen > 0.5 * seg.bursts[i].coast_s) {
      char line[400];
      std::snprintf(line, sizeof line,
                    "the tail is not seen for %.3g s of the %.3g s coast after the burst ending at %.3g s: strokes out "
                    "of view cannot be told from a coast here; if the fish swam steadily, fit with --mode cruise",
                    unseen, seg.bursts[i].coast_s, from);
      res.warnings.push_back(line);
    }
  }
}

// The frames the fit sees: the chosen burst's, from half-way through the coast before it to
// half-way through the coast after it (the whole record when cruising), each with its valid
// points and its placement as the data's head frame shows it. Refuses what cannot be fitted: too
// few frames, a recording that is not a swimmer, no tail movement, less than half a beat.
Bout prepare_bout(const Recording& rec, const FitOptions& opt, const Midlines& m, const HeadFrame& hf,
                  FitResult& res) {
  const Segmentation& seg = res.segmentation;
  if (m.time_s.size() < 8) throw FitError(rec.source + ": too few frames to fit (" + std::to_string(m.time_s.size()) + ")");
  refuse_non_swimmer(rec.source, m, hf);
  if (seg.bursts.empty()) throw FitError(rec.source + ": no tail movement found: nothing to fit");

  Bout b;
  b.source = rec.source;
  b.cruise = opt.mode == "cruise" || (opt.mode == "auto" && seg.mode == "cruise");
  b.win_a = m.time_s.front(), b.win_b = m.time_s.back();
  if (!b.cruise) {
    if (opt.bout < 0 || opt.bout >= static_cast<int>(seg.bursts.size()))
      throw FitError(rec.source + ": bout " + std::to_string(opt.bout) + " does not exist (" +
                     std::to_string(seg.bursts.size()) + " bursts found)");
    b.burst = &seg.bursts[opt.bout];
    if (opt.bout > 0) b.win_a = seg.bursts[opt.bout - 1].end_s + 0.5 * (b.burst->start_s - seg.bursts[opt.bout - 1].end_s);
    if (opt.bout + 1 < static_cast<int>(seg.bursts.size())) b.win_b = b.burst->end_s + 0.5 * b.burst->coast_s;
  }
  int strokes = 0;
  for (const auto& burst : seg.bursts)
    if (b.cruise || &burst == b.burst) strokes += burst.complete_strokes;
  if (strokes < 1)
    throw FitError(rec.source + ": bout too short to fit: no complete tail stroke (less than half a beat)");
  res.mode = b.cruise ? "cruise" : b.burst->mode;
  if (!b.cruise) warn_unseen_coasts(m, seg, res);
  res.window_start_s = b.win_a;
  res.window_end_s = b.win_b;

  for (std::size_t f = 0; f < m.time_s.size(); ++f) {
    if (m.time_s[f] < b.win_a - 1e-12 || m.time_s[f] > b.win_b + 1e-12 || !std::isfinite(hf.heading_rad[f])) continue;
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
    b.frames.push_back(std::move(fp));
    b.pose_xy.push_back(hf.snout_L[f]);
    b.pose_heading.push_back(hf.heading_rad[f]);
  }
  if (b.frames.size() < 8) throw FitError(rec.source + ": too few usable frames in the bout (" + std::to_string(b.frames.size()) + ")");
  for (const auto& f : b.frames) b.n_res += 2 * static_cast<int>(f.X.size());

  b.act_a = b.cruise ? b.win_a : b.burst->start_s, b.act_b = b.cruise ? b.win_b : b.burst->end_s;
  for (const auto& f : b.frames)
    if (f.t_s >= b.act_a && f.t_s <= b.act_b && f.X.back() > 0.9) b.tail_t.push_back(f.t_s), b.tail_d.push_back(f.d.back());
  b.dt = (m.time_s.back() - m.time_s.front()) / (m.time_s.size() - 1);
  b.span = std::max(b.act_b - b.act_a, 4 * b.dt);
  return b;
}

// The bounds of every parameter and those held (by the options, or because a cruise has no
// burst). Refuses a bout with fewer points than free parameters.
Setup setup_parameters(const Bout& b, const FitOptions& opt) {
  Setup s;
  const double inf = std::numeric_limits<double>::infinity();
  const double lo[kNumParams] = {0.0, 0.2, 4 * b.dt, -inf, 0.0, b.win_a - 4 * b.span, 0.2, 0.1, -2, -2, 0.0, 0.5};
  const double hi[kNumParams] = {0.5, 10.0, 8 * (b.win_b - b.win_a + b.span), inf, 5.0, b.win_b, 20.0, 1.0, 2, 2, 0.8, 1.5};
  std::copy(lo, lo + kNumParams, s.lo);
  std::copy(hi, hi + kNumParams, s.hi);
  if (opt.X0_L) s.fixed.push_back(kX0);
  if (!opt.fit_a1_shape) s.fixed.push_back(kAlpha);
  if (!opt.fit_bend) s.fixed.push_back(kB1), s.fixed.push_back(kB2);
  if (b.cruise) s.fixed.push_back(kOnset), s.fixed.push_back(kBurst), s.fixed.push_back(kRamp);
  std::sort(s.fixed.begin(), s.fixed.end());
  s.n_free = kNumParams - static_cast<int>(s.fixed.size()) + 3 * static_cast<int>(b.frames.size());
  if (b.n_res <= s.n_free) throw FitError(b.source + ": not enough points for the parameters");
  return s;
}

// The period's first guess: the tail's own period over the active frames; for a burst of one
// half beat (HT), or when the spectrum shows none, the burst's length.
double initial_period(const Bout& b) {
  // A burst holds a few beats at most (shorter trial periods would find noise); a cruise may hold
  // dozens (the flume zebrafish: 27 beats in 5 s).
  const double shortest_T = b.cruise ? 4 * b.dt : std::max(4 * b.dt, b.span / 20);
  double T0 = b.tail_d.size() >= 8 ? tail_beat_period(b.tail_t, b.tail_d, shortest_T, 2 * b.span)
              : b.tail_d.size() >= 4 ? tail_spectrum_period(b.tail_t, b.tail_d, shortest_T, 2 * b.span) : b.span;
  if (!b.cruise) {
    // A burst of h half beats lasts about 0.75 h T (paper: MT 1.5 T with 2, HT 0.75 T with 1).
    double T_beats = b.span / (0.75 * b.burst->half_beats);
    if (!std::isfinite(T0) || b.burst->half_beats <= 1) T0 = T_beats;
  }
  if (!std::isfinite(T0)) T0 = b.span;
  return T0;
}

// λ, φ0 and A at period T from the phase of each station's sinusoid along the body (a travelling
// wave's phase falls linearly with X) and the tail's amplitude; p is left as it is where the
// stations show no phase.
void phase_guess(const Bout& b, const Midlines& m, double X0g, double T, double p[kNumParams]) {
  // Complex amplitude per station over the active frames.
  std::vector<double> xs, psi, wts;
  for (std::size_t i = 0; i < m.X_L.size(); ++i) {
    if (m.X_L[i] < X0g + 0.05) continue;
    std::vector<double> t, y;
    for (const auto& f : b.frames) {
      if (f.t_s < b.act_a || f.t_s > b.act_b) continue;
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
  double a2_mean = b.cruise ? 1.0 : 0.7;
  double a1_tail = 1.0;
  p[kA] = std::clamp(tail_amp / (a2_mean * a1_tail), 0.01, 0.4);
}

// The multi-start's candidates: periods around the spectrum's, wavelengths around the phase
// guess and both signs of the wave (4 × --starts of them, the first --starts tried).
std::vector<Params> initial_guesses(const Bout& b, const Midlines& m, const FitOptions& opt) {
  const double T0 = initial_period(b);
  const double X0g = opt.X0_L.value_or(opt.X0_guess_L);
  auto make_start = [&](double T, double lambda_scale, double phase_shift) {
    Params p{};
    p[kT] = T;
    p[kX0] = X0g;
    p[kAlpha] = 0.0;
    p[kScale] = 1.0;
    p[kOnset] = b.cruise ? b.win_a : b.burst->start_s - 0.15 * T;
    p[kBurst] = b.cruise ? 1.0 : std::max(0.5, (b.burst->end_s - b.burst->start_s) / T + 0.3);
    p[kRamp] = 0.6;
    p[kLambda] = 1.0;
    p[kA] = 0.1;
    phase_guess(b, m, X0g, T, p.data());
    p[kLambda] *= lambda_scale;
    p[kPhi0] += phase_shift;
    return p;
  };
  std::vector<Params> starts;
  const double Ts[] = {1.0, 0.8, 1.25, 0.65, 1.5};
  const double lams[] = {1.0, 0.6, 1.6};
  for (double ts : Ts)
    for (double ls : lams)
      for (double ph : {0.0, std::numbers::pi})
        if (static_cast<int>(starts.size()) < std::max(1, opt.starts * 4)) starts.push_back(make_start(T0 * ts, ls, ph));
  return starts;
}

// Everything measured in units of the data's median chord length, rescaled to the fitted L;
// the residuals per frame.
void rescale_to_fitted_length(const Bout& b, const JointFit& f, const Midlines& m, const FitOptions& opt,
                              FitResult& res) {
  const double scale = f.p[kScale];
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
  for (auto& burst : res.segmentation.bursts) {
    burst.speed_start_L_per_s /= scale;
    burst.speed_end_L_per_s /= scale;
    burst.speed_coast_end_L_per_s /= scale;
  }
  std::vector<double> r = world_residuals(b, f, false);
  for (double& v : r) v /= scale;
  double ss = 0.0;
  std::size_t idx = 0;
  for (const auto& fr : b.frames) {
    double fs = 0.0;
    for (std::size_t i = 0; i < fr.X.size(); ++i, idx += 2) fs += r[idx] * r[idx] + r[idx + 1] * r[idx + 1];
    ss += fs;
    res.frame_time_s.push_back(fr.t_s);
    res.frame_rms_L.push_back(std::sqrt(fs / fr.X.size()));
  }
  res.frames = static_cast<int>(b.frames.size());
  res.points = b.n_res / 2;
  res.rms_residual_L = std::sqrt(ss / res.points);
}

// fit.parameters (value, se, fitted; a cruise has no burst parameters), the derived ramp_T and
// the correlations between the fitted ones.
void report_parameters(const Bout& b, const Setup& s, const Params& p, const Covariance& cov, FitResult& res) {
  std::vector<int> free_idx;
  for (int i = 0; i < kNumParams; ++i) {
    bool is_fixed = s.is_fixed(i);
    Parameter par{kParamNames[i], p[i], is_fixed ? 0.0 : std::sqrt(std::max(0.0, cov(i, i))), !is_fixed};
    if (!is_fixed && !std::isfinite(cov(i, i))) par.se = kNaN;
    if (b.cruise && (i == kOnset || i == kBurst || i == kRamp)) continue;
    if (!is_fixed) free_idx.push_back(i);
    res.parameters.push_back(par);
  }
  if (!b.cruise) {
    // ramp_T = f burst / 2, its se by the delta method.
    double f = p[kRamp], burst = p[kBurst];
    double var = 0.25 * (burst * burst * cov(kRamp, kRamp) + f * f * cov(kBurst, kBurst) + 2 * f * burst * cov(kRamp, kBurst));
    res.parameters.push_back(
        {"ramp_T", eq1::ramp_T_of_fraction(f, burst), std::isfinite(var) ? std::sqrt(std::max(0.0, var)) : kNaN, false});
  }
  res.correlation.resize(free_idx.size(), free_idx.size());
  for (std::size_t i = 0; i < free_idx.size(); ++i)
    for (std::size_t j = 0; j < free_idx.size(); ++j)
      res.correlation(i, j) = cov(free_idx[i], free_idx[j]) / std::sqrt(cov(free_idx[i], free_idx[i]) * cov(free_idx[j], free_idx[j]));
}

// The case the fit describes: Eq. (1) in a case's parameters (koi/eq1.hpp's mapping), t = 0 at
// the burst onset (or the first frame when cruising), the coast lasting until the next burst.
void describe_case(const Bout& b, const Params& p, const FitOptions& opt, FitResult& res) {
  const Segmentation& seg = res.segmentation;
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
  if (b.cruise) {
    mod.burst_envelope.kind = BurstEnvelope::Kind::cruise;
  } else {
    auto& e = mod.burst_envelope;
    e.kind = BurstEnvelope::Kind::burst_and_coast;
    e.onset_T = 0.0;
    e.burst_T = p[kBurst];
    e.ramp_T = eq1::ramp_T_of_fraction(p[kRamp], p[kBurst]);
    double next = opt.bout + 1 < static_cast<int>(seg.bursts.size()) ? seg.bursts[opt.bout + 1].start_s : b.win_b;
    e.coast_T = std::max(0.0, (next - p[kOnset]) / p[kT] - p[kBurst]);
    e.tail_beats = 0.5 * b.burst->half_beats;
    e.cycles = 0;
  }
  // A fish that holds station (a flow tank) swims against water the video does not show: its
  // ground speed is not its swimming speed.
  if (b.cruise && res.frames > 1) flow_warnings(b, opt, res);
}

// The evidence against taking the numbers at face value (status.cpp weighs it).
void assess(const Bout& b, const Setup& s, const Params& p, double sigma_data, FitResult& res) {
  FitEvidence ev;
  // α = 0 (a1 rising from X0) and X0 = 0 (no rigid head: an eel, a larva) are shapes, not
  // the edge of what the data allow.
  for (int i = 0; i < kNumParams; ++i)
    if ((i != kX0 && s.free_on_lower(p, i)) || s.free_on_upper(p, i)) ev.at_bound.push_back(kParamNames[i]);
  ev.noise_L = std::isfinite(sigma_data) ? sigma_data / p[kScale] : kNaN;
  ev.fit_sigma_L = res.sigma_L;
  // The tail's own period over the active frames, from periods of 2.5 frames up to the span (a
  // longer one is no oscillation the data can show).
  ev.spectrum_T_s = b.tail_d.size() >= 8 ? tail_beat_period(b.tail_t, b.tail_d, 2.5 * b.dt, b.act_b - b.act_a) : kNaN;
  res.spectrum_T_s = ev.spectrum_T_s;
  ev.active_s = b.act_b - b.act_a;
  ev.half_beats = 0;
  for (const auto& burst : res.segmentation.bursts)
    if (b.cruise || &burst == b.burst) ev.half_beats += burst.half_beats;
  assess_status(res, ev);
}

}  // namespace

int count_bouts(const Recording& rec, const FitOptions& opt) {
  const BoutData d = bout_data(rec, opt);
  const bool cruise = opt.mode == "cruise" || (opt.mode == "auto" && d.seg.mode == "cruise");
  return cruise ? 1 : static_cast<int>(d.seg.bursts.size());
}

FitResult fit_recording(const Recording& rec, const FitOptions& opt) {
  FitResult res;
  BoutData data = bout_data(rec, opt);
  describe_recording(rec, data, res);
  res.flow_velocity_m_s = opt.flow_velocity_m_s;
  res.body = std::move(data.body);
  res.segmentation = std::move(data.seg);
  Bout bout = prepare_bout(rec, opt, data.m, data.hf, res);
  const Setup setup = setup_parameters(bout, opt);

  const RankedStarts starts = rank_starts(bout, setup, initial_guesses(bout, data.m, opt), opt, res);
  // A fit whose residual is clearly above the noise the data show by themselves has stopped in a
  // local minimum.
  const double sigma_data = data_noise(bout.frames);
  JointFit fit;
  joint_fit(bout, setup, starts, sigma_data, opt, fit, res);
  if (opt.station_weights) reweight_end_stations(bout, setup, data.m, opt, fit, res);
  robust_pass(bout, setup, opt, fit, res);
  res.cost = fit.sum.final_cost;
  res.converged = fit.sum.termination_type == ceres::CONVERGENCE || fit.sum.termination_type == ceres::USER_SUCCESS;
  if (!res.converged) res.message = "Ceres did not converge: " + fit.sum.message;
  res.sigma_L = fit.fit_sigma(fit.sum, bout, setup);
  const Covariance cov = parameter_covariance(bout, fit, res);

  rescale_to_fitted_length(bout, fit, data.m, opt, res);
  Params& p = fit.p;
  double phi = std::fmod(p[kPhi0], kTwoPi);
  if (phi < 0) phi += kTwoPi;
  p[kPhi0] = phi;
  report_parameters(bout, setup, p, cov, res);
  describe_case(bout, p, opt, res);
  assess(bout, setup, p, sigma_data, res);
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
