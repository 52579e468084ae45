// koi::solver — 2D incompressible Navier–Stokes on a uniform staggered (MAC) grid with immersed
// bodies by Brinkman penalization (Gazzola et al. 2011; CubismUP-2D), a direct FFT Poisson solve
// and a window that can follow a body. Numerics, boundary conditions and force definitions:
// docs/solver.md. All quantities are SI per unit span (2D): forces N/m, moments N, power W/m.
#pragma once

#include <array>
#include <functional>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

namespace koi::solver {

using Vec2 = Eigen::Vector2d;

// What happens at each side of the window.
//  periodic: both sides of that direction wrap (must be set on both).
//  inflow:   velocity fixed to the free stream (pressure: zero normal gradient).
//  outflow:  velocity extrapolated (zero gradient), pressure fixed to 0, so vortices leave and
//            the boundary normal velocity is decided by the projection.
enum class Side { periodic, inflow, outflow };

// How χ turns the velocity into the body velocity u_s.
//  implicit: u ← (u + λΔtχ u_s)/(1 + λΔtχ). With a stiff λΔt every face with χ > 0 is held at
//            u_s, so χ only decides where the body ends (a sharp mask); rigid bodies.
//  blend:    u ← u + χ(u_s − u): the body's edge is smooth in space and time (faces join the
//            body gradually as it moves), which a free deforming body needs to converge.
enum class PenalizationForm { implicit, blend };

struct SolverConfig {
  int nx = 128, ny = 128;           // cells
  double h_m = 1.0 / 128;           // cell size
  Vec2 origin_m{0.0, 0.0};          // lower-left corner of the window
  double density_kg_m3 = 1.0;
  double kinematic_viscosity_m2_s = 1e-3;
  Vec2 free_stream_m_per_s{0.0, 0.0};
  std::array<Side, 4> sides{Side::outflow, Side::outflow, Side::outflow, Side::outflow};  // left, right, bottom, top
  double cfl = 0.4;                  // max |u| dt / h
  double fourier = 0.2;              // max ν dt / h² (explicit diffusion; stability limit 0.25)
  double fixed_dt_s = 0.0;           // > 0: use this step instead of the adaptive one
  double max_dt_s = 1e30;
  PenalizationForm penalization_form = PenalizationForm::implicit;
  double penalization_lambda_dt = 1e6;  // λ Δt of the implicit penalization (χ = 1 → u = u_s to 1e-6)
  int penalization_passes = 1;         // penalize → project repetitions per stage (Simulation::constrain)
  double mollification_cells = 1.0;   // χ goes from 1 to 0 over ±this many cells of ...
  double interface_shift_cells = 0.5;  // ... the level sd = −shift·h: with a stiff λ the no-slip
                                       // surface then sits on the body surface (docs/solver.md)
  double surface_probe_cells = 2.0;  // tractions are sampled this far outside the surface
  double divergence_cfl = 3.0;       // a step whose CFL exceeds this is declared diverged
  int follow_body = -1;              // index of the body the window keeps centred (−1: fixed window)
  int threads = 0;                   // OpenMP threads (0: default)
};

// Thrown when the solution blows up (NaN or CFL beyond divergence_cfl).
struct DivergenceError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct Box {
  Vec2 lo_m, hi_m;
};

struct SurfacePoint {
  Vec2 position_m;
  Vec2 normal;      // unit, pointing into the fluid
  double length_m;  // arc-length element
};

// Rigid part of the body motion; the solver adds u = U + ω × (x − c) to the deformation velocity.
struct RigidMotion {
  Vec2 centre_m{0.0, 0.0};
  Vec2 velocity_m_per_s{0.0, 0.0};
  double angular_velocity_rad_per_s = 0.0;
};

// Moments of the fluid covered by one body, before penalization, each face weighted by the share
// p of its velocity that the penalization replaces (λΔtχ/(1 + λΔtχ) implicit, χ blended). A free body
// (issue 6) takes its rigid motion from these (Gazzola et al. 2011, Eq. 12): a rigid motion with
// ∫p (u_s − u) = 0 and ∫p (x − c) × (u_s − u) = 0 makes the penalization exchange no momentum, so
// fluid and body together conserve it. Weighting by χ instead would not: a stiff λ holds even the
// faces with χ ≪ 1 at u_s, and the body then gains the momentum of that shell for free.
// On the staggered grid u and v live on different faces, so each integral of a velocity
// component runs over that component's faces: the x parts over the u faces, the y parts over the
// v faces. Their weights need not add up to the same area (a narrow edge makes the difference
// O(h) noise), and a body swimming along y would otherwise be moved by the wrong mass.
struct FluidMomentum {
  double area_m2 = 0.0;                    // ∫ p dA over the u faces (the x momentum's mass)
  double area_y_m2 = 0.0;                  // ∫ p dA over the v faces (the y momentum's mass)
  // (∫ p x dA over the v faces / area_y, ∫ p y dA over the u faces / area): the point about which
  // the rigid motion's linear and angular parts separate exactly.
  Vec2 centroid_m{0.0, 0.0};
  Vec2 linear_m3_per_s{0.0, 0.0};          // ∫ p u dA
  double angular_m4_per_s = 0.0;           // ∫ p (x − c) × u dA about centroid_m
  double polar_m4 = 0.0;                   // ∫ p |x − c|² dA
  Vec2 deformation_linear_m3_per_s{0.0, 0.0};  // ∫ p u_def dA
  double deformation_angular_m4_per_s = 0.0;   // ∫ p (x − c) × u_def dA
  // The rigid velocity at centroid_m that makes the exchange momentum-free: each component's
  // momentum less the deformation's, over that component's area.
  Vec2 rigid_velocity_m_per_s() const {
    const Vec2 p = linear_m3_per_s - deformation_linear_m3_per_s;
    return {area_m2 > 0 ? p.x() / area_m2 : 0.0, area_y_m2 > 0 ? p.y() / area_y_m2 : 0.0};
  }
};

// An immersed body. The solver asks it, once per step, for its signed distance and deformation
// velocity at grid points near it, mollifies the distance into χ and imposes u_s there.
class Body {
 public:
  virtual ~Body() = default;
  virtual std::string name() const = 0;
  // Moves and deforms the body to time t (prescribed parts only).
  virtual void set_time(double time_s) = 0;
  // A box that contains the body at the current time.
  virtual Box bounds() const = 0;
  // Signed distance (m, negative inside) and deformation velocity (m/s, lab frame, without the
  // rigid part) at each point.
  virtual void sample(std::span<const Vec2> points_m, std::span<double> signed_distance_m,
                      std::span<Vec2> deformation_velocity_m_per_s) const = 0;
  virtual RigidMotion rigid_motion() const = 0;
  // Called before each penalization with the fluid momentum under the body and the stage length.
  // Prescribed bodies ignore it; a free body updates its rigid motion here.
  virtual void couple(const FluidMomentum& /*fluid*/, double /*dt_s*/) {}
  // Points on the surface, about spacing_m apart.
  virtual std::vector<SurfacePoint> surface(double spacing_m) const = 0;
  // Extra state a checkpoint must keep (free bodies: position, velocity...).
  virtual std::vector<double> state() const { return {}; }
  virtual void restore(std::span<const double> /*state*/) {}
};

// A circular cylinder with prescribed centre motion and rotation.
class Cylinder final : public Body {
 public:
  using VecOfTime = std::function<Vec2(double)>;
  using ScalarOfTime = std::function<double(double)>;
  // Fixed cylinder.
  Cylinder(double radius_m, Vec2 centre_m);
  // position(t), velocity(t) = d position / dt; rotation(t) = angular velocity (may be empty).
  Cylinder(double radius_m, VecOfTime position_m, VecOfTime velocity_m_per_s,
           ScalarOfTime angular_velocity_rad_per_s = {});
  std::string name() const override { return "cylinder"; }
  void set_time(double time_s) override;
  Box bounds() const override;
  void sample(std::span<const Vec2> points_m, std::span<double> signed_distance_m,
              std::span<Vec2> deformation_velocity_m_per_s) const override;
  RigidMotion rigid_motion() const override { return motion_; }
  std::vector<SurfacePoint> surface(double spacing_m) const override;
  double radius_m() const { return radius_m_; }

