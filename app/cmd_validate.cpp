// koi validate CASE: runs a published benchmark case with the solver and prints computed versus
// published values (docs/validation.md).
#include <cstdio>
#include <string>

#include <CLI/CLI.hpp>

#include "cli_common.hpp"
#include "koi/validation.hpp"

namespace koi::cli {

void register_validate(CLI::App& app) {
  struct Opts {
    std::string name;
    int resolution = 0;
    double duration = 1.0;
    bool json = false;
    std::string output_dir;
  };
  auto opts = std::make_shared<Opts>();
  std::string cases;
  for (const auto& c : solver::validation_cases()) cases += (cases.empty() ? "" : ", ") + c;
  auto* cmd = app.add_subcommand("validate", "Run a solver benchmark case and compare with published values");
  cmd->add_option("case", opts->name, "benchmark case: " + cases)->required();
  cmd->add_option("--resolution", opts->resolution,
                  "grid override: cells per cylinder diameter, or cells per 2π side for taylor-green "
                  "(0 = the case's full resolution)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--duration-scale", opts->duration,
                  "fraction of the case's simulated time to run (dimensionless, 1 = published length)")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--json", opts->json, "print one JSON object instead of the table");
  cmd->add_option("-o,--output", opts->output_dir,
                  "folder for forces.csv (N/m, s), fields.vtk and vorticity.png of the final state");
  cmd->callback([opts] {
    if (!opts->output_dir.empty()) check_output_folder({"-o", opts->output_dir});
    solver::ValidationOptions vo;
    vo.resolution = opts->resolution;
    vo.duration_scale = opts->duration;
    vo.output_dir = opts->output_dir;
    auto progress = std::make_shared<ProgressLine>("validate " + opts->name);
    vo.progress = [progress](double f, const std::string& detail) {
      if (interrupted) throw Interrupted("interrupted");
      progress->update(f, detail);
    };
    solver::ValidationResult r;
    try {
      r = solver::run_validation(opts->name, vo);
    } catch (const std::invalid_argument& e) {
      throw Error(e.what());
    }
    progress->finish();
    std::string out = opts->json ? solver::to_json(r) + "\n" : solver::to_text(r);
    std::fputs(out.c_str(), stdout);
    std::fflush(stdout);
    // A script (or CI) must not read a failed comparison as a success: the table above says which
    // value missed its published range.
    if (!r.pass)
      throw Error(opts->name + ": a computed value lies outside its published range (\"pass\": false above)");
  });
}

}  // namespace koi::cli
