// JSON formats koi.case/1, koi.fit/1 and koi.midlines/1, plus the midline CSV (docs/formats.md).
#include "koi/formats.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <signal.h>
#include <unistd.h>

namespace koi {

using nlohmann::json;
namespace fs = std::filesystem;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr int kMaxFrame = 1 << 30;  // frame numbers are ints
// No tracker resamples a midline into more points; more is a corrupt index, not a body.
constexpr int kMaxMidlinePoints = 4096;
// Text that did not come from JSON (a CSV's flag column, a case named after its file) may hold
// bytes that are not UTF-8, which nlohmann-json refuses to write; they become U+FFFD instead.
constexpr auto kReplaceInvalidUtf8 = json::error_handler_t::replace;

// Reads fields with errors of the form "<file>: <path.to.field> <problem>".
class Reader {
 public:
  Reader(const json& j, std::string source, std::string path = "")
      : j_(j), source_(std::move(source)), path_(std::move(path)) {}

  [[noreturn]] void fail(const std::string& field, const std::string& problem) const {
    throw FormatError(source_ + ": " + qualified(field) + " " + problem);
  }
  bool has(const std::string& key) const { return j_.is_object() && j_.contains(key); }
  Reader child(const std::string& key) const {
    if (!has(key)) fail(key, "is missing");
    if (!j_.at(key).is_object()) fail(key, "must be an object");
    return Reader(j_.at(key), source_, qualified(key));
  }
  double number(const std::string& key) const {
    if (!has(key)) fail(key, "is missing");
    const json& v = j_.at(key);
    if (!v.is_number()) fail(key, "must be a number (got " + v.dump() + ")");
    // JSON has no NaN, but 1e999 parses as infinity.
    if (!std::isfinite(v.get<double>())) fail(key, "must be a finite number (got " + v.dump() + ")");
    return v.get<double>();
  }
  double number(const std::string& key, double fallback) const {
    return has(key) ? number(key) : fallback;
  }
  std::string string(const std::string& key, const std::string& fallback) const {
    if (!has(key)) return fallback;
    if (!j_.at(key).is_string()) fail(key, "must be a string");
    return j_.at(key).get<std::string>();
  }
  std::vector<double> numbers(const std::string& key) const {
    if (!has(key) || !j_.at(key).is_array()) fail(key, "must be an array of numbers");
    std::vector<double> out;
    for (const auto& v : j_.at(key)) {
      if (!v.is_number() || !std::isfinite(v.get<double>())) fail(key, "must contain only finite numbers");
      out.push_back(v.get<double>());
    }
    return out;
  }
  // Range checks with the value in the message.
  double positive(const std::string& key) const {
    double v = number(key);
    if (!(v > 0) || !std::isfinite(v)) fail(key, "must be > 0 (got " + fmt(v) + ")");
    return v;
  }
  double non_negative(const std::string& key, double fallback) const {
    double v = number(key, fallback);
    if (!(v >= 0) || !std::isfinite(v)) fail(key, "must be >= 0 (got " + fmt(v) + ")");
    return v;
  }
  // A value in [lo, hi]; `unset` (the fallback when absent) is allowed too.
  double in_range(const std::string& key, double unset, double lo, double hi) const {
    double v = number(key, unset);
    if (v != unset && !(v >= lo && v <= hi))
      fail(key, "must lie in " + fmt(lo) + ".." + fmt(hi) + " (got " + fmt(v) + ")");
    return v;
  }
  // A whole number in [lo, hi] (or `unset`), safe to convert to int.
  int whole(const std::string& key, int unset, int lo, int hi) const {
    double v = in_range(key, unset, lo, hi);
    if (v != std::floor(v)) fail(key, "must be a whole number (got " + fmt(v) + ")");
    return static_cast<int>(v);
  }
  const json& raw() const { return j_; }
  std::string qualified(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }
  static std::string fmt(double v) {
    std::ostringstream o;
    o << v;
    return o.str();
  }

