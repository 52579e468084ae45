// koi::solver — a composite grid of nested refined patches over the uniform base window, its
// conservative projection and a time step with the uniform solver's operators, with immersed
// bodies on the finest level (issue 23: fixed patches). Design, reasons and measurements: docs/solver.md,
// "Refined grid".
//
// Level 0 is the base window (SolverConfig: nx × ny cells of h, its sides). Level l ≥ 1 is one
// rectangle of the level below, refined by 2 in each direction, at least kPatchMargin cells of
// that level away from its edges. A cell of level l is *valid* unless level l + 1 covers it;
// the valid cells of all levels tile the window once. Each level keeps its whole rectangle
// (covered cells and faces included): what the finer level covers is replaced by the mean of
// its faces (average down), so every coarse face on a coarse–fine edge carries exactly the
// flux of the fine faces beside it.
#pragma once

#include <functional>
#include <memory>
#include <utility>
#include <vector>

#include <Eigen/SparseCore>

#include "koi/solver.hpp"

namespace koi::solver {

// A refined patch: the rectangle of cells [i0, i0 + nx) × [j0, j0 + ny) of the level below;
// the patch has 2 nx × 2 ny cells.
struct PatchBox {
  int i0 = 0, j0 = 0, nx = 0, ny = 0;
};

// Cells of the level below between a patch and that level's edge: the fine ghosts (3 fine
// faces) and their quadratic interpolation (one more coarse face) stay inside it.
constexpr int kPatchMargin = 3;

struct LevelGeometry {
  int nx = 0, ny = 0;         // cells
  double h_m = 0.0;           // cell size
  Vec2 origin_m{0.0, 0.0};    // lower-left corner
  PatchBox in_parent;         // level ≥ 1: where it lies in the level below
};

// The composite grid's cells and faces and its discrete operators, as sparse matrices over
// them, so that divergence, gradient and Laplacian are one consistent set (L = D G: a
// projection with them leaves D u = 0 up to the solver's tolerance).
class CompositeGrid {
 public:
  struct Cell {
    int level, i, j;
  };
  struct Face {
    int level, component, i, j;  // component 0: u (x-face), 1: v (y-face)
    bool fixed;                  // the velocity is held (an inflow side): not corrected
    bool coarse_fine;            // a fine face on the edge of its patch
  };
  using Matrix = Eigen::SparseMatrix<double, Eigen::RowMajor>;

  // Throws std::invalid_argument naming the level when a patch is not properly nested.
  CompositeGrid(const SolverConfig& base, std::vector<PatchBox> patches);

  int levels() const { return static_cast<int>(levels_.size()); }
  const LevelGeometry& level(int l) const { return levels_.at(l); }
  const std::array<Side, 4>& sides() const { return sides_; }
  // Valid cells (composite unknowns of the pressure), level by level, row-major in each.
  const std::vector<Cell>& cells() const { return cells_; }
  int cell_index(int level, int i, int j) const;  // −1: covered by a finer level
  double cell_area_m2(int c) const;
  Vec2 cell_centre_m(int c) const;
  // Distinct faces that carry a velocity unknown or a held value (a periodic direction's last
  // face is its first).
  const std::vector<Face>& faces() const { return faces_; }
  int face_index(int level, int component, int i, int j) const;  // −1: covered or not a face
  Vec2 face_centre_m(int f) const;
  double face_length_m(int f) const;
  // (D u)_c = Σ ±u_f len_f / area_c; a coarse cell beside a patch sees the fine faces there.
  const Matrix& divergence() const { return divergence_; }
  // (G φ)_f = (φ_high − φ_low)/h, zero on held faces. On a coarse–fine face the outer value is
  // the coarse pressure interpolated (quadratic along the edge, then along the normal with the
  // two fine cells inside: Martin & Colella 2000), so the coarse cell beside it sees that flux.
  const Matrix& gradient() const { return gradient_; }
  const Matrix& laplacian() const { return laplacian_; }  // D G
  // No outflow side: the pressure is defined up to a constant.
  bool singular() const { return singular_; }

