// koi: video of a freely swimming fish → a validated fluid-dynamics simulation of that fish.
#include <cstdio>
#include <exception>
#include <filesystem>
#include <new>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "cli_common.hpp"
#include "koi_commands.hpp"

namespace {

// What the command works on (its first positional argument, e.g. the video or the case, else
// the first option naming an existing file, e.g. --manifest), named in messages of exceptions
// that do not name a file themselves.
std::string subject(const CLI::App* cmd) {
  for (const CLI::Option* o : cmd->get_options())
    if (o->get_positional() && o->count() > 0) return o->results().front();
  std::error_code ec;
  for (const CLI::Option* o : cmd->get_options())
    if (o->count() > 0 && std::filesystem::is_regular_file(o->results().front(), ec)) return o->results().front();
  return cmd->get_name();
}

// The last resort for an exception that escapes a worker thread or a noexcept function: one
// line and exit status 1 instead of "terminate called ..." and an abort (134).
[[noreturn]] void one_line_terminate() {
  std::string what = "unknown error";
  if (auto e = std::current_exception()) {
    try {
      std::rethrow_exception(e);
    } catch (const std::exception& x) {
      what = x.what();
    } catch (...) {
    }
  }
  std::fprintf(stderr, "koi: error: %s (uncaught, in a worker thread)\n", what.c_str());
  std::_Exit(1);
}

}  // namespace

int main(int argc, char** argv) {
  std::set_terminate(one_line_terminate);
  CLI::App app{"koi — from fish video to a self-propelled swimming simulation (Eq. 1 of Yang et al.)"};
  app.set_version_flag("--version", std::string("koi ") + KOI_VERSION);
  app.require_subcommand(1);
  koi::cli::register_all(app);
  koi::cli::require_finite_numbers(app);
  app.failure_message([](const CLI::App* a, const CLI::Error& e) {
    const auto subs = a->get_subcommands();
    const std::string cmd = subs.empty() ? "koi" : "koi " + subs[0]->get_name();
    return cmd + ": error: " + e.what() + " (" + cmd + " --help)\n";
  });
  koi::cli::install_interrupt_handler();
  for (int i = 0; i < argc; ++i) koi::cli::invocation += (i ? " " : "") + std::string(argv[i]);
  // One line naming the file and the problem; the subcommand's name gives the context.
  auto fail = [&](const std::string& message, const char* kind = "error: ") {
    const auto subs = app.get_subcommands();
    std::string cmd = subs.empty() ? "" : " " + subs[0]->get_name();
    std::fprintf(stderr, "koi%s: %s%s\n", cmd.c_str(), kind, message.c_str());
    return koi::cli::interrupted ? 130 : 1;
  };
  auto about = [&] { return app.get_subcommands().empty() ? std::string("koi") : subject(app.get_subcommands()[0]); };
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const koi::cli::Interrupted& e) {
    return fail(e.what(), "");
  } catch (const std::bad_alloc&) {
    return fail(about() + ": out of memory (the input or the options ask for more than this machine has)");
  } catch (const nlohmann::json::exception& e) {
    std::string what = e.what();  // "[json.exception.type_error.302] type must be ...": the library's tag dropped
    if (const auto tag = what.find("] "); what.starts_with("[json.exception") && tag != std::string::npos)
      what.erase(0, tag + 2);
    return fail(about() + ": unexpected JSON content (" + what + ")");
  } catch (const cv::Exception& e) {  // its what() names OpenCV's source file, not the user's
    return fail(about() + ": " + e.err + " (OpenCV, " + e.func + ")");
  } catch (const std::filesystem::filesystem_error& e) {
    return fail(e.path1().string() + ": " + e.code().message());
  } catch (const std::exception& e) {
    return fail(e.what());
  } catch (...) {
    return fail(about() + ": unknown error");
  }
  // A command that finished its work although Ctrl-C came still reports the interruption.
  return koi::cli::interrupted ? 130 : 0;
}