 private:
  double radius_m_;
  VecOfTime position_, velocity_;
  ScalarOfTime angular_velocity_;
  RigidMotion motion_;
};

// Forces on one body during the last step, fluid on body.
struct BodyForces {
  // Momentum exchange: −ρ ∫ Δu_penalization / Δt. For a body that accelerates this equals the
  // hydrodynamic force minus ρ A dU/dt (the inertia of the fluid the body displaces).
  Vec2 penalization_N_per_m{0.0, 0.0};
  double penalization_moment_N = 0.0;      // about the body centre, counter-clockwise positive
  double penalization_power_W_per_m = 0.0; // power the body gives the fluid
  // Surface tractions sampled surface_probe_cells outside the surface.
  Vec2 pressure_N_per_m{0.0, 0.0};
  Vec2 viscous_N_per_m{0.0, 0.0};
  double pressure_moment_N = 0.0, viscous_moment_N = 0.0;
  double pressure_power_W_per_m = 0.0, viscous_power_W_per_m = 0.0;  // given to the fluid
  double area_m2 = 0.0;    // ∫ χ dA over the u faces (the mass of the body's x momentum)
  double area_y_m2 = 0.0;  // ... over the v faces (y momentum)
  RigidMotion motion;
};

struct StepInfo {
  long step = 0;
  double time_s = 0.0;
  double dt_s = 0.0;
  double cfl = 0.0;
  double max_divergence_per_s = 0.0;  // max |∇·u| after projection
};

class PoissonSolver;  // solver/src

namespace detail {
// One grid face covered by a body: where it is, how much (χ) and the deformation velocity
// component normal to the face.
struct FaceSample {
  int index;
  float chi;
  float pad;
  double x_m, y_m;
  double deformation_m_per_s;
};
struct BodyFaces {
  std::vector<FaceSample> u, v;
  // Cells inside the body: (j·nx + i, χ ∇·u_def in 1/s). The deformation of a bending body is
  // not solenoidal (the convex side stretches, the concave side shortens), so the projection
  // must keep that divergence inside the body instead of removing it (CubismUP-2D's pressure
  // right-hand side ∇·u − χ∇·u_def).
  std::vector<std::pair<int, double>> deformation_divergence;
};
struct PlacementScratch;  // solver/src/penalization.hpp
}  // namespace detail

class Simulation {
 public:
  explicit Simulation(SolverConfig config);
  ~Simulation();
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  // Bodies are owned by the simulation; returns the body's index.
  int add_body(std::unique_ptr<Body> body);
  Body& body(int i) { return *bodies_.at(i); }
  int body_count() const { return static_cast<int>(bodies_.size()); }

