// The local mode: the sweep's points as child `dem-sim run ... --continue` processes, `jobs`
// at once. Processes, not threads: a point that crashes or is killed takes only itself down.
// The children die with the sweep (PR_SET_PDEATHSIG): a kill -9 of the sweep leaves every log
// cut at its last commit, which the same command resumes, ending as if never interrupted.
#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <thread>

#include "log_manifest.h"
#include "log_reader.h"
#include "scene/scene.h"
#include "sweep/sweep.h"

namespace dem {

namespace fs = std::filesystem;

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_stop(int) { g_stop = 1; }

using Clock = std::chrono::steady_clock;

struct Child {
  pid_t pid;
  std::size_t point;
};

std::string log_status(const std::string& db) {
  try {
    const auto keys = events::LogReader(db).run();
    const auto it = keys.find(events::run_key::status);
    return it == keys.end() ? "" : it->second;
  } catch (const std::exception& e) {
    return std::string("unreadable log: ") + e.what();
  }
}

// The last "dem-sim: ... NN %" progress line of a point's output, as a fraction.
double progress_of(const std::string& txt) {
  std::ifstream in(txt, std::ios::ate);
  const std::streamoff size = in.tellg();
  if (size <= 0) return 0;
  const std::streamoff from = std::max<std::streamoff>(0, size - 400);
  in.seekg(from);
  std::string tail((std::istreambuf_iterator<char>(in)), {});
  const auto pct = tail.rfind(" %  step ");
  if (pct == std::string::npos) return 0;
  const auto start = tail.rfind("dem-sim:", pct);
  if (start == std::string::npos) return 0;
  return std::atof(tail.c_str() + start + 8) / 100;
}

// The last line of a point's output: why it failed.
std::string last_line(const std::string& txt) {
  std::ifstream in(txt);
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty() && line.rfind("== ", 0) != 0) last = line;
  return last;
}

std::string duration(double s) {
  char b[32];
  const long t = static_cast<long>(s + 0.5);
  if (t >= 3600) std::snprintf(b, sizeof b, "%ldh%02ldm", t / 3600, t / 60 % 60);
  else if (t >= 60) std::snprintf(b, sizeof b, "%ldm%02lds", t / 60, t % 60);
  else std::snprintf(b, sizeof b, "%lds", t);
  return b;
}

}  // namespace

