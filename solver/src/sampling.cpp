// Sampling the fields (bilinear), surface-traction forces, cell-centred outputs and checkpoints.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

#include "koi/solver.hpp"

namespace koi::solver {

Vec2 Simulation::velocity_at(const Vec2& x) const {
  const double h = cfg_.h_m;
  auto interp = [&](const std::vector<double>& f, double fx, double fy) {
    int i = static_cast<int>(std::floor(fx)), j = static_cast<int>(std::floor(fy));
    i = std::clamp(i, -G, cfg_.nx + G - 1);
    j = std::clamp(j, -G, cfg_.ny + G - 1);
    const double a = std::clamp(fx - i, 0.0, 1.0), b = std::clamp(fy - j, 0.0, 1.0);
    return (1 - b) * ((1 - a) * f[idx(i, j)] + a * f[idx(i + 1, j)]) +
           b * ((1 - a) * f[idx(i, j + 1)] + a * f[idx(i + 1, j + 1)]);
  };
  const double fx = (x.x() - cfg_.origin_m.x()) / h, fy = (x.y() - cfg_.origin_m.y()) / h;
  return {interp(u_, fx, fy - 0.5), interp(v_, fx - 0.5, fy)};
}

double Simulation::pressure_at(const Vec2& x) const {
  const double h = cfg_.h_m;
  const double fx = (x.x() - cfg_.origin_m.x()) / h - 0.5, fy = (x.y() - cfg_.origin_m.y()) / h - 0.5;
  const int i = std::clamp(static_cast<int>(std::floor(fx)), 0, cfg_.nx - 2);
  const int j = std::clamp(static_cast<int>(std::floor(fy)), 0, cfg_.ny - 2);
  const double a = std::clamp(fx - i, 0.0, 1.0), b = std::clamp(fy - j, 0.0, 1.0);
  const int nx = cfg_.nx;
  return (1 - b) * ((1 - a) * p_[j * nx + i] + a * p_[j * nx + i + 1]) +
         b * ((1 - a) * p_[(j + 1) * nx + i] + a * p_[(j + 1) * nx + i + 1]);
}

// Tractions t = −p n + μ (∇u + ∇uᵀ) n sampled a few cells outside the surface, where the
// penalized layer no longer smears the velocity gradient (docs/solver.md).
void Simulation::surface_forces() {
  const double h = cfg_.h_m, mu = cfg_.density_kg_m3 * cfg_.kinematic_viscosity_m2_s;
  const double delta = cfg_.surface_probe_cells * h;
  for (size_t b = 0; b < bodies_.size(); ++b) {
    const auto pts = bodies_[b]->surface(h);
    if (pts.empty()) continue;
    std::vector<Vec2> where(pts.size()), udef(pts.size());
    std::vector<double> sd(pts.size());
    for (size_t k = 0; k < pts.size(); ++k) where[k] = pts[k].position_m;
    bodies_[b]->sample(where, sd, udef);
    const RigidMotion rm = bodies_[b]->rigid_motion();
    BodyForces& F = forces_[b];
    for (size_t k = 0; k < pts.size(); ++k) {
      const Vec2 n = pts[k].normal, q = pts[k].position_m + delta * n;
      const double p = pressure_at(q);
      const Vec2 ex(h, 0), ey(0, h);
      const Vec2 dudx = (velocity_at(q + ex) - velocity_at(q - ex)) / (2 * h);
      const Vec2 dudy = (velocity_at(q + ey) - velocity_at(q - ey)) / (2 * h);
      const double sxx = 2 * dudx.x(), syy = 2 * dudy.y(), sxy = dudy.x() + dudx.y();
      const Vec2 tp = -p * n, tv = mu * Vec2(sxx * n.x() + sxy * n.y(), sxy * n.x() + syy * n.y());
      const double ds = pts[k].length_m;
      const Vec2 r = pts[k].position_m - rm.centre_m;
      const Vec2 ub = rm.velocity_m_per_s + rm.angular_velocity_rad_per_s * Vec2(-r.y(), r.x()) + udef[k];
      F.pressure_N_per_m += tp * ds;
      F.viscous_N_per_m += tv * ds;
      F.pressure_moment_N += (r.x() * tp.y() - r.y() * tp.x()) * ds;
      F.viscous_moment_N += (r.x() * tv.y() - r.y() * tv.x()) * ds;
      F.pressure_power_W_per_m -= tp.dot(ub) * ds;
      F.viscous_power_W_per_m -= tv.dot(ub) * ds;
    }
  }
}

std::vector<double> Simulation::vorticity_cells() const {
  const int nx = cfg_.nx, ny = cfg_.ny, s = stride_;
  const double ih = 1.0 / cfg_.h_m;
  std::vector<double> w(static_cast<size_t>(nx) * ny);
  // ω lives on the cell corners; a cell gets the mean of its four corners.
  auto corner = [&](int i, int j) {
    const int k = idx(i, j);
    return (v_[k] - v_[k - 1] - u_[k] + u_[k - s]) * ih;
  };
#pragma omp parallel for schedule(static)
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i)
      w[j * nx + i] = 0.25 * (corner(i, j) + corner(i + 1, j) + corner(i, j + 1) + corner(i + 1, j + 1));
  return w;
}

std::vector<Vec2> Simulation::velocity_cells() const {
  const int nx = cfg_.nx, ny = cfg_.ny, s = stride_;
  std::vector<Vec2> out(static_cast<size_t>(nx) * ny);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const int k = idx(i, j);
      out[j * nx + i] = Vec2(0.5 * (u_[k] + u_[k + 1]), 0.5 * (v_[k] + v_[k + s]));
    }
  return out;
}

