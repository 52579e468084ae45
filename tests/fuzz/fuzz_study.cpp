// libFuzzer target: read_spec (koi.study/1) and expand_points (without the per-point case check,
// see below) on arbitrary bytes. Every input must
// end in a StudyError or a FormatError (both name the file), or in a study whose points expand;
// a crash, a sanitizer report or any other exception (a raw nlohmann-json message, a
// std::out_of_range from a value index) is a bug. The spec is written into a folder that also
// holds the bundled HT and MT cases, so inputs that name "ht.json" or "mt.json" as their base case
// reach past the base-case check (the seeds in corpus/study do). Runs: tests/fuzz.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>

#include "koi/study.hpp"

namespace fs = std::filesystem;

namespace {

struct Folder {
  fs::path dir = fs::temp_directory_path() / ("koi_fuzz_study_" + std::to_string(::getpid()));
  Folder() {
    fs::create_directories(dir);
    for (const char* name : {"ht.json", "mt.json"})
      fs::copy_file(fs::path(KOI_CASES_DIR) / name, dir / name, fs::copy_options::overwrite_existing);
  }
  ~Folder() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const Folder folder;
  const std::string path = (folder.dir / "study.json").string();
  std::ofstream(path, std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(data),
                                                                static_cast<std::streamsize>(size));
  try {
    const koi::study::Spec spec = koi::study::read_spec(path);
    // Without the per-point case check: it deforms the body over a cycle, about 3 s per point
    // under the sanitizers, which would leave a 30 s run a handful of inputs.
    koi::study::expand_points(spec, false, false);
    koi::study::expand_points(spec, true, false);
  } catch (const koi::study::StudyError&) {
  } catch (const koi::FormatError&) {
  }
  return 0;
}