  // Initial velocity: a function of position (m) returning m/s; the field is projected.
  void set_velocity(const std::function<Vec2(const Vec2&)>& velocity_m_per_s);

  // The moments of the current velocity under body b, as the free-body coupling sees them
  // (places the bodies at the current time first).
  FluidMomentum momentum_under_body(int b);

  // One time step; throws DivergenceError if the solution blew up.
  StepInfo step();
  double time_s() const { return time_s_; }
  long step_count() const { return step_; }
  const StepInfo& last_step() const { return info_; }
  const std::vector<BodyForces>& forces() const { return forces_; }
  const SolverConfig& config() const { return cfg_; }
  Vec2 origin_m() const { return cfg_.origin_m; }

  // Sampling (bilinear), for tests and outputs.
  Vec2 velocity_at(const Vec2& x_m) const;
  double pressure_at(const Vec2& x_m) const;
  // Cell-centred fields, row-major (j * nx + i), i along x.
  std::vector<double> vorticity_cells() const;       // 1/s
  std::vector<Vec2> velocity_cells() const;           // m/s
  std::vector<double> pressure_cells() const;         // Pa
  std::vector<double> mask_cells() const;             // χ of all bodies
  // Max |∇·u| over cells (1/s).
  double max_divergence() const;
  // Kinetic energy per unit density and span, ½∫|u|² dA (m⁴/s²).
  double kinetic_energy() const;
  // Momentum per unit density and span of everything in the window, ∫u dA (m³/s), bodies included.
  Vec2 total_momentum_m3_per_s() const;

  // Moves the window by whole cells (new cells get the free stream).
  void shift_window(int cells_x, int cells_y);

  // Checkpoint: fields, time, step counter and body state; write is atomic. Restart reproduces
  // the uninterrupted run bit for bit (same thread count, same build).
  void save_checkpoint(const std::string& path) const;
  void load_checkpoint(const std::string& path);
  // The same state as bytes, for a driver that keeps it in a checkpoint of its own together with
  // its records (koi simulate); `name` is the file named in error messages.
  std::string checkpoint_bytes() const;
  void restore_checkpoint_bytes(const std::string& data, const std::string& name);

 private:
  void fill_ghosts(std::vector<double>& u, std::vector<double>& v) const;
  void place_bodies();
  void rhs(const std::vector<double>& u, const std::vector<double>& v, std::vector<double>& ru,
           std::vector<double>& rv) const;
  void penalize(std::vector<double>& u, std::vector<double>& v, double dt, double weight);
  void project(std::vector<double>& u, std::vector<double>& v, double pressure_scale, bool accumulate = false);
  void constrain(double dt, double force_weight, double pressure_scale);
  FluidMomentum fluid_momentum(int body, const std::vector<double>& u,
                               const std::vector<double>& v) const;
  void surface_forces();
  void follow();
  double compute_dt() const;
  double max_speed(const std::vector<double>& u, const std::vector<double>& v) const;
  template <class T, class F>
  T sum_over_cells(const T& zero, F f) const;
  int idx(int i, int j) const { return (j + G) * stride_ + (i + G); }

  static constexpr int G = 3;  // ghost layers
  SolverConfig cfg_;
  int stride_ = 0, rows_ = 0;
  // Unknown (updated) face ranges, inclusive.
  int ui0_ = 0, ui1_ = 0, uj0_ = 0, uj1_ = 0, vi0_ = 0, vi1_ = 0, vj0_ = 0, vj1_ = 0;
  std::vector<double> u_, v_, u0_, v0_, ru_, rv_;
  std::vector<double> p_;  // cell centres, j * nx + i
  std::vector<detail::BodyFaces> faces_;
  std::unique_ptr<detail::PlacementScratch> scratch_;
  std::vector<std::unique_ptr<Body>> bodies_;
  std::vector<BodyForces> forces_;
  std::unique_ptr<PoissonSolver> poisson_;
  double time_s_ = 0.0;
  long step_ = 0;
  StepInfo info_;
};

}  // namespace koi::solver
