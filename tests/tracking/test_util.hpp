// Helpers shared by the tracking tests that draw their own image sequences.
#pragma once

#include <cstdio>
#include <filesystem>
#include <unistd.h>

#include "koi/tracking.hpp"

namespace koi::tracking::testing {

// A fresh folder under the system's temporary directory for one test's files, named by the
// test's tag and the process id (ctest runs tests of one binary in parallel processes).
inline std::filesystem::path temp_dir(const char* prefix, const char* tag) {
  char name[96];
  std::snprintf(name, sizeof name, "%s_%s_%d", prefix, tag, static_cast<int>(::getpid()));
  std::filesystem::path p = std::filesystem::temp_directory_path() / name;
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p;
}

// Options for a drawn sequence: its frame rate (images have none) and 1 px = 1 mm.
inline TrackOptions drawn_options(double fps) {
  TrackOptions o;
  o.fps = fps;
  o.pixels_per_metre = 1000;
  return o;
}

}  // namespace koi::tracking::testing
