// χ, the momentum under a body and the penalization on one MAC rectangle (penalization.hpp).
#include "penalization.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace koi::solver::detail {
namespace {

// Mollified Heaviside of the signed distance over ±eps (Gazzola et al. 2011, Eq. 8 family).
inline double mollify(double sd, double eps) {
  if (sd <= -eps) return 1.0;
  if (sd >= eps) return 0.0;
  double r = sd / eps;
  return 0.5 * (1.0 - r - std::sin(std::numbers::pi * r) / std::numbers::pi);
}

// χ_c ∇·u_def on the cells whose four faces all belong to the body, χ_c the smallest face χ.
void deformation_divergence(const BodyLattice& at, BodyFaces& out, PlacementScratch& s) {
  out.deformation_divergence.clear();
  if (out.u.empty() || out.v.empty()) return;
  const MacLayout& L = at.layout;
  const size_t n = L.size();
  if (s.chi_u.size() != n) {
    s.chi_u.assign(n, 0.0f), s.chi_v.assign(n, 0.0f);
    s.udef_u.assign(n, 0.0), s.udef_v.assign(n, 0.0);
  }
  for (const auto& f : out.u) s.chi_u[f.index] = f.chi, s.udef_u[f.index] = f.deformation_m_per_s;
  for (const auto& f : out.v) s.chi_v[f.index] = f.chi, s.udef_v[f.index] = f.deformation_m_per_s;
  const int nx = L.nx, st = L.stride;
  const double ih = 1.0 / at.h_m;
  // A cell's lower-left u face has the cell's idx(); the u list bounds the cells to visit.
  for (const auto& f : out.u) {
    const int k = f.index;
    const float chi = std::min({s.chi_u[k], s.chi_u[k + 1], s.chi_v[k], s.chi_v[k + st]});
    if (chi <= 0.0f) continue;
    const int i = k % st - kGhost, j = k / st - kGhost;
    if (i < 0 || i >= nx || j < 0 || j >= L.ny) continue;
    const double div = (s.udef_u[k + 1] - s.udef_u[k] + s.udef_v[k + st] - s.udef_v[k]) * ih;
    out.deformation_divergence.emplace_back(j * nx + i, chi * div);
  }
  for (const auto& f : out.u) s.chi_u[f.index] = 0.0f, s.udef_u[f.index] = 0.0;
  for (const auto& f : out.v) s.chi_v[f.index] = 0.0f, s.udef_v[f.index] = 0.0;
}

}  // namespace

void place_body(const Body& body, const BodyLattice& at, const SolverConfig& cfg, BodyFaces& out,
                PlacementScratch& scratch) {
  const double h = at.h_m, x0 = at.origin_m.x(), y0 = at.origin_m.y();
  const double eps = cfg.mollification_cells * h, margin = eps + 2.0 * h;
  const double shift = cfg.interface_shift_cells * h;
  auto& pts = scratch.points;
  auto& vel = scratch.velocity;
  auto& sd = scratch.signed_distance;
  const Box box = body.bounds();
  for (int comp = 0; comp < 2; ++comp) {
    // Face (i, j) of component comp sits at (i + 0.5·comp', j + 0.5·(1 − comp)) h, comp' = comp.
    const double ox = comp == 0 ? 0.0 : 0.5, oy = comp == 0 ? 0.5 : 0.0;
    const FaceRange& r = comp == 0 ? at.layout.u : at.layout.v;
    const int ia = std::max(r.i0, static_cast<int>(std::floor((box.lo_m.x() - margin - x0) / h - ox)));
    const int ib = std::min(r.i1, static_cast<int>(std::ceil((box.hi_m.x() + margin - x0) / h - ox)));
    const int ja = std::max(r.j0, static_cast<int>(std::floor((box.lo_m.y() - margin - y0) / h - oy)));
    const int jb = std::min(r.j1, static_cast<int>(std::ceil((box.hi_m.y() + margin - y0) / h - oy)));
    pts.clear();
    for (int j = ja; j <= jb; ++j)
      for (int i = ia; i <= ib; ++i) pts.emplace_back(x0 + (i + ox) * h, y0 + (j + oy) * h);
    sd.assign(pts.size(), 0.0);
    vel.assign(pts.size(), Vec2::Zero());
    if (!pts.empty()) body.sample(pts, sd, vel);
    auto& list = comp == 0 ? out.u : out.v;
    list.clear();
    size_t n = 0;
    for (int j = ja; j <= jb; ++j)
      for (int i = ia; i <= ib; ++i, ++n) {
        double chi = mollify(sd[n] + shift, eps);
        if (chi <= 0.0) continue;
        list.push_back({at.layout.idx(i, j), static_cast<float>(chi), 0.0f, pts[n].x(), pts[n].y(), vel[n][comp]});
      }
  }
  deformation_divergence(at, out, scratch);
}

