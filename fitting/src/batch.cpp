// Batch refitting: a pool of threads, one Ceres fit per bout on one core each. Every result is
// written atomically when it finishes (<bout>.fit.json, or <bout>.failed.json with the reason),
// so a killed batch loses nothing and a re-run skips what exists.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <exception>
#include <filesystem>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include "koi/fitting.hpp"

namespace koi::fit {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {
std::string fit_path(const BatchOptions& o, const BoutJob& j) { return (fs::path(o.out_dir) / (j.bout + ".fit.json")).string(); }
std::string failed_path(const BatchOptions& o, const BoutJob& j) { return (fs::path(o.out_dir) / (j.bout + ".failed.json")).string(); }
// Burst k >= 1 of a recording, as a bout of its own.
BoutJob later_bout(const BoutJob& j, int k) {
  BoutJob b = j;
  b.bout = j.bout + "~b" + std::to_string(k);
  return b;
}

// A file left by an earlier run counts as done only if it parses (atomic writes make a torn
// file impossible, but a user may have edited one).
bool done(const std::string& path) {
  if (!fs::exists(path)) return false;
  try {
    return json::parse(read_file(path)).is_object();
  } catch (const std::exception&) {
    return false;
  }
}

std::string csv_safe(std::string s) {
  for (auto& c : s)
    if (c == ',' || c == '\n' || c == '\r' || c == '"') c = ';';
  return s;
}

std::string fmt(const json& v) {
  if (!v.is_number()) return "";
  std::ostringstream ss;
  ss.precision(8);
  ss << v.get<double>();
  return ss.str();
}

std::string summary_row(const BatchOptions& o, const BoutJob& job) {
  std::string row = csv_safe(job.bout) + ",";
  // Columns after mean_speed_L_per_s: status_reason, input, format, spectrum_T_s, flow_speed_m_s.
  auto tail = [&](const std::string& reason, const std::string& format, const std::string& spectrum,
                  const std::string& flow_speed = "") {
    // (A stream: "," + std::string trips GCC 12's false -Wrestrict, PR 105329.)
    std::ostringstream out;
    out << ',' << csv_safe(reason) << ',' << csv_safe(job.input) << ',' << csv_safe(format) << ',' << spectrum << ','
        << flow_speed;
    return out.str();
  };
  const std::string empty_values = ",,,,,,,,,,,,";  // mode .. mean_speed_L_per_s
  try {
    if (fs::exists(fit_path(o, job))) {
      json j = json::parse(read_file(fit_path(o, job)));
      const json& f = j.at("fit");
      const json& p = f.at("parameters");
      auto val = [&](const char* n) { return p.contains(n) ? fmt(p[n]["value"]) : std::string(); };
      auto se = [&](const char* n) { return p.contains(n) ? fmt(p[n]["se"]) : std::string(); };
      std::string reasons;
      for (const auto& r : f.value("status_reasons", json::array())) reasons += (reasons.empty() ? "" : "; ") + r.get<std::string>();
      row += csv_safe(f.value("status", "failed")) + "," + f.value("mode", "") + ",";
      row += val("A_max_L") + "," + se("A_max_L") + "," + val("lambda_L") + "," + se("lambda_L") + "," + val("T_s") + "," +
             se("T_s") + "," + val("phi0_rad") + "," + se("phi0_rad") + "," + val("X0_L") + ",";
      row += fmt(f["residuals"]["rms_L"]) + "," + fmt(f["whole_body"]["turning_deg"]) + "," +
             fmt(f["whole_body"]["mean_speed_L_per_s"]);
      const json input = f.value("input", json::object());
      // The speed of the water the whole-body speeds are relative to; empty: over the ground.
      const json flow = f.value("flow_velocity_m_s", json());
      const std::string flow_speed =
          flow.is_array() && flow.size() == 2 && flow[0].is_number() && flow[1].is_number()
              ? fmt(std::hypot(flow[0].get<double>(), flow[1].get<double>()))
              : std::string();
      return row + tail(reasons, input.value("format", ""), fmt(f.value("spectrum_T_s", json())), flow_speed);
    }
    if (fs::exists(failed_path(o, job))) {
      json j = json::parse(read_file(failed_path(o, job)));
      return row + "failed" + empty_values + tail(j.value("reason", j.value("status", "")), "", "");
    }
  } catch (const std::exception& e) {
    return row + "failed" + empty_values + tail(std::string("unreadable result: ") + e.what(), "", "");
  }
  return row + "not run" + empty_values + tail("", "", "");
}
}  // namespace

std::vector<BoutJob> read_manifest(const std::string& path) {
  json j;
  try {
    j = json::parse(read_file(path));
  } catch (const json::parse_error& e) {
    throw FitError(path + ": malformed JSON at byte " + std::to_string(e.byte));
  } catch (const FormatError& e) {
    throw FitError(e.what());
  }
  if (j.is_object() && j.contains("bouts")) j = j["bouts"];
  if (!j.is_array()) throw FitError(path + ": manifest must be a JSON list of bouts (or {\"bouts\": [...]})");
  fs::path base = fs::path(path).parent_path();
  std::vector<BoutJob> jobs;
  std::set<std::string> names;
  for (std::size_t i = 0; i < j.size(); ++i) {
    const json& e = j[i];
    BoutJob b;
    if (e.is_string()) {
      b.input = e.get<std::string>();
    } else if (e.is_object() && (e.contains("input") || e.contains("file"))) {
      b.input = e.value("input", e.value("file", ""));
      b.bout = e.value("bout", "");
      auto positive = [&](const char* k) {
        if (!e.contains(k)) return 0.0;
        if (!e[k].is_number() || !(e[k].get<double>() > 0) || !std::isfinite(e[k].get<double>()))
          throw FitError(path + ": entry " + std::to_string(i) + ": \"" + k + "\" must be a positive number");
        return e[k].get<double>();
      };
      b.fps = positive("fps");
      b.px_per_m = positive("px_per_m");
      b.length_m = positive("length_m");
      try {
        if (e.contains("parts")) b.parts = e["parts"].get<std::vector<std::string>>();
        b.track = e.contains("track") ? (e["track"].is_number_integer() ? std::to_string(e["track"].get<int>())
                                                                          : e["track"].get<std::string>())
                                      : "";
        b.mode = e.value("mode", "");
      } catch (const json::exception&) {
        throw FitError(path + ": entry " + std::to_string(i) + ": parts must be a list of names, track a name or index, mode a name");
      }
      if (!b.mode.empty() && b.mode != "auto" && b.mode != "cruise" && b.mode != "burst")
        throw FitError(path + ": entry " + std::to_string(i) + ": mode must be auto, cruise or burst");
      if (e.contains("flow_velocity_m_s")) {
        // As koi fit's --flow-velocity and koi run's manifest: [VX, VY] in m/s, image axes (y down).
        const json& v = e["flow_velocity_m_s"];
        if (!v.is_array() || v.size() != 2 || !v[0].is_number() || !v[1].is_number())
          throw FitError(path + ": entry " + std::to_string(i) + ": \"flow_velocity_m_s\" must be [VX, VY] in m/s");
        b.flow_velocity_m_s = Vec2(v[0].get<double>(), 0.0 - v[1].get<double>());
        check_flow_velocity(*b.flow_velocity_m_s, path + ": entry " + std::to_string(i));
      }
    } else {
      throw FitError(path + ": entry " + std::to_string(i) + " is neither a path nor {\"bout\", \"input\"}");
    }
    if (fs::path(b.input).is_relative()) b.input = (base / b.input).string();
    if (b.bout.empty()) b.bout = fs::path(b.input).stem().string();
    b.bout = checked_file_name(b.bout, path, "entry " + std::to_string(i) + ": bout name");
    if (!names.insert(b.bout).second) throw FitError(path + ": duplicate bout name \"" + b.bout + "\"");
    jobs.push_back(b);
  }
  return jobs;
}

std::vector<BoutJob> scan_folder(const std::string& dir) {
  if (!fs::is_directory(dir)) throw FitError(dir + ": not a folder");
  std::vector<BoutJob> jobs;
  for (const auto& e : fs::directory_iterator(dir)) {
    std::string name = e.path().filename().string();
    std::string ext = e.path().extension().string();
    for (auto& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (!e.is_regular_file() || (ext != ".csv" && ext != ".json" && ext != ".h5" && ext != ".slp")) continue;
    if (name.ends_with(".fit.json") || name.ends_with(".failed.json") || name == "summary.csv" || name == "bouts.json" ||
        name == "koi.parts.json")
      continue;
    BoutJob job;
    job.bout = e.path().stem().string();
    job.input = e.path().string();
    jobs.push_back(job);
  }
  std::sort(jobs.begin(), jobs.end(), [](const BoutJob& a, const BoutJob& b) { return a.bout < b.bout; });
  for (std::size_t i = 1; i < jobs.size(); ++i)
    if (jobs[i].bout == jobs[i - 1].bout) {
      // (std::string::append here trips GCC 12's false -Wrestrict, PR 105329.)
      std::ostringstream renamed;
      renamed << jobs[i].bout << '_' << i;
      jobs[i].bout = renamed.str();
    }
  return jobs;
}

BatchReport run_batch(const std::vector<BoutJob>& jobs, const BatchOptions& o) {
  if (o.out_dir.empty()) throw FitError("batch: no output folder");
  std::error_code ec;
  fs::create_directories(o.out_dir, ec);
  if (!fs::is_directory(o.out_dir)) throw FitError(o.out_dir + ": cannot create the output folder");
  // A batch killed while writing leaves its temporary file; the rerun clears it.
  remove_orphaned_temp_files(o.out_dir);
  BatchReport rep;
  rep.total = static_cast<int>(jobs.size());
  std::atomic<std::size_t> next{0};
  std::atomic<int> fitted{0}, failed{0}, skipped{0}, not_started{0}, finished{0}, later_bouts{0};
  std::mutex progress_mutex;
  auto worker = [&] {
    for (;;) {
      std::size_t i = next.fetch_add(1);
      if (i >= jobs.size()) return;
      const BoutJob& job = jobs[i];
      if (o.stop && o.stop->load()) {
        ++not_started;
        continue;
      }
      const std::string ok_path = fit_path(o, job), bad_path = failed_path(o, job);
      if (!o.force && (done(ok_path) || done(bad_path))) {
        ++skipped;
      } else {
        try {
          ReadOptions read = o.read;
          FitOptions fit = o.fit;
          if (job.fps > 0) read.fps = job.fps;
          if (job.px_per_m > 0) read.metres_per_unit = 1.0 / job.px_per_m;
          if (job.length_m > 0) fit.length_m = job.length_m;
          if (!job.parts.empty()) read.parts = job.parts;
          if (!job.track.empty()) read.track = job.track;
          if (!job.mode.empty()) fit.mode = job.mode;
          if (job.flow_velocity_m_s) fit.flow_velocity_m_s = job.flow_velocity_m_s;
          Recording rec = read_recording(job.input, read);
          // The later bursts first and the first bout's file last: that file marks the
          // recording done for a re-run, so a kill mid-recording redoes all of it.
          int bouts = 1;
          if (o.every_bout && fit.bout == 0) {
            try {
              bouts = std::max(1, count_bouts(rec, fit));
            } catch (const FitError&) {
              bouts = 1;  // the first bout's fit reports why
            }
          }
          for (int k = bouts - 1; k >= 1; --k) {
            const BoutJob later = later_bout(job, k);
            FitOptions fk = fit;
            fk.bout = k;
            try {
              write_fit(fit_recording(rec, fk), fit_path(o, later));
              fs::remove(failed_path(o, later), ec);
            } catch (const FitError& e) {
              json j = {{"bout", later.bout}, {"input", job.input}, {"status", "failed"}, {"reason", e.what()}};
              write_file_atomic(failed_path(o, later), j.dump(1) + "\n");
              fs::remove(fit_path(o, later), ec);
            }
            ++later_bouts;
          }
          FitResult r = fit_recording(rec, fit);
          write_fit(r, ok_path);
          fs::remove(bad_path, ec);
          ++fitted;
        } catch (const std::exception& e) {
          json j = {{"bout", job.bout}, {"input", job.input}, {"status", "failed"}, {"reason", e.what()}};
          write_file_atomic(bad_path, j.dump(1) + "\n");
          fs::remove(ok_path, ec);
          ++failed;
        }
      }
      int d = ++finished;
      if (o.progress) {
        std::lock_guard<std::mutex> lock(progress_mutex);
        o.progress(d, rep.total, job.bout);
      }
    }
  };
  int threads = o.threads > 0 ? o.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  threads = std::max(1, std::min<int>(threads, static_cast<int>(jobs.size())));
  // An exception that escapes a worker (an output folder that cannot be written) would end the
  // program with std::terminate; the first one is rethrown here instead.
  std::exception_ptr escaped;
  auto guarded = [&] {
    try {
      worker();
    } catch (...) {
      std::lock_guard<std::mutex> lock(progress_mutex);
      if (!escaped) escaped = std::current_exception();
    }
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) pool.emplace_back(guarded);
  for (auto& t : pool) t.join();
  if (escaped) std::rethrow_exception(escaped);
  rep.fitted = fitted;
  rep.failed = failed;
  rep.later_bouts = later_bouts;
  rep.skipped = skipped;
  rep.not_started = not_started;
  std::string csv = std::string(kSummaryHeader) + "\n";
  for (const auto& job : jobs) {
    csv += summary_row(o, job) + "\n";
    // Its later bursts, as far as their results exist (a re-run without --force keeps them).
    for (int k = 1;; ++k) {
      const BoutJob later = later_bout(job, k);
      if (!fs::exists(fit_path(o, later)) && !fs::exists(failed_path(o, later))) break;
      csv += summary_row(o, later) + "\n";
    }
  }
  write_file_atomic((fs::path(o.out_dir) / "summary.csv").string(), csv);
  return rep;
}

}  // namespace koi::fit
