// The discretization uncertainty of each bout's simulation, from bouts/<bout>/sim/verification.json
// (koi.verification/1, written by `koi run --verify`; docs/formats.md), or, without it, a plain
// statement that the numerical error was not estimated and what the default grid is known to miss.
#include <cmath>
#include <filesystem>
#include <sstream>

#include "koi/plot.hpp"
#include "page.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace koi::report::detail {

namespace {

std::string esc(const std::string& s) { return plot::xml_escape(s); }

double num(const json& j, const char* key) {
  return j.is_object() && j.contains(key) && j.at(key).is_number() ? j.at(key).get<double>() : kNaN;
}

// Each kind's word in the page: what the ± means, or why there is none.
std::string kind_words(const std::string& kind) {
  if (kind == "monotonic") return "fine-grid GCI";
  if (kind == "oscillatory") return "oscillatory with the grid: half the range of the three grids, not a GCI";
  if (kind == "grid_independent") return "equal on the three grids";
  if (kind == "divergent") return "divergent with the grid: not estimated";
  if (kind == "no_order") return "no observed order found: not estimated";
  if (kind == "fine_pair_equal") return "two finer grids equal, coarsest not: not estimated";
  if (kind == "unreasonable_order") return "observed order implausible (outside half to twice the scheme's): formal order with safety factor 3, not a GCI";
  return kind + ": not estimated";
}

// The quantities a bout's prediction reports, in the paper's words: the last cycle's figures of
// result.json (for a koi run bout, its one cycle) and the c.m. at the end, the keys that
// koi.verification/1 and koi.ensemble/1 share.
struct ReportedQuantity {
  const char* key;
  const char* words;
  const char* unit;
};
constexpr ReportedQuantity kReported[] = {
    {"U_a_L_per_T", "U<sub>a</sub>, mean speed over the cycle", "L/T"},
    {"turning_burst_deg", "θ<sub>b</sub>, turn at the burst's end", "°"},
    {"turning_min_deg", "θ<sub>min</sub>, most clockwise heading", "°"},
    {"turning_deg", "θ<sub>t</sub>, net turn", "°"},
    {"C_P", "C<sub>P</sub>, power coefficient", "½ρL⁴/T³ per unit span"},
    {"froude_efficiency", "Froude efficiency", "1"},
    {"final_x_L", "final c.m. x (world)", "L"},
    {"final_y_L", "final c.m. y (world)", "L"},
};

// A quantity named in a sentence, e.g. "mean speed over the cycle U<sub>a</sub>" for
// U_a_L_per_T (the key where unknown).
std::string sentence_words(const std::string& key) {
  for (const ReportedQuantity& rq : kReported)
    if (key == rq.key) {
      const std::string w = rq.words;
      const size_t comma = w.find(", ");
      return comma == std::string::npos ? w : w.substr(comma + 2) + " " + w.substr(0, comma);
    }
  return esc(key);
}

}  // namespace

Discretization load_discretization(const Bout& b) {
  Discretization d;
  d.path = (fs::path(b.dir) / "sim" / "verification.json").string();
  if (b.result && b.result->contains("cells_per_length") && b.result->at("cells_per_length").is_number())
    d.cells_per_length = b.result->at("cells_per_length").get<int>();
  // Only a result.json that points to the file is verified by it: a later run into the same
  // folder without --verify rewrites result.json and leaves an older verification.json behind.
  const bool pointed = b.result && b.result->is_object() && b.result->contains("verification");
  if (!fs::exists(d.path)) return d;
  if (!pointed) {
    d.stale = true;
    return d;
  }
  json j;
  try {
    j = json::parse(koi::read_file(d.path));
  } catch (const json::parse_error& e) {
    throw ReportError(d.path + ": malformed JSON at byte " + std::to_string(e.byte));
  }
  if (!j.is_object() || j.value("format", "") != "koi.verification/1" || !j.contains("quantities") ||
      !j.at("quantities").is_object())
    throw ReportError(d.path + ": not a koi.verification/1 file (format or quantities missing)");
  if (j.contains("grids") && j.at("grids").is_array())
    for (const json& g : j.at("grids"))
      if (g.is_object() && g.contains("cells_per_length")) d.grids.push_back(g.at("cells_per_length").get<int>());
  for (const auto& [key, q] : j.at("quantities").items()) {
    VerifiedQuantity v;
    v.value = q.contains("values") && q.at("values").is_array() && !q.at("values").empty() && q.at("values")[0].is_number()
                  ? q.at("values")[0].get<double>()
                  : kNaN;
    v.band_abs = num(q, "band_abs");
    v.phi_ext = num(q, "phi_ext");
    v.p = num(q, "p");
    v.kind = q.value("kind", "");
    v.unit = q.value("unit", "");
    d.quantities[key] = v;
  }
  d.estimated = true;
  return d;
}