 private:
  const json& j_;
  std::string source_, path_;
};

AmplitudeEnvelope read_amplitude_envelope(const Reader& r, double X0) {
  if (!r.has("amplitude_envelope")) return AmplitudeEnvelope::rising_from(X0);
  Reader a = r.child("amplitude_envelope");
  std::string type = a.string("type", a.has("coefficients") ? "polynomial" : "rising");
  if (type == "rising") return AmplitudeEnvelope::rising_from(X0);
  if (type == "carangiform") return AmplitudeEnvelope::carangiform();
  if (type == "anguilliform") return AmplitudeEnvelope::anguilliform();
  if (type != "polynomial") a.fail("type", "must be rising, carangiform, anguilliform or polynomial");
  auto c = a.numbers("coefficients");
  if (c.size() != 3) a.fail("coefficients", "must hold 3 numbers c0, c1, c2");
  if (std::abs(c[0] + c[1] + c[2]) < 1e-12) a.fail("coefficients", "sum to zero: a1(1) cannot be normalized to 1");
  return AmplitudeEnvelope{{c[0], c[1], c[2]}};
}

json amplitude_envelope_json(const AmplitudeEnvelope& a) {
  return {{"type", "polynomial"}, {"coefficients", a.coefficients}};
}

BurstEnvelope read_burst_envelope(const Reader& r) {
  BurstEnvelope e;
  if (!r.has("burst_envelope")) return e;
  Reader b = r.child("burst_envelope");
  std::string type = b.string("type", "burst_and_coast");
  if (type == "cruise") {
    e.kind = BurstEnvelope::Kind::cruise;
    e.startup_ramp_T = b.non_negative("startup_ramp_T", 0.0);
    return e;
  }
  if (type != "burst_and_coast") b.fail("type", "must be cruise or burst_and_coast (got \"" + type + "\")");
  e.kind = BurstEnvelope::Kind::burst_and_coast;
  e.onset_T = b.number("onset_T", 0.0);
  e.burst_T = b.positive("burst_T");
  e.coast_T = b.non_negative("coast_T", 0.0);
  e.ramp_T = b.non_negative("ramp_T", 0.0);
  if (2 * e.ramp_T > e.burst_T + 1e-12)
    b.fail("ramp_T", "must be at most half of burst_T (got " + Reader::fmt(e.ramp_T) + ")");
  e.tail_beats = b.non_negative("tail_beats", 1.0);
  e.cycles = b.whole("cycles", 0, 0, 1000000);
  return e;
}

json burst_envelope_json(const BurstEnvelope& e) {
  if (e.kind == BurstEnvelope::Kind::cruise)
    return {{"type", "cruise"}, {"startup_ramp_T", e.startup_ramp_T}};
  return {{"type", "burst_and_coast"}, {"onset_T", e.onset_T},   {"burst_T", e.burst_T},
          {"coast_T", e.coast_T},      {"ramp_T", e.ramp_T},     {"tail_beats", e.tail_beats},
          {"cycles", e.cycles}};
}

BodyShape read_body_shape(const Reader& body) {
  if (body.has("half_width_table")) {
    Reader t = body.child("half_width_table");
    BodyShape b;
    b.kind = BodyShape::Kind::table;
    b.table_s_L = t.numbers("s_L");
    b.table_w_L = t.numbers("w_L");
    if (b.table_s_L.size() != b.table_w_L.size() || b.table_s_L.size() < 2)
      t.fail("s_L", "and w_L must have the same length, at least 2");
    for (std::size_t i = 0; i < b.table_s_L.size(); ++i) {
      if (b.table_s_L[i] < 0 || b.table_s_L[i] > 1) t.fail("s_L", "values must lie in [0, 1]");
      if (i > 0 && b.table_s_L[i] <= b.table_s_L[i - 1]) t.fail("s_L", "must be strictly increasing");
      if (b.table_w_L[i] < 0 || b.table_w_L[i] > 0.5) t.fail("w_L", "values must lie in [0, 0.5]");
    }
    return b;
  }
  std::string profile = body.string("profile", "NACA0012");
  if (profile.size() != 8 || profile.rfind("NACA00", 0) != 0 || !isdigit(profile[6]) || !isdigit(profile[7]))
    body.fail("profile", "must be NACA00xx (e.g. NACA0012) or use half_width_table (got \"" + profile + "\")");
  int xx = std::stoi(profile.substr(6));
  if (xx <= 0) body.fail("profile", "thickness must be > 0");
  return BodyShape::naca00(xx / 100.0);
}

json body_shape_json(const BodyShape& b, double length_m) {
  json j = {{"length_m", length_m}};
  if (b.kind == BodyShape::Kind::table) {
    j["half_width_table"] = {{"s_L", b.table_s_L}, {"w_L", b.table_w_L}};
  } else {
    char buf[16];
    std::snprintf(buf, sizeof buf, "NACA00%02d", static_cast<int>(std::lround(b.naca_thickness * 100)));
    j["profile"] = buf;
  }
  return j;
}

}  // namespace

