// koi file formats shared by every stage (docs/formats.md). All are versioned JSON; the midline
// format also has a CSV twin. Readers throw koi::FormatError with a one-line message that names
// the file and the problem.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "koi/kinematics.hpp"

namespace koi {

struct FormatError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct Fluid {
  double density_kg_m3 = 998.0;      // water at 20 °C
  double viscosity_Pa_s = 1.002e-3;
};

// Optional simulation settings stored in a case (the solver's defaults apply when absent).
struct SimulationSettings {
  int cells_per_length = 0;   // 0: solver default
  int cycles = 0;             // burst-and-coast cycles to simulate (0: solver default)
  double domain_L = 0.0;      // domain width in L (0: solver default)
  double domain_height_L = 0.0;  // domain height in L (0: half the width)
  double reynolds = 0.0;      // if > 0 overrides Re = L²ρ/(μT)
  // > 0: stop once the cycle-averaged speed has changed by less than this fraction over each of
  // the last two cycles (the periodic state); `cycles` is then the most that are run.
  double periodic_tolerance = 0.0;
  // The window's sides: "open" (outflow) or "closed" (fluid held at rest); empty: open.
  std::string far_field;
};

// "koi.case/1": one swimmer. A fit ("koi.fit/1") is a case plus a "fit" object; read_case
// accepts both.
struct Case {
  std::string name;
  double length_m = 0.0556;
  BodyShape body;
  Fluid fluid;
  UndulationModel kinematics;
  SimulationSettings simulation;
  nlohmann::json provenance = nlohmann::json::object();  // which values come from where
  nlohmann::json extra = nlohmann::json::object();       // e.g. the "fit" object of koi.fit/1

  double reynolds() const;  // L²ρ/(μT), or simulation.reynolds when set
};

Case case_from_json(const nlohmann::json& j, const std::string& source);
nlohmann::json case_to_json(const Case& c);
Case read_case(const std::string& path);
void write_case(const Case& c, const std::string& path);

// "koi.midlines/1": per-frame midlines, snout first, as tracking writes and the renderer's truth.
// Coordinates: points_px are image pixels (x right, y down, the top-left pixel's CENTRE at (0, 0)
// ). points_m are world metres in a RIGHT-HANDED frame seen from above: x_m = x_px / ppm,
// y_m = -y_px / ppm (image rows flipped so that counter-clockwise turns are positive, as in the
// solver), plus the camera offset when the camera moves (world_coordinates = true).
struct MidlineFrame {
  int frame = 0;
  double time_s = 0.0;
  std::vector<Vec2> points_px;
  std::vector<Vec2> points_m;
  std::vector<double> half_width_px;
  double length_m = 0.0;
  double quality = 1.0;   // 0..1
  std::string flag;       // empty for a good frame, else a short reason
  bool ok() const { return flag.empty(); }
};

struct MidlineSet {
  std::string source;          // video or generator
  double fps = 0.0;
  std::string fps_source;      // "flag", "container", "render", "csv"
  double pixels_per_metre = 0.0;
  // World offset of the image origin in metres (camera motion already applied when true).
  bool world_coordinates = false;
  nlohmann::json meta = nlohmann::json::object();
  std::vector<MidlineFrame> frames;
};

nlohmann::json midlines_to_json(const MidlineSet& m);
MidlineSet midlines_from_json(const nlohmann::json& j, const std::string& source);
MidlineSet read_midlines(const std::string& path);   // .json, or the .csv below
void write_midlines(const MidlineSet& m, const std::string& path);

// CSV: frame,time_s,point,x_px,y_px,x_m,y_m,half_width_px,quality,flag (one row per point).
inline constexpr const char* kMidlineCsvHeader =
    "frame,time_s,point,x_px,y_px,x_m,y_m,half_width_px,quality,flag";
void write_midlines_csv(const MidlineSet& m, const std::string& path);
MidlineSet read_midlines_csv(const std::string& path);

// A name taken from an input (a manifest's bout name, a case's name) that becomes one component
// of an output file's name: returned unchanged when it is safe, so the file stays inside its
// output folder. Refused (FormatError "<source>: <what> \"<name>\" cannot be used in a file
// name: <why>"): empty, "." or "..", a '/' or '\\', a control character, more than 200 bytes.
std::string checked_file_name(const std::string& name, const std::string& source, const std::string& what);

// Writes text to path atomically (temp file in the same folder, then rename).
void write_file_atomic(const std::string& path, const std::string& content);
// Removes from dir (and, with below, from every folder under it) the temporary files of atomic
// writes whose process is gone (<name>.tmp.<pid>, left by a kill); a live writer's are kept.
// Returns how many it removed.
int remove_orphaned_temp_files(const std::string& dir, bool below = false);
std::string read_file(const std::string& path);  // throws FormatError naming the file

}  // namespace koi
