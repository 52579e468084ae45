// The report's figures and its HTML page, built from a loaded run folder.
#pragma once

#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "koi/report.hpp"
#include "run_folder.hpp"

namespace koi::report::detail {

// A figure saved as <figures_dir>/<stem>.svg and .png; the page inlines `svg`.
struct FigureOut {
  std::string stem, caption, svg;
};

// One bout's comparison, as the summary table and the across-bout figures need it.
struct BoutRow {
  std::string name, mode;
  bool compared = false;
  std::string problem;  // why there is no comparison
  TrajectoryMetrics metrics;
  double T_s = kNaN;
  double turning_tracked_ci_deg = kNaN, turning_predicted_ci_deg = kNaN;       // 95 % half-widths
  double speed_tracked_ci_L_per_T = kNaN, speed_predicted_ci_L_per_T = kNaN;  // 95 % half-widths
  // Parts of the predicted ones (ensemble_view.hpp): fit-propagated (koi run --ensemble) and
  // discretization (verification.json); the predicted ones are their root-sum-square.
  int ensemble_members = 0;
  double speed_fit_ci_L_per_T = kNaN, turning_fit_ci_deg = kNaN;
  double speed_gci_L_per_T = kNaN, turning_gci_deg = kNaN;
  // The members' 95 % half-widths of the comparison's other metrics (no discretization band:
  // verification.json holds the final position, not the distance to the tracked path).
  double rms_distance_fit_ci_L = kNaN, final_heading_fit_ci_deg = kNaN;
};

BoutRow compare_bout(const Bout& b);
std::vector<FigureOut> bout_figures(const Run& run, const Bout& b, const BoutRow& row, const std::string& figures_dir);
std::vector<FigureOut> across_figures(const std::vector<BoutRow>& rows, const std::string& figures_dir);

std::string html_page(const Run& run, const std::vector<BoutRow>& rows,
                      const std::vector<std::vector<FigureOut>>& per_bout, const std::vector<FigureOut>& across,
                      const std::vector<std::string>& missing, const std::string& figures_link);

std::string fmt(double v, int precision = 3);  // "n/a" for NaN
extern const char* const kPageStyle;  // the pages' inline CSS (run report and batch index)

// The fit's warnings, and the request for --flow-velocity when the fish holds station
// (fit_notes.cpp).
void fit_notes_html(std::ostringstream& h, const Bout& b);

// A bout's discretization uncertainty from sim/verification.json (uncertainty_view.cpp).
struct VerifiedQuantity {
  double value = kNaN, band_abs = kNaN, phi_ext = kNaN, p = kNaN;  // fine-grid value ± band_abs
  std::string kind, unit;
};
struct Discretization {
  bool estimated = false;  // a verification.json that result.json points to
  bool stale = false;      // a verification.json that result.json does not point to (ignored)
  std::string path;
  int cells_per_length = 0;  // of the simulation shown (result.json)
  std::vector<int> grids;
  std::map<std::string, VerifiedQuantity> quantities;
};
Discretization load_discretization(const Bout& b);  // ReportError naming a malformed file
// " ± band (discretization of KEY: kind)" for a value shown next to the quantity KEY; with
// `relative` the band is scaled by shown / fine-grid value. Empty when not estimated.
std::string plus_minus(const Discretization& d, const std::string& key, double shown, bool relative, int precision = 2);
// The per-bout table, or the note that the numerical error was not estimated.
// The ± of a last-cycle quantity KEY of result.json in words, both parts named ("± 0.044
// discretization, ± 0.003 fit", "discretization not estimated (divergent), ± 0.003 fit"), or
// "not estimated" when neither was (and for every figure --verify and --ensemble do not measure).
std::string uncertainty_words(const Bout& b, const Discretization& d, const std::string& key);
void discretization_html(std::ostringstream& h, const Bout& b, const Discretization& d);

}  // namespace koi::report::detail