double Case::reynolds() const {
  if (simulation.reynolds > 0) return simulation.reynolds;
  return length_m * length_m * fluid.density_kg_m3 / (fluid.viscosity_Pa_s * kinematics.T_s);
}

Case case_from_json(const json& j, const std::string& source) {
  if (!j.is_object()) throw FormatError(source + ": not a JSON object");
  Reader r(j, source);
  std::string format = r.string("format", "");
  if (format != "koi.case/1" && format != "koi.fit/1")
    r.fail("format", format.empty() ? "is missing (expected \"koi.case/1\" or \"koi.fit/1\")"
                                    : "is \"" + format + "\", expected \"koi.case/1\" or \"koi.fit/1\"");
  Case c;
  c.name = r.string("name", fs::path(source).stem().string());
  Reader body = r.child("body");
  // Fish from a 4 mm larva to a whale; outside, a scale was wrong (e.g. pixels taken as metres).
  c.length_m = body.positive("length_m");
  if (c.length_m < 1e-4 || c.length_m > 100)
    body.fail("length_m", "must lie in 1e-4..100 m (got " + Reader::fmt(c.length_m) + ")");
  c.body = read_body_shape(body);
  if (r.has("fluid")) {
    Reader f = r.child("fluid");
    c.fluid.density_kg_m3 = f.has("density_kg_m3") ? f.positive("density_kg_m3") : c.fluid.density_kg_m3;
    c.fluid.viscosity_Pa_s = f.has("viscosity_Pa_s") ? f.positive("viscosity_Pa_s") : c.fluid.viscosity_Pa_s;
  }
  Reader k = r.child("kinematics");
  UndulationModel& m = c.kinematics;
  m.A_max_L = k.non_negative("A_max_L", -1.0);
  if (!k.has("A_max_L")) k.fail("A_max_L", "is missing");
  m.lambda_L = k.positive("lambda_L");
  m.T_s = k.positive("T_s");
  m.phi0_rad = k.number("phi0_rad", 0.0);
  m.X0_L = k.non_negative("X0_L", 0.0);
  if (m.X0_L >= 1.0) k.fail("X0_L", "must lie in [0, 1) (got " + Reader::fmt(m.X0_L) + ")");
  m.amplitude_envelope = read_amplitude_envelope(k, m.X0_L);
  m.burst_envelope = read_burst_envelope(k);
  if (k.has("bend")) {
    Reader b = k.child("bend");
    m.bend.linear_L = b.number("linear_L", 0.0);
    m.bend.quadratic_L = b.number("quadratic_L", 0.0);
  }
  if (r.has("simulation")) {
    Reader s = r.child("simulation");
    // The ranges of koi simulate's flags (0: unset).
    c.simulation.cells_per_length = s.whole("cells_per_length", 0, 16, 4096);
    c.simulation.cycles = s.whole("cycles", 0, 1, 10000);
    c.simulation.domain_L = s.in_range("domain_L", 0, 2, 100);
    c.simulation.domain_height_L = s.in_range("domain_height_L", 0, 1, 100);
    c.simulation.reynolds = s.non_negative("reynolds", 0);
    c.simulation.periodic_tolerance = s.non_negative("periodic_tolerance", 0);
    if (c.simulation.periodic_tolerance >= 0.5)
      s.fail("periodic_tolerance", "must be a fraction below 0.5 (got " + Reader::fmt(c.simulation.periodic_tolerance) + ")");
    c.simulation.far_field = s.string("far_field", "");
    if (!c.simulation.far_field.empty() && c.simulation.far_field != "open" && c.simulation.far_field != "closed")
      s.fail("far_field", "must be \"open\" or \"closed\" (got \"" + c.simulation.far_field + "\")");
  }
  if (r.has("provenance")) c.provenance = j.at("provenance");
  for (const auto& [key, value] : j.items())
    if (key != "format" && key != "name" && key != "body" && key != "fluid" && key != "kinematics" &&
        key != "simulation" && key != "provenance")
      c.extra[key] = value;
  return c;
}

