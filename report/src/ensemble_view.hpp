// The fit-propagated uncertainty of a bout's prediction in the report: the members of
// `koi run --ensemble N` (sim/ensemble.json, koi.ensemble/1, and sim/ensemble/<k>/timeseries.csv)
// and, where `--verify` wrote one, the discretization error of sim/verification.json.
#pragma once

#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "koi/plot.hpp"
#include "koi/report.hpp"

namespace koi::report::detail {

// One reported quantity over the members (koi.ensemble/1's quantities.<q>: the last cycle's).
struct EnsembleQuantity {
  double nominal = kNaN, mean = kNaN, sd = kNaN, q025 = kNaN, q975 = kNaN;
  int n = 0;
};

struct BoutEnsemble {
  std::string path;  // sim/ensemble.json
  std::string kind;  // "fit" or "sensitivity"
  int members = 0, members_ok = 0;
  std::map<std::string, EnsembleQuantity> quantities;
  std::vector<Track> tracks;  // the finished members, t in the bout's fitted T
  // The c.m. band (world L) at times t_T: the members' mean and the 95 % interval's half-widths
  // ((q975 − q025) / 2 of ensemble.json).
  std::vector<double> t_T, x_mean_L, y_mean_L, x_half_L, y_half_L;
};

// The ensemble of a simulation folder, or nullopt when it has no ensemble.json. A malformed
// file is a ReportError naming it; members without a timeseries are left out.
std::optional<BoutEnsemble> load_ensemble(const std::string& sim_dir, double T_s, double length_m);

// verification.json's discretization band (koi.verification/1's band_abs: the fine grid's GCI,
// Celik et al. 2008, where the convergence allows one) of U_a as a fraction of its fine-grid
// value (values[0]) and of the net turn in degrees; NaN where the folder has none.
struct DiscretizationBand {
  double speed_fraction = kNaN, turning_deg = kNaN;
};
DiscretizationBand load_discretization_band(const std::string& sim_dir);

struct Bout;
struct BoutRow;
// The members' predicted mean speed and turning over the row's comparison window (each member
// compared with the tracked track as the nominal is): their 95 % half-widths, and the
// combination with the discretization band and the tracked error bars that decides whether
// tracked and predicted agree (docs/report.md, "Uncertainty").
void add_uncertainty(const Bout& b, const Track& tracked, BoutRow& row);
// The members' c.m. paths and the 95 % crosses of the band, in the trajectory figure's frame.
void add_ensemble_band(plot::Figure& f, const Bout& b, double ox, double oy);
// The members' histories of one quantity (y_of a member's track) as faint lines, drawn first.
void add_member_lines(plot::Figure& f, const Bout& b, const std::function<std::vector<double>(const Track&)>& y_of);
// The agreement table: per bout and quantity, |predicted − tracked| against the combined 95 %.
std::string agreement_html(const std::vector<BoutRow>& rows);
// " ± 0.012 (fit)" for a finite half-width, else "".
std::string plus_minus(double half_width, const char* what, int precision = 2);

}  // namespace koi::report::detail
