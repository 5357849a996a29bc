#include "cbtrl/distributed/launcher.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstring>
#include <deque>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "cbtrl/analysis/convergence.h"
#include "cbtrl/btxml/xml_loader.h"
#include "cbtrl/distributed/live_status.h"
#include "cbtrl/distributed/message_checks.h"
#include "cbtrl/distributed/process.h"
#include "cbtrl/distributed/progress_line.h"
#include "cbtrl/distributed/run_end.h"
#include "cbtrl/io/bounded_file.h"
#include "cbtrl/training/run_files.h"
#include "cbtrl/training/run_setup.h"
#include "cbtrl/training/violation_log.h"
#include "cbtrl/training/train_config.h"
#include "cbtrl/training/trainer.h"
#include "cbtrl/transport/transport.h"

namespace cbtrl::distributed {

namespace {

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

struct Child {
  std::string name;  // "learner", "feasibility", "actor-0", ...
  std::string binary;
  pid_t pid = -1;
  bool running = false;
  int status = 0;
  std::filesystem::path log;
  std::vector<std::string> args;
  Role role = Role::Actor;
  int restarts_left = 0;
  std::string base_name;  // actors: the first incarnation's id; a restart is <base>.r<k>
  int incarnation = 0;
  double cpu_seconds = 0;  // user + system time of every process that ran under this name
};

// Sets `flag`'s value in an argument list, adding the pair if it is absent.
void setArgument(std::vector<std::string>& args, const std::string& flag, const std::string& value) {
  const auto it = std::find(args.begin(), args.end(), flag);
  if (it != args.end() && it + 1 != args.end()) {
    *(it + 1) = value;
  } else {
    args.push_back(flag);
    args.push_back(value);
  }
}

// fork + exec with the output in the child's log; the child dies with the launcher.
pid_t spawn(const std::string& path, const std::vector<std::string>& args, const std::filesystem::path& log,
            bool append = false) {
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error(std::string("fork failed: ") + std::strerror(errno));
  if (pid > 0) return pid;
  ::prctl(PR_SET_PDEATHSIG, SIGTERM);
  if (::getppid() != parent) ::_exit(127);
  const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | (append ? O_APPEND : O_TRUNC) | O_CLOEXEC, 0644);
  if (fd >= 0) {
    ::dup2(fd, STDOUT_FILENO);
    ::dup2(fd, STDERR_FILENO);
  }
  std::vector<char*> argv;
  argv.push_back(const_cast<char*>(path.c_str()));
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  ::execv(path.c_str(), argv.data());
  std::fprintf(stderr, "cannot execute %s: %s\n", path.c_str(), std::strerror(errno));
  ::_exit(127);
}

std::string describeExit(int status) {
  if (WIFEXITED(status)) return "exit code " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) {
    const int sig = WTERMSIG(status);
    const char* name = ::sigabbrev_np(sig);
    return "killed by signal " + std::to_string(sig) + (name ? std::string(" (SIG") + name + ")" : "");
  }
  return "status " + std::to_string(status);
}

std::string lastLines(const std::filesystem::path& path, int n) {
  std::ifstream in(path);
  std::deque<std::string> lines;
  for (std::string line; std::getline(in, line);) {
    lines.push_back(line);
    if (static_cast<int>(lines.size()) > n) lines.pop_front();
  }
  std::string out;
  for (const auto& l : lines) out += "    | " + l + "\n";
  return out;
}

// A Fast DDS shared-memory file is in use while its lock file is flock-ed by a
// live process.
bool lockHeld(const std::filesystem::path& lock) {
  const int fd = ::open(lock.c_str(), O_RDWR | O_CLOEXEC);
  if (fd < 0) return false;
  const bool held = ::flock(fd, LOCK_EX | LOCK_NB) != 0;
  ::close(fd);
  return held;
}

