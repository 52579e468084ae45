// The index of a `koi run FOLDER -o DIR` batch: DIR/index.csv and DIR/index.html, one table of
// every video with its status and, per bout of a finished run, the numbers its report leads with.
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "koi/plot.hpp"
#include "koi/report.hpp"
#include "page.hpp"

namespace fs = std::filesystem;

namespace koi::report {

using namespace detail;

namespace {

struct IndexRow {
  const IndexEntry* entry = nullptr;
  int frames = -1, frames_tracked = -1;  // -1: no tracking output
  std::string bout, fit_status, mode, reason;
  double T_s = kNaN;
  TrajectoryMetrics metrics;  // NaN where there is no comparison
};

// A relative link: every byte outside the unreserved set percent-encoded, '/' kept.
std::string href(const std::string& path) {
  std::string out;
  char b[4];
  for (unsigned char c : path) {
    if (std::isalnum(c) || c == '-' || c == '_' || c == '.' || c == '~' || c == '/') out += static_cast<char>(c);
    else std::snprintf(b, sizeof b, "%%%02X", c), out += b;
  }
  return out;
}

void count_frames(const fs::path& run_dir, IndexRow& row) {
  const fs::path m = run_dir / "tracking" / "midlines.json";
  if (!fs::exists(m)) return;
  try {
    const MidlineSet s = read_midlines(m.string());
    row.frames = static_cast<int>(s.frames.size());
    row.frames_tracked = 0;
    for (const auto& f : s.frames) row.frames_tracked += f.ok();
  } catch (const std::exception& e) {
    row.reason = e.what();
  }
}

// The rows of one video: one per bout of a finished run, else one.
std::vector<IndexRow> video_rows(const std::string& dir, const IndexEntry& e) {
  IndexRow base;
  base.entry = &e;
  base.reason = e.reason;
  if (e.run_dir.empty()) return {base};  // refused before it had a folder
  const fs::path run_dir = fs::path(dir) / e.run_dir;
  count_frames(run_dir, base);
  if (e.status != "done") return {base};
  std::vector<IndexRow> rows;
  try {
    const Run run = load_run(run_dir.string());
    for (const Bout& b : run.bouts) {
      IndexRow r = base;
      r.bout = b.name;
      r.fit_status = b.has_fit ? (b.fit_status.empty() ? "not stated" : b.fit_status) : "failed";
      r.mode = b.mode;
      r.T_s = b.T_s;
      const BoutRow c = compare_bout(b);
      if (c.compared) r.metrics = c.metrics;
      else r.reason = c.problem;
      rows.push_back(r);
    }
  } catch (const std::exception& x) {
    base.reason = x.what();
    return {base};
  }
  if (rows.empty()) {
    base.fit_status = "no bouts";
    base.reason = "the segmentation found no burst and no steady swimming";
    rows.push_back(base);
  }
  return rows;
}

std::string index_csv(const std::vector<IndexRow>& rows) {
  std::string out = std::string(kIndexCsvHeader) + "\n";
  for (const IndexRow& r : rows) {
    const TrajectoryMetrics& m = r.metrics;
    out += csv_field(r.entry->video) + "," + r.entry->status + "," + (r.frames < 0 ? "" : std::to_string(r.frames)) + "," +
           (r.frames_tracked < 0 ? "" : std::to_string(r.frames_tracked)) + "," + csv_field(r.bout) + "," +
           csv_field(r.fit_status) + "," + csv_field(r.mode) + "," + csv_number(r.T_s, 6) + "," +
           csv_number(m.mean_speed_tracked_L_per_T, 6) + "," + csv_number(m.mean_speed_predicted_L_per_T, 6) + "," +
           csv_number(m.mean_speed_error_pct, 4) + "," + csv_number(m.turning_tracked_deg, 6) + "," +
           csv_number(m.turning_predicted_deg, 6) + "," + csv_field(r.entry->run_dir) + "," + csv_field(r.reason) + "\n";
  }
  return out;
}

std::string index_html(const std::vector<IndexRow>& rows, const IndexSummary& s, const std::string& dir,
                       const std::string& command) {
  auto esc = [](const std::string& t) { return plot::xml_escape(t); };
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>koi run: " << esc(dir)
    << "</title>\n<style>" << kPageStyle << "</style></head>\n<body>\n<h1>koi run over a folder of videos</h1>\n"
    << "<p class=\"small\">Output folder <code>" << esc(dir) << "</code> · command <code>" << esc(command) << "</code></p>\n"
    << "<p>" << s.videos << " videos: <b>" << s.done << " done</b>, " << s.failed << " failed, " << s.not_run
    << " not run. Each run's report compares the tracked whole-body motion with the simulation of each bout; "
       "U<sub>a</sub> is the mean c.m. speed over the window both cover, turning the heading change over it "
       "(docs/report.md). The same table: <a href=\"index.csv\">index.csv</a>.</p>\n";
  h << "<table id=\"index\"><tr><th class=\"l\">video</th><th class=\"l\">status</th><th>frames tracked</th>"
       "<th class=\"l\">bout</th><th class=\"l\">fit status</th><th class=\"l\">mode</th><th>T (s)</th>"
       "<th>U<sub>a</sub> tracked / predicted (L/T)</th><th>U<sub>a</sub> error (%)</th>"
       "<th>turning tracked / predicted (°)</th><th class=\"l\">reason</th></tr>\n";
  for (const IndexRow& r : rows) {
    const IndexEntry& e = *r.entry;
    const std::string link = e.status == "done" ? e.run_dir + "/report.html" : e.run_dir + "/koi.log";
    const TrajectoryMetrics& m = r.metrics;
    h << "<tr><td class=\"l\">";
    if (e.run_dir.empty()) h << esc(e.video);
    else h << "<a href=\"" << esc(href(link)) << "\">" << esc(e.video) << "</a>";
    h << "</td><td class=\"l\">"
      << esc(e.status) << "</td><td>"
      << (r.frames < 0 ? std::string("–") : std::to_string(r.frames_tracked) + " / " + std::to_string(r.frames))
      << "</td><td class=\"l\">" << esc(r.bout) << "</td><td class=\"l\">" << esc(r.fit_status) << "</td><td class=\"l\">"
      << esc(r.mode) << "</td><td>" << fmt(r.T_s, 4) << "</td><td>" << fmt(m.mean_speed_tracked_L_per_T, 3) << " / "
      << fmt(m.mean_speed_predicted_L_per_T, 3) << "</td><td>" << fmt(m.mean_speed_error_pct, 3) << "</td><td>"
      << fmt(m.turning_tracked_deg, 3) << " / " << fmt(m.turning_predicted_deg, 3) << "</td><td class=\"l\">"
      << esc(r.reason) << "</td></tr>\n";
  }
  h << "</table>\n</body></html>\n";
  return h.str();
}

}  // namespace

IndexSummary build_index(const std::string& dir, const std::vector<IndexEntry>& entries, const std::string& command) {
  IndexSummary s;
  s.videos = static_cast<int>(entries.size());
  std::vector<IndexRow> rows;
  for (const IndexEntry& e : entries) {
    s.done += e.status == "done";
    s.failed += e.status == "failed";
    s.not_run += e.status == "not run";
    for (IndexRow& r : video_rows(dir, e)) rows.push_back(std::move(r));
  }
  s.rows = static_cast<int>(rows.size());
  s.csv_path = (fs::path(dir) / "index.csv").string();
  s.html_path = (fs::path(dir) / "index.html").string();
  write_file_atomic(s.csv_path, index_csv(rows));
  write_file_atomic(s.html_path, index_html(rows, s, dir, command));
  return s;
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string csv_number(double v, int precision) {
  if (!std::isfinite(v)) return "";
  char b[40];
  std::snprintf(b, sizeof b, "%.*g", precision, v);
  return b;
}

}  // namespace koi::report
