// koi run FOLDER -o DIR (video_folder.hpp). Each video is the koi program itself, `koi run VIDEO
// -o DIR/<name>`, started as a child process like koi study's points (study::run_child), so a
// crash or a refused video stays in its own run folder and one video can be rerun by hand.
#include "video_folder.hpp"

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <thread>

#include <sys/wait.h>

#include <nlohmann/json.hpp>

#include "cli_common.hpp"
#include "koi/report.hpp"
#include "koi/study.hpp"
#include "koi/tracking.hpp"
#include "pipeline.hpp"

namespace koi::cli {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string lower_extension(const fs::path& p) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return std::tolower(c); });
  return e;
}

bool is_video_name(const fs::path& p) {
  static const std::set<std::string> kVideo = {".avi", ".mp4", ".mov", ".mkv", ".m4v", ".mpg", ".mpeg", ".wmv", ".webm"};
  return kVideo.count(lower_extension(p)) > 0;
}

struct Video {
  fs::path path;
  std::string file, name;  // file name in FOLDER; run folder name under DIR
  json options = json::object();  // its manifest entry, less "video" and "name"
  std::string refused;            // why it cannot run (a name that cannot be a folder)
  std::string status = "not run", reason;
};

// Manifest key → koi run flag (values: a positive number, or the flag's words).
const std::map<std::string, std::string> kManifestFlags = {
    {"fps", "--fps"},           {"pixels_per_metre", "--pixels-per-metre"}, {"body_length_m", "--body-length"},
    {"polarity", "--polarity"}, {"background", "--background"},            {"flow_velocity_m_s", "--flow-velocity"}};

// {"videos": [{"video": FILE, "name": ..., "fps": ...}, ...]} or the bare list.
std::map<std::string, json> read_video_manifest(const std::string& path) {
  json j;
  try {
    j = json::parse(read_file(path));
  } catch (const json::exception& e) {
    throw Error(path + ": not JSON (" + std::string(e.what()) + ")");
  }
  if (j.is_object() && j.contains("videos")) j = j.at("videos");
  if (!j.is_array()) throw Error(path + ": expected a list of videos or {\"videos\": [...]}");
  std::map<std::string, json> out;
  for (const json& e : j) {
    if (!e.is_object() || !e.contains("video") || !e.at("video").is_string())
      throw Error(path + ": every entry needs \"video\": the video's file name in the folder");
    const std::string video = e.at("video").get<std::string>();
    for (const auto& [k, v] : e.items()) {
      if (k == "video") continue;
      if (k == "name") {
        if (!v.is_string()) throw Error(path + ": video " + video + ": \"name\" must be a string");
        continue;
      }
      if (!kManifestFlags.count(k))
        throw Error(path + ": video " + video + ": unknown key \"" + k +
                    "\" (known: name, fps, pixels_per_metre, body_length_m, polarity, background, flow_velocity_m_s)");
      const bool ok = k == "polarity" || k == "background" ? v.is_string()
                      : k == "flow_velocity_m_s"           ? v.is_array() && v.size() == 2 && v[0].is_number() && v[1].is_number()
                                                           : v.is_number() && v.get<double>() > 0 && std::isfinite(v.get<double>());
      if (!ok) throw Error(path + ": video " + video + ": \"" + k + "\" has a value of the wrong kind: " + v.dump());
    }
    if (!out.emplace(video, e).second) throw Error(path + ": video " + video + " is listed twice");
  }
  return out;
}