json case_to_json(const Case& c) {
  const UndulationModel& m = c.kinematics;
  json j = {{"format", c.extra.contains("fit") ? "koi.fit/1" : "koi.case/1"},
            {"name", c.name},
            {"body", body_shape_json(c.body, c.length_m)},
            {"fluid", {{"density_kg_m3", c.fluid.density_kg_m3}, {"viscosity_Pa_s", c.fluid.viscosity_Pa_s}}},
            {"kinematics",
             {{"A_max_L", m.A_max_L}, {"lambda_L", m.lambda_L}, {"T_s", m.T_s}, {"phi0_rad", m.phi0_rad},
              {"X0_L", m.X0_L}, {"amplitude_envelope", amplitude_envelope_json(m.amplitude_envelope)},
              {"burst_envelope", burst_envelope_json(m.burst_envelope)},
              {"bend", {{"linear_L", m.bend.linear_L}, {"quadratic_L", m.bend.quadratic_L}}}}},
            {"simulation",
             {{"cells_per_length", c.simulation.cells_per_length}, {"cycles", c.simulation.cycles},
              {"domain_L", c.simulation.domain_L}, {"reynolds", c.simulation.reynolds}}},
            {"provenance", c.provenance}};
  // Written only when set, so that cases without them read and write back unchanged.
  if (c.simulation.periodic_tolerance > 0) j["simulation"]["periodic_tolerance"] = c.simulation.periodic_tolerance;
  if (c.simulation.domain_height_L > 0) j["simulation"]["domain_height_L"] = c.simulation.domain_height_L;
  if (!c.simulation.far_field.empty()) j["simulation"]["far_field"] = c.simulation.far_field;
  for (const auto& [key, value] : c.extra.items()) j[key] = value;
  return j;
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FormatError(path + ": cannot open file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

static json parse_json_file(const std::string& path) {
  std::string text = read_file(path);
  try {
    return json::parse(text);
  } catch (const json::parse_error& e) {
    throw FormatError(path + ": malformed JSON at byte " + std::to_string(e.byte));
  } catch (const json::out_of_range&) {  // a number such as 1e999 that no double holds
    throw FormatError(path + ": malformed JSON: a number is out of the range of a double");
  }
}

Case read_case(const std::string& path) { return case_from_json(parse_json_file(path), path); }

void write_case(const Case& c, const std::string& path) {
  write_file_atomic(path, case_to_json(c).dump(2, ' ', false, kReplaceInvalidUtf8) + "\n");
}

std::string checked_file_name(const std::string& name, const std::string& source, const std::string& what) {
  auto refuse = [&](const std::string& why) {
    std::string shown;
    for (unsigned char ch : name) {
      if (ch < 0x20 || ch == 0x7f) {
        char hex[8];
        std::snprintf(hex, sizeof hex, "\\x%02x", ch);
        shown += hex;
      } else {
        shown += static_cast<char>(ch);
      }
    }
    throw FormatError(source + ": " + what + " \"" + shown + "\" cannot be used in a file name: " + why);
  };
  if (name.empty()) refuse("it is empty");
  if (name == "." || name == "..") refuse("it names a folder");
  if (name.size() > 200) refuse("longer than 200 bytes");
  for (unsigned char ch : name) {
    if (ch == '/' || ch == '\\') refuse("it holds a path separator (a name, not a path, is expected)");
    if (ch < 0x20 || ch == 0x7f) refuse("it holds a control character");
  }
  return name;
}

int remove_orphaned_temp_files(const std::string& dir, bool below) {
  int removed = 0;
  std::error_code ec;
  std::vector<fs::path> subfolders;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (below && e.is_directory(ec) && !e.is_symlink(ec)) subfolders.push_back(e.path());
    const std::string name = e.path().filename().string();
    const auto at = name.rfind(".tmp.");
    if (at == std::string::npos || !e.is_regular_file(ec)) continue;
    const std::string pid = name.substr(at + 5);
    if (pid.empty() || pid.size() > 9 || pid.find_first_not_of("0123456789") != std::string::npos) continue;
    // kill(pid, 0) fails with ESRCH when no such process exists: the writer was killed.
    if (::kill(static_cast<pid_t>(std::stol(pid)), 0) != 0 && errno == ESRCH && fs::remove(e.path(), ec)) ++removed;
  }
  for (const fs::path& d : subfolders) removed += remove_orphaned_temp_files(d.string(), true);
  return removed;
}

void write_file_atomic(const std::string& path, const std::string& content) {
  fs::path target(path);
  fs::path tmp = target;
  tmp += ".tmp." + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw FormatError(path + ": cannot write (folder missing or not writable)");
    out << content;
    out.flush();
    if (!out) throw FormatError(path + ": write failed (disk full?)");
  }
  std::error_code ec;
  fs::rename(tmp, target, ec);
  if (ec) {
    fs::remove(tmp);
    throw FormatError(path + ": cannot replace file: " + ec.message());
  }
}

