// koi report: the validation report of a run folder (HTML with inline figures + PNG/SVG files).
#include <cstdio>
#include <filesystem>
#include <memory>

#include <CLI/CLI.hpp>

#include "cli_common.hpp"
#include "koi/report.hpp"

namespace koi::cli {

void register_report(CLI::App& app) {
  struct Args {
    std::string dir, output;
  };
  auto args = std::make_shared<Args>();
  auto* cmd = app.add_subcommand(
      "report", "Build the validation report of a run folder: tracked vs predicted motion per bout, agreement across "
                "bouts, provenance");
  cmd->add_option("dir", args->dir, "Run folder written by koi run (holds run.json, tracking/, bouts/)")->required();
  cmd->add_option("-o,--output", args->output,
                  "HTML file to write (default: DIR/report.html); the figures always go to DIR/report/ as PNG and SVG "
                  "(PNG at 2 px per SVG px)");
  cmd->callback([args] {
    if (!args->output.empty()) {
      namespace fs = std::filesystem;
      check_distinct_paths({{"the run folder", args->dir}}, {{"-o", args->output}});
      // Every file already in the run folder is an input of the report, except the report itself.
      std::error_code ec;
      const std::string out = fs::weakly_canonical(fs::absolute(args->output), ec).string();
      const std::string in = (fs::weakly_canonical(fs::absolute(args->dir), ec) / "").string();
      if (fs::is_regular_file(args->output, ec) && out.starts_with(in) && out != in + "report.html")
        throw Error(args->output + ": -o is a file of the run folder " + args->dir +
                    "; koi never writes over its inputs, choose another output");
    }
    ProgressLine progress("report " + args->dir);
    koi::report::ReportOptions o;
    o.html_path = args->output;
    o.progress = [&](double f, const std::string& what) { progress.update(f, what); };
    const koi::report::ReportSummary s = koi::report::build_report(args->dir, o);
    progress.finish();
    std::printf("wrote %s (%d figures, also as PNG and SVG in %s; %d of %d bouts compared)\n", s.html_path.c_str(),
                s.figures, s.figures_dir.c_str(), s.bouts_compared, s.bouts);
    if (!s.missing.empty())
      std::printf("%zu optional piece%s missing (listed in the report), first: %s\n", s.missing.size(),
                  s.missing.size() == 1 ? "" : "s", s.missing.front().c_str());
  });
}

}  // namespace koi::cli
