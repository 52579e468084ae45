// What every pose tracker's file holds before koi makes a midline of it: named body parts per
// frame for one animal, in image coordinates. The readers of DeepLabCut and SLEAP files (CSV
// and HDF5) fill one of these; recording_from_pose() turns it into a Recording with the body
// chain chosen by body_chain() (docs/fitting.md, "Body parts").
#pragma once

#include <string>
#include <vector>

#include "koi/fitting.hpp"

namespace koi::fit::detail {

struct PoseTable {
  std::string format;                         // deeplabcut, deeplabcut-h5, sleap, sleap-h5, sleap-slp
  std::vector<std::string> parts;             // as the file spells them, in the file's order
  std::vector<std::string> animals;           // every track / individual in the file
  std::string animal;                         // the one read
  std::vector<int> frame;
  std::vector<std::vector<Vec2>> xy;          // [frame][part], pixels, y down; NaN when missing
  std::vector<std::vector<double>> score;     // [frame][part]; NaN when the file has no score
  double fps = 0.0;                           // frame rate when the file carries one
  void add(int f, std::vector<Vec2> points, std::vector<double> scores) {
    frame.push_back(f);
    xy.push_back(std::move(points));
    score.push_back(std::move(scores));
  }
};

// Which animal of `animals` to read: the only one, or the one named/numbered by `wanted`
// (--track). Several animals and no choice is an error listing them: koi never mixes animals.
int choose_animal(const std::string& path, const std::vector<std::string>& animals, const std::string& wanted);

Recording recording_from_pose(const std::string& path, PoseTable table, const ReadOptions& opt);

PoseTable read_deeplabcut_h5(const std::string& path, const ReadOptions& opt);
PoseTable read_sleap_analysis_h5(const std::string& path, const ReadOptions& opt);
PoseTable read_sleap_slp(const std::string& path, const ReadOptions& opt);
// The first bytes of an HDF5 file, whatever its extension.
bool is_hdf5(const std::string& path);
// "deeplabcut-h5", "sleap-h5", "sleap-slp", or "" for another HDF5 layout.
std::string hdf5_kind(const std::string& path);

// The parts, in snout-to-tail order, that make the midline: `requested` when given (names as the
// file spells them; "a+b" is the midpoint of a and b), else a koi.parts/1 file next to the data,
// else the chain the names make clear. Throws FitError listing the parts when none applies.
struct BodyChain {
  std::vector<std::vector<int>> members;      // per midline point: the parts averaged into it
  std::vector<std::string> names;             // per midline point, as requested
  std::string source;                         // "--parts", the koi.parts/1 path, or "names"
};
BodyChain body_chain(const std::string& path, const std::vector<std::string>& parts,
                     const std::vector<std::string>& requested);

}  // namespace koi::fit::detail
