#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include "koi/render.hpp"

namespace koi {

Trajectory Trajectory::steady(Vec2 start_m, double heading_rad, double speed_m_s, double turn_rate_rad_s) {
  Trajectory t;
  t.f_ = [=](double time_s) {
    double theta = heading_rad + turn_rate_rad_s * time_s;
    Vec2 p = start_m;
    if (std::abs(turn_rate_rad_s) < 1e-12) {
      p += speed_m_s * time_s * Vec2(std::cos(heading_rad), std::sin(heading_rad));
    } else {
      double r = speed_m_s / turn_rate_rad_s;  // signed radius of the arc
      p += r * Vec2(std::sin(theta) - std::sin(heading_rad), -std::cos(theta) + std::cos(heading_rad));
    }
    return Pose{p, theta};
  };
  return t;
}

Trajectory Trajectory::from_samples(std::vector<Sample> samples) {
  if (samples.empty()) throw std::invalid_argument("trajectory has no samples");
  std::sort(samples.begin(), samples.end(), [](const Sample& a, const Sample& b) { return a.t_s < b.t_s; });
  for (std::size_t i = 1; i < samples.size(); ++i) {  // unwrap so interpolation takes the short way
    double d = samples[i].heading_rad - samples[i - 1].heading_rad;
    samples[i].heading_rad -= 2 * std::numbers::pi * std::round(d / (2 * std::numbers::pi));
  }
  Trajectory t;
  t.f_ = [s = std::move(samples)](double time_s) {
    if (time_s <= s.front().t_s) return Pose{s.front().cm_m, s.front().heading_rad};
    if (time_s >= s.back().t_s) return Pose{s.back().cm_m, s.back().heading_rad};
    auto it = std::upper_bound(s.begin(), s.end(), time_s, [](double v, const Sample& x) { return v < x.t_s; });
    const Sample& b = *it;
    const Sample& a = *(it - 1);
    double f = (time_s - a.t_s) / (b.t_s - a.t_s);
    return Pose{a.cm_m + f * (b.cm_m - a.cm_m), a.heading_rad + f * (b.heading_rad - a.heading_rad)};
  };
  return t;
}

Trajectory Trajectory::read_csv(const std::string& path) { return from_samples(read_samples_csv(path)); }

std::vector<Trajectory::Sample> Trajectory::read_samples_csv(const std::string& path) {
  std::istringstream in(read_file(path));
  std::string line;
  if (!std::getline(in, line)) throw FormatError(path + ": empty trajectory file");
  std::vector<std::string> names;
  {
    std::stringstream ls(line);
    std::string c;
    while (std::getline(ls, c, ',')) {
      while (!c.empty() && (c.back() == '\r' || c.back() == ' ')) c.pop_back();
      names.push_back(c);
    }
  }
  auto col = [&](const std::string& n) {
    auto it = std::find(names.begin(), names.end(), n);
    if (it == names.end()) throw FormatError(path + ": trajectory CSV needs a column " + n + " (t_s,x_m,y_m,heading_deg)");
    return static_cast<std::size_t>(it - names.begin());
  };
  std::size_t ct = col("t_s"), cx = col("x_m"), cy = col("y_m"), ch = col("heading_deg");
  std::vector<Sample> samples;
  int row = 1;
  while (std::getline(in, line)) {
    ++row;
    if (line.empty() || line == "\r") continue;
    std::vector<double> v;
    std::stringstream ls(line);
    std::string c;
    while (std::getline(ls, c, ',')) {
      try {
        v.push_back(std::stod(c));
      } catch (const std::exception&) {
        throw FormatError(path + ": line " + std::to_string(row) + ": not a number: \"" + c + "\"");
      }
      if (!std::isfinite(v.back()))  // std::stod reads "nan" and "inf"
        throw FormatError(path + ": line " + std::to_string(row) + ": not a finite number: \"" + c + "\"");
    }
    if (v.size() <= std::max({ct, cx, cy, ch}))
      throw FormatError(path + ": line " + std::to_string(row) + ": too few columns");
    samples.push_back({v[ct], Vec2(v[cx], v[cy]), v[ch] * std::numbers::pi / 180.0});
  }
  if (samples.empty()) throw FormatError(path + ": trajectory has no rows");
  return samples;
}

Pose Trajectory::at(double t_s) const { return f_(t_s); }

}  // namespace koi