std::vector<Video> list_videos(const VideoFolderOptions& o, const std::string& manifest) {
  std::vector<Video> videos;
  for (const auto& e : fs::directory_iterator(o.folder))
    if (e.is_regular_file() && is_video_name(e.path())) {
      Video v;
      v.path = e.path();
      v.file = e.path().filename().string();
      videos.push_back(std::move(v));
    }
  std::sort(videos.begin(), videos.end(), [](const Video& a, const Video& b) { return a.file < b.file; });
  std::map<std::string, json> entries;
  if (!manifest.empty()) entries = read_video_manifest(manifest);
  std::map<std::string, int> stems;
  for (const Video& v : videos) ++stems[v.path.stem().string()];
  for (Video& v : videos) {
    // Two videos of one stem (a.avi, a.mp4) keep their extensions, so neither takes the other's folder.
    v.name = stems[v.path.stem().string()] > 1 ? v.file : v.path.stem().string();
    if (auto it = entries.find(v.file); it != entries.end()) {
      if (it->second.contains("name")) v.name = it->second.at("name").get<std::string>();
      for (const auto& [k, val] : it->second.items())
        if (k != "video" && k != "name") v.options[k] = val;
      entries.erase(it);
    }
    try {
      checked_file_name(v.name, manifest.empty() ? o.folder : manifest, "run folder name");
      if (v.name == "index.html" || v.name == "index.csv") throw Error("run folder name \"" + v.name + "\" is the index's");
    } catch (const std::exception& e) {
      v.refused = e.what();
    }
  }
  if (!entries.empty()) throw Error(manifest + ": video " + entries.begin()->first + " is not a video in " + o.folder);
  std::set<std::string> names;
  for (const Video& v : videos)
    if (v.refused.empty() && !names.insert(v.name).second) throw Error(manifest + ": two videos are named " + v.name);
  return videos;
}

// The child's flags: the command line's, with the manifest's values in place of the same flags.
std::vector<std::string> video_flags(const VideoFolderOptions& o, const Video& v) {
  std::vector<std::string> args;
  std::set<std::string> replaced;
  for (const auto& [k, val] : v.options.items()) {
    const std::string flag = kManifestFlags.at(k);
    replaced.insert(flag);
    args.push_back(flag);
    if (val.is_array()) {
      for (const json& x : val) args.push_back(x.dump());
    } else {
      args.push_back(val.is_string() ? val.get<std::string>() : val.dump());
    }
  }
  for (const auto& [flag, values] : o.flags) {
    if (replaced.count(flag)) continue;
    args.push_back(flag);
    args.insert(args.end(), values.begin(), values.end());
  }
  return args;
}

bool finished_before(const fs::path& run_dir, const json& stamp) {
  try {
    return fs::exists(run_dir / "report.html") && fs::exists(run_dir / "batch.stamp.json") &&
           json::parse(read_file((run_dir / "batch.stamp.json").string())) == stamp;
  } catch (const std::exception&) {
    return false;
  }
}

// DIR/<name>/batch.status.json: the video's outcome, written once it has one (done or failed);
// the file a workflow engine waits for.
void write_status(const fs::path& run_dir, const std::string& file, const std::string& status, const std::string& reason) {
  write_file_atomic((run_dir / "batch.status.json").string(),
                    json{{"video", file}, {"status", status}, {"reason", reason}}.dump(2) + "\n");
}

// One video's `koi run` as a child process, its output appended to DIR/<name>/koi.log. Returns
// its status (done, failed, not run) and a failure's reason, also kept in failed.txt; a finished
// run gets batch.stamp.json, what it was made from.
std::pair<std::string, std::string> run_one(const std::string& koi, const VideoFolderOptions& o, const Video& v,
                                            const json& stamp) {
  const fs::path run_dir = fs::path(o.out_dir) / v.name, log = run_dir / "koi.log";
  fs::create_directories(run_dir);
  fs::remove(run_dir / "failed.txt");
  std::ofstream(log, std::ios::app) << "== koi run FOLDER: running " << v.file << " into " << v.name << "/\n";
  const std::size_t log_from = fs::file_size(log);  // the reason is read from this attempt's output
  std::vector<std::string> argv = {koi, "run", fs::absolute(v.path).string(), "-o", fs::absolute(run_dir).string()};
  const std::vector<std::string> flags = video_flags(o, v);
  argv.insert(argv.end(), flags.begin(), flags.end());
  const study::Child c = study::run_child(argv, ".", log.string());
  if (c.started && WIFEXITED(c.status) && WEXITSTATUS(c.status) == 0 && fs::exists(run_dir / "report.html")) {
    write_file_atomic((run_dir / "batch.stamp.json").string(), stamp.dump(2) + "\n");
    write_status(run_dir, v.file, "done", "");
    return {"done", ""};
  }
  // Ctrl-C reaches the children too (one process group): they keep their finished stages and
  // exit 130, an interruption to resume rather than a failure.
  if (interrupted) return {"not run", ""};
  std::string reason = c.started ? study::last_line(log, log_from) : c.error;
  if (c.started) reason += (reason.empty() ? "(" : " (") + study::describe_exit(c.status) + "; log: " + v.name + "/koi.log)";
  write_file_atomic((run_dir / "failed.txt").string(), reason + "\n");
  write_status(run_dir, v.file, "failed", reason);
  return {"failed", reason};
}

