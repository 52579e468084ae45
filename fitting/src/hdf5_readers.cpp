// Pose trackers' HDF5 files, read with the HDF5 C library:
//  - DeepLabCut `.h5`: a pandas table (PyTables "table" format) under one key, usually
//    `df_with_missing`; the column MultiIndex (scorer, [individual,] bodypart, coord) is a
//    protocol-0 pickle in the `values_block_<k>_kind` attributes of the table.
//  - SLEAP `.analysis.h5`: `tracks` (tracks × xy × nodes × frames), `node_names`, `track_names`,
//    `track_occupancy`, optionally `point_scores`.
//  - SLEAP `.slp`: `frames`, `instances`, `pred_points` / `points` compound tables and the
//    skeleton in the JSON attribute of `metadata`.
#include <hdf5.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>

#include <nlohmann/json.hpp>

#include "pickle.hpp"
#include "pose_table.hpp"

namespace koi::fit::detail {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// One HDF5 handle, closed by the function that matches its kind.
class Handle {
 public:
  Handle(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle() {
    if (id_ >= 0) close_(id_);
  }
  operator hid_t() const { return id_; }
  bool ok() const { return id_ >= 0; }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

struct File {
  std::string path;
  Handle h;
  explicit File(const std::string& p) : path(p), h(H5Fopen(p.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose) {
    if (!h.ok()) throw FitError(p + ": cannot open as HDF5");
  }
  [[noreturn]] void fail(const std::string& what) const { throw FitError(path + ": " + what); }
  bool has(const std::string& name) const { return H5Lexists(h, name.c_str(), H5P_DEFAULT) > 0; }
};

std::vector<hsize_t> dims_of(hid_t dataset) {
  Handle space(H5Dget_space(dataset), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space);
  std::vector<hsize_t> d(std::max(rank, 0));
  if (rank > 0) H5Sget_simple_extent_dims(space, d.data(), nullptr);
  return d;
}

std::vector<double> read_doubles(const File& f, const std::string& name, std::vector<hsize_t>* dims = nullptr) {
  Handle ds(H5Dopen2(f.h, name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!ds.ok()) f.fail("no dataset " + name);
  auto d = dims_of(ds);
  hsize_t n = 1;
  for (auto v : d) n *= v;
  std::vector<double> out(n);
  if (n > 0 && H5Dread(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
    f.fail("cannot read " + name + " as numbers");
  if (dims) *dims = d;
  return out;
}

std::string strip_nul(const char* s, std::size_t n) {
  std::size_t len = 0;
  while (len < n && s[len] != '\0') ++len;
  return std::string(s, len);
}

// A string dataset or attribute (fixed-length or variable-length) as a list of strings.
std::vector<std::string> read_strings(hid_t obj, hid_t type, hid_t space, bool attribute, const std::string& what,
                                      const File& f) {
  const hssize_t n = H5Sget_simple_extent_npoints(space);
  std::vector<std::string> out;
  if (H5Tget_class(type) != H5T_STRING) f.fail(what + " is not text");
  if (H5Tis_variable_str(type) > 0) {
    std::vector<char*> buf(n);
    Handle mem(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(mem, H5T_VARIABLE);
    herr_t e = attribute ? H5Aread(obj, mem, buf.data()) : H5Dread(obj, mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data());
    if (e < 0) f.fail("cannot read " + what);
    for (auto* s : buf) out.push_back(s ? s : "");
    H5Dvlen_reclaim(mem, space, H5P_DEFAULT, buf.data());
  } else {
    const std::size_t size = H5Tget_size(type);
    std::vector<char> buf(size * n);
    Handle mem(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(mem, size);
    // The file's padding: a null-padded string that fills its size has no terminator, and a
    // null-terminated memory type of the same size would drop its last character.
    H5Tset_strpad(mem, H5Tget_strpad(type));
    herr_t e = attribute ? H5Aread(obj, mem, buf.data()) : H5Dread(obj, mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data());
    if (e < 0) f.fail("cannot read " + what);
    for (hssize_t i = 0; i < n; ++i) out.push_back(strip_nul(buf.data() + i * size, size));
  }
  return out;
}

std::vector<std::string> dataset_strings(const File& f, const std::string& name) {
  Handle ds(H5Dopen2(f.h, name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!ds.ok()) f.fail("no dataset " + name);
  Handle type(H5Dget_type(ds), H5Tclose);
  Handle space(H5Dget_space(ds), H5Sclose);
  return read_strings(ds, type, space, false, name, f);
}

std::string attribute_string(const File& f, hid_t obj, const std::string& name) {
  if (H5Aexists(obj, name.c_str()) <= 0) return "";
  Handle at(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose);
  Handle type(H5Aget_type(at), H5Tclose);
  Handle space(H5Aget_space(at), H5Sclose);
  auto v = read_strings(at, type, space, true, "attribute " + name, f);
  return v.empty() ? "" : v.front();
}

// One field of a compound dataset, converted to `mem_type` (HDF5 matches fields by name).
template <typename T>
std::vector<T> compound_field(const File& f, hid_t ds, const std::string& dataset, const std::string& field, hid_t native) {
  const hsize_t n = dims_of(ds).empty() ? 0 : dims_of(ds)[0];
  Handle mem(H5Tcreate(H5T_COMPOUND, sizeof(T)), H5Tclose);
  H5Tinsert(mem, field.c_str(), 0, native);
  std::vector<T> out(n);
  if (n > 0 && H5Dread(ds, mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
    f.fail("cannot read field " + field + " of " + dataset);
  return out;
}

bool has_field(hid_t ds, const std::string& field) {
  Handle type(H5Dget_type(ds), H5Tclose);
  return H5Tget_member_index(type, field.c_str()) >= 0;
}

}  // namespace

bool is_hdf5(const std::string& path) {
  static const unsigned char kSignature[8] = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};
  std::ifstream in(path, std::ios::binary);
  unsigned char head[8] = {};
  in.read(reinterpret_cast<char*>(head), 8);
  return in.gcount() == 8 && std::memcmp(head, kSignature, 8) == 0;
}

std::string hdf5_kind(const std::string& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  File f(path);
  if (f.has("instances") && f.has("frames") && f.has("metadata")) return "sleap-slp";
  if (f.has("tracks") && f.has("node_names")) return "sleap-h5";
  H5G_info_t info;
  H5Gget_info(f.h, &info);
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    char name[256] = {};
    H5Lget_name_by_idx(f.h, ".", H5_INDEX_NAME, H5_ITER_INC, i, name, sizeof name, H5P_DEFAULT);
    if (f.has(std::string(name) + "/table") || f.has(std::string(name) + "/axis0_level0")) return "deeplabcut-h5";
  }
  return "";
}

// ---------------------------------------------------------------------------------------------
PoseTable read_deeplabcut_h5(const std::string& path, const ReadOptions& opt) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // errors are reported as FitError, not printed
  File f(path);
  // The pandas key: DeepLabCut writes `df_with_missing`; take any top-level group with a table.
  std::string key = "df_with_missing";
  if (!f.has(key + "/table")) {
    key.clear();
    H5G_info_t info;
    H5Gget_info(f.h, &info);
    for (hsize_t i = 0; i < info.nlinks && key.empty(); ++i) {
      char name[256] = {};
      H5Lget_name_by_idx(f.h, ".", H5_INDEX_NAME, H5_ITER_INC, i, name, sizeof name, H5P_DEFAULT);
      if (f.has(std::string(name) + "/table")) key = name;
    }
    if (key.empty()) {
      if (f.has("df_with_missing/axis0_level0") || f.has("df_with_missing/block0_values"))
        f.fail("a pandas table in the 'fixed' format: save it with format='table' (DeepLabCut's own layout)");
      f.fail("HDF5 without a pandas table: not a DeepLabCut .h5 (nor SLEAP: no 'tracks' or 'instances')");
    }
  }
  Handle ds(H5Dopen2(f.h, (key + "/table").c_str(), H5P_DEFAULT), H5Dclose);
  const hsize_t rows = dims_of(ds).empty() ? 0 : dims_of(ds)[0];
  // Columns: every values_block_<k>, each with its pickled list of column tuples.
  struct Column { std::string individual, part, coord; };
  std::vector<Column> columns;
  std::vector<std::vector<double>> values;  // [column][row]
  for (int block = 0;; ++block) {
    const std::string field = "values_block_" + std::to_string(block);
    if (!has_field(ds, field)) break;
    std::string kind_pickle = attribute_string(f, ds, field + "_kind");
    PickleValue kinds;
    try {
      kinds = unpickle_protocol0(kind_pickle);
    } catch (const PickleError& e) {
      f.fail("cannot read the column names of " + key + " (" + field + "_kind): " + e.what());
    }
    Handle type(H5Dget_type(ds), H5Tclose);
    Handle member(H5Tget_member_type(type, H5Tget_member_index(type, field.c_str())), H5Tclose);
    hsize_t width = 1;
    if (H5Tget_class(member) == H5T_ARRAY) {
      const int r = H5Tget_array_ndims(member);
      std::vector<hsize_t> ad(r);
      H5Tget_array_dims2(member, ad.data());
      for (auto v : ad) width *= v;
    }
    if (kinds.list().size() != width) f.fail(field + " has " + std::to_string(width) + " columns but names for " +
                                             std::to_string(kinds.list().size()));
    // Read the block as rows × width doubles through a compound of one array member.
    Handle arr(H5Tarray_create2(H5T_NATIVE_DOUBLE, 1, &width), H5Tclose);
    Handle mem(H5Tcreate(H5T_COMPOUND, width * sizeof(double)), H5Tclose);
    H5Tinsert(mem, field.c_str(), 0, arr);
    std::vector<double> buf(rows * width);
    if (rows > 0 && H5Dread(ds, mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()) < 0) f.fail("cannot read " + field);
    for (hsize_t c = 0; c < width; ++c) {
      const auto& tuple = kinds.list()[c].list();
      std::vector<std::string> names;
      for (const auto& t : tuple) names.push_back(t.kind == PickleValue::Kind::text ? t.text : std::to_string(t.integer));
      // (scorer, bodypart, coord) or, multi-animal, (scorer, individual, bodypart, coord).
      if (names.size() != 3 && names.size() != 4) f.fail("column names are not DeepLabCut's (scorer, [individuals,] bodyparts, coords)");
      columns.push_back({names.size() == 4 ? names[1] : "", names[names.size() - 2], names.back()});
      std::vector<double> col(rows);
      for (hsize_t r = 0; r < rows; ++r) col[r] = buf[r * width + c];
      values.push_back(std::move(col));
    }
  }
  if (columns.empty()) f.fail(key + "/table has no value columns");

  PoseTable t;
  t.format = "deeplabcut-h5";
  for (const auto& c : columns)
    if (std::find(t.animals.begin(), t.animals.end(), c.individual) == t.animals.end()) t.animals.push_back(c.individual);
  const int a = choose_animal(path, t.animals, opt.track);
  t.animal = t.animals[a];
  std::map<std::string, std::array<int, 3>> slot;  // part -> x, y, likelihood column
  for (std::size_t c = 0; c < columns.size(); ++c) {
    if (columns[c].individual != t.animal) continue;
    const std::string& p = columns[c].part;
    if (!slot.count(p)) slot[p] = {-1, -1, -1}, t.parts.push_back(p);
    const std::string& k = columns[c].coord;
    const int which = k == "x" ? 0 : k == "y" ? 1 : k == "likelihood" ? 2 : -1;
    if (which >= 0) slot[p][which] = static_cast<int>(c);
  }
  // The index: frame numbers, or (labelled data) image paths whose last number is the frame.
  Handle type(H5Dget_type(ds), H5Tclose);
  const int idx_member = H5Tget_member_index(type, "index");
  std::vector<long long> frames(rows);
  for (hsize_t r = 0; r < rows; ++r) frames[r] = static_cast<long long>(r);
  if (idx_member >= 0) {
    Handle it(H5Tget_member_type(type, idx_member), H5Tclose);
    if (H5Tget_class(it) == H5T_INTEGER) {
      frames = compound_field<long long>(f, ds, key + "/table", "index", H5T_NATIVE_LLONG);
    } else if (H5Tget_class(it) == H5T_STRING && H5Tis_variable_str(it) <= 0) {
      const std::size_t size = H5Tget_size(it);
      Handle str(H5Tcopy(H5T_C_S1), H5Tclose);
      H5Tset_size(str, size);
      Handle mem(H5Tcreate(H5T_COMPOUND, size), H5Tclose);
      H5Tinsert(mem, "index", 0, str);
      std::vector<char> buf(rows * size);
      if (rows > 0 && H5Dread(ds, mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()) < 0) f.fail("cannot read the index");
      for (hsize_t r = 0; r < rows; ++r) {
        std::string s = strip_nul(buf.data() + r * size, size);
        auto end = s.find_last_of("0123456789");
        if (end == std::string::npos) continue;
        auto begin = s.find_last_not_of("0123456789", end);
        frames[r] = std::stoll(s.substr(begin == std::string::npos ? 0 : begin + 1, end - (begin == std::string::npos ? 0 : begin + 1) + 1));
      }
    }
  }
  for (hsize_t r = 0; r < rows; ++r) {
    std::vector<Vec2> xy;
    std::vector<double> score;
    for (const auto& p : t.parts) {
      auto s = slot[p];
      auto get = [&](int c) { return c >= 0 ? values[c][r] : kNaN; };
      xy.emplace_back(get(s[0]), get(s[1]));
      score.push_back(get(s[2]));
    }
    t.add(static_cast<int>(frames[r]), std::move(xy), std::move(score));
  }
  return t;
}

// ---------------------------------------------------------------------------------------------
PoseTable read_sleap_analysis_h5(const std::string& path, const ReadOptions& opt) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  File f(path);
  PoseTable t;
  t.format = "sleap-h5";
  t.parts = dataset_strings(f, "node_names");
  const std::size_t nodes = t.parts.size();
  std::vector<hsize_t> d;
  auto tracks = read_doubles(f, "tracks", &d);
  if (d.size() != 4) f.fail("'tracks' is not 4-dimensional");
  // SLEAP writes (tracks, xy, nodes, frames); without its transpose the order is reversed.
  const bool standard = d[1] == 2 && d[2] == nodes;
  if (!standard && !(d[2] == 2 && d[1] == nodes)) f.fail("'tracks' does not match node_names (" + std::to_string(nodes) + " nodes)");
  const hsize_t n_tracks = standard ? d[0] : d[3], n_frames = standard ? d[3] : d[0];
  auto at = [&](hsize_t tr, int xy, hsize_t node, hsize_t fr) {
    return standard ? tracks[((tr * 2 + xy) * nodes + node) * n_frames + fr] : tracks[((fr * nodes + node) * 2 + xy) * n_tracks + tr];
  };
  if (f.has("track_names")) t.animals = dataset_strings(f, "track_names");
  if (t.animals.size() != n_tracks) {
    t.animals.clear();
    for (hsize_t i = 0; i < n_tracks; ++i) t.animals.push_back("track_" + std::to_string(i));
  }
  const int a = choose_animal(path, t.animals, opt.track);
  t.animal = t.animals[a];
  std::vector<double> occupancy, scores;
  std::vector<hsize_t> od, sd;
  if (f.has("track_occupancy")) occupancy = read_doubles(f, "track_occupancy", &od);
  if (f.has("point_scores")) scores = read_doubles(f, "point_scores", &sd);
  for (hsize_t fr = 0; fr < n_frames; ++fr) {
    // track_occupancy is (frames, tracks) as written by SLEAP, (tracks, frames) untransposed.
    if (!occupancy.empty()) {
      const double occ = od.size() == 2 && od[0] == n_frames ? occupancy[fr * od[1] + a] : occupancy[a * n_frames + fr];
      if (!(occ > 0)) continue;
    }
    std::vector<Vec2> xy;
    std::vector<double> score;
    for (hsize_t n = 0; n < nodes; ++n) {
      xy.emplace_back(at(a, 0, n, fr), at(a, 1, n, fr));
      double s = kNaN;
      if (sd.size() == 3) s = sd[1] == nodes ? scores[(a * nodes + n) * n_frames + fr] : scores[(fr * nodes + n) * n_tracks + a];
      score.push_back(s);
    }
    t.add(static_cast<int>(fr), std::move(xy), std::move(score));
  }
  return t;
}

// ---------------------------------------------------------------------------------------------
PoseTable read_sleap_slp(const std::string& path, const ReadOptions& opt) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  File f(path);
  if (!f.has("instances") || !f.has("frames") || !f.has("metadata")) f.fail("not a SLEAP .slp file (no frames/instances/metadata)");
  Handle meta(H5Gopen2(f.h, "metadata", H5P_DEFAULT), H5Gclose);
  nlohmann::json md;
  try {
    md = nlohmann::json::parse(attribute_string(f, meta, "json"));
  } catch (const nlohmann::json::exception&) {
    f.fail("metadata/json is not valid JSON");
  }
  // Skeleton node order: each skeleton node's id indexes the file-wide node list.
  PoseTable t;
  t.format = "sleap-slp";
  const auto& all_nodes = md.value("nodes", nlohmann::json::array());
  const auto& skeletons = md.value("skeletons", nlohmann::json::array());
  if (skeletons.empty()) f.fail("no skeleton in metadata");
  if (skeletons.size() > 1) f.fail("several skeletons in one file: koi reads one body");
  for (const auto& n : skeletons[0].value("nodes", nlohmann::json::array())) {
    const auto id = n.value("id", -1);
    if (id < 0 || id >= static_cast<int>(all_nodes.size())) f.fail("skeleton node id out of range");
    t.parts.push_back(all_nodes[id].value("name", "node" + std::to_string(id)));
  }
  const std::size_t nodes = t.parts.size();
  // Tracks: one JSON [spawned_on, name] per row.
  if (f.has("tracks_json"))
    for (const auto& s : dataset_strings(f, "tracks_json")) {
      auto j = nlohmann::json::parse(s, nullptr, false);
      t.animals.push_back(j.is_array() && j.size() > 1 && j[1].is_string() ? j[1].get<std::string>() : s);
    }
  // Frame rate: some video backends record it.
  if (f.has("videos_json"))
    for (const auto& s : dataset_strings(f, "videos_json")) {
      auto j = nlohmann::json::parse(s, nullptr, false);
      if (!j.is_object()) continue;
      const auto& b = j.value("backend", nlohmann::json::object());
      for (const char* k : {"fps", "frame_rate"})
        if (b.contains(k) && b[k].is_number() && b[k].get<double>() > 0) t.fps = b[k].get<double>();
    }
  Handle inst(H5Dopen2(f.h, "instances", H5P_DEFAULT), H5Dclose);
  Handle frames(H5Dopen2(f.h, "frames", H5P_DEFAULT), H5Dclose);
  auto frame_idx = compound_field<unsigned long long>(f, frames, "frames", "frame_idx", H5T_NATIVE_ULLONG);
  auto frame_video = compound_field<unsigned>(f, frames, "frames", "video", H5T_NATIVE_UINT);
  auto frame_id = compound_field<unsigned long long>(f, frames, "frames", "frame_id", H5T_NATIVE_ULLONG);
  std::map<unsigned long long, std::size_t> frame_row;
  for (std::size_t i = 0; i < frame_id.size(); ++i) frame_row[frame_id[i]] = i;
  for (unsigned v : frame_video)
    if (v != frame_video.front()) f.fail("frames from several videos: split the file per video");
  auto i_frame = compound_field<unsigned long long>(f, inst, "instances", "frame_id", H5T_NATIVE_ULLONG);
  auto i_type = compound_field<unsigned char>(f, inst, "instances", "instance_type", H5T_NATIVE_UCHAR);
  auto i_track = compound_field<int>(f, inst, "instances", "track", H5T_NATIVE_INT);
  auto i_start = compound_field<unsigned long long>(f, inst, "instances", "point_id_start", H5T_NATIVE_ULLONG);
  auto i_end = compound_field<unsigned long long>(f, inst, "instances", "point_id_end", H5T_NATIVE_ULLONG);
  bool untracked = false;
  for (int tr : i_track) untracked = untracked || tr < 0;
  if (t.animals.empty() || untracked) {
    // Instances without a track: one animal per frame is all koi can tell apart.
    std::map<unsigned long long, int> per_frame;
    for (auto fr : i_frame) ++per_frame[fr];
    for (const auto& [fr, n] : per_frame)
      if (n > 1 && untracked) f.fail("untracked instances, several per frame: track the animals in SLEAP first");
    if (t.animals.empty()) t.animals = {""};
  }
  const int a = choose_animal(path, t.animals, opt.track);
  t.animal = t.animals[a];
  // Points: predicted instances (type 1) index pred_points, user-labelled ones (type 0) points.
  struct Points { std::vector<double> x, y, score; std::vector<unsigned char> visible; };
  auto read_points = [&](const std::string& name, bool scored) {
    Points p;
    Handle ds(H5Dopen2(f.h, name.c_str(), H5P_DEFAULT), H5Dclose);
    if (!ds.ok()) return p;
    p.x = compound_field<double>(f, ds, name, "x", H5T_NATIVE_DOUBLE);
    p.y = compound_field<double>(f, ds, name, "y", H5T_NATIVE_DOUBLE);
    // `visible` is an enum over int8: read it in its own one-byte type (HDF5 does not convert
    // enums to integers).
    Handle type(H5Dget_type(ds), H5Tclose);
    Handle vis(H5Tget_member_type(type, H5Tget_member_index(type, "visible")), H5Tclose);
    if (H5Tget_size(vis) != 1) f.fail(name + ": 'visible' is not one byte");
    p.visible = compound_field<unsigned char>(f, ds, name, "visible", vis);
    if (scored && has_field(ds, "score")) p.score = compound_field<double>(f, ds, name, "score", H5T_NATIVE_DOUBLE);
    return p;
  };
  const Points user = read_points("points", false), pred = read_points("pred_points", true);
  std::map<unsigned long long, std::pair<std::vector<Vec2>, std::vector<double>>> by_frame;
  for (std::size_t i = 0; i < i_frame.size(); ++i) {
    if (i_track[i] >= 0 ? i_track[i] != a : a != 0) continue;
    const Points& src = i_type[i] == 0 ? user : pred;
    if (i_end[i] < i_start[i] || i_end[i] > src.x.size() || i_end[i] - i_start[i] != nodes)
      f.fail("instance " + std::to_string(i) + " has points that do not match the skeleton");
    auto fr = frame_row.find(i_frame[i]);
    if (fr == frame_row.end()) f.fail("instance " + std::to_string(i) + " refers to a frame that does not exist");
    auto& slot = by_frame[frame_idx[fr->second]];
    // A user-labelled instance replaces the prediction it corrected.
    if (!slot.first.empty() && i_type[i] != 0) continue;
    slot.first.clear();
    slot.second.clear();
    for (auto k = i_start[i]; k < i_end[i]; ++k) {
      const bool vis = src.visible[k] != 0;
      slot.first.emplace_back(vis ? src.x[k] : kNaN, vis ? src.y[k] : kNaN);
      slot.second.push_back(src.score.empty() ? kNaN : src.score[k]);
    }
  }
  for (auto& [fr, pts] : by_frame) {
    t.add(static_cast<int>(fr), std::move(pts.first), std::move(pts.second));
  }
  return t;
}

}  // namespace koi::fit::detail
