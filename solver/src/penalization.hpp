// The immersed body's χ, the momentum under it and the Brinkman penalization on one uniform MAC
// rectangle: the uniform window (simulation.cpp) and the finest level of the refined grid
// (refined_bodies.cpp) use the same functions, so a body sees the same discretization on both.
#pragma once

#include <memory>
#include <vector>

#include "koi/solver.hpp"
#include "mac_grid.hpp"

namespace koi::solver::detail {

// The rectangle a body is placed on: its storage, cell size and lower-left corner.
struct BodyLattice {
  const MacLayout& layout;
  double h_m;
  Vec2 origin_m;
};

// Dense per-face scratch for deformation_divergence, sized to the layout on first use and left
// zero after each call.
struct PlacementScratch {
  std::vector<Vec2> points, velocity;
  std::vector<double> signed_distance;
  std::vector<float> chi_u, chi_v;
  std::vector<double> udef_u, udef_v;
};

// χ = H_ε(sd + shift) and u_def on the updated faces near the body (docs/solver.md, "Bodies"),
// and χ_c ∇·u_def on the cells whose four faces all belong to it.
void place_body(const Body& body, const BodyLattice& at, const SolverConfig& cfg, BodyFaces& out,
                PlacementScratch& scratch);

// The moments the free-body coupling takes (FluidMomentum), each face weighted by the share of
// its velocity the penalization replaces.
FluidMomentum fluid_momentum(const BodyFaces& faces, double h_m, const SolverConfig& cfg, const std::vector<double>& u,
                             const std::vector<double>& v);

// Couples the body to the fluid under it, then penalizes its faces and adds weight × the
// momentum removed (over dt) to F (docs/solver.md, "Forces").
void penalize_body(Body& body, const BodyFaces& faces, double h_m, const SolverConfig& cfg, std::vector<double>& u,
                   std::vector<double>& v, double dt, double weight, BodyForces& F);

// The largest rigid-body speed over the bodies' boxes, |U| + |ω| r: a body started impulsively
// in fluid at rest must limit the first time step.
double body_speed_bound(const std::vector<std::unique_ptr<Body>>& bodies);

}  // namespace koi::solver::detail
