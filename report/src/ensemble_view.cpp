// The prediction's uncertainty in the report (ensemble_view.hpp; docs/report.md, "Uncertainty").
#include "ensemble_view.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <filesystem>
#include <sstream>

#include "page.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace koi::report::detail {
namespace {

double num(const json& j, const char* key) {
  return j.is_object() && j.contains(key) && j[key].is_number() ? j[key].get<double>() : kNaN;
}
double num_at(const json& a, size_t i) { return a.is_array() && i < a.size() && a[i].is_number() ? a[i].get<double>() : kNaN; }

// The p-quantile as koi.ensemble/1 defines it (Hyndman–Fan type 7), of the finite values.
double quantile7(std::vector<double> v, double p) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  if (v.size() < 2) return kNaN;
  std::sort(v.begin(), v.end());
  const double h = (double(v.size()) - 1.0) * p;
  const size_t lo = static_cast<size_t>(h), hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (h - double(lo)) * (v[hi] - v[lo]);
}
double half_width95(const std::vector<double>& v) { return 0.5 * (quantile7(v, 0.975) - quantile7(v, 0.025)); }

// Root-sum-square of the finite parts; NaN when none is.
double rss(std::initializer_list<double> parts) {
  double s = 0;
  bool any = false;
  for (double p : parts)
    if (std::isfinite(p)) s += p * p, any = true;
  return any ? std::sqrt(s) : kNaN;
}

Track member_track(const Table& t, double T_member_s, double T_s) {
  // A member's clock is its own T; the report's is the bout's fitted T.
  const double f = T_member_s / T_s;
  Track k;
  for (double v : t.col("t_T")) k.t_T.push_back(v * f);
  k.x_L = t.col("x_L");
  k.y_L = t.col("y_L");
  for (double v : t.col("speed_L_per_T")) k.speed_L_per_T.push_back(v / f);
  k.heading_deg = t.col("heading_deg");
  k.turning_deg = t.col("turning_deg");
  return k;
}

}  // namespace

std::optional<BoutEnsemble> load_ensemble(const std::string& sim_dir, double T_s, double length_m) {
  const fs::path path = fs::path(sim_dir) / "ensemble.json";
  if (!fs::exists(path)) return std::nullopt;
  const json j = read_json(path.string());
  if (!j.is_object() || j.value("format", "") != "koi.ensemble/1")
    throw ReportError(path.string() + ": format is not koi.ensemble/1");
  if (!(T_s > 0) || !(length_m > 0)) return std::nullopt;  // no fit: no clock to put members on
  BoutEnsemble e;
  e.path = path.string();
  e.kind = j.value("kind", "");
  e.members = j.value("members", 0);
  e.members_ok = j.value("members_ok", 0);
  if (j.contains("quantities") && j["quantities"].is_object())
    for (const auto& [key, q] : j["quantities"].items()) {
      EnsembleQuantity s;
      s.nominal = num(q, "nominal"), s.mean = num(q, "mean"), s.sd = num(q, "sd");
      s.q025 = num(q, "q025"), s.q975 = num(q, "q975");
      s.n = q.is_object() && q.contains("n") && q["n"].is_number_integer() ? q["n"].get<int>() : 0;
      e.quantities[key] = s;
    }
  if (j.contains("member_list") && j["member_list"].is_array())
    for (const json& m : j["member_list"]) {
      if (!m.is_object() || m.value("status", "") != "ok" || !m.contains("dir") || !m["dir"].is_string()) continue;
      const fs::path dir = fs::path(sim_dir) / m["dir"].get<std::string>();
      if (!fs::exists(dir / "timeseries.csv") || !fs::exists(dir / "case.json")) continue;
      const json c = read_json((dir / "case.json").string());
      const double T_m = c.contains("kinematics") ? num(c["kinematics"], "T_s") : kNaN;
      if (!(T_m > 0)) throw ReportError((dir / "case.json").string() + ": kinematics.T_s is not a positive number");
      e.tracks.push_back(member_track(read_csv_table((dir / "timeseries.csv").string()), T_m, T_s));
    }
  const json band = j.value("trajectory_band", json::object());
  if (band.contains("t_s") && band.contains("x_m") && band.contains("y_m"))
    for (size_t i = 0; i < band["t_s"].size(); ++i) {
      const json &x = band["x_m"], &y = band["y_m"];
      e.t_T.push_back(num_at(band["t_s"], i) / T_s);
      e.x_mean_L.push_back(num_at(x.value("mean", json()), i) / length_m);
      e.y_mean_L.push_back(num_at(y.value("mean", json()), i) / length_m);
      e.x_half_L.push_back(0.5 * (num_at(x.value("q975", json()), i) - num_at(x.value("q025", json()), i)) / length_m);
      e.y_half_L.push_back(0.5 * (num_at(y.value("q975", json()), i) - num_at(y.value("q025", json()), i)) / length_m);
    }
  return e;
}