// ---- midlines -------------------------------------------------------------------------------

static json points_json(const std::vector<Vec2>& pts) {
  json a = json::array();
  for (const auto& p : pts) {
    json q = json::array();
    q.push_back(std::isfinite(p.x()) ? json(p.x()) : json(nullptr));
    q.push_back(std::isfinite(p.y()) ? json(p.y()) : json(nullptr));
    a.push_back(q);
  }
  return a;
}

static std::vector<Vec2> points_from(const Reader& r, const std::string& key) {
  std::vector<Vec2> out;
  if (!r.has(key)) return out;
  const json& a = r.raw().at(key);
  if (!a.is_array()) r.fail(key, "must be an array of [x, y]");
  for (const auto& q : a) {
    if (!q.is_array() || q.size() != 2) r.fail(key, "must be an array of [x, y]");
    auto num = [](const json& v) { return v.is_number() ? v.get<double>() : kNaN; };
    out.emplace_back(num(q[0]), num(q[1]));
  }
  return out;
}

json midlines_to_json(const MidlineSet& m) {
  json frames = json::array();
  for (const auto& f : m.frames) {
    json hw = json::array();
    for (double w : f.half_width_px) hw.push_back(std::isfinite(w) ? json(w) : json(nullptr));
    frames.push_back({{"frame", f.frame}, {"time_s", f.time_s}, {"points_px", points_json(f.points_px)},
                      {"points_m", points_json(f.points_m)}, {"half_width_px", hw},
                      {"length_m", std::isfinite(f.length_m) ? json(f.length_m) : json(nullptr)},
                      {"quality", f.quality}, {"flag", f.flag}});
  }
  return {{"format", "koi.midlines/1"}, {"source", m.source}, {"fps", m.fps}, {"fps_source", m.fps_source},
          {"pixels_per_metre", m.pixels_per_metre}, {"world_coordinates", m.world_coordinates},
          {"meta", m.meta}, {"frames", frames}};
}

