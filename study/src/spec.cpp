// koi.study/1: reading and checking a study file, and the cases of its points (docs/formats.md).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <set>

#include "koi/study.hpp"
#include "koi/swimmer.hpp"

namespace koi::study {

using nlohmann::json;
namespace fs = std::filesystem;

namespace {

// Fields with one-line errors "<file>: <path.to.field> <problem> (got <value>)".
class Fields {
 public:
  Fields(const json& j, const std::string& file, std::string path = "") : j_(j), file_(file), path_(std::move(path)) {}
  [[noreturn]] void fail(const std::string& key, const std::string& problem) const {
    throw StudyError(file_ + ": " + qualified(key) + " " + problem);
  }
  [[noreturn]] void fail_got(const std::string& key, const std::string& problem, const json& got) const {
    fail(key, problem + " (got " + got.dump() + ")");
  }
  bool has(const std::string& key) const { return j_.contains(key); }
  const json& at(const std::string& key) const {
    if (!has(key)) fail(key, "is missing");
    return j_.at(key);
  }
  Fields child(const std::string& key) const {
    if (!at(key).is_object()) fail_got(key, "must be an object", at(key));
    return Fields(j_.at(key), file_, qualified(key));
  }
  std::string text(const std::string& key) const {
    if (!at(key).is_string()) fail_got(key, "must be a string", at(key));
    return j_.at(key).get<std::string>();
  }
  std::string text(const std::string& key, const std::string& fallback) const { return has(key) ? text(key) : fallback; }
  double number(const std::string& key) const {
    const json& v = at(key);
    if (!v.is_number() || !std::isfinite(v.get<double>())) fail_got(key, "must be a finite number", v);
    return v.get<double>();
  }
  double number(const std::string& key, double fallback) const { return has(key) ? number(key) : fallback; }
  int whole(const std::string& key, int lo, int hi) const {
    const double v = number(key);
    if (v != std::floor(v) || v < lo || v > hi)
      fail_got(key, "must be a whole number in " + std::to_string(lo) + ".." + std::to_string(hi), at(key));
    return static_cast<int>(v);
  }
  const json& array(const std::string& key) const {
    if (!at(key).is_array()) fail_got(key, "must be an array", at(key));
    return j_.at(key);
  }
  std::string qualified(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }
  const json& raw() const { return j_; }

