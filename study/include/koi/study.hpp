// koi::study — parameter studies of the self-propelled fish (the paper's Figs. 9–11; issue 20).
// A study file (koi.study/1, docs/formats.md) names a base case and the parameters to vary; every
// point of the sweep is one plain `koi simulate` run in DIR/points/<name>/ with its case file
// written there first, so any point can be rerun or inspected alone, locally (run_points) or by
// a workflow engine (write_snakefile). collect() turns the finished folders into DIR/study.csv
// and DIR/study.html with the paper's figures and claims. Layout and rules: docs/pipeline.md.
#pragma once

#include <atomic>
#include <filesystem>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "koi/formats.hpp"

namespace koi::study {

// A study file that is not a valid koi.study/1 ("<file>: <field> <problem>"), or a study folder
// that cannot be used.
struct StudyError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// One varied parameter: its name (one of kParameterNames) and the values of the sweep. Numbers
// are kept as numbers; `mode` holds "burst_and_coast" or "cruise".
struct Parameter {
  std::string name;
  std::vector<double> numbers;
  std::vector<std::string> modes;
  double burst_T_per_burst = 0.0;  // `bursts` only: burst duration per burst, units of T
  std::size_t size() const { return name == "mode" ? modes.size() : numbers.size(); }
  std::string value_text(std::size_t i) const;  // as in names and study.csv
};

// Parameters a study may vary and how each changes the base case (docs/formats.md):
//   A_max_L          kinematics.A_max_L (L)
//   bursts           burst count n: burst_T = n · burst_T_per_burst, tail_beats = n / 2
//   burst_T, coast_T burst envelope durations (T)
//   mode             burst_and_coast (the base's envelope) or cruise (steady, same A, λ, T)
//   reynolds         simulation.reynolds
//   cells_per_length simulation.cells_per_length (the grid)
inline const std::vector<std::string> kParameterNames = {"A_max_L", "bursts", "burst_T", "coast_T",
                                                         "mode", "reynolds", "cells_per_length"};
// The cycle averages of a point's result.json (`last_cycle`, docs/swimmer.md) a study can collect;
// "first_cycle_<name>" collects the first cycle's (from rest, `all_cycles[0]`).
inline const std::vector<std::string> kQuantityNames = {
    "U_a_L_per_T", "net_speed_L_per_T", "C_P", "froude_efficiency", "turning_deg", "turning_min_deg",
    "turning_max_deg", "turning_burst_deg", "C_T", "C_L", "C_M", "C_Df_burst", "C_Df_coast", "C_L_burst",
    "speed_min_L_per_T", "speed_max_L_per_T", "window_drift_L_per_T"};

// A figure of study.html: `scatter` draws y against x, one series per value of group_by (may be
// empty); `trajectories` draws each point's c.m. path (x_L, y_L from its timeseries.csv), one
// series per point, labelled by group_by.
struct FigureSpec {
  std::string type, title, x, y, group_by;
};

// A claim of the paper checked against the collected table (docs/formats.md lists the kinds).
struct ClaimSpec {
  std::string kind, text, x, y, than, group_by, a, b, relation;
  double lo = 0.0, hi = 0.0, tolerance = 0.0;
};

struct Spec {
  std::string path;            // the study file
  std::string name, title;
  std::string base_case_path;  // resolved against the study file's folder
  Case base;
  std::vector<Parameter> parameters;
  SimulationSettings simulation;  // overrides of the base's (0: keep the base's)
  int quick_cells_per_length = 48, quick_cycles = 2;
  // `koi study --cells-per-length N`: every point's grid, before --quick's (0: none). The same
  // study at a second resolution, into another folder.
  int cells_per_length_override = 0;
  std::vector<std::string> collect;
  std::vector<FigureSpec> figures;
  std::vector<ClaimSpec> claims;
  nlohmann::json provenance = nlohmann::json::object();
};

Spec read_spec(const std::string& path);

// One point of the sweep: its parameter values, its folder name and its case.
struct Point {
  std::string name;
  std::vector<std::size_t> index;  // into each Parameter's values
  Case c;
};
// Every point, in the order of the parameters (the last varies fastest). quick: coarse grid and
// few cycles (Spec::quick_*). Throws StudyError for a point whose case cannot exist.
// check_cases = false skips swimmer::check_case on each point (it deforms the body over a cycle,
// seconds under the sanitizers): only the study-spec fuzz target, which fuzzes the reader and the
// expansion, not the case check (fuzzed through read_case and koi simulate's tests), passes it.
std::vector<Point> expand_points(const Spec& spec, bool quick, bool check_cases = true);

// How a point is run: `<koi> simulate points/<name>/case.json -o points/<name> --threads <n>`, the
// same line for the local runner and the Snakefile.
struct RunSettings {
  std::string koi_executable;  // absolute path of the koi program
  int jobs = 1;                // points at once
  int threads_per_point = 1;
  bool quick = false;
  const std::atomic<bool>* stop = nullptr;
  // Called after every change: points done (before this run and now), running, failed, total,
  // and the estimated seconds left (< 0: unknown yet).
  std::function<void(int done, int running, int failed, int total, double eta_s)> progress;
};

// Writes DIR/points/<name>/case.json and command.sh for every point (a point whose case changed
// loses its old results). Returns the points.
std::vector<Point> prepare_points(const Spec& spec, const std::string& dir, const RunSettings& settings);

struct RunSummary {
  int total = 0, skipped = 0, finished = 0, failed = 0;
  bool interrupted = false;
};
// Runs every point that has no result yet, `jobs` at once, each as a child process of its own
// that dies with this one; a failed point's reason goes to its failed.txt and the others go on.
RunSummary run_points(const Spec& spec, const std::string& dir, const RunSettings& settings);

struct CollectSummary {
  std::string csv_path, html_path;
  int points = 0, finished = 0, failed = 0, missing = 0;
  int claims_hold = 0, claims_fail = 0, claims_untestable = 0;
};
// study.csv (one row per point: parameters, status, collected quantities, the reason of a
// failure) and study.html, both written atomically. Points without a result are listed as
// `missing`.
CollectSummary collect(const Spec& spec, const std::string& dir, bool quick);

// A child process of the koi program (run_child), for the local runner here and koi run FOLDER.
struct Child {
  int status = 0;  // waitpid's
  bool started = false;
  std::string error;  // why it could not be started
};
// fork + exec of argv (argv[0] a path) with its output appended to log and cwd as its working
// folder. The child is killed (SIGKILL) when the thread that started it ends, so a killed parent
// leaves no child running on: a rerun resumes its work from its checkpoint instead of racing a
// live one for the same folder.
Child run_child(const std::vector<std::string>& argv, const std::string& cwd, const std::string& log);
// The last non-blank line written to log from byte `from` on: koi's one-line error.
std::string last_line(const std::filesystem::path& log, std::size_t from);
std::string describe_exit(int status);  // "exit status N" or "killed by signal N"

// DIR/Snakefile: one rule per point calling koi simulate, and a final rule calling
// `koi study SPEC -o DIR --collect` (docs/pipeline.md, "Studies on Snakemake and SLURM").
std::string write_snakefile(const Spec& spec, const std::string& dir, const RunSettings& settings);
// A Python string literal for a Snakefile (JSON's escapes are Python's for these characters).
std::string python_string(const std::string& s);

}  // namespace koi::study