MidlineSet midlines_from_json(const json& j, const std::string& source) {
  if (!j.is_object()) throw FormatError(source + ": not a JSON object");
  Reader r(j, source);
  if (r.string("format", "") != "koi.midlines/1") r.fail("format", "must be \"koi.midlines/1\"");
  MidlineSet m;
  m.source = r.string("source", "");
  m.fps = r.non_negative("fps", 0.0);
  m.fps_source = r.string("fps_source", "");
  m.pixels_per_metre = r.non_negative("pixels_per_metre", 0.0);
  m.world_coordinates = j.value("world_coordinates", false);
  if (r.has("meta")) m.meta = j.at("meta");
  if (!r.has("frames") || !j.at("frames").is_array()) r.fail("frames", "must be an array");
  int index = 0;
  for (const auto& fj : j.at("frames")) {
    Reader fr(fj, source, "frames[" + std::to_string(index++) + "]");
    MidlineFrame f;
    const double frame_number = fr.number("frame");
    if (!(frame_number >= 0 && frame_number <= kMaxFrame && frame_number == std::floor(frame_number)))
      fr.fail("frame", "must be a whole number >= 0 (got " + Reader::fmt(frame_number) + ")");
    f.frame = static_cast<int>(frame_number);
    f.time_s = fr.number("time_s");
    f.points_px = points_from(fr, "points_px");
    f.points_m = points_from(fr, "points_m");
    if (fr.has("half_width_px"))
      for (const auto& w : fj.at("half_width_px")) f.half_width_px.push_back(w.is_number() ? w.get<double>() : kNaN);
    f.length_m = fj.contains("length_m") && fj.at("length_m").is_number() ? fj.at("length_m").get<double>() : kNaN;
    f.quality = fr.number("quality", 1.0);
    f.flag = fr.string("flag", "");
    m.frames.push_back(std::move(f));
  }
  return m;
}

void write_midlines(const MidlineSet& m, const std::string& path) {
  if (fs::path(path).extension() == ".csv") return write_midlines_csv(m, path);
  write_file_atomic(path, midlines_to_json(m).dump(-1, ' ', false, kReplaceInvalidUtf8) + "\n");
}

MidlineSet read_midlines(const std::string& path) {
  if (fs::path(path).extension() == ".csv") return read_midlines_csv(path);
  return midlines_from_json(parse_json_file(path), path);
}

