// From a pose tracker's named body parts to a snout-to-tail midline: which parts lie along the
// body, in which order, and for which animal (docs/fitting.md, "Body parts"). Trackers label
// eyes, fins, ears and legs besides the body axis, and SLEAP keeps its skeleton's node order,
// not the body's; taking every part in column order fits nonsense, so the chain is chosen by
// name, checked by geometry, and refused with the list of parts when it is not clear.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <regex>
#include <set>

#include <nlohmann/json.hpp>

#include "pose_table.hpp"

namespace koi::fit::detail {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

// Lower case without separators: "Tail_Tip", "tail-tip" and "tailtip" are one name.
std::string key(const std::string& name) {
  std::string k;
  for (char c : name)
    if (std::isalnum(static_cast<unsigned char>(c))) k += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return k;
}

enum class Role { tip, axis, end, off_axis, unknown };

// Rank among tips (snout before head) or ends (tail tip before caudal); lower is more terminal.
struct Classified { Role role; int rank = 0; };

Classified classify(const std::string& name) {
  const std::string k = key(name);
  // Paired or appendage parts: a side word or an L/R mark on a word ("left_eye", "eyeL",
  // "forelegR4", "r_fin"), or a structure that is not on the body axis.
  static const std::regex sided("^(left|right|l|r)[_. -].*|^(left|right).*|.*[_. -](l|r|left|right)[0-9]*$", std::regex::icase);
  static const std::regex camel_sided(".*[a-z](L|R)[0-9]*$");  // eyeL, forelegR4: case matters
  static const std::regex appendage(".*(eye|ear|pec|pelvic|anal|dorsalfin|leg|wing|paw|antenn|whisker|hip|knee|elbow|"
                                    "shoulder|ankle|wrist|hyoid|gill|opercul|anus|barbel|centroid|center|centre).*");
  static const std::map<std::string, int> tips = {{"snout", 0}, {"snouttip", 0}, {"tipofsnout", 0}, {"nose", 1}, {"rostrum", 1},
                                                  {"mouth", 2}, {"jaw", 2}, {"headtip", 0}, {"head", 3}};
  static const std::map<std::string, int> ends = {{"tailtip", 0}, {"tailend", 0}, {"tail", 1}, {"caudaltip", 1},
                                                  {"caudalfin", 2}, {"caudal", 2}, {"tailfin", 2}, {"fluke", 2}};
  if (auto t = tips.find(k); t != tips.end()) return {Role::tip, t->second};
  if (auto e = ends.find(k); e != ends.end()) return {Role::end, e->second};
  // Along the body: numbered points of a chain, and the named trunk stations.
  static const std::regex numbered("^(bp|body|bodypart|s|t|spine|seg|segment|point|pt|p|node|mid|m|midline|tail|trunk)[0-9]+$");
  static const std::regex trunk("^(neck|trunk|mid|midbody|peduncle|caudalpeduncle|tailbase|thorax|abdomen|back|dorsum|"
                                "spine|body|waist|belly)$");
  if (std::regex_match(k, numbered) || std::regex_match(k, trunk)) return {Role::axis, 0};
  if (std::regex_match(k, appendage) || std::regex_match(name, sided) || std::regex_match(name, camel_sided))
    return {Role::off_axis, 0};
  return {Role::unknown, 0};
}

int trailing_number(const std::string& name) {
  std::smatch m;
  static const std::regex num("([0-9]+)$");
  return std::regex_search(name, m, num) ? std::stoi(m[1]) : -1;
}

std::vector<std::string> split_list(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s) {
    if (c == sep) out.push_back(cur), cur.clear();
    else cur += c;
  }
  out.push_back(cur);
  return out;
}

// koi.parts/1 next to the data: {"format": "koi.parts/1", "parts": [...]}.
std::vector<std::string> saved_parts(const std::string& path, std::string& from) {
  namespace fs = std::filesystem;
  const fs::path file = fs::path(path).parent_path() / "koi.parts.json";
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) return {};
  std::ifstream in(file);
  nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  if (j.is_discarded() || !j.is_object() || j.value("format", "") != "koi.parts/1" || !j.contains("parts") ||
      !j["parts"].is_array())
    throw FitError(file.string() + ": not a koi.parts/1 file ({\"format\": \"koi.parts/1\", \"parts\": [names]})");
  std::vector<std::string> parts;
  for (const auto& p : j["parts"]) {
    if (!p.is_string()) throw FitError(file.string() + ": parts must be names");
    parts.push_back(p.get<std::string>());
  }
  from = file.string();
  return parts;
}

}  // namespace