int run_sweep_local(const SweepPlan& plan, const SweepOptions& o) {
  write_points(plan, o.out);
  // One sweep per DIR. The lock's file stays open in the children, so a second sweep also waits
  // for the runs of one that was killed.
  const std::string lock_path = o.out + "/.sweep.lock";
  const int lock = ::open(lock_path.c_str(), O_RDWR | O_CREAT, 0644);
  if (lock < 0) throw SceneError(lock_path + ": cannot create (" + std::strerror(errno) + ")");
  if (::flock(lock, LOCK_EX | LOCK_NB) != 0) {
    std::cerr << "dem-sim: another sweep (or its runs) is using " << o.out << "; waiting for it\n";
    if (::flock(lock, LOCK_EX) != 0) throw SceneError(lock_path + ": cannot lock");
  }
  if (!::getenv("OMP_WAIT_POLICY")) ::setenv("OMP_WAIT_POLICY", "passive", 1);  // N runs share the cores

  std::map<std::string, PointState> states = read_manifest(o.out);
  std::vector<std::size_t> todo;
  std::vector<bool> force(plan.points.size(), false);
  for (std::size_t i = 0; i < plan.points.size(); ++i) {
    const SweepPoint& p = plan.points[i];
    const std::string db = point_dir(o.out, p) + "/run.db";
    PointState& s = states[p.id];
    const bool was_failed = s.status == "failed";
    const std::string status = fs::exists(db) ? log_status(db) : "";
    if (status == "completed") {
      s = {"completed", ""};
    } else if (status.rfind("stopped: unstable", 0) == 0 || status.rfind("unreadable log", 0) == 0 || was_failed) {
      if (o.retry_failed) {
        todo.push_back(i), force[i] = true, s = {"pending", ""};
      } else {
        s.status = "failed";
        if (s.reason.empty()) s.reason = status;
      }
    } else {
      todo.push_back(i);
      if (s.status != "interrupted") s = {"pending", ""};
    }
  }
  write_manifest(plan, o.out, states);
  auto count = [&](const std::string& st) {
    std::size_t n = 0;
    for (const SweepPoint& p : plan.points) n += states[p.id].status == st;
    return n;
  };
  std::cerr << "dem-sim: sweep of " << plan.points.size() << " points into " << o.out << ": " << count("completed")
            << " completed, " << count("failed") << " failed (" << (o.retry_failed ? "retried" : "not retried without --retry-failed")
            << "), " << todo.size() << " to run, " << o.jobs << " at once\n";

  struct sigaction sa {};
  sa.sa_handler = on_stop;
  sigemptyset(&sa.sa_mask);
  struct sigaction old_int {}, old_term {};
  sigaction(SIGINT, &sa, &old_int);
  sigaction(SIGTERM, &sa, &old_term);
  const pid_t self = ::getpid();
  const bool tty = ::isatty(STDERR_FILENO);
  const auto t0 = Clock::now();
  std::vector<Child> running;
  std::size_t next = 0, finished = 0;
  std::string last_progress;
  bool stopping = false;

  while (next < todo.size() || !running.empty()) {
    if (g_stop && !stopping) {
      stopping = true;  // no new points; the running ones checkpoint and stop (their Ctrl-C)
      for (const Child& c : running) ::kill(c.pid, SIGINT);
      std::cerr << "\ndem-sim: sweep interrupted: stopping the running points (the same command continues)\n";
    }
    while (!stopping && next < todo.size() && running.size() < static_cast<std::size_t>(o.jobs)) {
      const std::size_t i = todo[next++];
      const SweepPoint& p = plan.points[i];
      const std::vector<std::string> args = point_command(o, p, force[i]);
      const std::string txt = point_dir(o.out, p) + "/dem-sim.txt";
      {
        std::ofstream out(txt, std::ios::app);
        out << "== dem-sim";
        for (const auto& a : args) out << " " << a;
        out << "\n";
      }
      const pid_t pid = ::fork();
      if (pid < 0) throw SceneError(std::string("cannot start a point's dem-sim: ") + std::strerror(errno));
      if (pid == 0) {
        ::prctl(PR_SET_PDEATHSIG, SIGKILL);
        if (::getppid() != self) ::_exit(127);
        const int fd = ::open(txt.c_str(), O_WRONLY | O_APPEND | O_CREAT, 0644);
        if (fd >= 0) ::dup2(fd, STDOUT_FILENO), ::dup2(fd, STDERR_FILENO);
        std::vector<char*> argv{const_cast<char*>(o.dem_sim.c_str())};
        for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
        argv.push_back(nullptr);
        signal(SIGINT, SIG_DFL);
        signal(SIGTERM, SIG_DFL);
        ::execv(o.dem_sim.c_str(), argv.data());
        std::fprintf(stderr, "dem-sim: cannot run %s: %s\n", o.dem_sim.c_str(), std::strerror(errno));
        ::_exit(127);
      }
      running.push_back({pid, i});
      states[p.id] = {"running", ""};
      write_manifest(plan, o.out, states);
    }

    int wstatus = 0;
    const pid_t done = ::waitpid(-1, &wstatus, WNOHANG);
    if (done > 0) {
      for (std::size_t k = 0; k < running.size(); ++k) {
        if (running[k].pid != done) continue;
        const SweepPoint& p = plan.points[running[k].point];
        const std::string pd = point_dir(o.out, p);
        PointState& s = states[p.id];
        if (WIFEXITED(wstatus)) {
          const int rc = WEXITSTATUS(wstatus);
          const std::string status = rc == 2 ? "" : log_status(pd + "/run.db");
          if (rc == 0) s = {"completed", ""};
          else if (status.rfind("stopped: interrupted", 0) == 0) s = {"interrupted", status};
          else s = {"failed", rc == 2 ? last_line(pd + "/dem-sim.txt") : status.empty() ? last_line(pd + "/dem-sim.txt") : status};
        } else if (WIFSIGNALED(wstatus)) {
          const int sig = WTERMSIG(wstatus);
          const std::string name = std::string("killed by signal ") + std::to_string(sig) + " (" + strsignal(sig) + ")";
          if (sig == SIGKILL || sig == SIGINT || sig == SIGTERM || sig == SIGHUP)
            s = {"interrupted", name + "; the same command resumes it"};
          else
            s = {"failed", name};
        }
        ++finished;
        running.erase(running.begin() + static_cast<std::ptrdiff_t>(k));
        write_manifest(plan, o.out, states);
        break;
      }
      continue;  // reap the next at once
    }

    // The progress line: done, running, failed, and an ETA from the work done so far.
    double work = static_cast<double>(finished);
    for (const Child& c : running) work += progress_of(point_dir(o.out, plan.points[c.point]) + "/dem-sim.txt");
    const double elapsed = std::chrono::duration<double>(Clock::now() - t0).count();
    std::string eta = "ETA -";
    if (work > 0.01) eta = "ETA " + duration(elapsed / work * (static_cast<double>(todo.size()) - work));
    const std::string line = "sweep: " + std::to_string(count("completed")) + "/" + std::to_string(plan.points.size()) +
                             " done, " + std::to_string(running.size()) + " running, " + std::to_string(count("failed")) +
                             " failed, " + std::to_string(todo.size() - next) + " waiting";
    if (tty) std::cerr << "\r" << line << "  " << eta << "   " << std::flush;
    else if (line != last_progress) std::cerr << "dem-sim: " << line << "  " << eta << "\n";
    last_progress = line;
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  sigaction(SIGINT, &old_int, nullptr);
  sigaction(SIGTERM, &old_term, nullptr);
  if (tty) std::cerr << "\n";
  std::size_t left = 0;
  for (const SweepPoint& p : plan.points) {
    const PointState& s = states[p.id];
    if (s.status == "completed") continue;
    ++left;
    std::cerr << "dem-sim: " << p.id << " " << s.status << (s.reason.empty() ? "" : ": " + s.reason) << "\n";
  }
  std::cerr << "dem-sim: sweep: " << count("completed") << " of " << plan.points.size() << " points completed; manifest "
            << o.out << "/manifest.csv\n";
  ::close(lock);
  return left == 0 ? 0 : 1;
}

}  // namespace dem
