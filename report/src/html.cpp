// The self-contained HTML page: inline CSS, figures as data: URIs, no scripts, no network.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <sstream>

#include "koi/plot.hpp"
#include "page.hpp"

using nlohmann::json;

namespace koi::report::detail {

std::string fmt(double v, int precision) {
  if (!std::isfinite(v)) return "n/a";
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*g", precision, v);
  return buf;
}

namespace {

std::string esc(const std::string& s) { return plot::xml_escape(s); }

std::string json_text(const json& v) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_number_float()) return fmt(v.get<double>(), 6);
  return v.dump();
}

}  // namespace

const char* const kPageStyle = R"(
body{font-family:"DejaVu Sans",Helvetica,Arial,sans-serif;margin:0 auto;max-width:1180px;padding:16px 24px;color:#1e1e1e;line-height:1.4}
h1{font-size:1.6em;margin:.2em 0}h2{border-bottom:2px solid #0072b2;padding-bottom:3px;margin-top:1.6em}
h3{margin-top:1.2em}table{border-collapse:collapse;margin:.6em 0;font-size:.92em}
th,td{border:1px solid #ccc;padding:3px 8px;text-align:right}th{background:#eef4f8}td.l,th.l{text-align:left}
.note{background:#fff6e0;border-left:4px solid #e69f00;padding:6px 12px;margin:.8em 0}
.missing{background:#fbeaea;border-left:4px solid #d55e00;padding:6px 12px}
.grid{display:flex;flex-wrap:wrap;gap:12px}figure.koi-figure{margin:6px 0;border:1px solid #ddd;padding:6px;background:#fff}
figure.koi-figure img{display:block;max-width:100%;height:auto}figcaption{font-size:.85em;color:#444;max-width:720px}
.grid figure.koi-figure{flex:0 1 540px}
code{background:#f3f3f3;padding:0 3px}.small{font-size:.85em;color:#555}td.na{color:#777;font-size:.85em}
.indicative{color:#d55e00;font-weight:bold}
)";

namespace {

void figure_html(std::ostringstream& h, const FigureOut& f, const std::string& link) {
  h << "<figure class=\"koi-figure\" id=\"fig-" << esc(f.stem) << "\"><img alt=\"" << esc(f.caption)
    << "\" src=\"data:image/svg+xml;base64," << plot::base64(f.svg) << "\"><figcaption>" << esc(f.caption)
    << " <span class=\"small\">(<a href=\"" << esc(link + f.stem) << ".png\">PNG</a>, <a href=\""
    << esc(link + f.stem) << ".svg\">SVG</a>)</span></figcaption></figure>\n";
}

// The metrics that verification.json has no band for (the distance to the tracked path, the
// final heading error) are shown with this: their discretization error is never estimated.
const Discretization kNoDiscretization{};

// What a predicted number lacks, said where it is shown: "" when both parts were estimated.
std::string not_estimated(const Discretization& d, double fit_half_width) {
  const bool fit = std::isfinite(fit_half_width);
  if (d.estimated && fit) return "";
  const char* what = d.estimated ? "fit-propagated error not estimated" : fit ? "discretization error not estimated"
                                                                             : "uncertainty not estimated";
  return std::string(" <span class=\"small na\">(") + what + ")</span>";
}

void summary_table(std::ostringstream& h, const std::vector<BoutRow>& rows, const std::vector<Discretization>& disc) {
  h << "<table id=\"summary\"><tr><th class=\"l\">bout</th><th class=\"l\">mode</th><th>window (T)</th>"
       "<th>RMS distance (L)</th><th>RMS / path (%)</th><th>final heading error (°)</th>"
       "<th>mean speed tracked / predicted (L/T)</th><th>mean-speed error (%)</th>"
       "<th>turning tracked / predicted (°)</th></tr>\n";
  for (size_t i = 0; i < rows.size(); ++i) {
    const BoutRow& r = rows[i];
    h << "<tr><td class=\"l\">" << esc(r.name) << "</td><td class=\"l\">" << esc(r.mode.empty() ? "?" : r.mode) << "</td>";
    if (!r.compared) {
      h << "<td class=\"l\" colspan=\"7\">no comparison: " << esc(r.problem) << "</td></tr>\n";
      continue;
    }
    const TrajectoryMetrics& m = r.metrics;
    h << "<td>" << fmt(m.window_start_T, 3) << " – " << fmt(m.window_end_T, 3) << "</td><td>" << fmt(m.rms_distance_L, 3)
      << "</td><td>" << fmt(100 * m.rms_distance_per_path, 3) << "</td><td>" << fmt(m.final_heading_error_deg, 3)
      << "</td><td>" << fmt(m.mean_speed_tracked_L_per_T, 3) << " / " << fmt(m.mean_speed_predicted_L_per_T, 3)
      << plus_minus(disc[i], "U_a_L_per_T", m.mean_speed_predicted_L_per_T, true)
      << plus_minus(r.speed_fit_ci_L_per_T, "fit") << not_estimated(disc[i], r.speed_fit_ci_L_per_T) << "</td><td>"
      << fmt(m.mean_speed_error_pct, 3) << "</td><td>" << fmt(m.turning_tracked_deg, 3) << " / "
      << fmt(m.turning_predicted_deg, 3) << plus_minus(disc[i], "turning_deg", m.turning_predicted_deg, false)
      << plus_minus(r.turning_fit_ci_deg, "fit") << not_estimated(disc[i], r.turning_fit_ci_deg) << "</td></tr>\n";
  }
  h << "</table>\n<p class=\"small\">Predicted speed and turn: ± discretization (<code>--verify</code>) and ± fit "
       "(<code>--ensemble N</code>), 95 %, where estimated. The RMS distance, the final heading error and the speed error "
       "derive from the prediction too: each bout's section gives their fit-propagated ± where an ensemble exists; their "
       "discretization error is not estimated (verification.json bands the final c.m. position, not the distance to the "
       "tracked path).</p>\n";
}

void parameter_table(std::ostringstream& h, const Bout& b) {
  h << "<table class=\"params\"><tr><th class=\"l\">parameter</th><th>value</th><th>standard error</th>"
       "<th>95 % interval (value ± 1.96 se)</th><th class=\"l\">unit</th></tr>\n";
  for (const Parameter& p : b.parameters) {
    h << "<tr><td class=\"l\">" << esc(p.name) << "</td><td>" << fmt(p.value, 5) << "</td><td>"
      << (p.fixed ? std::string("fixed") : fmt(p.se, 3)) << "</td><td>";
    if (std::isfinite(p.se)) h << fmt(p.value - 1.96 * p.se, 5) << " … " << fmt(p.value + 1.96 * p.se, 5);
    else h << "n/a";
    h << "</td><td class=\"l\">" << esc(p.unit) << "</td></tr>\n";
  }
  h << "</table>\n<p>Fit: mode <b>" << esc(b.mode.empty() ? "not stated" : b.mode) << "</b>, RMS residual "
    << fmt(b.rms_residual_L, 3) << " L, bout " << fmt(b.t_start_s, 5) << " s – " << fmt(b.t_end_s, 5)
    << " s of the video, body length " << fmt(b.length_m, 4) << " m.";
  if (b.parameters_from_case) h << " The fit file has no parameter table: values are the case's, without errors.";
  h << "</p>\n";
  // A fit that converged is not thereby right (docs/fitting.md, "Status"): say so where the
  // numbers are shown.
  if (!b.fit_status.empty()) {
    h << "<p class=\"" << (b.fit_status == "ok" ? "fit-ok" : "missing") << "\">Fit status: <b>" << esc(b.fit_status) << "</b>";
    for (std::size_t i = 0; i < b.fit_status_reasons.size(); ++i)
      h << (i == 0 ? ": " : "; ") << esc(b.fit_status_reasons[i]);
    if (b.fit_status != "ok") h << ". Treat the parameters above, and the simulation driven by them, with caution.";
    h << "</p>\n";
  }
  fit_notes_html(h, b);
}

void metrics_list(std::ostringstream& h, const BoutRow& r, const Discretization& d) {
  if (!r.compared) {
    h << "<p class=\"missing\">No tracked-versus-predicted comparison: " << esc(r.problem) << "</p>\n";
    return;
  }
  const TrajectoryMetrics& m = r.metrics;
  h << "<ul class=\"metrics\"><li>common window " << fmt(m.window_start_T, 4) << " – " << fmt(m.window_end_T, 4) << " T ("
    << m.samples << " samples)</li><li>RMS distance between the c.m. trajectories: <b>" << fmt(m.rms_distance_L, 4)
    << " L</b>" << plus_minus(r.rms_distance_fit_ci_L, "fit, 95 %") << not_estimated(kNoDiscretization, r.rms_distance_fit_ci_L)
    << " (" << fmt(100 * m.rms_distance_per_path, 3) << " % of the " << fmt(m.path_length_L, 4)
    << " L travelled; final distance " << fmt(m.final_distance_L, 4) << " L)</li><li>final heading error: <b>"
    << fmt(m.final_heading_error_deg, 4) << "°</b>" << plus_minus(r.final_heading_fit_ci_deg, "fit, 95 %")
    << not_estimated(kNoDiscretization, r.final_heading_fit_ci_deg) << "</li><li>mean speed: tracked " << fmt(m.mean_speed_tracked_L_per_T, 4)
    << " L/T, predicted " << fmt(m.mean_speed_predicted_L_per_T, 4) << " L/T"
    << plus_minus(d, "U_a_L_per_T", m.mean_speed_predicted_L_per_T, true) << plus_minus(r.speed_fit_ci_L_per_T, "fit, 95 %")
    << not_estimated(d, r.speed_fit_ci_L_per_T) << ", error <b>" << fmt(m.mean_speed_error_pct, 3) << " %</b></li><li>turning angle: tracked " << fmt(m.turning_tracked_deg, 4)
    << "° ± " << fmt(r.turning_tracked_ci_deg, 2) << "°, predicted " << fmt(m.turning_predicted_deg, 4) << "°"
    << plus_minus(d, "turning_deg", m.turning_predicted_deg, false) << plus_minus(r.turning_fit_ci_deg, "fit, 95 %")
    << not_estimated(d, r.turning_fit_ci_deg) << "</li></ul>\n";
}

void result_table(std::ostringstream& h, const Bout& b, const Discretization& d) {
  if (!b.result || !b.result->is_object()) return;
  h << "<table class=\"result\"><tr><th class=\"l\">simulation result (result.json)</th><th>value</th>"
       "<th class=\"l\">uncertainty of a predicted number</th></tr>\n";
  // Scalars, and those one object down (the simulator groups per-cycle figures in "last_cycle").
  // The top-level scalars are settings and bookkeeping; the cycle's figures are predictions, each
  // with its ± or "not estimated".
  for (const auto& [k, v] : b.result->items()) {
    if (v.is_primitive())
      h << "<tr><td class=\"l\">" << esc(k) << "</td><td>" << esc(json_text(v)) << "</td><td class=\"l\"></td></tr>\n";
    if (v.is_object())
      for (const auto& [k2, v2] : v.items()) {
        if (!v2.is_primitive()) continue;
        const bool predicted = k == "last_cycle" && v2.is_number() && k2 != "t0_T" && k2 != "t1_T";
        const std::string u = predicted ? uncertainty_words(b, d, k2) : "";
        h << "<tr><td class=\"l\">" << esc(k + "." + k2) << "</td><td>" << esc(json_text(v2)) << "</td><td class=\"l"
          << (u == "not estimated" ? " na" : "") << "\">" << esc(u) << "</td></tr>\n";
      }
  }
  h << "</table>\n";
}

void provenance(std::ostringstream& h, const json& run) {
  auto get = [&](const char* k) { return run.contains(k) ? json_text(run.at(k)) : std::string("not recorded"); };
  h << "<h2 id=\"provenance\">Provenance</h2>\n<table class=\"provenance\">\n";
  h << "<tr><td class=\"l\">koi version</td><td class=\"l\">" << esc(get("koi_version")) << "</td></tr>\n";
  h << "<tr><td class=\"l\">command line</td><td class=\"l\"><code>" << esc(get("command")) << "</code></td></tr>\n";
  h << "<tr><td class=\"l\">resolution</td><td class=\"l\">" << esc(get("resolution_cells_per_length"))
    << " cells per body length</td></tr>\n";
  h << "<tr><td class=\"l\">wall time</td><td class=\"l\">" << esc(get("wall_time_s")) << " s</td></tr>\n";
  std::string flow = "not used (still water; tracked velocities are relative to the camera)";
  if (run.contains("flow_velocity_m_s") && run["flow_velocity_m_s"].is_array() && run["flow_velocity_m_s"].size() == 2)
    // run.json holds the world axes the fit uses (y up); the page shows what --flow-velocity was given, image axes.
    flow = "used: --flow-velocity " + json_text(run["flow_velocity_m_s"][0]) + " " +
           json_text(json(-run["flow_velocity_m_s"][1].get<double>())) +
           " (m/s, image axes: x right, y down) was subtracted; tracked velocities are relative to the water";
  h << "<tr><td class=\"l\">flow velocity</td><td class=\"l\">" << esc(flow) << "</td></tr>\n";
  h << "<tr><td class=\"l\">demo</td><td class=\"l\">"
    << (run.value("demo", false) ? "yes (demo resolution)" : "no") << "</td></tr>\n</table>\n";
  h << "<h3>Inputs</h3>\n<table class=\"inputs\"><tr><th class=\"l\">path</th><th class=\"l\">SHA-256</th></tr>\n";
  if (run.contains("inputs") && run["inputs"].is_array())
    for (const json& in : run["inputs"])
      h << "<tr><td class=\"l\">" << esc(in.is_object() ? in.value("path", "?") : json_text(in)) << "</td><td class=\"l\"><code>"
        << esc(in.is_object() ? in.value("sha256", "not recorded") : "not recorded") << "</code></td></tr>\n";
  h << "</table>\n";
  static const char* shown[] = {"koi_version", "command", "inputs", "wall_time_s", "resolution_cells_per_length",
                                "flow_velocity_m_s", "demo"};
  std::ostringstream rest;
  for (const auto& [k, v] : run.items()) {
    if (std::find(std::begin(shown), std::end(shown), k) != std::end(shown)) continue;
    rest << "<tr><td class=\"l\">" << esc(k) << "</td><td class=\"l\"><code>" << esc(json_text(v)) << "</code></td></tr>\n";
  }
  if (!rest.str().empty()) h << "<h3>Other run settings</h3>\n<table>" << rest.str() << "</table>\n";
}

}  // namespace

std::string html_page(const Run& run, const std::vector<BoutRow>& rows, const std::vector<std::vector<FigureOut>>& per_bout,
                      const std::vector<FigureOut>& across, const std::vector<std::string>& missing,
                      const std::string& link) {
  std::ostringstream h;
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  char stamp[32];
  std::strftime(stamp, sizeof stamp, "%Y-%m-%d %H:%M UTC", std::gmtime(&now));
  h << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>koi report: " << esc(run.dir)
    << "</title>\n<style>" << kPageStyle << "</style></head>\n<body>\n";
  h << "<h1>koi validation report</h1>\n<p class=\"small\">Run folder <code>" << esc(run.dir) << "</code> · "
    << rows.size() << " bout" << (rows.size() == 1 ? "" : "s") << " · koi "
    << esc(run.run.contains("koi_version") ? json_text(run.run["koi_version"]) : "?") << " · written " << stamp
    << "</p>\n";
  if (run.run.value("demo", false))
    h << "<p class=\"note\" id=\"demo-note\"><b>Demo resolution.</b> This run used a coarse grid ("
      << esc(run.run.contains("resolution_cells_per_length") ? json_text(run.run["resolution_cells_per_length"]) : "?")
      << " cells per body length) so that it finishes in minutes; forces and wakes are indicative only.</p>\n";
  if (run.run.contains("flow_velocity_m_s") && run.run["flow_velocity_m_s"].is_array())
    h << "<p class=\"note\">A flow velocity was given: tracked velocities are relative to the water and the simulation "
         "swims in still water (see Provenance).</p>\n";
  h << "<p>Tracked (video) versus predicted (simulation driven by the fitted Eq. (1) kinematics) whole-body motion. "
       "Lengths in body lengths L, times in fitted periods T from each bout's start.</p>\n";
  std::vector<Discretization> disc;
  for (const Bout& b : run.bouts) disc.push_back(load_discretization(b));
  h << "<h2 id=\"summary-h\">Agreement per bout</h2>\n";
  summary_table(h, rows, disc);
  h << "<h3 id=\"agreement-h\">Within the combined uncertainty?</h3>\n" << agreement_html(rows);
  if (!across.empty()) {
    h << "<h2 id=\"across\">Across bouts</h2>\n<div class=\"grid\">\n";
    for (const FigureOut& f : across) figure_html(h, f, link);
    h << "</div>\n";
  }
  for (size_t i = 0; i < run.bouts.size(); ++i) {
    const Bout& b = run.bouts[i];
    h << "<h2 id=\"bout-" << esc(b.name) << "\">Bout " << esc(b.name) << "</h2>\n";
    if (!b.failure.empty()) h << "<p class=\"missing\"><b>koi run failed on this bout:</b> " << esc(b.failure) << "</p>\n";
    if (b.has_fit) parameter_table(h, b);
    metrics_list(h, rows[i], disc[i]);
    discretization_html(h, b, disc[i]);
    result_table(h, b, disc[i]);
    for (const FigureOut& f : per_bout[i]) figure_html(h, f, link);
    if (!b.missing.empty()) {
      h << "<div class=\"missing\"><b>Missing for this bout:</b><ul>";
      for (const std::string& m : b.missing) h << "<li><code>" << esc(m) << "</code></li>";
      h << "</ul></div>\n";
    }
  }
  provenance(h, run.run);
  if (!missing.empty()) {
    h << "<h2 id=\"missing\">Missing pieces</h2>\n<div class=\"missing\"><ul>";
    for (const std::string& m : missing) h << "<li><code>" << esc(m) << "</code></li>";
    h << "</ul></div>\n";
  }
  h << "</body></html>\n";
  return h.str();
}

}  // namespace koi::report::detail