 private:
  void number_cells();
  void number_faces();
  void build_operators();
  std::vector<std::pair<int, double>> pressure_at(int level, int i, int j) const;

  std::array<Side, 4> sides_;
  std::vector<LevelGeometry> levels_;
  std::vector<Cell> cells_;
  std::vector<std::vector<int>> cell_map_;                 // per level, j·nx + i → cell or −1
  std::vector<std::array<std::vector<int>, 2>> face_map_;  // per level and component
  std::vector<Face> faces_;
  Matrix divergence_, gradient_, laplacian_;
  bool singular_ = false;
};

// How CompositePoisson solves L φ = f.
enum class CompositeMethod {
  // Direct: the composite operator is the block-diagonal FFT operator of the levels' whole
  // rectangles plus a correction in the rows beside each coarse–fine edge; the Sherman–
  // Morrison–Woodbury formula with that correction's capacitance matrix (dense, factored once
  // per layout) gives the exact solve: two FFT sweeps and one dense triangular solve.
  capacitance,
  // GMRES(20) right-preconditioned by one sweep of FFT solves from the base up (stage 1).
  gmres_sweep,
};

// Solves the composite L φ = f (CompositeGrid::laplacian) to a relative residual. The
// capacitance method checks its residual and, should round-off leave it above the tolerance,
// finishes with GMRES preconditioned by itself; gmres_sweep iterates from the start (below).
class CompositePoisson {
 public:
  CompositePoisson(const CompositeGrid& grid, double relative_tolerance = 1e-10, int max_iterations = 200,
                   CompositeMethod method = CompositeMethod::capacitance);
  ~CompositePoisson();
  CompositePoisson(const CompositePoisson&) = delete;
  CompositePoisson& operator=(const CompositePoisson&) = delete;
  // Returns φ (one value per valid cell). gmres_sweep starts from initial_guess if given (a
  // time step's previous φ: fewer iterations); the direct method needs none and ignores it, so
  // its answer does not depend on the previous step. A singular problem: f's area-weighted
  // mean is removed first, and φ has zero mean. Throws std::runtime_error when it does not
  // converge.
  Eigen::VectorXd solve(const Eigen::VectorXd& f, const Eigen::VectorXd* initial_guess = nullptr);
  // GMRES iterations of the last solve (0: the direct solve met the tolerance by itself).
  int last_iterations() const { return iterations_; }
  double last_relative_residual() const { return residual_; }
  // The capacitance matrix's size (rows beside the coarse–fine edges) and the CPU seconds its
  // set-up took (0 for gmres_sweep).
  int capacitance_size() const;
  double setup_cpu_s() const;

 private:
  void precondition(const Eigen::VectorXd& r, Eigen::VectorXd& z);
  void sweep(const Eigen::VectorXd& r, Eigen::VectorXd& z);
  void direct(const Eigen::VectorXd& r, Eigen::VectorXd& z);
  void build_capacitance();
  Eigen::VectorXd gmres(const Eigen::VectorXd& f, Eigen::VectorXd x);
  struct Impl;
  const CompositeGrid& grid_;
  std::unique_ptr<Impl> impl_;
  double tolerance_;
  int max_iterations_, iterations_ = 0;
  double residual_ = 0.0;
  CompositeMethod method_;
};

struct RefinedConfig {
  SolverConfig base;               // the base window; its cfl, fourier and fixed_dt_s apply to the finest h
  std::vector<PatchBox> patches;   // level 1, 2, …: each in the cells of the level below
  double poisson_tolerance = 1e-10;  // relative residual of each projection
  CompositeMethod poisson_method = CompositeMethod::capacitance;
};

// CPU seconds (all threads) spent in each part of the steps so far (docs/benchmarks.md,
// "Refined grid").
struct RefinedTimings {
  double advect_diffuse_s = 0.0;  // the momentum right-hand side and the stage update, all levels
  double levels_s = 0.0;          // average down and ghost faces (boundary and coarse-to-fine)
  double bodies_s = 0.0;          // placing the bodies (χ) and penalizing
  double project_s = 0.0;         // divergence, composite Poisson solve, correction
  long poisson_iterations = 0;
  long projections = 0;
};

// The incompressible flow on a CompositeGrid. Every level advances with one Δt (the finest
// level's CFL), by the uniform solver's Heun stages: advect–diffuse each level, penalize the
// bodies on the finest level, project on the composite grid, average down.
class RefinedSimulation {
 public:
  explicit RefinedSimulation(RefinedConfig config);
  ~RefinedSimulation();
  RefinedSimulation(const RefinedSimulation&) = delete;
  RefinedSimulation& operator=(const RefinedSimulation&) = delete;