// What a run folder says of its video: done (finished with the same stamp), failed (failed.txt),
// else not run. The index built from this equals the one a local batch builds from its runs.
void read_status(const fs::path& run_dir, const json& stamp, Video& v) {
  if (finished_before(run_dir, stamp)) {
    v.status = "done", v.reason.clear();
  } else if (fs::exists(run_dir / "failed.txt")) {
    std::string reason = read_file((run_dir / "failed.txt").string());
    while (!reason.empty() && (reason.back() == '\n' || reason.back() == '\r')) reason.pop_back();
    v.status = "failed", v.reason = reason;
  }
}

// Threads for each video's koi run: OMP_NUM_THREADS when set, else the cores split between --jobs.
int threads_per_video(int jobs) {
  if (const char* env = std::getenv("OMP_NUM_THREADS")) {
    const int n = std::atoi(env);
    if (n > 0) return n;
  }
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  return static_cast<int>(std::max(1u, cores / static_cast<unsigned>(std::max(1, jobs))));
}

const auto py = study::python_string;

// DIR/Snakefile: rule video (output <name>/batch.status.json) is `koi run FOLDER -o DIR --only
// FILE [flags]`, rule index is `koi run FOLDER -o DIR --index [flags]`: the local batch's own
// pieces, so the two paths build the same index.
std::string write_video_snakefile(const VideoFolderOptions& o, const std::vector<Video>& videos, const std::string& koi) {
  std::vector<std::string> args;
  if (!o.manifest.empty()) args.insert(args.end(), {"--manifest", fs::absolute(o.manifest).lexically_normal().string()});
  for (const auto& [flag, values] : o.flags) {
    args.push_back(flag);
    args.insert(args.end(), values.begin(), values.end());
  }
  std::string s =
      "# Written by `" + o.command_line + "` (docs/pipeline.md, \"A folder of videos on Snakemake and SLURM\").\n"
      "# One job per video (koi run FOLDER -o DIR --only VIDEO), then the index (koi run FOLDER -o DIR --index).\n"
      "# Here: snakemake -s Snakefile --cores 2\n"
      "# SLURM without accounting: snakemake --cluster \"sbatch -p PARTITION -c {threads}\" --jobs 8\n"
      "# SLURM with accounting (Snakemake 7.21+): snakemake --slurm --default-resources slurm_partition=PARTITION --jobs 8\n"
      "import shlex\n";
  s += "KOI = " + py(koi) + "\n";
  s += "FOLDER = " + py(fs::absolute(o.folder).lexically_normal().string()) + "\n";
  s += "OUT = " + py(fs::absolute(o.out_dir).lexically_normal().string()) + "\n";
  s += "THREADS = " + std::to_string(threads_per_video(o.jobs)) + "  # per video (OMP_NUM_THREADS of its koi run)\n";
  s += "ARGS = [";
  for (std::size_t i = 0; i < args.size(); ++i) s += (i ? ", " : "") + py(args[i]);
  s += "]  # koi run's flags, for every video (a manifest entry's own values replace them)\n";
  s += "VIDEOS = {  # run folder name: video file in FOLDER\n";
  for (const Video& v : videos)
    if (v.refused.empty()) s += "    " + py(v.name) + ": " + py(v.file) + ",\n";
  s += "}\nFLAGS = \" \".join(shlex.quote(a) for a in ARGS)\n\n"
       "workdir: OUT\nwildcard_constraints:\n    name=\"[^/]+\"\nlocalrules: all, index\n\n"
       "rule all:\n    input: \"index.csv\"\n\n"
       "rule video:\n"
       "    output: \"{name}/batch.status.json\"\n"
       "    threads: THREADS\n"
       "    params: koi=KOI, folder=FOLDER, out=OUT, video=lambda w: VIDEOS[w.name], flags=FLAGS\n"
       "    shell: \"OMP_NUM_THREADS={threads} {params.koi:q} run {params.folder:q} -o {params.out:q} "
       "--only {params.video:q} {params.flags}\"\n\n"
       "rule index:\n"
       "    input: expand(\"{name}/batch.status.json\", name=VIDEOS)\n"
       "    output: \"index.csv\", \"index.html\"\n"
       "    params: koi=KOI, folder=FOLDER, out=OUT, flags=FLAGS\n"
       "    shell: \"{params.koi:q} run {params.folder:q} -o {params.out:q} --index {params.flags}\"\n";
  const std::string path = (fs::path(o.out_dir) / "Snakefile").string();
  write_file_atomic(path, s);
  return path;
}

}  // namespace