std::string plus_minus(const Discretization& d, const std::string& key, double shown, bool relative, int precision) {
  if (!d.estimated) return "";
  const auto it = d.quantities.find(key);
  if (it == d.quantities.end()) return "";
  const VerifiedQuantity& q = it->second;
  if (!std::isfinite(q.band_abs))
    return " <span class=\"small\">(discretization of " + sentence_words(key) + ": " + esc(kind_words(q.kind)) + ")</span>";
  // A relative band carries the GCI of the cycle's quantity over to the value shown (e.g. the mean
  // speed over the comparison window against the cycle-averaged U_a).
  const double band = relative && q.value != 0 ? std::abs(shown * q.band_abs / q.value) : q.band_abs;
  return " ± " + fmt(band, precision) + " <span class=\"small\">(discretization of " + sentence_words(key) + ": " +
         esc(kind_words(q.kind)) + ")</span>";
}

namespace {


// The value the simulation shown predicts: its result.json (the fine grid's under --verify), or
// for the final position the last timeseries row.
double predicted_value(const Bout& b, const std::string& key) {
  if (key == "final_x_L" || key == "final_y_L") {
    if (!b.timeseries) return kNaN;
    const std::vector<double>& c = b.timeseries->col(key == "final_x_L" ? "x_L" : "y_L");
    return c.empty() ? kNaN : c.back();
  }
  if (!b.result || !b.result->is_object() || !b.result->contains("last_cycle")) return kNaN;
  return num(b.result->at("last_cycle"), key.c_str());
}

// Whether a band may be read as a bound on the error. Only Celik's GCI of a monotonic quantity
// whose observed order is plausible is one; the oscillatory spread and the formal-order
// fallback of an implausible order only say how unsettled the value is: on the HT case at
// 192/147/113 cells/L such bands missed the 768 cells/L burst turn, most clockwise heading and
// C_P (docs/validation.md, "Discretization error of the default grid").
bool band_is_a_bound(const VerifiedQuantity& q) { return q.kind == "monotonic" || q.kind == "grid_independent"; }

std::string interval95(const EnsembleQuantity& e, int precision) {
  if (!std::isfinite(e.q025) || !std::isfinite(e.q975)) return "";
  return "± " + fmt(0.5 * (e.q975 - e.q025), precision) + " <span class=\"small\">(" + fmt(e.q025, 4) + " … " +
         fmt(e.q975, 4) + ", " + std::to_string(e.n) + " members)</span>";
}

}  // namespace

std::string uncertainty_words(const Bout& b, const Discretization& d, const std::string& key) {
  bool known = false;
  for (const ReportedQuantity& rq : kReported) known = known || key == rq.key;
  if (!known) return "not estimated";
  // Both parts named, so that a missing one is not hidden by the other.
  std::string disc = d.estimated ? "discretization not estimated (not in verification.json)"
                                 : "discretization not estimated (no --verify)";
  bool any = false;
  if (const auto it = d.quantities.find(key); d.estimated && it != d.quantities.end()) {
    if (std::isfinite(it->second.band_abs)) {
      disc = "± " + fmt(it->second.band_abs, 2) + " discretization" + (band_is_a_bound(it->second) ? "" : " (not a bound, †)");
      any = true;
    } else {
      disc = "discretization not estimated (" + it->second.kind + ")";
    }
  }
  std::string fit = "fit not estimated (no --ensemble)";
  if (b.ensemble && b.ensemble->kind != "sensitivity")
    if (const auto it = b.ensemble->quantities.find(key); it != b.ensemble->quantities.end()) {
      const EnsembleQuantity& e = it->second;
      if (std::isfinite(e.q025) && std::isfinite(e.q975)) {
        fit = "± " + fmt(0.5 * (e.q975 - e.q025), 2) + " fit";
        any = true;
      }
    }
  return any ? disc + ", " + fit : "not estimated";
}