// Processes killed by a signal leave their Fast DDS shared-memory files in
// /dev/shm. Removes the participant segments whose lock no live process holds
// (what `fastdds shm clean` does) and this domain's port segments that no live
// process holds (those can be left without a lock file, which that tool misses).
void cleanSharedMemory(int domain) {
  const std::filesystem::path shm = "/dev/shm";
  std::error_code ec;
  const int first_port = 7400 + 250 * domain, end_port = first_port + 250;
  std::vector<std::filesystem::path> remove;
  for (const auto& e : std::filesystem::directory_iterator(shm, ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("fastrtps_port", 0) == 0) {
      const std::string digits = name.substr(13, name.find_first_not_of("0123456789", 13) - 13);
      if (digits.empty() || digits.size() != name.size() - 13) continue;  // the port file itself, not its locks
      const int port = std::stoi(digits);
      if (port < first_port || port >= end_port) continue;
      if (lockHeld(shm / (name + "_el")) || lockHeld(shm / (name + "_sl"))) continue;
      for (const auto& f : {name, name + "_el", name + "_sl", "sem." + name + "_mutex"}) remove.push_back(shm / f);
    } else if (name.rfind("fastrtps_", 0) == 0 && name.size() == 9 + 16 + 3 && name.ends_with("_el")) {
      if (lockHeld(e.path())) continue;
      remove.push_back(e.path());
      remove.push_back(shm / name.substr(0, name.size() - 3));
    }
  }
  for (const auto& f : remove) std::filesystem::remove(f, ec);
}

volatile std::sig_atomic_t g_interrupted = 0;
extern "C" void onLauncherSignal(int) { g_interrupted = 1; }

// A line in a child's log where a new process of that name begins writing to it.
void markLog(const std::filesystem::path& log, const std::string& what) {
  std::ofstream(log, std::ios::app) << "---- cbtrl launch: " << what << " ----" << std::endl;
}

// What a resumed launch takes over from the launch before it (its launch.json).
struct PreviousLaunch {
  int launch = 0;                     ///< 0: the run's first launch
  int learner_incarnation = 0;        ///< of its last learner
  std::map<int, std::string> actors;  ///< actor index -> the id it last ran under
};

PreviousLaunch readPreviousLaunch(const std::filesystem::path& run_dir) {
  const std::filesystem::path file = run_dir / "launch.json";
  if (!std::filesystem::is_regular_file(file) || !std::filesystem::is_regular_file(run_dir / "config.yaml")) {
    throw std::runtime_error(run_dir.string() + " holds no launch (launch.json and config.yaml): nothing to resume");
  }
  if (std::filesystem::exists(run_dir / "train_summary.json")) {
    throw std::runtime_error(run_dir.string() + " holds a finished run (train_summary.json): nothing to resume");
  }
  PreviousLaunch p;
  try {
    const auto j = nlohmann::json::parse(io::readRegularFile(file, 1 << 20, "a launch record"));
    p.launch = j.value("launch", 0);
    p.learner_incarnation = j.value("learner_incarnation", 0);
    for (const auto& [name, process] : j.at("processes").items()) {
      if (!name.starts_with("actor-")) continue;
      p.actors[std::stoi(name.substr(6))] = name;  // actor-<index>[.suffix]
    }
  } catch (const std::exception& e) {
    throw std::runtime_error(file.string() + ": not a launch record: " + e.what());
  }
  return p;
}

}  // namespace

int domainFor(const std::filesystem::path& run_dir) {
  return 1 + static_cast<int>(stableHash(std::filesystem::absolute(run_dir).lexically_normal().string()) % 232);
}

