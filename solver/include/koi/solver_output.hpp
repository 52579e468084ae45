// Outputs of a solver run: force/body time series (CSV), field snapshots as legacy VTK images
// (ParaView opens them) and vorticity PNGs with a blue–white–red map. Every file is written
// atomically (temp file + rename).
#pragma once

#include <string>
#include <vector>

#include "koi/solver.hpp"

namespace koi::solver {

// Cell-centred vorticity, velocity, pressure and body mask as a binary STRUCTURED_POINTS file.
void write_vtk(const Simulation& sim, const std::string& path);
// Vorticity clipped at ±omega_max (1/s), blue negative (clockwise), red positive; bodies grey.
void write_vorticity_png(const Simulation& sim, const std::string& path, double omega_max_per_s);

// Rows of forces and body state, one per body per recorded step.
class ForceLog {
 public:
  void record(const Simulation& sim);
  // A step of any solver (the refined grid's): one row per body.
  void record(const StepInfo& step, const std::vector<BodyForces>& forces);
  std::string csv() const;
  void write_csv(const std::string& path) const;
  size_t size() const { return rows_.size(); }

  struct Row {
    double time_s;
    long step;
    double dt_s;
    int body;
    BodyForces forces;
  };
  const std::vector<Row>& rows() const { return rows_; }

 private:
  std::vector<Row> rows_;
};

// Writes bytes to path atomically (temp file in the same folder, then rename).
void write_bytes_atomic(const std::string& path, const std::string& bytes);

}  // namespace koi::solver