void discretization_html(std::ostringstream& h, const Bout& b, const Discretization& d) {
  if (!b.timeseries) return;
  const bool fit_ensemble = b.ensemble && b.ensemble->kind != "sensitivity" && !b.ensemble->quantities.empty();
  const bool sensitivity = b.ensemble && b.ensemble->kind == "sensitivity" && !b.ensemble->quantities.empty();
  if (!d.estimated) {
    h << "<p class=\"note discretization\"><b>Numerical error not estimated.</b> This bout was simulated without "
         "<code>--verify</code>";
    if (d.stale) h << " (the <code>sim/verification.json</code> there belongs to an earlier run)";
    h << ", so the predicted numbers carry no discretization error bar. At "
      << (d.cells_per_length > 0 ? std::to_string(d.cells_per_length) : std::string("its"))
      << " cells per body length, know what the grid misses: at the default 192 cells/L the HT case's cycle-averaged "
         "speeds are 13–17 % below those at 768 cells/L, and the net turn of later cycles moves by several degrees "
         "between grids (docs/validation.md, \"Self-propelled fish\"). <code>koi run --verify</code> estimates it.";
    if (!b.ensemble) h << " The fit's own error was not propagated either (<code>koi run --ensemble N</code> does).";
    h << "</p>\n";
    if (!fit_ensemble && !sensitivity) return;
  }
  h << "<table class=\"uncertainty\"><tr><th class=\"l\">predicted (" << (d.estimated ? "fine grid, " : "")
    << d.cells_per_length << " cells/L)</th><th>value</th><th>± discretization</th><th class=\"l\">convergence (observed order"
       ", extrapolated)</th><th>± fit, 95 %</th><th>± sensitivity, 95 %</th><th class=\"l\">unit</th></tr>\n";
  bool footnote = false, unbounded = false;
  for (const ReportedQuantity& rq : kReported) {
    const auto vq = d.estimated ? d.quantities.find(rq.key) : d.quantities.end();
    const VerifiedQuantity* v = vq == d.quantities.end() ? nullptr : &vq->second;
    const EnsembleQuantity* e = nullptr;
    if (b.ensemble)
      if (const auto it = b.ensemble->quantities.find(rq.key); it != b.ensemble->quantities.end()) e = &it->second;
    // The fine-grid value the band belongs to (the simulation shown), else the ensemble's nominal run.
    const double value = v && std::isfinite(v->value) ? v->value
                         : e && std::isfinite(e->nominal) ? e->nominal
                                                          : predicted_value(b, rq.key);
    if (!std::isfinite(value) && !v && !e) continue;  // e.g. the burst turn of a cruising fish
    h << "<tr data-quantity=\"" << rq.key << "\"><td class=\"l\">" << rq.words << "</td><td>" << fmt(value, 4) << "</td>";
    if (!d.estimated)
      h << "<td class=\"na\">not estimated (no --verify)</td><td class=\"l\"></td>";
    else if (!v)
      h << "<td class=\"na\">not estimated (not in verification.json)</td><td class=\"l\"></td>";
    else {
      h << "<td class=\"band\">";
      if (std::isfinite(v->band_abs)) {
        h << "± " << fmt(v->band_abs, 2);
        if (!band_is_a_bound(*v)) h << " <span class=\"indicative\">†</span>", footnote = true;
      } else {
        h << "not estimated";
        unbounded = true;
      }
      h << "</td><td class=\"l\">" << esc(kind_words(v->kind));
      if (std::isfinite(v->p)) h << "; p = " << fmt(v->p, 3);
      if (std::isfinite(v->phi_ext)) h << "; extrapolated " << fmt(v->phi_ext, 4);
      h << "</td>";
    }
    const std::string fit = fit_ensemble && e ? interval95(*e, 2) : "";
    h << "<td" << (fit.empty() ? " class=\"na\">" : ">") << (fit.empty() ? "not estimated (no --ensemble)" : fit) << "</td>";
    const std::string sens = sensitivity && e ? interval95(*e, 2) : "";
    h << "<td" << (sens.empty() ? " class=\"na\">" : ">") << (sens.empty() ? "not measured" : sens) << "</td>";
    h << "<td class=\"l\">" << rq.unit << "</td></tr>\n";
  }
  h << "</table>\n<p class=\"small\">";
  if (d.estimated) {
    h << "Discretization: three grids (";
    for (size_t i = 0; i < d.grids.size(); ++i) h << (i ? ", " : "") << d.grids[i];
    h << " cells/L), Celik et al. 2008's procedure with safety factor 1.25 (<code>sim/verification.json</code>); "
         "the finest grid is the simulation shown. ";
  }
  if (unbounded)
    h << "Where the discretization error is not estimated, know what the grid misses: at the default 192 cells/L "
         "the HT case's cycle-averaged speeds are 13–17 % below those at 768 cells/L and later cycles' turns move by "
         "degrees between grids (docs/validation.md). ";
  if (footnote)
    h << "† Not a bound on the error: at these grids the quantity oscillates with the grid or its observed order lies "
         "outside half to twice the scheme's, so the three grids are not in the asymptotic range and the band only says "
         "how unsettled the value is (on the HT case such bands at 192/147/113 cells/L missed the 768 cells/L burst turn, "
         "most clockwise heading and C<sub>P</sub>; docs/swimmer.md, \"Discretization error\"). ";
  if (fit_ensemble)
    h << "Fit: half the 2.5–97.5 % range of the <code>koi run --ensemble</code> members (Eq. (1) drawn from the fit's "
         "covariance; with 16 members it covers about 85 % on average), the range in brackets. ";
  h << "Sensitivity: the spread of runs whose start is perturbed by 1e-6 (<code>koi simulate --sensitivity N</code>)"
    << (sensitivity ? "." : ", not measured for this bout.") << "</p>\n";
}

}  // namespace koi::report::detail
