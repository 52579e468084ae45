// The local runner of `koi study`: each point is the koi program itself, `koi simulate` in the
// point's folder, run as a child process (docs/pipeline.md, "Studies").
#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <thread>

#include "koi/study.hpp"

namespace koi::study {

namespace fs = std::filesystem;

namespace {

// The command of a point, relative to the study folder (where it runs), as a list of arguments.
std::vector<std::string> point_argv(const RunSettings& r, const std::string& name) {
  const std::string folder = "points/" + name;
  return {r.koi_executable, "simulate", folder + "/case.json", "-o", folder, "--threads",
          std::to_string(std::max(1, r.threads_per_point))};
}

std::string shell_quote(const std::string& s) {
  if (!s.empty() && s.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-./=+,:") ==
                        std::string::npos)
    return s;
  std::string q = "'";
  for (char ch : s) q += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
  return q + "'";
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

}  // namespace

std::string last_line(const fs::path& log, std::size_t from) {
  std::string text = read_text(log);
  text = from < text.size() ? text.substr(from) : "";
  std::string best;
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find_first_of("\r\n", start);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(start, end - start);
    if (line.find_first_not_of(" \t") != std::string::npos) best = line;
    start = end + 1;
  }
  return best;
}

Child run_child(const std::vector<std::string>& argv, const std::string& cwd, const std::string& log) {
  Child out;
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd < 0) {
    out.error = log + ": cannot be opened (" + std::strerror(errno) + ")";
    return out;
  }
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid == 0) {  // only async-signal-safe calls from here to exec
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) ::_exit(137);
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    const int devnull = ::open("/dev/null", O_RDONLY);
    if (devnull >= 0) ::dup2(devnull, 0);
    if (::chdir(cwd.c_str()) != 0) ::_exit(126);
    ::execv(args[0], args.data());
    ::_exit(127);
  }
  ::close(fd);
  if (pid < 0) {
    out.error = std::string("cannot start a process (") + std::strerror(errno) + ")";
    return out;
  }
  out.started = true;
  while (::waitpid(pid, &out.status, 0) < 0 && errno == EINTR) {
  }
  return out;
}

std::string describe_exit(int status) {
  if (WIFSIGNALED(status)) return "killed by signal " + std::to_string(WTERMSIG(status));
  return "exit status " + std::to_string(WEXITSTATUS(status));
}

std::vector<Point> prepare_points(const Spec& spec, const std::string& dir, const RunSettings& settings) {
  std::vector<Point> points = expand_points(spec, settings.quick);
  fs::create_directories(fs::path(dir) / "points");
  for (const Point& p : points) {
    const fs::path folder = fs::path(dir) / "points" / p.name;
    const std::string case_text = case_to_json(p.c).dump(2) + "\n";
    // A point whose case changed (another spec, --quick or not) starts afresh: its checkpoint
    // and results belong to the old case (koi simulate would refuse the checkpoint anyway).
    // The folder is renamed away first (atomic), so a kill while it is being removed cannot leave
    // the new case beside the old checkpoint.
    if (fs::exists(folder / "case.json") && read_text(folder / "case.json") != case_text) {
      const fs::path stale = fs::path(dir) / "points" / ("." + p.name + ".stale");
      fs::remove_all(stale);
      fs::rename(folder, stale);
      fs::remove_all(stale);
    }
    fs::create_directories(folder);
    if (!fs::exists(folder / "case.json")) write_file_atomic((folder / "case.json").string(), case_text);
    std::string cmd = "#!/bin/sh\n# koi study ";
    cmd += spec.name;
    cmd += ", point ";
    cmd += p.name;
    cmd += ": rerun it alone with this file (from anywhere)\ncd \"$(dirname \"$0\")/../..\" && exec";
    for (const std::string& a : point_argv(settings, p.name)) cmd += " " + shell_quote(a);
    cmd += "\n";
    if (!fs::exists(folder / "command.sh") || read_text(folder / "command.sh") != cmd) {
      write_file_atomic((folder / "command.sh").string(), cmd);
      fs::permissions(folder / "command.sh", fs::perms::owner_exec | fs::perms::group_exec | fs::perms::others_exec,
                      fs::perm_options::add);
    }
  }
  return points;
}

RunSummary run_points(const Spec& spec, const std::string& dir, const RunSettings& settings) {
  const std::vector<Point> points = prepare_points(spec, dir, settings);
  RunSummary sum;
  sum.total = static_cast<int>(points.size());
  std::vector<const Point*> todo;
  for (const Point& p : points) {
    if (fs::exists(fs::path(dir) / "points" / p.name / "result.json"))
      ++sum.skipped;  // finished: result.json is the last file koi simulate writes
    else
      todo.push_back(&p);
  }
  std::mutex m;
  std::size_t next = 0;
  int running = 0;
  double busy_s = 0.0;  // wall time of the points finished in this run
  auto report = [&] {  // with m held
    if (!settings.progress) return;
    const int done = sum.skipped + sum.finished;
    const int left = sum.total - done - sum.failed;
    double eta = -1.0;
    if (sum.finished > 0) {
      // Points still to run at the mean wall time of those finished in this run, `jobs` at once.
      eta = busy_s / sum.finished * left / std::max(1, settings.jobs);
    }
    settings.progress(done, running, sum.failed, sum.total, eta);
  };
  auto stopped = [&] { return settings.stop && settings.stop->load(); };
  auto worker = [&] {
    while (true) {
      const Point* p = nullptr;
      {
        std::lock_guard<std::mutex> lock(m);
        if (next >= todo.size() || stopped()) return;
        p = todo[next++];
        ++running;
        report();
      }
      const fs::path folder = fs::path(dir) / "points" / p->name;
      fs::remove(folder / "failed.txt");
      const fs::path log = folder / "koi.log";
      const std::size_t log_from = fs::exists(log) ? fs::file_size(log) : 0;
      {
        std::ofstream l(log, std::ios::app);
        l << "== koi study " << spec.name << ": running points/" << p->name << "/command.sh\n";
      }
      const auto start = std::chrono::steady_clock::now();
      const Child c = run_child(point_argv(settings, p->name), dir, log.string());
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const bool ok = c.started && WIFEXITED(c.status) && WEXITSTATUS(c.status) == 0 && fs::exists(folder / "result.json");
      // Ctrl-C reaches the children too (one process group): koi simulate checkpoints and exits
      // 130, which is an interruption to resume, not a failure.
      const bool interrupted = c.started && stopped() && !ok;
      std::string reason;
      if (!ok && !interrupted) {
        reason = c.started ? last_line(log, log_from) : c.error;
        if (c.started) reason = (reason.empty() ? "" : reason + " ") + "(" + describe_exit(c.status) + "; log: points/" + p->name + "/koi.log)";
        write_file_atomic((folder / "failed.txt").string(), reason + "\n");
      }
      std::lock_guard<std::mutex> lock(m);
      --running;
      if (ok) {
        ++sum.finished;
        busy_s += wall;
      } else if (interrupted) {
        sum.interrupted = true;
      } else {
        ++sum.failed;
      }
      report();
    }
  };
  std::vector<std::thread> pool;
  for (int j = 0; j < std::max(1, settings.jobs); ++j) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  if (stopped()) sum.interrupted = true;
  return sum;
}

}  // namespace koi::study