bool is_video_folder(const std::string& folder) {
  bool videos = false, images = false;
  for (const auto& e : fs::directory_iterator(folder)) {
    if (!e.is_regular_file()) continue;
    videos = videos || is_video_name(e.path());
    images = images || tracking::is_image_name(e.path().string());
  }
  if (videos && images)
    throw Error(folder + ": holds both videos and images; give a glob ('" + folder +
                "/*.png') to track the images as one recording, or keep the videos in a folder of their own");
  return videos;
}

namespace {

json stamp_of(const VideoFolderOptions& o, const Video& v) {
  return {{"video", v.file}, {"video_sha256", sha256_file(v.path.string())}, {"flags", video_flags(o, v)}};
}

void print_index(const report::IndexSummary& s, int skipped) {
  std::printf("%d videos: %d done (%d already), %d failed, %d not run -> %s\n", s.videos, s.done, skipped, s.failed,
              s.not_run, s.html_path.c_str());
}

std::vector<report::IndexEntry> index_entries(const std::vector<Video>& videos) {
  std::vector<report::IndexEntry> entries;
  for (const Video& v : videos) entries.push_back({v.file, v.refused.empty() ? v.name : "", v.status, v.reason});
  return entries;
}

// --only FILE: one video of the batch, as the local batch would run it.
void run_only(const VideoFolderOptions& o, std::vector<Video>& videos, const std::string& koi) {
  auto it = std::find_if(videos.begin(), videos.end(), [&](const Video& v) { return v.file == o.only_video; });
  if (it == videos.end()) throw Error(o.folder + ": --only " + o.only_video + ": no such video in the folder");
  if (!it->refused.empty()) throw Error(o.folder + ": --only " + o.only_video + ": " + it->refused);
  const fs::path run_dir = fs::path(o.out_dir) / it->name;
  const json stamp = stamp_of(o, *it);
  std::string status, reason;
  if (!o.force && finished_before(run_dir, stamp)) {
    status = "done (already)";
    if (!fs::exists(run_dir / "batch.status.json")) write_status(run_dir, it->file, "done", "");
  } else {
    std::tie(status, reason) = run_one(koi, o, *it, stamp);
  }
  if (interrupted) throw Interrupted("interrupted; run the same command again to go on");
  std::printf("%s: %s%s%s\n", it->file.c_str(), status.c_str(), reason.empty() ? "" : ": ", reason.c_str());
}

}  // namespace

