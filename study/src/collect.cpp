// study.csv from the point folders, and the checks of the paper's claims (docs/formats.md,
// koi.study/1 "claims").
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>

#include "koi/report.hpp"
#include "koi/study.hpp"
#include "table.hpp"

namespace koi::study {

namespace fs = std::filesystem;
using nlohmann::json;
using report::csv_field;
using report::csv_number;

namespace detail {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string trim_line(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r' || s.back() == ' ')) s.pop_back();
  return s;
}
}  // namespace

std::string fmt(double v, int digits) {
  if (!std::isfinite(v)) return "n/a";
  char b[40];
  std::snprintf(b, sizeof b, "%.*g", digits, v);
  return b;
}

double Row::value(const std::string& name) const {
  const auto it = number.find(name);
  return it == number.end() ? kNaN : it->second;
}

Table read_table(const Spec& spec, const std::vector<Point>& points, const std::string& dir) {
  Table t;
  t.header = {"point"};
  for (const Parameter& p : spec.parameters) t.header.push_back(p.name);
  t.header.push_back("status");
  // The run's grid, cycles and Re, unless a varied parameter of that name already says it.
  const auto varied = [&](const std::string& n) {
    return std::any_of(spec.parameters.begin(), spec.parameters.end(), [&](const Parameter& p) { return p.name == n; });
  };
  for (const char* h : {"cells_per_length", "cycles", "reynolds"})
    if (!varied(h)) t.header.push_back(h);
  for (const std::string& q : spec.collect) t.header.push_back(q);
  t.header.push_back("reason");
  for (const Point& p : points) {
    Row r;
    r.point = p.name;
    for (std::size_t k = 0; k < spec.parameters.size(); ++k) {
      const Parameter& par = spec.parameters[k];
      r.text[par.name] = par.value_text(p.index[k]);
      if (par.name != "mode") r.number[par.name] = par.numbers[p.index[k]];
    }
    const fs::path folder = fs::path(dir) / "points" / p.name;
    if (fs::exists(folder / "result.json")) {
      const std::string path = (folder / "result.json").string();
      json j;
      try {
        j = json::parse(read_file(path));
        r.cells_per_length = j.at("cells_per_length").get<int>();
        r.cycles = j.at("cycles").get<int>();
        r.reynolds = j.at("reynolds").get<double>();
        const json& last = j.at("last_cycle");
        const json& first = j.at("all_cycles").at(0);
        for (const std::string& q : spec.collect) {
          const bool from_first = q.starts_with("first_cycle_");
          const json& c = from_first ? first : last;
          const std::string key = from_first ? q.substr(12) : q;
          r.number[q] = c.contains(key) && c.at(key).is_number() ? c.at(key).get<double>() : kNaN;
        }
      } catch (const std::exception& e) {
        throw StudyError(path + ": not a koi simulate result.json (" + e.what() + ")");
      }
      r.status = "finished";
    } else if (fs::exists(folder / "failed.txt")) {
      r.status = "failed";
      r.reason = trim_line(read_file((folder / "failed.txt").string()));
    } else {
      r.status = "missing";
      r.reason = "not run yet";
    }
    const bool done = r.status == "finished";
    r.cells.push_back(r.point);
    for (const Parameter& par : spec.parameters) r.cells.push_back(r.text.at(par.name));
    r.cells.push_back(r.status);
    if (!varied("cells_per_length")) r.cells.push_back(done ? std::to_string(r.cells_per_length) : "");
    if (!varied("cycles")) r.cells.push_back(done ? std::to_string(r.cycles) : "");
    if (!varied("reynolds")) r.cells.push_back(done ? csv_number(r.reynolds, 9) : "");
    for (const std::string& q : spec.collect) r.cells.push_back(csv_number(r.value(q), 9));
    r.cells.push_back(r.reason);
    t.rows.push_back(std::move(r));
  }
  return t;
}

std::string table_csv(const Table& t) {
  std::string out;
  for (std::size_t i = 0; i < t.header.size(); ++i) {
    if (i) out += ',';
    out += t.header[i];
  }
  out += '\n';
  for (const Row& r : t.rows) {
    for (std::size_t i = 0; i < r.cells.size(); ++i) {
      if (i) out += ',';
      out += csv_field(r.cells[i]);
    }
    out += '\n';
  }
  return out;
}

namespace {

struct XY {
  double x, y;
  const Row* row;
};

// Finished rows with finite x and y and x in [lo, hi], sorted by x.
std::vector<XY> series(const Table& t, const std::string& x, const std::string& y, double lo, double hi,
                       const std::string& group_by = "", const std::string& group = "") {
  std::vector<XY> out;
  for (const Row& r : t.rows) {
    if (r.status != "finished") continue;
    if (!group_by.empty() && r.text.at(group_by) != group) continue;
    const double vx = r.value(x), vy = r.value(y);
    if (std::isfinite(vx) && std::isfinite(vy) && vx >= lo && vx <= hi) out.push_back({vx, vy, &r});
  }
  std::sort(out.begin(), out.end(), [](const XY& a, const XY& b) { return a.x < b.x; });
  return out;
}

std::string list(const std::vector<XY>& s, bool xs) {
  std::string out;
  for (const XY& p : s) out += (out.empty() ? "" : ", ") + fmt(xs ? p.x : p.y, 3);
  return out;
}

}  // namespace

ClaimResult check_claim(const ClaimSpec& c, const Table& t) {
  ClaimResult r{c.text, "", "not testable"};
  auto verdict = [&](bool holds) { r.verdict = holds ? "holds" : "does not hold"; };
  if (c.kind == "monotonic") {
    const auto s = series(t, c.x, c.y, c.lo, c.hi);
    r.measured = c.y + " = " + list(s, false) + " at " + c.x + " = " + list(s, true);
    if (s.size() < 2) return r;
    bool ok = true;
    for (std::size_t i = 1; i < s.size(); ++i)
      ok = ok && (c.relation == "increasing" ? s[i].y > s[i - 1].y : s[i].y < s[i - 1].y);
    verdict(ok);
  } else if (c.kind == "steeper") {
    const auto y = series(t, c.x, c.y, c.lo, c.hi), than = series(t, c.x, c.than, c.lo, c.hi);
    if (y.size() < 2 || than.size() < 2) return r;
    const double gy = y.back().y / y.front().y, gt = than.back().y / than.front().y;
    r.measured = "from " + c.x + " = " + fmt(y.front().x, 3) + " to " + fmt(y.back().x, 3) + ": " + c.y + " ×" +
                 fmt(gy, 3) + " (" + fmt(y.front().y, 3) + " → " + fmt(y.back().y, 3) + "), " + c.than + " ×" +
                 fmt(gt, 3) + " (" + fmt(than.front().y, 3) + " → " + fmt(than.back().y, 3) + ")";
    if (!(y.front().y > 0 && than.front().y > 0)) return r;
    verdict(gy > gt);
  } else if (c.kind == "argmax_in" || c.kind == "abs_argmax_in") {
    const auto s = series(t, c.x, c.y, -INFINITY, INFINITY);
    if (s.empty()) return r;
    const bool ab = c.kind == "abs_argmax_in";
    const auto best = std::max_element(s.begin(), s.end(), [&](const XY& a, const XY& b) {
      return ab ? std::abs(a.y) < std::abs(b.y) : a.y < b.y;
    });
    const bool at_end = best == s.begin() || best + 1 == s.end();
    r.measured = std::string(ab ? "largest |" + c.y + "|" : "largest " + c.y) + " = " + fmt(best->y, 3) + " at " +
                 c.x + " = " + fmt(best->x, 3) + " (point " + best->row->point + (at_end ? ", an end of the sweep" : "") +
                 "); range claimed " + fmt(c.lo, 3) + "–" + fmt(c.hi, 3);
    verdict(best->x >= c.lo && best->x <= c.hi);
  } else if (c.kind == "odd_even") {
    const auto s = series(t, c.x, c.y, c.lo, c.hi);
    double odd_min = INFINITY, even_max = -INFINITY;
    std::string odd, even;
    for (const XY& p : s) {
      const bool is_odd = static_cast<long>(std::llround(p.x)) % 2 != 0;
      (is_odd ? odd : even) += (is_odd ? odd : even).empty() ? "" : ", ";
      (is_odd ? odd : even) += fmt(p.x, 3) + ": " + fmt(p.y, 3);
      if (is_odd) odd_min = std::min(odd_min, std::abs(p.y));
      else even_max = std::max(even_max, std::abs(p.y));
    }
    r.measured = c.y + " odd " + c.x + " {" + odd + "}, even {" + even + "}; smallest odd |" + c.y + "| " +
                 fmt(odd_min, 3) + " against largest even " + fmt(even_max, 3);
    if (odd.empty() || even.empty()) return r;
    verdict(odd_min > even_max);
  } else if (c.kind == "compare_groups") {
    const auto a = series(t, c.x, c.y, c.lo, c.hi, c.group_by, c.a);
    const auto b = series(t, c.x, c.y, -INFINITY, INFINITY, c.group_by, c.b);
    std::string ratios;
    bool ok = true;
    int n = 0;
    for (const XY& p : a) {
      if (b.size() < 2 || p.x < b.front().x || p.x > b.back().x) continue;
      std::size_t k = 1;
      while (k + 1 < b.size() && b[k].x < p.x) ++k;
      const double w = b[k].x > b[k - 1].x ? (p.x - b[k - 1].x) / (b[k].x - b[k - 1].x) : 0.0;
      const double yb = b[k - 1].y + w * (b[k].y - b[k - 1].y);
      const double ratio = p.y / yb;
      ratios += (ratios.empty() ? "" : ", ") + fmt(ratio, 3) + " at " + fmt(p.x, 3);
      ++n;
      if (c.relation == "close") ok = ok && std::abs(ratio - 1.0) <= c.tolerance;
      if (c.relation == "greater") ok = ok && p.y > yb;
      if (c.relation == "less") ok = ok && p.y < yb;
    }
    r.measured = c.y + " " + c.a + " / " + c.b + " (the latter interpolated at the same " + c.x + "): " +
                 (n ? ratios : "no " + c.a + " point inside the " + c.b + " points' range of " + c.x) +
                 (c.relation == "close" ? "; tolerance ±" + fmt(100 * c.tolerance, 3) + " %" : "");
    if (n > 0) verdict(ok);
  }
  return r;
}

}  // namespace detail

CollectSummary collect(const Spec& spec, const std::string& dir, bool quick) {
  const std::vector<Point> points = expand_points(spec, quick);
  const detail::Table t = detail::read_table(spec, points, dir);
  CollectSummary s;
  s.points = static_cast<int>(t.rows.size());
  for (const auto& r : t.rows) {
    if (r.status == "finished") ++s.finished;
    if (r.status == "failed") ++s.failed;
    if (r.status == "missing") ++s.missing;
  }
  s.csv_path = (fs::path(dir) / "study.csv").string();
  write_file_atomic(s.csv_path, detail::table_csv(t));
  std::vector<detail::ClaimResult> claims;
  for (const ClaimSpec& c : spec.claims) {
    claims.push_back(detail::check_claim(c, t));
    const std::string& v = claims.back().verdict;
    (v == "holds" ? s.claims_hold : v == "does not hold" ? s.claims_fail : s.claims_untestable)++;
  }
  s.html_path = detail::write_page(spec, t, claims, dir, quick);
  return s;
}

}  // namespace koi::study