int launch(const LaunchOptions& options) {
  LaunchOptions o = options;
  PreviousLaunch previous;
  if (o.resume) {
    // The run's own resolved config (the first launch's overrides and seed are in it).
    previous = readPreviousLaunch(o.run_dir);
    o.config_path = (o.run_dir / "config.yaml").string();
    o.overrides.clear();
    o.seed.reset();
  }
  const training::TrainConfig config = training::loadTrainConfig(o.config_path, o.overrides);
  const bool has_feasibility = config.method != training::Method::Standard;
  const int nodes = static_cast<int>(
      analysis::ConvergenceAnalysis(btxml::loadTreeFile(training::resolvePath(config.tree, config.source))).progression().size());
  if (o.actors < 1) throw std::runtime_error("cbtrl launch: --actors must be at least 1");
  if (!o.resume && std::filesystem::exists(o.run_dir) && !std::filesystem::is_empty(o.run_dir)) {
    throw std::runtime_error(o.run_dir.string() + " already holds files (" +
                             std::filesystem::directory_iterator(o.run_dir)->path().filename().string() +
                             ", ...): a launch needs a new run directory, or remove that one (or --resume it)");
  }
  if (o.resume) {
    // The stop it resumes from is over; the launch before may have died without cleaning up.
    std::filesystem::remove(o.run_dir / "interrupted.json");
    cleanSharedMemory(o.domain);
    std::cerr << "cbtrl launch: resuming " << o.run_dir.string() << " (launch " << previous.launch + 1 << " of this run)"
              << std::endl;
  }
  std::filesystem::create_directories(o.run_dir / "logs");
  const std::string run_id = std::filesystem::absolute(o.run_dir).lexically_normal().string();

  std::vector<std::string> common = {
      "--config", o.config_path, "--run-dir", o.run_dir.string(), "--domain", std::to_string(o.domain), "--run-id", run_id};
  if (o.seed) common.insert(common.end(), {"--seed", std::to_string(*o.seed)});
  for (const auto& s : o.overrides) common.insert(common.end(), {"--set", s});
  if (!o.profiles.empty()) common.insert(common.end(), {"--profiles", o.profiles});
  if (!o.security_dir.empty()) common.insert(common.end(), {"--security", o.security_dir});
  if (!o.shared_memory) common.push_back("--no-shared-memory");
  std::vector<Child> children;
  auto add = [&](const std::string& name, Role role, std::vector<std::string> extra) {
    Child c;
    c.name = name;
    c.role = role;
    c.binary = (o.bin_dir / binaryName(role)).string();
    if (!std::filesystem::exists(c.binary)) throw std::runtime_error("cbtrl launch: " + c.binary + " not found (build it first)");
    c.log = o.run_dir / "logs" / (name + ".log");
    c.args = common;
    c.args.insert(c.args.end(), extra.begin(), extra.end());
    if (o.resume) markLog(c.log, "resumed (launch " + std::to_string(previous.launch + 1) + " of this run)");
    c.pid = spawn(c.binary, c.args, c.log, o.resume);
    c.running = true;
    children.push_back(std::move(c));
  };

  struct sigaction sa {};
  sa.sa_handler = onLauncherSignal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  // A resumed run's learner is its next incarnation: it goes on from the last finished stage.
  std::vector<std::string> learner_args = {"--actors", std::to_string(o.actors), "--stall-timeout",
                                           std::to_string(o.stall_seconds)};
  if (o.resume) learner_args.insert(learner_args.end(), {"--incarnation", std::to_string(previous.learner_incarnation + 1)});
  add("learner", Role::Learner, learner_args);
  children.back().restarts_left = o.learner_restarts;
  children.back().incarnation = o.resume ? previous.learner_incarnation + 1 : 0;
  if (has_feasibility) {
    add("feasibility", Role::Feasibility, {"--actors", std::to_string(o.actors)});
    children.back().restarts_left = o.feasibility_restarts;
  }
  for (int i = 0; i < o.actors; ++i) {
    // A resumed run's actors are new senders (their sequence numbers start at 0
    // again, and the trainer's log holds their predecessors' batches), so new ids.
    const std::string id = "actor-" + std::to_string(i) + (o.resume ? ".resume" + std::to_string(previous.launch + 1) : "");
    std::vector<std::string> actor_args = {"--id", id, "--index", std::to_string(i), "--actors", std::to_string(o.actors)};
    if (const auto before = previous.actors.find(i); o.resume && before != previous.actors.end()) {
      actor_args.insert(actor_args.end(), {"--supersedes", before->second});
    }
    add(id, Role::Actor, actor_args);
    children.back().restarts_left = o.actor_restarts;
    children.back().base_name = children.back().name;
  }
  auto writeLaunchFile = [&] {
    nlohmann::ordered_json j;
    j["config"] = o.config_path;
    j["domain"] = o.domain;
    j["run_id"] = run_id;
    j["launch"] = o.resume ? previous.launch + 1 : 0;
    j["learner_incarnation"] = children.front().incarnation;
    for (const auto& c : children) {
      j["processes"][c.name] = {{"pid", c.pid}, {"binary", c.binary}, {"log", c.log.string()}};
      if (c.cpu_seconds > 0) j["processes"][c.name]["cpu_seconds"] = c.cpu_seconds;
    }
    training::writeFileAtomically(o.run_dir / "launch.json", j.dump(2) + "\n");
  };
  writeLaunchFile();
  std::cerr << "cbtrl launch: " << children.size() << " processes on DDS domain " << o.domain << ", run directory "
            << o.run_dir.string() << " (logs in " << (o.run_dir / "logs").string() << ")" << std::endl;

  transport::TransportOptions t;
  t.domain_id = o.domain;
  t.profiles_file = o.profiles;
  t.name = "cbtrl/launcher";
  t.security_dir = o.security_dir;
  t.security_role = "launcher";
  t.shared_memory = o.shared_memory;
  t.partition = runPartition(run_id);
  // The launcher's own participant, closed before the shared-memory clean-up.
  struct View {
    explicit View(const transport::TransportOptions& t) : participant(t), stats_in(participant), control_in(participant) {}
    transport::Participant participant;
    transport::StatsSubscriber stats_in;
    transport::ControlSubscriber control_in;
  };
  auto view = std::make_unique<View>(t);
  transport::StatsSubscriber& stats_in = view->stats_in;
  transport::ControlSubscriber& control_in = view->control_in;
  std::map<std::string, transport::ProcessStats> stats;
  bool run_stopping = false;  // the learner published stop: actors and the trainer may end now

  auto signalAll = [&](int sig) {
    for (const auto& c : children) {
      if (c.running) ::kill(c.pid, sig);
    }
  };
  auto reap = [&](bool block) {
    for (auto& c : children) {
      if (!c.running) continue;
      int status = 0;
      rusage usage{};
      const pid_t r = ::wait4(c.pid, &status, block ? 0 : WNOHANG, &usage);
      if (r == c.pid) {
        c.running = false;
        c.status = status;
        c.cpu_seconds += static_cast<double>(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
                         1e-6 * static_cast<double>(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
      }
    }
  };
  auto anyRunning = [&] {
    for (const auto& c : children) {
      if (c.running) return true;
    }
    return false;
  };
  // Stops every process: SIGTERM (a clean stop), then SIGKILL after the grace period.
  bool killed = false;
  auto stopAll = [&](std::chrono::seconds grace) {
    signalAll(SIGTERM);
    const auto end = Clock::now() + grace;
    while (anyRunning() && Clock::now() < end) {
      reap(false);
      std::this_thread::sleep_for(20ms);
    }
    if (anyRunning()) {
      signalAll(SIGKILL);
      killed = true;
      reap(true);
    }
  };

  const auto started = Clock::now();
  RunShape shown;  // what statistics must fit to be shown (their consumers report the rest)
  shown.stages = static_cast<int>(config.stages.size());
  shown.nodes = nodes;
  shown.environments = config.num_envs;
  LiveStatus live(o.run_dir, nodes);
  ProgressLine progress(config, o.actors);
  auto last_live = Clock::now() - 1s;
  auto writeLive = [&] {
    std::vector<ProcessState> states;
    for (const auto& c : children) {
      const int code = c.running               ? -1
                       : WIFEXITED(c.status)   ? WEXITSTATUS(c.status)
                       : WIFSIGNALED(c.status) ? 128 + WTERMSIG(c.status)
                                               : -1;
      states.push_back({c.name, c.pid, c.running, code});
    }
    live.write(stats, states, std::chrono::duration<double>(Clock::now() - started).count());
    last_live = Clock::now();
  };
  std::string failure;
  bool learner_done = false;
  bool restarted_after_a_signal = false;  // its predecessor's shared memory is left to clean up
  auto last_line = Clock::now();
  const auto learner_end_grace = 60s;
  Clock::time_point learner_end{};
  while (anyRunning()) {
    for (auto& s : stats_in.take(100ms)) {
      if (!statsProblem(s, shown).empty()) continue;  // the view shows only what fits the run
      progress.heard(s.process, std::chrono::duration<double>(Clock::now() - started).count());
      stats[s.process] = std::move(s);
    }
    for (const auto& c : control_in.take(0ms)) run_stopping = run_stopping || (c.run == run_id && c.stop);
    reap(false);
    for (auto& c : children) {
      if (c.running) continue;
      const bool ok = WIFEXITED(c.status) && WEXITSTATUS(c.status) == 0;
      if (!ok && c.restarts_left > 0 && !run_stopping && !learner_done && !g_interrupted) {
        // Its dataset is on disk and its estimators checkpointed: a new one goes on from them.
        --c.restarts_left;
        std::cerr << "cbtrl launch: " << c.name << " (pid " << c.pid << ") died: " << describeExit(c.status)
                  << "; restarting it (" << c.restarts_left << " restarts left)" << std::endl;
        restarted_after_a_signal = restarted_after_a_signal || WIFSIGNALED(c.status);
        markLog(c.log, "restarted after " + describeExit(c.status));
        // Its predecessor may have died inside a write to a peer's shared-memory
        // port, which Fast DDS 2.9 does not recover: the new one talks over UDP.
        if (WIFSIGNALED(c.status) && std::find(c.args.begin(), c.args.end(), "--no-shared-memory") == c.args.end()) {
          c.args.push_back("--no-shared-memory");
        }
        // An actor comes back under a new id that supersedes the dead one: its
        // batches are counted apart (sequence numbers from 0 again), and the
        // consumers stop waiting for its predecessor, whose last batches died with it.
        // A learner comes back as the run's next incarnation: it goes on from the
        // last finished stage, with versions above its predecessors'.
        if (c.role == Role::Learner) setArgument(c.args, "--incarnation", std::to_string(++c.incarnation));
        if (c.role == Role::Actor) {
          const std::string dead = c.name;
          c.name = c.base_name + ".r" + std::to_string(++c.incarnation);
          setArgument(c.args, "--id", c.name);
          setArgument(c.args, "--supersedes", dead);
          std::cerr << "cbtrl launch: " << dead << " comes back as " << c.name << std::endl;
        }
        c.pid = spawn(c.binary, c.args, c.log, true);
        c.running = true;
        c.status = 0;
        writeLaunchFile();
        continue;
      }
      if (c.name == "learner" && ok) {
        if (!learner_done) learner_end = Clock::now();
        learner_done = true;
        continue;
      }
      if (ok && !learner_done && !run_stopping) {
        // It ended as told by the learner's stop, which this process's own control
        // reader may not have yet: under load its match to the learner's writer can
        // lag an actor's (a resumed launch with nothing to train stops its actors at
        // once; one CI run under ASan failed so, 2026-12-25). The learner
        // publishes its control again every 500 ms.
        const auto until = Clock::now() + 5s;
        while (!run_stopping && Clock::now() < until) {
          for (const auto& m : control_in.take(100ms)) run_stopping = run_stopping || (m.run == run_id && m.stop);
        }
      }
      if (ok && (learner_done || run_stopping)) continue;
      // Actors and the trainer end only after the learner's stop: earlier is a failure, unless interrupted.
      if (failure.empty() && !g_interrupted) {
        failure = c.name + " (" + std::filesystem::path(c.binary).filename().string() + ", pid " + std::to_string(c.pid) + ") " +
                  (ok ? "ended before the run was done" : "died: " + describeExit(c.status)) + "\n  last lines of " +
                  c.log.string() + ":\n" + lastLines(c.log, 8);
      }
    }
    if (!failure.empty() || g_interrupted) break;
    if (learner_done && Clock::now() - learner_end > learner_end_grace) {
      failure = "the learner finished, but some processes did not end within " + std::to_string(learner_end_grace.count()) + " s";
      break;
    }
    if (Clock::now() - last_live > 250ms) writeLive();  // four times a second: a short run still shows
    if (o.progress && Clock::now() - last_line > 1s) {
      std::cerr << "[" << static_cast<long>(std::chrono::duration<double>(Clock::now() - started).count()) << " s] "
                << progress.line(stats, std::chrono::duration<double>(Clock::now() - started).count()) << std::endl;
      last_line = Clock::now();
    }
  }
  if (anyRunning()) stopAll(15s);
  reap(true);
  for (auto& s : stats_in.take(200ms)) {
    if (statsProblem(s, shown).empty()) stats[s.process] = std::move(s);  // the final reports, if still on their way
  }
  writeLive();
  for (const auto& c : children) {
    if (WIFSIGNALED(c.status)) killed = true;
  }
  killed = killed || restarted_after_a_signal;
  view.reset();
  if (killed) cleanSharedMemory(o.domain);
  if (!failure.empty()) {
    std::cerr << "cbtrl launch: " << failure << "cbtrl launch: stopped every other process; the run failed" << std::endl;
    return 1;
  }
  if (g_interrupted) {
    // A signal after the learner's final evaluation had ended: the run is complete.
    if (std::filesystem::exists(std::filesystem::path(o.run_dir) / "train_summary.json") &&
        !std::filesystem::exists(std::filesystem::path(o.run_dir) / "interrupted.json")) {
      std::cerr << "cbtrl launch: interrupted after the learner finished; the run is complete (train_summary.json)" << std::endl;
      return 130;
    }
    const std::optional<training::Interruption> at = training::readInterruption(o.run_dir);
    std::cerr << "cbtrl launch: interrupted; every process stopped; "
              << (at ? "the checkpoints hold the partial policy of " + at->describe() + " (interrupted.json)"
                     : std::string("the checkpoints of the finished stages are kept"))
              << std::endl;
    return 130;
  }
  // A normal end: each process must have exited 0.
  for (const auto& c : children) {
    if (!(WIFEXITED(c.status) && WEXITSTATUS(c.status) == 0)) {
      std::cerr << "cbtrl launch: " << c.name << " ended with " << describeExit(c.status) << "\n" << lastLines(c.log, 8);
      return 1;
    }
  }
  // One violations.csv as the single-process trainer writes, from every actor's own file.
  training::mergeViolationLogs(o.run_dir / "actors", o.run_dir / "violations.csv");
  // Which process the run waited on: each one's CPU seconds beside the wall time (also in launch.json).
  writeLaunchFile();
  std::cerr << "cbtrl launch: CPU seconds over " << std::chrono::duration<double>(Clock::now() - started).count() << " s wall:";
  for (const auto& c : children) std::cerr << " " << c.name << " " << std::fixed << std::setprecision(1) << c.cpu_seconds;
  std::cerr << std::defaultfloat << std::endl;
  std::cerr << "cbtrl launch: done; " << (o.run_dir / "train_summary.json").string() << std::endl;
  return 0;
}

}  // namespace cbtrl::distributed
