// koi::report — the validation report of a run folder (docs/report.md): tracked versus
// predicted whole-body motion per bout (the paper's Figs. 4–8), agreement across bouts, and the
// run's provenance, as one self-contained HTML page plus every figure as PNG and SVG.
// It reads only files (the run-folder layout written by `koi run`), never another stage's code.
#pragma once

#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace koi::report {

// A folder that is not a run folder, or a malformed file in it (one line naming the file).
struct ReportError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Whole-body motion of the c.m. in body lengths L and periods T, from the bout start.
struct Track {
  std::vector<double> t_T, x_L, y_L;
  std::vector<double> speed_L_per_T;  // may be empty: then from the positions
  std::vector<double> heading_deg;    // heading of the c.m. frame, ccw from +x
  std::vector<double> turning_deg;    // heading change since the bout start; may be empty
};

// How well a predicted track follows the tracked one, on their common time window.
struct TrajectoryMetrics {
  int samples = 0;                    // points of the uniform comparison grid
  double window_start_T = kNaN, window_end_T = kNaN;
  double rms_distance_L = kNaN;       // RMS over time of |c.m. predicted − c.m. tracked|
  double path_length_L = kNaN;        // distance the tracked c.m. travelled in the window
  double rms_distance_per_path = kNaN;  // rms_distance_L / path_length_L ("L per L travelled")
  double final_distance_L = kNaN;
  double final_heading_error_deg = kNaN;  // predicted − tracked at the window end, in (−180, 180]
  double mean_speed_tracked_L_per_T = kNaN, mean_speed_predicted_L_per_T = kNaN;
  double mean_speed_error_pct = kNaN;     // 100 (predicted − tracked) / tracked
  double turning_tracked_deg = kNaN, turning_predicted_deg = kNaN;  // heading change over the window
  double turning_error_deg = kNaN;
};

// Throws ReportError when the tracks do not overlap in time (fewer than two common samples).
TrajectoryMetrics compare_tracks(const Track& tracked, const Track& predicted);

double wrap_deg(double angle_deg);                          // into (−180, 180]
std::vector<double> unwrap_deg(const std::vector<double>& angles_deg);
// Standard deviation of white measurement noise on a smooth signal, from second differences:
// Var(y[i+1] − 2y[i] + y[i−1]) = 6σ² for white noise, while a smooth trend contributes little.
double noise_sigma(const std::vector<double>& y);
// Coefficient of determination of y against the line y = x: 1 − Σ(y−x)² / Σ(x−x̄)².
// NaN with fewer than two points or when all x are equal.
double r_squared_identity(const std::vector<double>& x, const std::vector<double>& y);

struct ReportOptions {
  std::string html_path;  // default DIR/report.html; figures go to DIR/report/
  std::function<void(double fraction, const std::string& what)> progress;
};

struct ReportSummary {
  std::string html_path, figures_dir;
  int bouts = 0, bouts_compared = 0, figures = 0;
  std::vector<std::string> missing;  // optional pieces that were absent, as shown in the page
};

ReportSummary build_report(const std::string& run_dir, const ReportOptions& options = {});

// One video of a `koi run FOLDER -o DIR` batch (docs/pipeline.md, "A folder of videos").
struct IndexEntry {
  std::string video;    // its file name in FOLDER
  std::string run_dir;  // its run folder, relative to DIR
  std::string status;   // done, failed or not run
  std::string reason;   // a failure's one-line error
};
struct IndexSummary {
  std::string html_path, csv_path;
  int videos = 0, done = 0, failed = 0, not_run = 0, rows = 0;
};
// DIR/index.csv (kIndexCsvHeader; one row per bout of a finished run, one per video otherwise)
// and DIR/index.html (the same table, each run linked to its report.html), both atomically.
// A finished run folder that cannot be read is listed with the reader's message.
inline constexpr const char* kIndexCsvHeader =
    "video,status,frames,frames_tracked,bout,fit_status,mode,T_s,U_a_tracked_L_per_T,U_a_predicted_L_per_T,"
    "U_a_error_pct,turning_tracked_deg,turning_predicted_deg,run_folder,reason";
IndexSummary build_index(const std::string& dir, const std::vector<IndexEntry>& entries, const std::string& command);

// A CSV cell: quoted (RFC 4180) when it holds a comma, a quote or a line break.
std::string csv_field(const std::string& s);
// A number as a CSV cell with `precision` significant digits; empty when not finite.
std::string csv_number(double v, int precision);

}  // namespace koi::report
