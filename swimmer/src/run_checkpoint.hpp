// The checkpoint of `koi simulate`: one file, checkpoint.bin, that holds everything a resumed run
// needs, written atomically (temp + rename). Being one file, no kill can leave parts of two
// different times behind; the records are kept at full precision, so the outputs a resumed run
// rewrites from them are those of the uninterrupted run, digit for digit. Internal to koi_swimmer.
#pragma once

#include <string>
#include <vector>

#include "koi/swimmer.hpp"

namespace koi::swimmer::detail {

struct RunCheckpoint {
  std::string fingerprint;  // run_fingerprint(): the case and the settings that change the numbers
  double t_T = 0.0;
  size_t next_snapshot = 0;
  double next_midline_T = 0.0, next_checkpoint_T = 0.0;
  double wall_s = 0.0;  // wall time spent so far
  std::vector<StepRecord> records;
  struct Midline {
    double time_s = 0.0;
    std::vector<Vec2> points_m;
  };
  std::vector<Midline> midlines;
  std::string solver_state;  // solver::Simulation::checkpoint_bytes()
};

void write_run_checkpoint(const std::string& path, const RunCheckpoint& c);
// Throws std::runtime_error with a one-line message naming the file: unreadable, truncated,
// written by an older koi simulate, or (fingerprint ≠ expected_fingerprint) of another run.
RunCheckpoint read_run_checkpoint(const std::string& path, const std::string& expected_fingerprint);

// SHA-256 of the text, lower-case hex.
std::string sha256_hex(const std::string& text);

}  // namespace koi::swimmer::detail
