// Angles made continuous over time (headings, turning angles): each stage measures them modulo a
// full turn (atan2), and a turn through ±180° must not read as a jump of a whole turn.
#pragma once

#include <cmath>
#include <limits>
#include <vector>

namespace koi {

// In place: each finite angle moves by whole turns (full_turn: 2π for radians, 360 for degrees)
// to lie within half a turn of the previous finite one; non-finite entries are skipped, so a gap
// does not break the sequence.
inline void unwrap_angles(std::vector<double>& a, double full_turn) {
  double prev = std::numeric_limits<double>::quiet_NaN(), offset = 0.0;
  for (double& x : a) {
    if (!std::isfinite(x)) continue;
    if (std::isfinite(prev)) offset -= full_turn * std::round((x + offset - prev) / full_turn);
    x += offset;
    prev = x;
  }
}

}  // namespace koi