void run_video_folder(const VideoFolderOptions& o) {
  std::string manifest = o.manifest;
  if (manifest.empty() && fs::exists(fs::path(o.folder) / "koi.videos.json"))
    manifest = (fs::path(o.folder) / "koi.videos.json").string();
  std::vector<Video> videos = list_videos(o, manifest);
  if (videos.empty()) throw Error(o.folder + ": no videos");
  {
    std::vector<PathArg> inputs{{"--manifest", manifest}},
        outputs = outputs_in({"-o", o.out_dir}, {"index.html", "index.csv", "Snakefile"});
    for (const Video& v : videos) {
      inputs.push_back({"the video " + v.file, v.path.string()});
      if (v.refused.empty()) outputs.push_back({"-o", (fs::path(o.out_dir) / v.name).string()});
    }
    check_distinct_paths(inputs, outputs);
    check_output_folder({"-o", o.out_dir});
  }
  fs::create_directories(o.out_dir);
  std::error_code ec;
  const std::string koi = fs::read_symlink("/proc/self/exe", ec).string();
  if (ec) throw Error("cannot find the koi program's own path (/proc/self/exe: " + ec.message() + ")");
  if (o.snakefile) {
    const std::string path = write_video_snakefile(o, videos, koi);
    std::printf("wrote %s (run: snakemake -s %s --cores N)\n", path.c_str(), path.c_str());
    return;
  }
  if (!o.only_video.empty()) return run_only(o, videos, koi);
  if (o.index_only) {
    for (Video& v : videos)
      if (!v.refused.empty()) v.status = "failed", v.reason = v.refused;
      else read_status(fs::path(o.out_dir) / v.name, stamp_of(o, v), v);
    print_index(report::build_index(o.out_dir, index_entries(videos), o.command_line), 0);
    return;
  }
  // N runs at once share the cores: each simulation's OpenMP team gets its part, unless the
  // user chose the threads.
  if (o.jobs > 1 && !std::getenv("OMP_NUM_THREADS"))
    ::setenv("OMP_NUM_THREADS", std::to_string(threads_per_video(o.jobs)).c_str(), 1);

  std::vector<Video*> todo;
  int skipped = 0;
  std::vector<json> stamps(videos.size());
  for (std::size_t i = 0; i < videos.size(); ++i) {
    Video& v = videos[i];
    if (!v.refused.empty()) {
      v.status = "failed", v.reason = v.refused;
      continue;
    }
    // What the run folder was made from: a finished run of the same video and flags is not
    // started again (koi run would skip its stages, but still rewrite run.json and the report).
    stamps[i] = stamp_of(o, v);
    if (!o.force && finished_before(fs::path(o.out_dir) / v.name, stamps[i])) v.status = "done", ++skipped;
    else todo.push_back(&v);
  }

  std::mutex m;
  std::size_t next = 0;
  int running = 0, finished = 0, failed = 0;
  ProgressLine progress("run " + std::to_string(videos.size()) + " videos");
  auto report = [&] {  // with m held
    const int done = skipped + finished;
    progress.update(double(done + failed) / double(todo.size() + skipped),
                    std::to_string(done) + "/" + std::to_string(todo.size() + skipped) + " videos done, " +
                        std::to_string(running) + " running, " + std::to_string(failed) + " failed");
  };
  auto worker = [&] {
    while (true) {
      Video* v = nullptr;
      {
        std::lock_guard<std::mutex> lock(m);
        if (next >= todo.size() || interrupted) return;
        v = todo[next++];
        ++running;
        report();
      }
      const auto [status, reason] = run_one(koi, o, *v, stamps[v - videos.data()]);
      std::lock_guard<std::mutex> lock(m);
      --running;
      v->status = status;
      v->reason = reason;
      finished += status == "done";
      failed += status == "failed";
      report();
    }
  };
  std::vector<std::thread> pool;
  for (int j = 0; j < std::max(1, std::min<int>(o.jobs, static_cast<int>(todo.size()))); ++j) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  progress.finish();

  const report::IndexSummary s = report::build_index(o.out_dir, index_entries(videos), o.command_line);
  print_index(s, skipped);
  if (interrupted) throw Interrupted("interrupted; finished runs are kept in " + o.out_dir + " (run the same command again to go on)");
  if (s.failed > 0)
    throw Error(o.out_dir + ": " + std::to_string(s.failed) + " of " + std::to_string(s.videos) +
                " videos failed (their reasons: index.csv and <name>/failed.txt)");
}

}  // namespace koi::cli
