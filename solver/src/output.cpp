#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <stdexcept>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "koi/solver_output.hpp"

namespace koi::solver {

void write_bytes_atomic(const std::string& path, const std::string& bytes) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    f.flush();
    if (!f) throw std::runtime_error(path + ": cannot write " + tmp);
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) throw std::runtime_error(path + ": cannot rename " + tmp);
}

namespace {

// Legacy VTK binary data is big-endian.
void put_be(std::string& out, double x) {
  std::uint64_t b;
  std::memcpy(&b, &x, sizeof b);
  if constexpr (std::endian::native == std::endian::little) b = __builtin_bswap64(b);
  out.append(reinterpret_cast<const char*>(&b), sizeof b);
}

}  // namespace

void write_vtk(const Simulation& sim, const std::string& path) {
  const auto& c = sim.config();
  const int nx = c.nx, ny = c.ny;
  char head[512];
  std::snprintf(head, sizeof head,
                "# vtk DataFile Version 3.0\nkoi solver t = %.9g s\nBINARY\nDATASET STRUCTURED_POINTS\n"
                "DIMENSIONS %d %d 1\nORIGIN %.12g %.12g 0\nSPACING %.12g %.12g 1\nPOINT_DATA %d\n",
                sim.time_s(), nx, ny, sim.origin_m().x() + 0.5 * c.h_m, sim.origin_m().y() + 0.5 * c.h_m,
                c.h_m, c.h_m, nx * ny);
  std::string out(head);
  auto scalars = [&](const char* name, const std::vector<double>& f) {
    out += std::string("SCALARS ") + name + " double 1\nLOOKUP_TABLE default\n";
    for (double x : f) put_be(out, x);
    out += "\n";
  };
  scalars("vorticity_per_s", sim.vorticity_cells());
  scalars("pressure_Pa", sim.pressure_cells());
  scalars("mask", sim.mask_cells());
  out += "VECTORS velocity_m_per_s double\n";
  for (const Vec2& v : sim.velocity_cells()) put_be(out, v.x()), put_be(out, v.y()), put_be(out, 0.0);
  out += "\n";
  write_bytes_atomic(path, out);
}

void write_vorticity_png(const Simulation& sim, const std::string& path, double wmax) {
  const auto& c = sim.config();
  const int nx = c.nx, ny = c.ny;
  const auto w = sim.vorticity_cells();
  const auto m = sim.mask_cells();
  cv::Mat img(ny, nx, CV_8UC3);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const double x = std::clamp(w[j * nx + i] / wmax, -1.0, 1.0);
      // Diverging map through white: red for counter-clockwise, blue for clockwise (BGR order).
      double r = x > 0 ? 1.0 : 1.0 + x, g = 1.0 - std::abs(x), b = x < 0 ? 1.0 : 1.0 - x;
      r = 0.23 + 0.77 * r, b = 0.23 + 0.77 * b, g = 0.05 + 0.95 * g;
      const double k = m[j * nx + i];
      r = (1 - k) * r + k * 0.45, g = (1 - k) * g + k * 0.45, b = (1 - k) * b + k * 0.45;
      img.at<cv::Vec3b>(ny - 1 - j, i) = cv::Vec3b(static_cast<uchar>(255 * b), static_cast<uchar>(255 * g),
                                                   static_cast<uchar>(255 * r));
    }
  std::vector<uchar> buf;
  if (!cv::imencode(".png", img, buf)) throw std::runtime_error(path + ": cannot encode PNG");
  write_bytes_atomic(path, std::string(buf.begin(), buf.end()));
}

void ForceLog::record(const Simulation& sim) {
  for (int b = 0; b < sim.body_count(); ++b)
    rows_.push_back({sim.time_s(), sim.step_count(), sim.last_step().dt_s, b, sim.forces()[b]});
}

void ForceLog::record(const StepInfo& step, const std::vector<BodyForces>& forces) {
  for (size_t b = 0; b < forces.size(); ++b) rows_.push_back({step.time_s, step.step, step.dt_s, static_cast<int>(b), forces[b]});
}

std::string ForceLog::csv() const {
  std::string out =
      "time_s,step,dt_s,body,Fx_penalization_N_per_m,Fy_penalization_N_per_m,M_penalization_N,"
      "Fx_pressure_N_per_m,Fy_pressure_N_per_m,Fx_viscous_N_per_m,Fy_viscous_N_per_m,M_pressure_N,"
      "M_viscous_N,P_penalization_W_per_m,P_pressure_W_per_m,P_viscous_W_per_m,area_m2,x_m,y_m,u_m_per_s,"
      "v_m_per_s,omega_rad_per_s\n";
  char line[1024];
  for (const auto& r : rows_) {
    const auto& f = r.forces;
    std::snprintf(line, sizeof line,
                  "%.10g,%ld,%.6g,%d,%.8g,%.8g,%.8g,%.8g,%.8g,%.8g,%.8g,%.8g,%.8g,%.8g,%.8g,%.8g,%.8g,%.10g,"
                  "%.10g,%.8g,%.8g,%.8g\n",
                  r.time_s, r.step, r.dt_s, r.body, f.penalization_N_per_m.x(), f.penalization_N_per_m.y(),
                  f.penalization_moment_N, f.pressure_N_per_m.x(), f.pressure_N_per_m.y(), f.viscous_N_per_m.x(),
                  f.viscous_N_per_m.y(), f.pressure_moment_N, f.viscous_moment_N, f.penalization_power_W_per_m,
                  f.pressure_power_W_per_m, f.viscous_power_W_per_m, f.area_m2, f.motion.centre_m.x(),
                  f.motion.centre_m.y(), f.motion.velocity_m_per_s.x(), f.motion.velocity_m_per_s.y(),
                  f.motion.angular_velocity_rad_per_s);
    out += line;
  }
  return out;
}

void ForceLog::write_csv(const std::string& path) const { write_bytes_atomic(path, csv()); }

}  // namespace koi::solver
