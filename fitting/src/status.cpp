#include "status.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace koi::fit::detail {
namespace {

std::string fmt(const char* f, double a, double b = 0.0, double c = 0.0) {
  char buf[200];
  std::snprintf(buf, sizeof buf, f, a, b, c);
  return buf;
}

double median(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

}  // namespace

void refuse_non_swimmer(const std::string& source, const Midlines& m, const HeadFrame& hf) {
  const std::size_t frames = m.time_s.size();
  // Continuity: in a video of a swimmer the body moves a small part of L per frame, half of the
  // time (the median: a fast start's few frames do not count). Measured: larval escapes at
  // 1000 fps 0.03 L, the prickleback at 60 fps 0.03 L; a fish cruising at 2 L/s filmed at
  // 10 fps would be 0.2 L. The DeepLabCut mouse's labelled frames jump 0.24 L.
  std::vector<Vec2> centre(frames, Vec2(std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()));
  for (std::size_t f = 0; f < frames; ++f)
    if (m.complete[f]) {
      Vec2 c(0, 0);
      for (const auto& p : m.points_L[f]) c += p;
      centre[f] = c / static_cast<double>(m.points_L[f].size());
    }
  std::vector<double> step;
  for (std::size_t f = 1; f < frames; ++f) step.push_back((centre[f] - centre[f - 1]).norm());
  const double jump = median(step);
  if (jump > 0.2)
    throw FitError(source + ": the body moves " + fmt("%.2g", jump) +
                   " L from one frame to the next (median): not a continuous recording (labelled frames, or a frame "
                   "rate far too low); koi fits video-rate pose tracks");
  // Bending: the tail's offset from the head's axis. A swimmer's tail sweeps 5-20 % of L (the
  // lamprey 10 %, the prickleback 18 %, larvae 33 %); a body that does not bend is not one,
  // whatever Eq. (1) would make of its noise.
  const std::size_t tail = m.X_L.size() - 1;
  std::vector<double> d;
  for (std::size_t f = 0; f < frames; ++f) d.push_back(hf.d_L[f][tail]);
  const double centre_d = median(d);
  // The 95th percentile of the excursion, not a spread: a burst-and-coast bout rests most of
  // its frames.
  std::vector<double> dev;
  for (double v : d)
    if (std::isfinite(v)) dev.push_back(std::abs(v - centre_d));
  double sweep = 0.0;
  if (!dev.empty()) {
    std::sort(dev.begin(), dev.end());
    sweep = dev[static_cast<std::size_t>(0.95 * (dev.size() - 1))];
  }
  if (!(sweep >= 0.02))
    throw FitError(source + ": the body does not bend: the tail's offset from the head's axis reaches " +
                   fmt("%.2g", 100 * sweep) + " % of L (95th percentile; a swimming fish's 5-30 %): not an undulating swimmer");
}

void assess_status(FitResult& r, const FitEvidence& e) {
  r.status_reasons.clear();
  if (!r.converged) {
    r.status = "failed";
    r.status_reasons.push_back(r.message.empty() ? "the solver did not converge" : r.message);
    return;
  }
  auto& why = r.status_reasons;
  for (const auto& name : e.at_bound) why.push_back(name + " on its bound");
  for (const char* name : {"A_max_L", "lambda_L", "T_s", "phi0_rad"}) {
    const Parameter* p = r.find(name);
    if (p && p->fitted && !std::isfinite(p->se)) why.push_back(std::string("no standard error for ") + name);
  }
  // Real fish depart from Eq. (1) by 1-2 % of L, several times their tracking noise (the
  // prickleback 5.3 times, the lamprey 4.1 times: docs/fitting.md, "Status"); ten times the
  // noise is a model that has not found the motion.
  if (std::isfinite(e.noise_L) && e.noise_L > 0 && e.fit_sigma_L > 10.0 * e.noise_L + 1e-4)
    why.push_back(fmt("residual %.2g %% L, %.0f times the tracking noise", 100 * e.fit_sigma_L, e.fit_sigma_L / e.noise_L));
  if (r.rms_residual_L > 0.05) why.push_back(fmt("RMS residual %.2g %% L (above 5 %% of L)", 100 * r.rms_residual_L));
  // The period against the tail's own oscillation, where the bout holds two beats or more to
  // measure it (a periodogram over fewer beats is too coarse to judge 15 %; a half beat, the
  // paper's HT bout, fixes T only through the model).
  const Parameter* T = r.find("T_s");
  if (T && e.half_beats >= 2 && std::isfinite(e.spectrum_T_s) && e.spectrum_T_s > 0 &&
      e.active_s >= 2 * e.spectrum_T_s && std::abs(T->value - e.spectrum_T_s) > 0.15 * e.spectrum_T_s)
    why.push_back(fmt("T %.3g s but the tail oscillates with period %.3g s", T->value, e.spectrum_T_s));
  if (T && r.window_end_s - r.window_start_s < 0.5 * T->value)
    why.push_back(fmt("T %.3g s is more than twice the %.3g s fitted: the data hold less than half a beat", T->value,
                      r.window_end_s - r.window_start_s));
  // Cruising: several beats, and a Strouhal number St = f (2 A) / U of a swimmer. Fish cruise
  // at St 0.2-0.4 (Taylor, Nudds & Thomas 2003, Nature 425:707); below 0.05 the "tail beat"
  // cannot be what moves the body (the walking fly's fitted T of 74 s gives St 0.002).
  if (T && r.mode == "cruise") {
    const double beats = (r.window_end_s - r.window_start_s) / T->value;
    if (beats < 2) why.push_back(fmt("cruising with %.2g tail beats in the record: too few to call it swimming", beats));
    const Parameter* A = r.find("A_max_L");
    const double U = r.body.mean_speed_L_per_s;
    if (A && U > 0 && T->value > 0) {
      const double St = 2 * A->value / (T->value * U);
      if (St < 0.05) why.push_back(fmt("Strouhal number %.2g (2 A_max / (T U)): far below a swimmer's 0.2-0.4", St));
    }
  }
  r.status = why.empty() ? "ok" : "suspect";
}

}  // namespace koi::fit::detail

namespace koi::fit {

void check_flow_velocity(const Vec2& flow_m_s, const std::string& where) {
  // The fastest water tunnels used for fish run at a few m/s (tuna and sharks, about 3 m/s);
  // 10 m/s is a unit slip (mm/s or cm/s given as m/s), not a flume.
  if (!std::isfinite(flow_m_s.x()) || !std::isfinite(flow_m_s.y()))
    throw FitError(where + ": the flow velocity must be two finite numbers in m/s");
  if (flow_m_s.norm() > 10.0)
    throw FitError(where + ": a flow of " + detail::fmt("%.3g", flow_m_s.norm()) +
                   " m/s is faster than any flume (at most 10 m/s): give VX VY in metres per second");
}

bool holds_station(double net_displacement_L, double duration_s, double wave_speed_L_per_s) {
  // A fish swimming freely travels a good part of its body wave's speed (the slip ratio
  // U T / lambda, typically above one half in steady swimming); a tenth is a fish that holds
  // its place against the water or the tank.
  return duration_s > 0 && net_displacement_L < 0.1 * wave_speed_L_per_s * duration_s;
}

}  // namespace koi::fit
