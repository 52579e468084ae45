// Helpers shared by the koi subcommands: one-line errors, a terminal progress line, the
// interrupt flag that lets long stages stop cleanly on Ctrl-C, and the rule that no output
// overwrites an input (docs/pipeline.md, "Errors and safety").
#pragma once

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <string>
#include <vector>

#include "koi/formats.hpp"

namespace CLI {
class App;
}

namespace koi::cli {

// Thrown by a subcommand for a user-facing error; main prints "koi <cmd>: <what>" and exits 1.
struct Error : std::runtime_error {
  using std::runtime_error::runtime_error;
};
// Thrown when a command stopped on Ctrl-C after saving what it had; main exits with 130.
struct Interrupted : Error {
  using Error::Error;
};

// One file or folder a command reads or writes, with the argument it came from (for the message).
struct PathArg {
  std::string flag, path;
};
// Refuses (Error) an output that is the same file as an input or as another output. Paths are
// compared resolved (symbolic links, "..", hard links), so `koi track V -o ./x/../V` is caught
// too; empty paths are skipped. Call it before anything is written.
void check_distinct_paths(const std::vector<PathArg>& inputs, const std::vector<PathArg>& outputs);
// Refuses an output folder that exists as something other than a folder.
void check_output_folder(const PathArg& folder);
// The outputs a command writes under a folder with fixed names, for check_distinct_paths.
std::vector<PathArg> outputs_in(const PathArg& folder, const std::vector<std::string>& names);

// A single progress line, redrawn in place on a terminal (stderr) and silent when piped.
class ProgressLine {
 public:
  explicit ProgressLine(std::string label);
  ~ProgressLine();
  // fraction in [0, 1]; detail is appended (e.g. "812 fps").
  void update(double fraction, const std::string& detail = "");
  void finish(const std::string& detail = "");
  static bool enabled();

 private:
  std::string label_;
  std::chrono::steady_clock::time_point start_, last_;
  bool active_ = false;
};

// Set when SIGINT arrives (install_interrupt_handler); long loops poll it and stop after writing
// what they have finished.
extern std::atomic<bool> interrupted;
// The command line as typed (recorded in provenance).
extern std::string invocation;
void install_interrupt_handler();

// One warning line on stderr when tracking found the video truncated (meta "truncated").
void warn_if_truncated(const MidlineSet& midlines, const std::string& input, const std::string& output);

// Adds a finiteness check to every floating-point option of app's subcommands: CLI11's
// PositiveNumber and Range let "nan" through (every comparison with NaN is false), and a NaN
// then fails the `> 0` tests that mean "given" and is silently dropped.
void require_finite_numbers(CLI::App& app);

}  // namespace koi::cli
