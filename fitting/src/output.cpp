// koi.fit/1: a koi.case/1 the solver can run, plus the "fit" object with uncertainties,
// residuals, segmentation and whole-body kinematics (docs/fitting.md).
#include <cmath>
#include <filesystem>

#include "koi/fitting.hpp"

namespace koi::fit {
namespace {
using nlohmann::json;

json num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json vec2_list(const std::vector<Vec2>& v) {
  json a = json::array();
  for (const auto& p : v) a.push_back({num(p.x()), num(p.y())});
  return a;
}
json list(const std::vector<double>& v) {
  json a = json::array();
  for (double x : v) a.push_back(num(x));
  return a;
}
// World axes (y up), those of whole_body's positions and velocities; null in still water.
json flow_json(const FitResult& r) {
  return r.flow_velocity_m_s ? json::array({r.flow_velocity_m_s->x(), r.flow_velocity_m_s->y()}) : json(nullptr);
}
json station_weights_json(const FitResult& r) {
  json a = json::array();
  for (const auto& [X, w] : r.station_weights) a.push_back({{"X_L", X}, {"weight", w}});
  return a;
}
}  // namespace

json fit_json(const FitResult& r) {
  json params = json::object();
  std::vector<std::string> names;
  for (const auto& p : r.parameters) {
    params[p.name] = {{"value", num(p.value)}, {"se", p.fitted ? num(p.se) : json(nullptr)}, {"fitted", p.fitted}};
    if (p.fitted) names.push_back(p.name);
  }
  json corr = json::array();
  for (Eigen::Index a = 0; a < r.correlation.rows(); ++a) {
    json row = json::array();
    for (Eigen::Index b = 0; b < r.correlation.cols(); ++b) row.push_back(num(r.correlation(a, b)));
    corr.push_back(row);
  }
  json bursts = json::array();
  for (const auto& b : r.segmentation.bursts)
    bursts.push_back({{"start_s", b.start_s}, {"end_s", b.end_s}, {"duration_s", b.end_s - b.start_s},
                      {"coast_s", b.coast_s}, {"half_beats", b.half_beats}, {"complete_strokes", b.complete_strokes},
                      {"mode", b.mode}, {"speed_start_L_per_s", num(b.speed_start_L_per_s)},
                      {"speed_end_L_per_s", num(b.speed_end_L_per_s)},
                      {"speed_coast_end_L_per_s", num(b.speed_coast_end_L_per_s)}});
  const WholeBody& w = r.body;
  return {
      {"status", r.status},
      {"status_reasons", r.status_reasons},
      {"message", r.message},
      {"spectrum_T_s", num(r.spectrum_T_s)},
      {"source", r.source},
      {"input", {{"format", r.format}, {"parts", r.parts}, {"parts_from", r.parts_source}, {"track", r.track}}},
      {"mode", r.mode},
      {"time_origin_s", r.time_origin_s},
      {"flow_velocity_m_s", flow_json(r)},
      {"window_s", {r.window_start_s, r.window_end_s}},
      {"length_units", r.length_units},
      {"parameters", params},
      {"correlation", {{"names", names}, {"matrix", corr}}},
      {"residuals",
       {{"sigma_L", num(r.sigma_L)}, {"rms_L", num(r.rms_residual_L)}, {"rms_percent_L", num(100 * r.rms_residual_L)},
        {"frames", r.frames}, {"points", r.points}, {"station_weights", station_weights_json(r)},
        {"frame_time_s", list(r.frame_time_s)},
        {"frame_rms_L", list(r.frame_rms_L)}}},
      {"segmentation", {{"mode", r.segmentation.mode}, {"threshold_L_per_s", r.segmentation.threshold_L}, {"bursts", bursts}}},
      {"whole_body",
       {{"turning_deg", w.turning_deg}, {"distance_L", w.distance_L}, {"net_displacement_L", w.net_displacement_L},
        {"mean_speed_L_per_s", w.mean_speed_L_per_s}, {"relative_to", r.flow_velocity_m_s ? "water" : "ground"},
        {"holds_station", r.holds_station}, {"savitzky_golay", {{"window_frames", w.sg_window}, {"order", w.sg_order}}},
        {"time_s", list(w.time_s)}, {"cm_L", vec2_list(w.cm_L)}, {"heading_rad", list(w.heading_rad)},
        {"velocity_L_per_s", vec2_list(w.velocity_L_per_s)}, {"acceleration_L_per_s2", vec2_list(w.acceleration_L_per_s2)},
        {"speed_L_per_s", list(w.speed_L_per_s)}}},
      {"solver", {{"iterations", r.iterations}, {"start_used", r.start_used}, {"cost", r.cost}}},
      {"warnings", r.warnings},
  };
}

Case to_case(const FitResult& r) {
  if (!(r.length_m > 0))
    throw FitError(r.source + ": body length in metres unknown (pixel data): give --length-m or --px-per-m");
  Case c;
  c.name = std::filesystem::path(r.source).stem().string();
  c.length_m = r.length_m;
  c.body = r.shape;
  c.kinematics = r.model;
  c.provenance = {{"fitted_by", "koi fit (Eq. 1, Ceres)"},
                  {"source", r.source},
                  {"time_origin_s", r.time_origin_s},
                  {"flow_velocity_m_s", flow_json(r)},
                  {"note", "kinematics fitted to digitized midlines; t = 0 at the burst onset (cruise: first frame)"}};
  c.extra["fit"] = fit_json(r);
  return c;
}

void write_fit(const FitResult& r, const std::string& path) {
  json j = case_to_json(to_case(r));
  j["format"] = "koi.fit/1";
  write_file_atomic(path, j.dump(1) + "\n");
}

}  // namespace koi::fit