FluidMomentum fluid_momentum(const BodyFaces& f, double h_m, const SolverConfig& cfg, const std::vector<double>& u,
                             const std::vector<double>& v) {
  FluidMomentum m;
  const double h2 = h_m * h_m, lam = cfg.penalization_lambda_dt;
  const bool blend = cfg.penalization_form == PenalizationForm::blend;
  const auto share = [lam, blend](float chi) { return blend ? double(chi) : lam * chi / (1.0 + lam * chi); };
  double sx = 0, sy = 0, au = 0, av = 0;
  for (const auto& s : f.u) {
    const double p = share(s.chi);
    au += p, sy += p * s.y_m;
  }
  for (const auto& s : f.v) {
    const double p = share(s.chi);
    av += p, sx += p * s.x_m;
  }
  if (au <= 0 || av <= 0) return m;
  m.area_m2 = au * h2;
  m.area_y_m2 = av * h2;
  // About this point Σ_u p (y − c_y) = Σ_v p (x − c_x) = 0, so U_x, U_y and ω decouple.
  m.centroid_m = Vec2(sx / av, sy / au);
  const Vec2 c = m.centroid_m;
  for (const auto& s : f.u) {
    const double p = share(s.chi) * h2, dy = s.y_m - c.y();
    m.linear_m3_per_s.x() += p * u[s.index];
    m.deformation_linear_m3_per_s.x() += p * s.deformation_m_per_s;
    m.angular_m4_per_s -= p * dy * u[s.index];
    m.deformation_angular_m4_per_s -= p * dy * s.deformation_m_per_s;
    m.polar_m4 += p * dy * dy;
  }
  for (const auto& s : f.v) {
    const double p = share(s.chi) * h2, dx = s.x_m - c.x();
    m.linear_m3_per_s.y() += p * v[s.index];
    m.deformation_linear_m3_per_s.y() += p * s.deformation_m_per_s;
    m.angular_m4_per_s += p * dx * v[s.index];
    m.deformation_angular_m4_per_s += p * dx * s.deformation_m_per_s;
    m.polar_m4 += p * dx * dx;
  }
  return m;
}

// Implicit u ← (u + λΔt χ u_s)/(1 + λΔt χ) or blended u ← u + χ(u_s − u)
// (SolverConfig::penalization_form); the momentum it removes is the force on the body. weight
// turns the stage's change into its share of the step's force (Heun: f = ½ Δ₁/Δt + Δ₂/Δt, see
// docs/solver.md).
void penalize_body(Body& body, const BodyFaces& faces, double h_m, const SolverConfig& cfg, std::vector<double>& u,
                   std::vector<double>& v, double dt, double weight, BodyForces& F) {
  const double lam = cfg.penalization_lambda_dt, rho_h2 = cfg.density_kg_m3 * h_m * h_m;
  const bool blend = cfg.penalization_form == PenalizationForm::blend;
  body.couple(fluid_momentum(faces, h_m, cfg, u, v), dt);
  const RigidMotion rm = body.rigid_motion();
  const Vec2 c = rm.centre_m;
  const double w = rm.angular_velocity_rad_per_s;
  for (const auto& s : faces.u) {
    const double us = rm.velocity_m_per_s.x() - w * (s.y_m - c.y()) + s.deformation_m_per_s;
    const double un = blend ? u[s.index] + s.chi * (us - u[s.index]) : (u[s.index] + lam * s.chi * us) / (1.0 + lam * s.chi);
    const double f = rho_h2 * (un - u[s.index]) / dt * weight;  // on the fluid
    u[s.index] = un;
    F.penalization_N_per_m.x() -= f;
    F.penalization_moment_N += (s.y_m - c.y()) * f;
    F.penalization_power_W_per_m += f * us;
  }
  for (const auto& s : faces.v) {
    const double vs = rm.velocity_m_per_s.y() + w * (s.x_m - c.x()) + s.deformation_m_per_s;
    const double vn = blend ? v[s.index] + s.chi * (vs - v[s.index]) : (v[s.index] + lam * s.chi * vs) / (1.0 + lam * s.chi);
    const double f = rho_h2 * (vn - v[s.index]) / dt * weight;
    v[s.index] = vn;
    F.penalization_N_per_m.y() -= f;
    F.penalization_moment_N -= (s.x_m - c.x()) * f;
    F.penalization_power_W_per_m += f * vs;
  }
}

double body_speed_bound(const std::vector<std::unique_ptr<Body>>& bodies) {
  double m = 0.0;
  for (const auto& b : bodies) {
    const RigidMotion rm = b->rigid_motion();
    const Box box = b->bounds();
    const double r = std::max((box.hi_m - rm.centre_m).norm(), (box.lo_m - rm.centre_m).norm());
    m = std::max(m, rm.velocity_m_per_s.norm() + std::abs(rm.angular_velocity_rad_per_s) * r);
  }
  return m;
}

}  // namespace koi::solver::detail