int choose_animal(const std::string& path, const std::vector<std::string>& animals, const std::string& wanted) {
  if (wanted.empty()) {
    if (animals.size() <= 1) return 0;
    throw FitError(path + ": " + std::to_string(animals.size()) + " animals (" + joined(animals) +
                   "): choose one with --track NAME or --track INDEX (koi fits one animal at a time)");
  }
  for (std::size_t i = 0; i < animals.size(); ++i)
    if (animals[i] == wanted) return static_cast<int>(i);
  if (!wanted.empty() && std::all_of(wanted.begin(), wanted.end(), [](char c) { return std::isdigit(static_cast<unsigned char>(c)); })) {
    const std::size_t i = std::stoul(wanted);
    if (i < animals.size()) return static_cast<int>(i);
  }
  throw FitError(path + ": no track \"" + wanted + "\" (the file has " + (animals.empty() ? std::string("none") : joined(animals)) + ")");
}

BodyChain body_chain(const std::string& path, const std::vector<std::string>& parts, const std::vector<std::string>& requested) {
  BodyChain chain;
  auto index_of = [&](const std::string& name) {
    for (std::size_t i = 0; i < parts.size(); ++i)
      if (parts[i] == name) return static_cast<int>(i);
    // Case and separators are forgiven when that is unambiguous.
    int found = -1;
    for (std::size_t i = 0; i < parts.size(); ++i)
      if (key(parts[i]) == key(name)) found = found < 0 ? static_cast<int>(i) : -2;
    return found;
  };
  std::vector<std::string> want = requested;
  chain.source = "--parts";
  if (want.empty()) want = saved_parts(path, chain.source);
  if (!want.empty()) {
    for (const auto& w : want) {
      std::vector<int> members;
      for (const auto& m : split_list(w, '+')) {
        const int i = index_of(m);
        if (i < 0)
          throw FitError(path + ": no body part \"" + m + "\" (from " + chain.source + "); the file has: " + joined(parts));
        members.push_back(i);
      }
      chain.members.push_back(members);
      chain.names.push_back(w);
    }
    return chain;
  }
  // Legs, wings, ears and an insect's tagmata are no fish's: such a file is refused by name
  // before any geometry is asked to tell a walking animal from a swimming one.
  static const std::regex legged(".*(leg|paw|knee|hip|elbow|wrist|ankle|wing|antenn|thorax|abdomen|whisker|haltere).*");
  // An ear as a word of its own ("ear_l", "leftear"), not inside "rear" or "near".
  static const std::regex ear("(^|[^a-z])ears?([^a-z]|$)|(left|right)ear|ear(left|right)", std::regex::icase);
  std::vector<std::string> animal;
  for (const auto& p : parts)
    if (std::regex_match(key(p), legged) || std::regex_search(p, ear)) animal.push_back(p);
  if (!animal.empty())
    throw FitError(path + ": body parts of a legged or winged animal (" + joined(animal) +
                   "), not a fish: koi fits undulating swimmers (give --parts to fit the chosen parts anyway)");
  // By name: one tip, one end, numbered or named trunk stations between; appendages dropped.
  chain.source = "names";
  int tip = -1, end = -1;
  std::vector<int> axis, unknown;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const Classified c = classify(parts[i]);
    const int ii = static_cast<int>(i);
    if (c.role == Role::tip && (tip < 0 || c.rank < classify(parts[tip]).rank)) {
      if (tip >= 0) axis.push_back(tip);
      tip = ii;
    } else if (c.role == Role::tip) {
      axis.push_back(ii);
    } else if (c.role == Role::end) {
      if (end >= 0 && classify(parts[end]).rank == c.rank) {
        throw FitError(path + ": two tail ends (" + parts[end] + ", " + parts[i] + "); choose the chain with --parts, e.g. --parts " +
                       "snout,...," + parts[end] + "+" + parts[i] + " for their midpoint. Parts found: " + joined(parts));
      }
      if (end < 0 || c.rank < classify(parts[end]).rank) {
        if (end >= 0) axis.push_back(end);
        end = ii;
      } else {
        axis.push_back(ii);
      }
    } else if (c.role == Role::axis) {
      axis.push_back(ii);
    } else if (c.role == Role::unknown) {
      unknown.push_back(ii);
    }
  }
  const bool named = tip >= 0 && unknown.empty();
  if (!named) {
    // No names to go by: the file's own order, if nothing in it is an appendage (checked
    // geometrically by the caller).
    bool any_off = false;
    for (const auto& p : parts) any_off = any_off || classify(p).role == Role::off_axis;
    if (any_off || parts.size() < 3) {
      std::vector<std::string> odd;
      for (int u : unknown) odd.push_back(parts[u]);
      throw FitError(path + ": cannot tell which body parts make the midline" +
                     (odd.empty() ? std::string(tip < 0 ? " (no snout or head)" : "") : " (unrecognised: " + joined(odd) + ")") +
                     "; give them snout to tail with --parts NAME,NAME,... (\"a+b\" for a midpoint). Parts found: " + joined(parts));
    }
    chain.source = "file order";
    for (std::size_t i = 0; i < parts.size(); ++i) chain.members.push_back({static_cast<int>(i)}), chain.names.push_back(parts[i]);
    return chain;
  }
  // Trunk stations: numbered ones in number order; the order among the rest is settled by
  // geometry in recording_from_pose (sorted there by position along the body).
  std::stable_sort(axis.begin(), axis.end(), [&](int a, int b) { return trailing_number(parts[a]) < trailing_number(parts[b]); });
  chain.members.push_back({tip});
  chain.names.push_back(parts[tip]);
  for (int a : axis) chain.members.push_back({a}), chain.names.push_back(parts[a]);
  if (end >= 0) chain.members.push_back({end}), chain.names.push_back(parts[end]);
  return chain;
}