 private:
  const json& j_;
  const std::string& file_;
  std::string path_;
};

// The rule each parameter's values must satisfy; empty when v is fine.
std::string value_problem(const std::string& name, double v) {
  if (name == "A_max_L" && !(v > 0 && v <= 0.5)) return "must lie in (0, 0.5] (L)";
  if (name == "bursts" && !(v == std::floor(v) && v >= 1 && v <= 50)) return "must be whole numbers in 1..50";
  if (name == "burst_T" && !(v > 0 && v <= 1000)) return "must lie in (0, 1000] (T)";
  if (name == "coast_T" && !(v >= 0 && v <= 1000)) return "must lie in [0, 1000] (T)";
  if (name == "reynolds" && !(v > 0)) return "must be positive";
  if (name == "cells_per_length" && !(v == std::floor(v) && v >= 16 && v <= 4096))
    return "must be whole numbers in 16..4096";
  return "";
}

Parameter read_parameter(const Fields& p) {
  Parameter out;
  out.name = p.text("name");
  if (std::find(kParameterNames.begin(), kParameterNames.end(), out.name) == kParameterNames.end())
    p.fail_got("name", "must be one of A_max_L, bursts, burst_T, coast_T, mode, reynolds, cells_per_length",
               p.at("name"));
  if (out.name == "mode") {
    for (const json& v : p.array("values")) {
      if (!v.is_string() || (v != "burst_and_coast" && v != "cruise"))
        p.fail_got("values", "of mode must be \"burst_and_coast\" or \"cruise\"", v);
      out.modes.push_back(v.get<std::string>());
    }
  } else if (p.has("values")) {
    for (const json& v : p.array("values")) {
      if (!v.is_number() || !std::isfinite(v.get<double>())) p.fail_got("values", "must be finite numbers", v);
      out.numbers.push_back(v.get<double>());
    }
  } else if (p.has("from")) {
    const double from = p.number("from"), to = p.number("to");
    if (!(to >= from)) p.fail_got("to", "must not be below from", p.at("to"));
    if (p.has("step") == p.has("count")) p.fail("step", "or count must be given, one of them (a range from..to)");
    if (p.has("step")) {
      const double step = p.number("step");
      if (!(step > 0)) p.fail_got("step", "must be positive", p.at("step"));
      const double n = std::floor((to - from) / step + 1e-9) + 1;
      if (n > 1000) p.fail_got("step", "makes more than 1000 values", p.at("step"));
      for (int i = 0; i < n; ++i) out.numbers.push_back(from + i * step);
    } else {
      const int n = p.whole("count", 2, 1000);
      for (int i = 0; i < n; ++i) out.numbers.push_back(from + (to - from) * i / (n - 1));
    }
  } else {
    p.fail("values", "is missing (a list, or a range from, to and step or count)");
  }
  if (out.size() == 0) p.fail("values", "must not be empty");
  for (double v : out.numbers)
    if (const std::string bad = value_problem(out.name, v); !bad.empty()) p.fail_got("values", bad, v);
  std::set<std::string> seen;
  for (std::size_t i = 0; i < out.size(); ++i)
    if (!seen.insert(out.value_text(i)).second) p.fail("values", "holds " + out.value_text(i) + " twice");
  if (out.name == "bursts" && p.has("burst_T_per_burst")) {
    out.burst_T_per_burst = p.number("burst_T_per_burst");
    if (!(out.burst_T_per_burst > 0)) p.fail_got("burst_T_per_burst", "must be positive (T)", p.at("burst_T_per_burst"));
  }
  return out;
}

bool is_parameter(const Spec& s, const std::string& n) {
  return std::any_of(s.parameters.begin(), s.parameters.end(), [&](const Parameter& p) { return p.name == n; });
}
bool is_column(const Spec& s, const std::string& n) {
  return is_parameter(s, n) || std::find(s.collect.begin(), s.collect.end(), n) != s.collect.end();
}

void read_figures(const Fields& f, Spec& s) {
  if (!f.has("figures")) return;
  const json& list = f.array("figures");
  for (std::size_t i = 0; i < list.size(); ++i) {
    const Fields g(list[i], s.path, "figures[" + std::to_string(i) + "]");
    if (!list[i].is_object()) g.fail_got("", "must be an object", list[i]);
    FigureSpec fig{g.text("type"), g.text("title", ""), g.text("x", ""), g.text("y", ""), g.text("group_by", "")};
    if (fig.type != "scatter" && fig.type != "trajectories")
      g.fail_got("type", "must be scatter or trajectories", g.at("type"));
    if (fig.type == "scatter")
      for (const char* k : {"x", "y"})
        if (!is_column(s, g.text(k))) g.fail_got(k, "must be a varied parameter or a collected quantity", g.at(k));
    if (!fig.group_by.empty() && !is_parameter(s, fig.group_by))
      g.fail_got("group_by", "must be a varied parameter", g.at("group_by"));
    s.figures.push_back(fig);
  }
}

void read_claims(const Fields& f, Spec& s) {
  if (!f.has("claims")) return;
  const json& list = f.array("claims");
  for (std::size_t i = 0; i < list.size(); ++i) {
    const Fields g(list[i], s.path, "claims[" + std::to_string(i) + "]");
    if (!list[i].is_object()) g.fail_got("", "must be an object", list[i]);
    ClaimSpec c;
    c.kind = g.text("kind");
    c.text = g.text("text");
    c.x = g.text("x");
    c.y = g.text("y");
    for (const std::string& k : {c.x, c.y})
      if (!is_column(s, k)) g.fail_got(k == c.x ? "x" : "y", "must be a varied parameter or a collected quantity", json(k));
    c.lo = g.number("lo", -INFINITY);
    c.hi = g.number("hi", INFINITY);
    if (!(c.lo <= c.hi)) g.fail_got("hi", "must not be below lo", g.at("hi"));
    c.relation = g.text("relation", "");
    if (c.kind == "monotonic") {
      if (c.relation != "increasing" && c.relation != "decreasing")
        g.fail_got("relation", "must be increasing or decreasing", json(c.relation));
    } else if (c.kind == "steeper") {
      c.than = g.text("than");
      if (!is_column(s, c.than)) g.fail_got("than", "must be a collected quantity", json(c.than));
    } else if (c.kind == "argmax_in" || c.kind == "abs_argmax_in") {
      if (!std::isfinite(c.lo) || !std::isfinite(c.hi)) g.fail("lo", "and hi must both be given");
    } else if (c.kind == "odd_even") {
      if (!is_parameter(s, c.x)) g.fail_got("x", "must be a varied whole-number parameter (bursts)", json(c.x));
    } else if (c.kind == "compare_groups") {
      c.group_by = g.text("group_by");
      if (!is_parameter(s, c.group_by)) g.fail_got("group_by", "must be a varied parameter", json(c.group_by));
      c.a = g.text("a");
      c.b = g.text("b");
      if (c.relation != "close" && c.relation != "greater" && c.relation != "less")
        g.fail_got("relation", "must be close, greater or less", json(c.relation));
      c.tolerance = g.number("tolerance", 0.0);
      if (c.relation == "close" && !(c.tolerance > 0)) g.fail("tolerance", "must be a positive fraction for close");
    } else {
      g.fail_got("kind", "must be monotonic, steeper, argmax_in, abs_argmax_in, odd_even or compare_groups",
                 json(c.kind));
    }
    s.claims.push_back(c);
  }
}

void read_simulation(const Fields& f, Spec& s) {
  if (!f.has("simulation")) return;
  const Fields g = f.child("simulation");
  for (const auto& [key, v] : g.raw().items())
    if (key != "cells_per_length" && key != "cycles" && key != "domain_L" && key != "domain_height_L" &&
        key != "far_field")
      g.fail_got(key, "is not a study setting (cells_per_length, cycles, domain_L, domain_height_L, far_field)", v);
  if (g.has("cells_per_length")) s.simulation.cells_per_length = g.whole("cells_per_length", 16, 4096);
  if (g.has("cycles")) s.simulation.cycles = g.whole("cycles", 1, 10000);
  if (g.has("domain_L")) {
    s.simulation.domain_L = g.number("domain_L");
    if (!(s.simulation.domain_L >= 2 && s.simulation.domain_L <= 100)) g.fail_got("domain_L", "must lie in 2..100", g.at("domain_L"));
  }
  if (g.has("domain_height_L")) {
    s.simulation.domain_height_L = g.number("domain_height_L");
    if (!(s.simulation.domain_height_L >= 1 && s.simulation.domain_height_L <= 100))
      g.fail_got("domain_height_L", "must lie in 1..100", g.at("domain_height_L"));
  }
  if (g.has("far_field")) {
    s.simulation.far_field = g.text("far_field");
    if (!swimmer::far_field_from_name(s.simulation.far_field)) g.fail_got("far_field", "must be open or closed", g.at("far_field"));
  }
}

}  // namespace

std::string Parameter::value_text(std::size_t i) const {
  if (name == "mode") return modes.at(i);
  char b[40];
  std::snprintf(b, sizeof b, "%.6g", numbers.at(i));
  return b;
}

Spec read_spec(const std::string& path) {
  json j;
  try {
    j = json::parse(read_file(path));
  } catch (const json::parse_error& e) {
    throw StudyError(path + ": not valid JSON (" + std::string(e.what()).substr(std::string(e.what()).find(']') + 2) + ")");
  } catch (const FormatError& e) {
    throw StudyError(e.what());
  }
  Spec s;
  s.path = path;
  const Fields f(j, s.path);
  if (!j.is_object()) throw StudyError(path + ": a koi.study/1 file must be a JSON object");
  if (!f.has("format") || f.at("format") != "koi.study/1") f.fail_got("format", "must be \"koi.study/1\"", f.has("format") ? f.at("format") : json(nullptr));
  s.name = f.text("name");
  try {
    checked_file_name(s.name, path, "study name");
  } catch (const FormatError& e) {
    throw StudyError(e.what());
  }
  s.title = f.text("title", s.name);
  s.base_case_path = (fs::path(path).parent_path() / f.text("base_case")).lexically_normal().string();
  try {
    s.base = read_case(s.base_case_path);
  } catch (const FormatError& e) {
    f.fail("base_case", std::string("cannot be read: ") + e.what());
  }
  const json& params = f.array("parameters");
  if (params.empty()) f.fail("parameters", "must name at least one parameter");
  std::size_t points = 1;
  for (std::size_t i = 0; i < params.size(); ++i) {
    const Fields p(params[i], s.path, "parameters[" + std::to_string(i) + "]");
    if (!params[i].is_object()) p.fail_got("", "must be an object", params[i]);
    s.parameters.push_back(read_parameter(p));
    for (std::size_t k = 0; k + 1 < s.parameters.size(); ++k)
      if (s.parameters[k].name == s.parameters.back().name) p.fail_got("name", "is varied twice", json(s.parameters.back().name));
    points *= s.parameters.back().size();
    if (points > 10000) f.fail("parameters", "make more than 10000 points");
  }
  const bool bc_base = s.base.kinematics.burst_envelope.kind == BurstEnvelope::Kind::burst_and_coast;
  for (const Parameter& p : s.parameters)
    if ((p.name == "bursts" || p.name == "burst_T" || p.name == "coast_T") && !bc_base)
      f.fail("parameters", "vary " + p.name + ", which needs a burst_and_coast base case (" + s.base_case_path + " is cruise)");
  read_simulation(f, s);
  if (f.has("quick")) {
    const Fields q = f.child("quick");
    if (q.has("cells_per_length")) s.quick_cells_per_length = q.whole("cells_per_length", 16, 4096);
    if (q.has("cycles")) s.quick_cycles = q.whole("cycles", 1, 10000);
  }
  const json& collect = f.array("collect");
  if (collect.empty()) f.fail("collect", "must name at least one quantity");
  for (const json& q : collect) {
    // "first_cycle_<name>": the same average over the first cycle, from rest (all_cycles[0]).
    std::string base = q.is_string() ? q.get<std::string>() : "";
    if (base.starts_with("first_cycle_")) base.erase(0, 12);
    if (std::find(kQuantityNames.begin(), kQuantityNames.end(), base) == kQuantityNames.end())
      f.fail_got("collect", "must hold names of result.json's last_cycle averages, or first_cycle_<name> (docs/swimmer.md)", q);
    if (std::find(s.collect.begin(), s.collect.end(), q.get<std::string>()) != s.collect.end())
      f.fail_got("collect", "names a quantity twice", q);
    if (is_parameter(s, q.get<std::string>())) f.fail_got("collect", "names a varied parameter", q);
    s.collect.push_back(q.get<std::string>());
  }
  read_figures(f, s);
  read_claims(f, s);
  if (f.has("provenance")) s.provenance = f.at("provenance");
  return s;
}

namespace {

// The base case with one point's values applied. bc_cycles: burst-and-coast cycles before
// the cruise conversion.
Case point_case(const Spec& s, const std::vector<std::size_t>& idx, bool quick) {
  Case c = s.base;
  auto& sim = c.simulation;
  if (s.simulation.cells_per_length) sim.cells_per_length = s.simulation.cells_per_length;
  if (s.simulation.cycles) sim.cycles = s.simulation.cycles;
  if (s.simulation.domain_L > 0) sim.domain_L = s.simulation.domain_L;
  if (s.simulation.domain_height_L > 0) sim.domain_height_L = s.simulation.domain_height_L;
  if (!s.simulation.far_field.empty()) sim.far_field = s.simulation.far_field;
  if (quick) {
    sim.cells_per_length = s.quick_cells_per_length;
    sim.cycles = s.quick_cycles;
  }
  if (s.cells_per_length_override) sim.cells_per_length = s.cells_per_length_override;
  if (sim.cycles == 0) sim.cycles = 3;  // koi simulate's default, written out so the case says it
  BurstEnvelope& e = c.kinematics.burst_envelope;
  const BurstEnvelope base_e = s.base.kinematics.burst_envelope;
  bool cruise = false;
  json values = json::object();
  for (std::size_t k = 0; k < s.parameters.size(); ++k) {
    const Parameter& p = s.parameters[k];
    values[p.name] = p.name == "mode" ? json(p.modes[idx[k]]) : json(p.numbers[idx[k]]);
    if (p.name == "mode") {
      cruise = p.modes[idx[k]] == "cruise";
      continue;
    }
    const double v = p.numbers[idx[k]];
    if (p.name == "A_max_L") c.kinematics.A_max_L = v;
    if (p.name == "reynolds") sim.reynolds = v;
    if (p.name == "cells_per_length") sim.cells_per_length = static_cast<int>(v);
    if (p.name == "burst_T") e.burst_T = v;
    if (p.name == "coast_T") e.coast_T = v;
    if (p.name == "bursts") {
      const double per = p.burst_T_per_burst > 0 ? p.burst_T_per_burst : base_e.burst_T / (2 * base_e.tail_beats);
      e.burst_T = v * per;
      e.tail_beats = 0.5 * v;
    }
  }
  e.ramp_T = std::min(e.ramp_T, 0.5 * e.burst_T);  // a shorter burst keeps ramps that fit in it
  if (cruise && e.kind == BurstEnvelope::Kind::burst_and_coast) {
    // Steady swimming with the same A, λ and T over the same simulated time; the start-up ramp is
    // the burst's, and the last period is reported (docs/formats.md, koi.study/1).
    const double time_T = sim.cycles * e.cycle_T();
    BurstEnvelope steady;
    steady.kind = BurstEnvelope::Kind::cruise;
    steady.startup_ramp_T = e.ramp_T;
    e = steady;
    sim.cycles = std::max(1, static_cast<int>(std::ceil(time_T - 1e-9)));
  }
  c.provenance["study"] = {{"file", s.path}, {"base_case", s.base_case_path}, {"values", values}, {"quick", quick}};
  return c;
}

}  // namespace

std::vector<Point> expand_points(const Spec& s, bool quick, bool check_cases) {
  std::vector<Point> out;
  std::vector<std::size_t> idx(s.parameters.size(), 0);
  while (true) {
    Point p;
    p.index = idx;
    for (std::size_t k = 0; k < s.parameters.size(); ++k)
      p.name += (k ? "_" : "") + s.parameters[k].name + "-" + s.parameters[k].value_text(idx[k]);
    try {
      checked_file_name(p.name, s.path, "point name");
    } catch (const FormatError& e) {
      throw StudyError(e.what());
    }
    p.c = point_case(s, idx, quick);
    p.c.name = p.name;
    try {
      if (check_cases) swimmer::check_case(p.c, s.path + " (point " + p.name + ")");
    } catch (const std::runtime_error& e) {
      throw StudyError(e.what());
    }
    out.push_back(std::move(p));
    std::size_t k = s.parameters.size();
    while (k > 0 && ++idx[k - 1] == s.parameters[k - 1].size()) idx[--k] = 0;
    if (k == 0) break;
  }
  return out;
}

}  // namespace koi::study