std::vector<double> Simulation::pressure_cells() const { return p_; }

std::vector<double> Simulation::mask_cells() const {
  const int nx = cfg_.nx, ny = cfg_.ny;
  std::vector<double> m(static_cast<size_t>(nx) * ny, 0.0);
  // Mean of the χ on the two x-faces of each cell.
  for (const auto& f : faces_)
    for (const auto& s : f.u) {
      const int i = s.index % stride_ - G, j = s.index / stride_ - G;
      for (int c : {i - 1, i})
        if (c >= 0 && c < nx && j >= 0 && j < ny) m[j * nx + c] = std::min(1.0, m[j * nx + c] + 0.5 * s.chi);
    }
  return m;
}

// ---- checkpoints -------------------------------------------------------------------------

namespace {
constexpr char kMagic[8] = {'K', 'O', 'I', 'C', 'K', 'P', 'T', '1'};

template <class T>
void put(std::string& out, const T& x) {
  out.append(reinterpret_cast<const char*>(&x), sizeof x);
}
void put_vec(std::string& out, const std::vector<double>& v) {
  put<std::uint64_t>(out, v.size());
  // An empty vector's data() may be null, which append (memcpy) must not be given.
  if (!v.empty()) out.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(double));
}
struct Reader {
  const std::string& data;
  const std::string& path;
  size_t pos = 0;
  template <class T>
  T get() {
    if (pos + sizeof(T) > data.size()) throw std::runtime_error("checkpoint " + path + ": file is truncated");
    T x;
    std::memcpy(&x, data.data() + pos, sizeof x);
    pos += sizeof x;
    return x;
  }
  std::vector<double> get_vec(size_t expect) {
    auto n = get<std::uint64_t>();
    if (expect != SIZE_MAX && n != expect)
      throw std::runtime_error("checkpoint " + path + ": field size does not match this grid");
    if (pos + n * sizeof(double) > data.size()) throw std::runtime_error("checkpoint " + path + ": file is truncated");
    std::vector<double> v(n);
    if (n > 0) std::memcpy(v.data(), data.data() + pos, n * sizeof(double));
    pos += n * sizeof(double);
    return v;
  }
};
}  // namespace

std::string Simulation::checkpoint_bytes() const {
  std::string out(kMagic, sizeof kMagic);
  put<std::int32_t>(out, cfg_.nx);
  put<std::int32_t>(out, cfg_.ny);
  put(out, cfg_.h_m);
  put(out, cfg_.origin_m.x());
  put(out, cfg_.origin_m.y());
  put(out, time_s_);
  put<std::int64_t>(out, step_);
  put_vec(out, u_);
  put_vec(out, v_);
  put_vec(out, p_);
  put<std::uint32_t>(out, static_cast<std::uint32_t>(bodies_.size()));
  for (const auto& b : bodies_) put_vec(out, b->state());
  return out;
}

void Simulation::save_checkpoint(const std::string& path) const {
  const std::string out = checkpoint_bytes();
  // Temp file in the same folder, then rename: a crash mid-write keeps the previous checkpoint.
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    f.write(out.data(), static_cast<std::streamsize>(out.size()));
    f.flush();
    if (!f) throw std::runtime_error("checkpoint " + path + ": cannot write " + tmp);
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0)
    throw std::runtime_error("checkpoint " + path + ": cannot rename the temporary file");
}

void Simulation::load_checkpoint(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error("checkpoint " + path + ": cannot open");
  std::stringstream ss;
  ss << f.rdbuf();
  restore_checkpoint_bytes(ss.str(), path);
}

void Simulation::restore_checkpoint_bytes(const std::string& data, const std::string& path) {
  if (data.size() < sizeof kMagic || std::memcmp(data.data(), kMagic, sizeof kMagic) != 0)
    throw std::runtime_error("checkpoint " + path + ": not a koi solver checkpoint");
  Reader r{data, path, sizeof kMagic};
  const int nx = r.get<std::int32_t>(), ny = r.get<std::int32_t>();
  const double h = r.get<double>();
  if (nx != cfg_.nx || ny != cfg_.ny || h != cfg_.h_m) {
    char msg[200];
    std::snprintf(msg, sizeof msg, ": grid %d×%d, h = %g m does not match this run's %d×%d, h = %g m", nx,
                  ny, h, cfg_.nx, cfg_.ny, cfg_.h_m);
    throw std::runtime_error("checkpoint " + path + msg);
  }
  const double ox = r.get<double>(), oy = r.get<double>();
  const double t = r.get<double>();
  const long step = static_cast<long>(r.get<std::int64_t>());
  auto u = r.get_vec(u_.size()), v = r.get_vec(v_.size()), p = r.get_vec(p_.size());
  const auto nb = r.get<std::uint32_t>();
  if (nb != bodies_.size()) throw std::runtime_error("checkpoint " + path + ": number of bodies differs");
  std::vector<std::vector<double>> states;
  for (std::uint32_t b = 0; b < nb; ++b) states.push_back(r.get_vec(SIZE_MAX));
  cfg_.origin_m = Vec2(ox, oy);
  time_s_ = t;
  step_ = step;
  u_ = std::move(u), v_ = std::move(v), p_ = std::move(p);
  for (std::uint32_t b = 0; b < nb; ++b) {
    bodies_[b]->restore(states[b]);
    bodies_[b]->set_time(time_s_);
  }
}

}  // namespace koi::solver