namespace {

// Fraction of (frame, interior point) pairs whose nearest other point is a chain neighbour: 1
// for parts in body order, well below for a shuffled chain (a fish folded onto itself is rare).
double chain_consistency(const std::vector<std::vector<Vec2>>& pts) {
  int good = 0, total = 0;
  for (const auto& f : pts) {
    const std::size_t n = f.size();
    for (std::size_t i = 0; i < n; ++i) {
      if (!std::isfinite(f[i].x())) continue;
      double best = std::numeric_limits<double>::infinity();
      std::size_t arg = i;
      for (std::size_t j = 0; j < n; ++j)
        if (j != i && std::isfinite(f[j].x()) && (f[j] - f[i]).norm() < best) best = (f[j] - f[i]).norm(), arg = j;
      if (arg == i) continue;
      ++total;
      // A neighbour in the chain, skipping missing points between.
      std::size_t lo = i, hi = i;
      while (lo > 0 && !std::isfinite(f[--lo].x())) {}
      while (hi + 1 < n && !std::isfinite(f[++hi].x())) {}
      good += arg == lo || arg == hi;
    }
  }
  return total > 0 ? static_cast<double>(good) / total : 0.0;
}

// Median position of each point along the first-to-last chord of its frame.
std::vector<double> position_along_body(const std::vector<std::vector<Vec2>>& pts, std::size_t n) {
  std::vector<std::vector<double>> s(n);
  for (const auto& f : pts) {
    if (!std::isfinite(f.front().x()) || !std::isfinite(f.back().x())) continue;
    const Vec2 axis = f.back() - f.front();
    if (!(axis.squaredNorm() > 0)) continue;
    for (std::size_t i = 0; i < n; ++i)
      if (std::isfinite(f[i].x())) s[i].push_back((f[i] - f.front()).dot(axis) / axis.squaredNorm());
  }
  std::vector<double> med(n, kNaN);
  for (std::size_t i = 0; i < n; ++i)
    if (!s[i].empty()) {
      std::nth_element(s[i].begin(), s[i].begin() + s[i].size() / 2, s[i].end());
      med[i] = s[i][s[i].size() / 2];
    }
  return med;
}

}  // namespace