  const CompositeGrid& grid() const { return grid_; }
  // Bodies live on the finest level, which must cover each with its mollified edge and
  // kBodyMargin more fine cells (checked every step: std::runtime_error naming the body and
  // both boxes). χ, the free-body coupling, the penalization (SolverConfig's form, λΔt and
  // passes) and the momentum-exchange force are the uniform solver's (penalization.hpp), on the
  // finest cells. Surface tractions are not computed on the refined grid: BodyForces' pressure
  // and viscous parts stay zero. No window following (SolverConfig::follow_body is refused).
  static constexpr int kBodyMargin = 4;
  int add_body(std::unique_ptr<Body> body);
  Body& body(int i) { return *bodies_.at(i); }
  int body_count() const { return static_cast<int>(bodies_.size()); }
  const std::vector<BodyForces>& forces() const { return forces_; }
  // ∫u dA of everything in the window (bodies included) from the base level's faces, whose
  // covered ones hold the fine faces' mean (m³/s per unit density and span).
  Vec2 total_momentum_m3_per_s() const;
  // Sets every level's faces from the function and projects.
  void set_velocity(const std::function<Vec2(const Vec2&)>& velocity_m_per_s);
  StepInfo step();
  double time_s() const { return time_s_; }
  long step_count() const { return step_; }
  // Velocity of face (i, j) of a level's component, stored values (covered faces hold the mean
  // of the finer faces).
  double face_velocity(int level, int component, int i, int j) const;
  // Composite face velocities in CompositeGrid::faces() order.
  Eigen::VectorXd face_velocities() const;
  // Cell-centred velocity of each valid cell, in CompositeGrid::cells() order.
  std::vector<Vec2> velocity_cells() const;
  std::vector<double> pressure_cells() const;  // Pa, same order
  // Max |∇·u| over the valid cells of one level, from that level's stored faces.
  double max_divergence(int level) const;
  double max_divergence() const;
  const RefinedTimings& timings() const { return timings_; }

 private:
  struct Level;
  void fill_ghosts();
  void average_down();
  void project(double pressure_scale, int stage = -1, bool accumulate = false);
  void stage(double dt, bool second);
  void place_bodies();
  void constrain(double dt, double force_weight, double pressure_scale, int stage);
  double compute_dt() const;

  RefinedConfig cfg_;
  CompositeGrid grid_;
  std::vector<Level> levels_;
  std::vector<std::unique_ptr<Body>> bodies_;
  std::vector<detail::BodyFaces> faces_;  // on the finest level
  std::unique_ptr<detail::PlacementScratch> scratch_;
  std::vector<BodyForces> forces_;
  std::unique_ptr<CompositePoisson> poisson_;
  Eigen::VectorXd pressure_;  // per valid cell, from the last second stage
  std::array<Eigen::VectorXd, 2> last_phi_;  // each stage's last φ, the next solve's start
  double time_s_ = 0.0;
  long step_ = 0;
  StepInfo info_;
  RefinedTimings timings_;
};

}  // namespace koi::solver