DiscretizationBand load_discretization_band(const std::string& sim_dir) {
  DiscretizationBand d;
  const fs::path path = fs::path(sim_dir) / "verification.json";
  if (!fs::exists(path)) return d;
  const json j = read_json(path.string());
  const json q = j.is_object() ? j.value("quantities", json::object()) : json::object();
  auto of = [&](const char* name) { return q.is_object() ? q.value(name, json::object()) : json::object(); };
  const json U = of("U_a_L_per_T"), turn = of("turning_deg");
  d.speed_fraction = num(U, "band_abs") / std::abs(num_at(U.value("values", json()), 0));
  d.turning_deg = num(turn, "band_abs");
  return d;
}

void add_uncertainty(const Bout& b, const Track& tracked, BoutRow& r) {
  if (!r.compared) return;
  // A sensitivity ensemble (koi simulate --sensitivity) perturbs the start by 1e-6, not the
  // kinematics by the fit's error: its spread is shown in the bout's table, never as "(fit)".
  if (b.ensemble && b.ensemble->kind != "sensitivity") {
    std::vector<double> speed, turning, rms, heading;
    for (const Track& m : b.ensemble->tracks) {
      try {
        const TrajectoryMetrics mm = compare_tracks(tracked, m);
        speed.push_back(mm.mean_speed_predicted_L_per_T);
        turning.push_back(mm.turning_predicted_deg);
        rms.push_back(mm.rms_distance_L);
        heading.push_back(mm.final_heading_error_deg);
      } catch (const ReportError&) {  // a member that does not overlap the tracked bout
      }
    }
    r.ensemble_members = static_cast<int>(speed.size());
    r.speed_fit_ci_L_per_T = half_width95(speed);
    r.turning_fit_ci_deg = half_width95(turning);
    r.rms_distance_fit_ci_L = half_width95(rms);
    r.final_heading_fit_ci_deg = half_width95(heading);
  }
  // As the bout's table (load_discretization): a verification.json that result.json does not
  // point to belongs to an earlier run into the folder, not to the simulation shown.
  const bool verified = b.result && b.result->is_object() && b.result->contains("verification");
  const DiscretizationBand d = verified ? load_discretization_band((fs::path(b.dir) / "sim").string()) : DiscretizationBand{};
  r.speed_gci_L_per_T = d.speed_fraction * r.metrics.mean_speed_predicted_L_per_T;
  r.turning_gci_deg = d.turning_deg;
  if (const double c = rss({r.speed_fit_ci_L_per_T, r.speed_gci_L_per_T}); std::isfinite(c)) r.speed_predicted_ci_L_per_T = c;
  if (const double c = rss({r.turning_fit_ci_deg, r.turning_gci_deg}); std::isfinite(c)) r.turning_predicted_ci_deg = c;
}

void add_ensemble_band(plot::Figure& f, const Bout& b, double ox, double oy) {
  if (!b.ensemble || b.ensemble->tracks.empty()) return;
  const BoutEnsemble& e = *b.ensemble;
  plot::Series paths;
  paths.label = (e.kind == "sensitivity" ? "sensitivity ensemble, " : "fit ensemble, ") + std::to_string(e.tracks.size()) +
                " members";
  paths.color = plot::palette::orange;
  paths.line_width_px = 0.9;
  paths.opacity = 0.45;
  for (const Track& k : e.tracks) {
    for (size_t i = 0; i < k.x_L.size() && i < k.y_L.size(); ++i) paths.x.push_back(k.x_L[i] - ox), paths.y.push_back(k.y_L[i] - oy);
    paths.x.push_back(plot::kNaN), paths.y.push_back(plot::kNaN);
  }
  f.series.push_back(paths);
  plot::Series cross;
  cross.label = e.kind == "sensitivity" ? "95 % interval of the c.m. (sensitivity)" : "95 % interval of the c.m. (fit)";
  cross.color = plot::palette::orange;
  cross.line_width_px = 0;
  cross.marker = plot::Marker::diamond;
  cross.marker_size_px = 3.5;
  const size_t n = e.t_T.size(), every = std::max<size_t>(1, n / 8);
  for (size_t i = every; i < n; i += every) {
    if (!std::isfinite(e.x_mean_L[i]) || !std::isfinite(e.y_mean_L[i])) continue;
    cross.x.push_back(e.x_mean_L[i] - ox), cross.y.push_back(e.y_mean_L[i] - oy);
    cross.x_err.push_back(e.x_half_L[i]), cross.y_err.push_back(e.y_half_L[i]);
  }
  if (!cross.x.empty()) f.series.push_back(cross);
}

