// Benchmark cases behind `koi validate` and the solver tests: each runs the solver on a published
// configuration and compares the computed numbers with the published ones (docs/validation.md).
#pragma once

#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace koi::solver {

struct ValidationOptions {
  int resolution = 0;            // cells per diameter (cylinders) or per 2π (Taylor–Green); 0: default
  double duration_scale = 1.0;   // fraction of the case's default simulated time (coarse tests)
  std::string output_dir;        // forces.csv, vorticity.png, fields.vtk; empty: none
  int threads = 0;               // OpenMP threads (0: default)
  std::function<void(double fraction, const std::string& detail)> progress;  // may be empty
};

struct Quantity {
  std::string key;
  double computed = 0.0;
  double reference = 0.0;                  // the published value (or the centre of their spread)
  double accept_lo = 0.0, accept_hi = 0.0; // passes when computed lies in [lo, hi]
  bool checked = true;                     // false: reported only
};

// One published source a case is compared with. Most of the papers could not be opened from this
// project's sessions; `found_in` then names the secondary source the numbers were read from.
struct PublishedReference {
  std::string source;    // the publication, e.g. "Calhoun 2002, J. Comput. Phys. 176:231"
  std::string found_in;  // where the values were read (a table quoting the paper); "" for an exact solution
  std::vector<std::pair<std::string, double>> values;  // Quantity key -> published value
};

struct ValidationResult {
  std::string case_name;
  int resolution = 0;
  std::string resolution_note;  // e.g. "16 cells per diameter, 320×240 cells"
  std::vector<Quantity> quantities;
  std::string reference_source;              // one line naming the sources and the pass criterion
  std::vector<PublishedReference> references;  // each source with its values (published_references)
  bool pass = false;
  long steps = 0;
  double wall_s = 0.0;
};

std::vector<std::string> validation_cases();
// The published drag history the impulsive-cylinder-re550 case is compared with: Koumoutsakos &
// Leonard (1995), digitized by cuIBM, as (T = U t / R, C_D) pairs (data/reference/README.md).
std::vector<std::pair<double, double>> koumoutsakos_leonard_re550_cd();
// The published sources a case is compared with; for the cylinders in a uniform stream the accepted
// range of C_D, C_L and St is the spread of these values. Throws std::invalid_argument for an
// unknown case name.
std::vector<PublishedReference> published_references(const std::string& case_name);
// Throws std::invalid_argument for an unknown case name.
ValidationResult run_validation(const std::string& name, const ValidationOptions& options = {});
// A cylinder case (cylinder-re100, cylinder-re200) on the refined grid with 2 or 3 levels:
// options.resolution is the finest cells per diameter, at the cylinder and its near wake
// (docs/validation.md, "Refined grid"). Throws std::invalid_argument for another case.
ValidationResult run_refined_validation(const std::string& name, int levels, const ValidationOptions& options = {});
// {"case":..., "resolution":..., "computed":{...}, "reference":{...}, "accepted_range":{...},
//  "reference_source":..., "references":[{"source":..., "found_in":..., "values":{...}}], "pass":...}
// plus details (docs/validation.md).
std::string to_json(const ValidationResult& result);
std::string to_text(const ValidationResult& result);

}  // namespace koi::solver