static std::string csv_number(double v) {
  if (!std::isfinite(v)) return "";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

void write_midlines_csv(const MidlineSet& m, const std::string& path) {
  std::size_t n_points = 0;
  for (const auto& f : m.frames) n_points = std::max({n_points, f.points_px.size(), f.points_m.size()});
  std::string out = std::string(kMidlineCsvHeader) + "\n";
  for (const auto& f : m.frames) {
    for (std::size_t p = 0; p < std::max<std::size_t>(n_points, 1); ++p) {
      auto at = [&](const std::vector<Vec2>& v, int c) { return p < v.size() ? v[p][c] : kNaN; };
      double hw = p < f.half_width_px.size() ? f.half_width_px[p] : kNaN;
      std::string flag = f.flag;
      for (char& ch : flag) if (ch == ',' || ch == '\n') ch = ';';
      out += std::to_string(f.frame) + "," + csv_number(f.time_s) + "," + std::to_string(p) + "," +
             csv_number(at(f.points_px, 0)) + "," + csv_number(at(f.points_px, 1)) + "," +
             csv_number(at(f.points_m, 0)) + "," + csv_number(at(f.points_m, 1)) + "," + csv_number(hw) +
             "," + csv_number(f.quality) + "," + flag + "\n";
    }
  }
  write_file_atomic(path, out);
}

MidlineSet read_midlines_csv(const std::string& path) {
  std::istringstream in(read_file(path));
  std::string line;
  if (!std::getline(in, line)) throw FormatError(path + ": empty file");
  if (!line.empty() && line.back() == '\r') line.pop_back();
  if (line.rfind(kMidlineCsvHeader, 0) != 0)
    throw FormatError(path + ": header must start with " + std::string(kMidlineCsvHeader));
  MidlineSet m;
  m.source = path;
  m.fps_source = "csv";
  int row = 1;
  auto num = [&](const std::string& s) {
    if (s.empty()) return kNaN;
    try {
      std::size_t used = 0;
      double v = std::stod(s, &used);
      if (used != s.size()) throw std::invalid_argument(s);
      return v;
    } catch (const std::exception&) {
      throw FormatError(path + ": line " + std::to_string(row) + ": not a number: \"" + s + "\"");
    }
  };
  // Rows are placed by their `point` column, so a frame's rows may come in any order; what the
  // column cannot say (a point listed twice or not at all, a frame split or out of order, two
  // times for one frame) is refused with the line, because a fit of such rows "converges" to
  // parameters on their bounds and looks fine.
  struct Row {
    Vec2 px, m;
    double half_width = kNaN;
  };
  std::vector<std::map<int, std::pair<int, Row>>> frame_rows;  // point -> (line, row)
  std::vector<int> frame_line;
  auto line_str = [&](int r) { return path + ": line " + std::to_string(r) + ": "; };
  while (std::getline(in, line)) {
    ++row;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    std::vector<std::string> cells;
    std::stringstream ls(line);
    std::string cell;
    while (std::getline(ls, cell, ',')) cells.push_back(cell);
    if (line.back() == ',') cells.emplace_back();
    if (cells.size() < 10) throw FormatError(line_str(row) + "expected 10 columns");
    const double frame_number = num(cells[0]);
    if (!(frame_number >= 0 && frame_number <= kMaxFrame && frame_number == std::floor(frame_number)))
      throw FormatError(line_str(row) + "frame must be a whole number >= 0 (got \"" + cells[0] + "\")");
    const double point_number = num(cells[2]);
    if (!(point_number >= 0 && point_number < kMaxMidlinePoints && point_number == std::floor(point_number)))
      throw FormatError(line_str(row) + "point must be a whole number from 0 to " + std::to_string(kMaxMidlinePoints - 1) +
                        " (got \"" + cells[2] + "\")");
    const int frame = static_cast<int>(frame_number), point = static_cast<int>(point_number);
    const double time_s = num(cells[1]), quality = num(cells[8]);
    // Empty cells read as NaN, which the JSON twin cannot hold (it writes null, which it refuses).
    if (!std::isfinite(time_s) || !std::isfinite(quality))
      throw FormatError(line_str(row) + "time_s and quality must be finite numbers");
    if (m.frames.empty() || m.frames.back().frame != frame) {
      if (!m.frames.empty() && frame < m.frames.back().frame)
        throw FormatError(line_str(row) + "frame " + std::to_string(frame) + " after frame " +
                          std::to_string(m.frames.back().frame) + ": frames must increase");
      MidlineFrame f;
      f.frame = frame;
      f.time_s = time_s;
      f.quality = quality;
      f.flag = cells[9];
      m.frames.push_back(std::move(f));
      frame_rows.emplace_back();
      frame_line.push_back(row);
    } else if (time_s != m.frames.back().time_s || quality != m.frames.back().quality || cells[9] != m.frames.back().flag) {
      throw FormatError(line_str(row) + "time_s, quality or flag differs from frame " + std::to_string(frame) +
                        "'s first row (line " + std::to_string(frame_line.back()) + ")");
    }
    auto [it, fresh] = frame_rows.back().try_emplace(point, row, Row{{num(cells[3]), num(cells[4])}, {num(cells[5]), num(cells[6])}, num(cells[7])});
    if (!fresh)
      throw FormatError(line_str(row) + "point " + std::to_string(point) + " of frame " + std::to_string(frame) +
                        " listed twice (first at line " + std::to_string(it->second.first) + ")");
  }
  int n_points = 0;
  for (const auto& rows : frame_rows) n_points = std::max(n_points, rows.rbegin()->first + 1);
  for (std::size_t i = 0; i < m.frames.size(); ++i) {
    const auto& rows = frame_rows[i];
    if (static_cast<int>(rows.size()) != n_points) {
      int missing = 0;
      while (rows.count(missing)) ++missing;
      throw FormatError(path + ": frame " + std::to_string(m.frames[i].frame) + " (line " + std::to_string(frame_line[i]) +
                        ") lacks point " + std::to_string(missing) + ": every frame lists points 0 (snout) to " +
                        std::to_string(n_points - 1) + ", with empty cells where a point is missing");
    }
    for (const auto& [point, entry] : rows) {
      m.frames[i].points_px.push_back(entry.second.px);
      m.frames[i].points_m.push_back(entry.second.m);
      m.frames[i].half_width_px.push_back(entry.second.half_width);
    }
  }
  for (auto& f : m.frames) {
    double len = 0;
    for (std::size_t i = 1; i < f.points_m.size(); ++i) len += (f.points_m[i] - f.points_m[i - 1]).norm();
    f.length_m = len;
  }
  if (m.frames.size() >= 2 && m.frames[1].time_s > m.frames[0].time_s)
    m.fps = 1.0 / (m.frames[1].time_s - m.frames[0].time_s);
  return m;
}

}  // namespace koi