Recording recording_from_pose(const std::string& path, PoseTable t, const ReadOptions& opt) {
  Recording rec;
  rec.source = path;
  rec.format = t.format;
  rec.unit = "px";
  rec.tracks = t.animals;
  rec.track = t.animal;
  rec.all_parts = t.parts;
  if (t.parts.size() < 3)
    throw FitError(path + ": fewer than 3 body parts (" + joined(t.parts) + "): a midline needs at least 3, snout to tail");
  const double fps = opt.fps > 0 ? opt.fps : t.fps;
  if (!(fps > 0)) throw FitError(path + ": the file carries no frame rate; give --fps");
  if (t.frame.empty()) throw FitError(path + ": no frames" + (t.animal.empty() ? "" : " for track " + t.animal));
  BodyChain chain = body_chain(path, t.parts, opt.parts);
  // Points per frame: each chain member's mean, missing when any member is (or scores low).
  auto build = [&](const BodyChain& c) {
    std::vector<std::vector<Vec2>> pts;
    for (std::size_t f = 0; f < t.frame.size(); ++f) {
      std::vector<Vec2> row;
      for (const auto& members : c.members) {
        Vec2 sum(0, 0);
        bool ok = true;
        for (int m : members) {
          const Vec2& p = t.xy[f][m];
          const double s = t.score[f][m];
          ok = ok && std::isfinite(p.x()) && std::isfinite(p.y()) && !(s < opt.min_likelihood);
          sum += p;
        }
        // Image rows grow downwards: flip y so that the world frame is right-handed.
        row.push_back(ok ? Vec2(sum.x() / members.size(), -sum.y() / members.size()) : Vec2(kNaN, kNaN));
      }
      pts.push_back(std::move(row));
    }
    return pts;
  };
  auto pts = build(chain);
  if (chain.source == "names" && chain.members.size() > 3) {
    // Named trunk stations between the ends, ordered by where they sit along the body.
    auto s = position_along_body(pts, chain.members.size());
    std::vector<std::size_t> order(chain.members.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    const bool has_end = classify(chain.names.back()).role == Role::end;
    for (double& v : s)
      if (!std::isfinite(v)) v = std::numeric_limits<double>::infinity();
    std::stable_sort(order.begin() + 1, order.end() - (has_end ? 1 : 0), [&](std::size_t a, std::size_t b) { return s[a] < s[b]; });
    BodyChain sorted{{}, {}, chain.source};
    for (auto i : order) sorted.members.push_back(chain.members[i]), sorted.names.push_back(chain.names[i]);
    chain = sorted;
    pts = build(chain);
  }
  if (chain.members.size() < 3)
    throw FitError(path + ": only " + std::to_string(chain.members.size()) + " body parts along the body (" + joined(chain.names) +
                   "): a midline needs at least 3, snout to tail; give them with --parts. Parts found: " + joined(t.parts));
  const double consistency = chain_consistency(pts);
  if (consistency < 0.8) {
    const std::string msg = path + ": the parts " + joined(chain.names) + " (from " + chain.source +
                            ") are not in order along the body: only " + std::to_string(static_cast<int>(100 * consistency)) +
                            " % of points lie next to their chain neighbours; give the order snout to tail with --parts";
    if (chain.source != "--parts") throw FitError(msg);
    rec.warnings.push_back(msg);
  }
  std::vector<std::string> dropped;
  std::set<int> used;
  for (const auto& m : chain.members) used.insert(m.begin(), m.end());
  for (std::size_t i = 0; i < t.parts.size(); ++i)
    if (!used.count(static_cast<int>(i))) dropped.push_back(t.parts[i]);
  if (!dropped.empty() && chain.source == "names")
    rec.warnings.push_back("body parts off the midline left out: " + joined(dropped));
  rec.part_names = chain.names;
  rec.parts_source = chain.source;
  // Frames in order, each once: a tracker never writes a frame twice, so a repeat is an error.
  std::vector<std::size_t> order(t.frame.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return t.frame[a] < t.frame[b]; });
  for (std::size_t k = 0; k < order.size(); ++k) {
    const std::size_t i = order[k];
    if (k > 0 && t.frame[i] == t.frame[order[k - 1]])
      throw FitError(path + ": frame " + std::to_string(t.frame[i]) + " appears twice" + (t.animal.empty() ? "" : " for track " + t.animal));
    rec.frame.push_back(t.frame[i]);
    rec.time_s.push_back(t.frame[i] / fps);
    rec.points.push_back(pts[i]);
  }
  return rec;
}

}  // namespace koi::fit::detail
