// Multivariate-normal draws of a fit's Eq. (1) parameters (koi/fit_draws.hpp).
#include "koi/fit_draws.hpp"
#include "koi/eq1.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <random>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

namespace koi {
namespace {

using nlohmann::json;

// The names koi fit writes (koi/eq1.hpp). length_scale is the body length, which is not drawn;
// the others map onto the case below.
const auto& kKnown = eq1::kFitParameterNames;

int index_of(const FitCovariance& cov, const char* name) {
  const auto it = std::find(cov.names.begin(), cov.names.end(), name);
  return it == cov.names.end() ? -1 : static_cast<int>(it - cov.names.begin());
}

// Standard normals from a Mersenne twister by Box–Muller: std::normal_distribution's sequence
// differs between standard libraries, this one does not.
class Normals {
 public:
  explicit Normals(std::uint64_t seed) : gen_(seed) {}
  double next() {
    if (has_spare_) return has_spare_ = false, spare_;
    const double u1 = uniform(), u2 = uniform();
    const double r = std::sqrt(-2.0 * std::log(u1)), a = 2.0 * std::numbers::pi * u2;
    spare_ = r * std::sin(a), has_spare_ = true;
    return r * std::cos(a);
  }

 private:
  double uniform() { return (static_cast<double>(gen_() >> 11) + 0.5) * 0x1.0p-53; }  // in (0, 1)
  std::mt19937_64 gen_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace

FitCovariance fit_covariance(const Case& c, const std::string& source) {
  auto bad = [&](const std::string& what) { throw FormatError(source + ": " + what); };
  if (!c.extra.contains("fit") || !c.extra["fit"].is_object())
    bad("no fit object: a koi.case/1 carries no covariance to draw kinematics from (--ensemble needs a koi.fit/1 from koi fit)");
  const json& f = c.extra["fit"];
  if (!f.contains("correlation") || !f["correlation"].is_object() || !f["correlation"].contains("names") ||
      !f["correlation"].contains("matrix"))
    bad("fit.correlation missing: the fit carries no covariance");
  if (!f.contains("parameters") || !f["parameters"].is_object()) bad("fit.parameters missing");
  const json& names = f["correlation"]["names"];
  const json& m = f["correlation"]["matrix"];
  if (!names.is_array() || names.empty()) bad("fit.correlation.names is empty: no fitted parameter");
  if (!m.is_array() || m.size() != names.size()) bad("fit.correlation.matrix must be square, one row per name");
  FitCovariance cov;
  const auto n = static_cast<Eigen::Index>(names.size());
  cov.value.resize(n);
  Eigen::VectorXd se(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    if (!names[i].is_string()) bad("fit.correlation.names must be strings");
    const std::string name = names[i].get<std::string>();
    if (std::find(std::begin(kKnown), std::end(kKnown), name) == std::end(kKnown))
      bad("fit.correlation.names: \"" + name + "\" is not an Eq. (1) parameter of koi fit");
    const json& p = f["parameters"].contains(name) ? f["parameters"][name] : json();
    if (!p.is_object() || !p.contains("value") || !p["value"].is_number())
      bad("fit.parameters." + name + ".value missing");
    if (!p.contains("se") || !p["se"].is_number() || !std::isfinite(p["se"].get<double>()) || p["se"].get<double>() < 0)
      bad("fit.parameters." + name + ".se is not a finite standard error (the fit's covariance was not computable)");
    cov.names.push_back(name);
    cov.value(i) = p["value"].get<double>();
    se(i) = p["se"].get<double>();
  }
  cov.covariance.resize(n, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    if (!m[i].is_array() || m[i].size() != names.size()) bad("fit.correlation.matrix must be square, one row per name");
    for (Eigen::Index j = 0; j < n; ++j) {
      const json& r = m[i][j];
      if (!r.is_number() || !(std::abs(r.get<double>()) <= 1.0 + 1e-9))
        bad("fit.correlation.matrix[" + std::to_string(i) + "][" + std::to_string(j) + "] is not a correlation in [-1, 1]");
      cov.covariance(i, j) = r.get<double>() * se(i) * se(j);
    }
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    if (std::abs(m[i][i].get<double>() - 1.0) > 1e-9)
      bad("fit.correlation.matrix: diagonal entry " + std::to_string(i) + " is not 1");
    for (Eigen::Index j = 0; j < i; ++j)
      if (std::abs(m[i][j].get<double>() - m[j][i].get<double>()) > 1e-9) bad("fit.correlation.matrix is not symmetric");
  }
  if (index_of(cov, "a1_shape") >= 0 && std::isnan(eq1::a1_shape_of(c.kinematics.amplitude_envelope.coefficients, c.kinematics.X0_L)))
    bad("kinematics.amplitude_envelope is not the fit's a1(X0, a1_shape), so a1_shape cannot be drawn");
  return cov;
}

Eigen::MatrixXd covariance_factor(const Eigen::MatrixXd& cov, const std::string& source, bool* repaired) {
  if (repaired) *repaired = false;
  Eigen::LLT<Eigen::MatrixXd> llt(cov);
  if (llt.info() == Eigen::Success) {
    const Eigen::MatrixXd L = llt.matrixL();
    if (L.allFinite() && L.diagonal().minCoeff() > 0) return L;
  }
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(cov);
  if (eig.info() != Eigen::Success) throw FormatError(source + ": the fit's covariance has no eigen-decomposition");
  const Eigen::VectorXd ev = eig.eigenvalues();
  const double top = std::max(ev.maxCoeff(), 0.0);
  if (ev.minCoeff() < -1e-8 * top) {
    char m[160];
    std::snprintf(m, sizeof m, "the fit's covariance is indefinite (eigenvalue %.3g against the largest %.3g)", ev.minCoeff(),
                  top);
    throw FormatError(source + ": " + m);
  }
  Eigen::VectorXd root = ev;
  for (Eigen::Index i = 0; i < ev.size(); ++i) root(i) = ev(i) > 1e-12 * top ? std::sqrt(ev(i)) : 0.0;
  if (repaired) *repaired = true;
  return eig.eigenvectors() * root.asDiagonal() * eig.eigenvectors().transpose();
}

Case case_with_parameters(const Case& nominal, const FitCovariance& cov, const Eigen::VectorXd& p) {
  Case c = nominal;
  UndulationModel& k = c.kinematics;
  const UndulationModel& k0 = nominal.kinematics;
  auto get = [&](const char* name, double fallback) {
    const int i = index_of(cov, name);
    return i < 0 ? fallback : p(i);
  };
  k.A_max_L = get("A_max_L", k0.A_max_L);
  k.lambda_L = get("lambda_L", k0.lambda_L);
  k.T_s = get("T_s", k0.T_s);
  k.phi0_rad = get("phi0_rad", k0.phi0_rad);
  k.X0_L = get("X0_L", k0.X0_L);
  k.bend.linear_L = get("bend_linear_L", k0.bend.linear_L);
  k.bend.quadratic_L = get("bend_quadratic_L", k0.bend.quadratic_L);
  const double alpha0 = eq1::a1_shape_of(k0.amplitude_envelope.coefficients, k0.X0_L);
  // The fit's envelope follows X0 and α.
  if (std::isfinite(alpha0)) k.amplitude_envelope.coefficients = eq1::a1_coefficients_of_shape(k.X0_L, get("a1_shape", alpha0));
  BurstEnvelope& e = k.burst_envelope;
  const BurstEnvelope& e0 = k0.burst_envelope;
  if (e.kind == BurstEnvelope::Kind::burst_and_coast) {
    e.burst_T = get("burst_T", e0.burst_T);
    e.ramp_T = eq1::ramp_T_of_fraction(get("ramp_fraction", eq1::ramp_fraction_of(e0.ramp_T, e0.burst_T)), e.burst_T);
    const double onset_shift_s = get("onset_s", 0.0) - (index_of(cov, "onset_s") < 0 ? 0.0 : cov.value(index_of(cov, "onset_s")));
    const double cycle_s = e0.cycle_T() * k0.T_s - onset_shift_s;
    e.coast_T = std::max(0.0, cycle_s / k.T_s - e.burst_T);
  }
  return c;
}

bool within_physical_bounds(const FitCovariance& cov, const Eigen::VectorXd& p, std::string* why) {
  struct Bound {
    const char* name;
    double lo, hi;
    bool lo_open, hi_open;
  };
  constexpr double inf = std::numeric_limits<double>::infinity();
  const Bound bounds[] = {{"A_max_L", 0.0, 0.5, false, false}, {"lambda_L", 0.0, inf, true, true},
                          {"T_s", 0.0, inf, true, true},       {"burst_T", 0.0, inf, true, true},
                          {"a1_shape", 0.0, inf, false, true}, {"X0_L", 0.0, 1.0, false, true},
                          {"ramp_fraction", 0.0, 1.0, false, false}};
  for (const Bound& b : bounds) {
    const int i = index_of(cov, b.name);
    if (i < 0) continue;
    const double v = p(i);
    const bool ok = std::isfinite(v) && (b.lo_open ? v > b.lo : v >= b.lo) && (b.hi_open ? v < b.hi : v <= b.hi);
    if (!ok) {
      if (why) *why = std::string(b.name) + " = " + std::to_string(v);
      return false;
    }
  }
  return true;
}

KinematicsDraws draw_kinematics(const Case& nominal, const FitCovariance& cov, const DrawOptions& o,
                                const std::string& source) {
  if (o.members < 1) throw FormatError(source + ": an ensemble needs at least one member");
  KinematicsDraws d;
  const Eigen::MatrixXd F = covariance_factor(cov.covariance, source, &d.repaired);
  Normals normal(o.seed);
  const long max_redraws = 100L * o.members;
  while (static_cast<int>(d.cases.size()) < o.members) {
    Eigen::VectorXd z(cov.value.size());
    for (Eigen::Index i = 0; i < z.size(); ++i) z(i) = normal.next();
    const Eigen::VectorXd p = cov.value + F * z;
    bool ok = within_physical_bounds(cov, p);
    Case c;
    if (ok) {
      c = case_with_parameters(nominal, cov, p);
      ok = !o.acceptable || o.acceptable(c);
    }
    if (!ok) {
      if (++d.redrawn > max_redraws)
        throw FormatError(source + ": more than 100 draws per member fell outside the physical bounds of Eq. (1); "
                                   "the fit's errors are too large to draw kinematics from");
      continue;
    }
    d.parameters.push_back(p);
    d.cases.push_back(std::move(c));
  }
  return d;
}

}  // namespace koi