void add_member_lines(plot::Figure& f, const Bout& b, const std::function<std::vector<double>(const Track&)>& y_of) {
  if (!b.ensemble || b.ensemble->tracks.empty()) return;
  plot::Series s;
  s.label = (b.ensemble->kind == "sensitivity" ? "sensitivity ensemble, " : "fit ensemble, ") +
            std::to_string(b.ensemble->tracks.size()) + " members";
  s.color = plot::palette::orange;
  s.line_width_px = 0.9;
  s.opacity = 0.45;
  for (const Track& k : b.ensemble->tracks) {
    const std::vector<double> y = y_of(k);
    for (size_t i = 0; i < k.t_T.size() && i < y.size(); ++i) s.x.push_back(k.t_T[i]), s.y.push_back(y[i]);
    s.x.push_back(plot::kNaN), s.y.push_back(plot::kNaN);
  }
  // Behind the tracked and predicted curves, so that those stay readable.
  f.series.insert(f.series.begin(), s);
}

std::string plus_minus(double half, const char* what, int precision) {
  if (!std::isfinite(half)) return "";
  return " ± " + fmt(half, precision) + " (" + what + ")";
}

std::string agreement_html(const std::vector<BoutRow>& rows) {
  std::ostringstream h;
  h << "<table id=\"agreement\"><tr><th class=\"l\">bout</th><th class=\"l\">quantity</th><th>tracked ± 95 %</th>"
       "<th>predicted ± fit ± GCI</th><th>|difference|</th><th>combined 95 %</th><th class=\"l\">within it?</th></tr>\n";
  for (const BoutRow& r : rows) {
    if (!r.compared) continue;
    const struct {
      const char* name;
      double tracked, predicted, ci_tracked, ci_fit, ci_gci;
    } qs[] = {{"mean speed (L/T)", r.metrics.mean_speed_tracked_L_per_T, r.metrics.mean_speed_predicted_L_per_T,
               r.speed_tracked_ci_L_per_T, r.speed_fit_ci_L_per_T, r.speed_gci_L_per_T},
              {"turning angle (°)", r.metrics.turning_tracked_deg, r.metrics.turning_predicted_deg, r.turning_tracked_ci_deg,
               r.turning_fit_ci_deg, r.turning_gci_deg}};
    for (const auto& q : qs) {
      const double diff = std::abs(q.predicted - q.tracked);
      const bool estimated = std::isfinite(q.ci_fit) || std::isfinite(q.ci_gci);
      const double combined = estimated ? rss({q.ci_tracked, q.ci_fit, q.ci_gci}) : kNaN;
      std::string verdict;
      if (!estimated)
        verdict = "not decided: the prediction's uncertainty was not estimated (koi run --ensemble N, --verify)";
      else
        verdict = std::string(diff <= combined ? "<b>agree</b>" : "<b>differ</b>") +
                  (std::isfinite(q.ci_gci) ? "" : " (discretization error not included)");
      h << "<tr><td class=\"l\">" << plot::xml_escape(r.name) << "</td><td class=\"l\">" << q.name << "</td><td>"
        << fmt(q.tracked, 4) << plus_minus(q.ci_tracked, "noise") << "</td><td>" << fmt(q.predicted, 4)
        << plus_minus(q.ci_fit, "fit") << plus_minus(q.ci_gci, "GCI") << "</td><td>" << fmt(diff, 3) << "</td><td>"
        << fmt(combined, 3) << "</td><td class=\"l\">" << verdict << "</td></tr>\n";
    }
  }
  h << "</table>\n<p class=\"small\">Combined 95 % = √(tracked² + fit² + GCI²), the root-sum-square of the 95 % "
       "half-widths taken as independent: tracked from the measurement noise, fit = (q97.5 − q2.5)/2 of the "
       "members of <code>koi run --ensemble N</code> (kinematics drawn from the fit's covariance; with 16 members "
       "this interval covers about 85 % on average, docs/formats.md), GCI the fine grid's discretization band of "
       "<code>--verify</code> (verification.json). Tracked and predicted agree when |difference| is within it.</p>\n";
  return h.str();
}

}  // namespace koi::report::detail
