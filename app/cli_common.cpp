#include "cli_common.hpp"

#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <unistd.h>

#include <CLI/CLI.hpp>

namespace koi::cli {

namespace fs = std::filesystem;

namespace {
bool same_file(const std::string& a, const std::string& b) {
  std::error_code ea, eb;
  // Existing files: the same inode, which also catches hard links and symbolic links.
  if (fs::exists(a, ea) && fs::exists(b, eb)) return fs::equivalent(a, b, ea);
  // A file still to be written: the same resolved path.
  return fs::weakly_canonical(fs::absolute(a, ea), ea) == fs::weakly_canonical(fs::absolute(b, eb), eb);
}
}  // namespace

void check_distinct_paths(const std::vector<PathArg>& inputs, const std::vector<PathArg>& outputs) {
  for (std::size_t i = 0; i < outputs.size(); ++i) {
    const PathArg& out = outputs[i];
    if (out.path.empty()) continue;
    for (const PathArg& in : inputs)
      if (!in.path.empty() && same_file(out.path, in.path))
        throw Error(out.path + ": " + out.flag + " would overwrite " + in.flag + " (" + in.path +
                    "); koi never writes over its inputs, choose another output");
    for (std::size_t k = 0; k < i; ++k)
      if (!outputs[k].path.empty() && same_file(out.path, outputs[k].path))
        throw Error(out.path + ": " + out.flag + " and " + outputs[k].flag + " name the same file (" +
                    outputs[k].path + "); give each output its own path");
  }
}

void check_output_folder(const PathArg& folder) {
  std::error_code ec;
  if (fs::exists(folder.path, ec) && !fs::is_directory(folder.path, ec))
    throw Error(folder.path + ": " + folder.flag + " must be a folder, but a file of that name exists");
}

std::vector<PathArg> outputs_in(const PathArg& folder, const std::vector<std::string>& names) {
  std::vector<PathArg> out{folder};
  for (const auto& n : names) out.push_back({folder.flag, (fs::path(folder.path) / n).string()});
  return out;
}

std::atomic<bool> interrupted{false};
std::string invocation;

void install_interrupt_handler() {
  std::signal(SIGINT, [](int) {
    if (interrupted.exchange(true)) std::_Exit(130);  // second Ctrl-C: stop now
  });
}

void warn_if_truncated(const MidlineSet& m, const std::string& input, const std::string& output) {
  if (!m.meta.contains("truncated")) return;
  const auto& t = m.meta.at("truncated");
  std::fprintf(stderr,
               "warning: %s: the video is truncated: the container announces %d frames, the file ends %d frames "
               "early (flagged in %s)\n",
               input.c_str(), t.value("frames_announced", 0), t.value("frames_missing_at_end", 0), output.c_str());
}

void require_finite_numbers(CLI::App& app) {
  const CLI::Validator finite(
      [](std::string& text) {
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        // Text that is not a number is left to CLI11's own conversion error.
        if (end == text.c_str() || *end != '\0' || std::isfinite(v)) return std::string();
        return "must be a finite number (got " + text + ")";
      },
      "FINITE");
  for (CLI::App* sub : app.get_subcommands({})) {
    for (CLI::Option* o : sub->get_options())
      if (o->get_type_name().starts_with("FLOAT")) o->check(finite);  // "FLOAT:POSITIVE" with a validator
    require_finite_numbers(*sub);
  }
}

bool ProgressLine::enabled() { return isatty(fileno(stderr)) != 0; }

ProgressLine::ProgressLine(std::string label)
    : label_(std::move(label)), start_(std::chrono::steady_clock::now()), last_(start_) {}

ProgressLine::~ProgressLine() {
  if (active_) std::fputs("\n", stderr);
}

void ProgressLine::update(double fraction, const std::string& detail) {
  if (!enabled()) return;
  auto now = std::chrono::steady_clock::now();
  if (active_ && now - last_ < std::chrono::milliseconds(100) && fraction < 1.0) return;
  last_ = now;
  active_ = true;
  double elapsed = std::chrono::duration<double>(now - start_).count();
  double eta = fraction > 1e-6 ? elapsed * (1.0 - fraction) / fraction : 0.0;
  std::fprintf(stderr, "\r\033[K%s %5.1f%%  %s  elapsed %.0fs, eta %.0fs", label_.c_str(),
               100.0 * fraction, detail.c_str(), elapsed, eta);
  std::fflush(stderr);
}

void ProgressLine::finish(const std::string& detail) {
  if (!enabled()) return;
  double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  std::fprintf(stderr, "\r\033[K%s done in %.1fs %s\n", label_.c_str(), elapsed, detail.c_str());
  active_ = false;
}

}  // namespace koi::cli
