#include "cbtrl/distributed/process.h"

#include <charconv>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <iostream>

#include <CLI/CLI.hpp>

namespace cbtrl::distributed {

namespace {
volatile std::sig_atomic_t g_stop = 0;
extern "C" void onStopSignal(int) { g_stop = 1; }
}  // namespace

std::string binaryName(Role role) {
  switch (role) {
    case Role::Actor:
      return "cbtrl-actor";
    case Role::Learner:
      return "cbtrl-learner";
    case Role::Feasibility:
      return "cbtrl-feasibility";
  }
  return "cbtrl-?";
}

void installStopHandlers() {
  struct sigaction sa {};
  sa.sa_handler = onStopSignal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

bool stopRequested() { return g_stop != 0; }

training::TrainConfig loadProcessConfig(const ProcessOptions& options) {
  training::TrainConfig config = training::loadTrainConfig(options.config_path, options.overrides);
  if (options.seed) config.seed = *options.seed;
  return config;
}

std::string runPartition(const std::string& run_id) { return "cbtrl-run:" + run_id; }

std::uint64_t stableHash(std::string_view text) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (const unsigned char c : text) h = (h ^ c) * 0x100000001b3ULL;
  return h;
}

transport::TransportOptions transportOptions(const ProcessOptions& options) {
  transport::TransportOptions t;
  t.domain_id = options.domain;
  t.profiles_file = options.profiles;
  t.name = "cbtrl/" + options.id;
  t.partition = runPartition(options.run_id);
  t.shared_memory = options.shared_memory;
  t.security_dir = options.security_dir;
  t.network = options.network;
  t.interface_address = options.interface_address;
  t.discovery_servers = options.discovery_servers;
  t.discovery_timeout = std::chrono::seconds(options.discovery_timeout_seconds);
  t.security_role = options.role == Role::Actor ? "actor" : options.role == Role::Learner ? "learner" : "feasibility";
  return t;
}

int processMain(Role role, int argc, char** argv) {
  const std::string name = binaryName(role);
  ProcessOptions o;
  CLI::App app;
  switch (role) {
    case Role::Actor:
      app.description(
          "An actor of a distributed cbtrl run: steps environments under the behaviour tree with the newest "
          "policies and estimators it has received, and publishes the transitions in batches.");
      break;
    case Role::Learner:
      app.description(
          "The learner of a distributed cbtrl run and its coordinator: runs the stages, trains each "
          "controller on the actors' transitions, publishes versioned weights, and writes the run directory "
          "(metrics, checkpoints, evaluation, plots).");
      break;
    case Role::Feasibility:
      app.description(
          "The feasibility trainer of a distributed cbtrl run: keeps the dataset of all transitions on disk "
          "(append-only), trains the estimators Q_i and publishes versioned estimators.");
      break;
  }
  app.name(name);
  app.add_option("--config", o.config_path, "training config (configs/<env>/<method>.yaml)")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--set", o.overrides, "override a config value: KEY=VALUE (repeatable)")->allow_extra_args(false);
  app.add_option("--run-dir", o.run_dir, "the run directory all processes write into")->required();
  app.add_option("--domain", o.domain, "DDS domain id (0..232; env CBTRL_DOMAIN)")->check(CLI::Range(0, 232));
  app.add_option("--run-id", o.run_id,
                 "run id, the same for every process of a run (default: the run directory's absolute path; env CBTRL_RUN_ID)");
  app.add_option("--profiles", o.profiles, "Fast DDS XML profiles (default: shared memory + UDP on 127.0.0.1)");
  app.add_option("--security", o.security_dir,
                 "DDS Security: the directory scripts/make-certs.sh made (this role's certificate, key and permissions)")
      ->check(CLI::ExistingDirectory);
  bool no_shared_memory = false;
  app.add_flag("--no-shared-memory", no_shared_memory,
               "with the default transport: UDP on 127.0.0.1 only (a process restarted after a kill; docs/reliability.md)");
  std::string network = "local", discovery;
  app.add_option("--network", network,
                 "local: this host only (shared memory + UDP on 127.0.0.1); udp: UDPv4 on --interface, no shared memory, "
                 "for processes on other hosts (env CBTRL_NETWORK)");
  app.add_option("--interface", o.interface_address,
                 "network udp: the IPv4 address of the interface to use (default all; env CBTRL_INTERFACE)");
  app.add_option("--discovery-server", discovery,
                 "network udp: discover the others through Fast DDS Discovery Servers IP:PORT[;IP:PORT...] instead of "
                 "multicast (env CBTRL_DISCOVERY_SERVER)");
  app.add_option("--discovery-timeout", o.discovery_timeout_seconds,
                 "seconds to wait for a Discovery Server to answer before ending with an error")
      ->check(CLI::PositiveNumber);
  std::uint64_t seed = 0;
  auto* seed_opt = app.add_option("--seed", seed, "override the config's seed");
  if (role == Role::Actor) {
    app.add_option("--id", o.id, "this actor's name, unique in the run (default actor-<index>)");
    app.add_option("--index", o.index, "this actor's index (seeds its environments)")->check(CLI::NonNegativeNumber);
    app.add_option("--actors", o.actors,
                   "actors in the run: each collects its share of a PPO batch per policy version (env CBTRL_ACTORS)")
        ->check(CLI::NonNegativeNumber);
    app.add_option("--rejoin-after", o.rejoin_seconds,
                   "seconds a peer may stay unmatched (a reader of its transitions, a writer of networks or control) before "
                   "the actor joins again as a new participant (0: never)")
        ->check(CLI::NonNegativeNumber);
    app.add_option(
        "--supersedes", o.supersedes,
        "the id of an actor that died and that this one replaces (its own id must differ); its environments are seeded anew");
  } else {
    app.add_option("--actors", o.actors, "actors to wait for at the end (0: those that reported; env CBTRL_ACTORS)")
        ->check(CLI::NonNegativeNumber);
  }
  if (role == Role::Feasibility) {
    app.add_option("--rejoin-after", o.rejoin_seconds,
                   "seconds without the learner's run control before the trainer joins again as a new participant (0: never)")
        ->check(CLI::NonNegativeNumber);
  }
  if (role == Role::Learner) {
    app.add_option("--stall-timeout", o.stall_seconds,
                   "seconds a stage may go without transitions before the run ends with an error (0: no limit)")
        ->check(CLI::NonNegativeNumber);
    app.add_option("--incarnation", o.incarnation,
                   "k > 0: the learner's k-th restart in this run: it goes on from the run directory's last finished stage "
                   "(progress.json and the checkpoints), its policy versions from k * 10^9")
        ->check(CLI::Range(0, 1000));
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  if (*seed_opt) o.seed = seed;
  // The environment gives what the flags do not (a container's entrypoint, a Kubernetes manifest).
  const auto fromEnv = [&](const char* flag, const char* var, std::string& value) {
    if (app.count(flag) == 0 && std::getenv(var)) value = std::getenv(var);
  };
  fromEnv("--network", "CBTRL_NETWORK", network);
  fromEnv("--interface", "CBTRL_INTERFACE", o.interface_address);
  fromEnv("--discovery-server", "CBTRL_DISCOVERY_SERVER", discovery);
  fromEnv("--run-id", "CBTRL_RUN_ID", o.run_id);
  const auto numberFromEnv = [&](const char* flag, const char* var, int& value, int low, int high) {
    if (app.count(flag) != 0 || !std::getenv(var)) return true;
    const std::string text = std::getenv(var);
    int v = 0;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
    if (ec != std::errc() || end != text.data() + text.size() || v < low || v > high) {
      std::cerr << name << ": " << var << "=" << text << ": expected a whole number " << low << ".." << high << std::endl;
      return false;
    }
    value = v;
    return true;
  };
  if (!numberFromEnv("--domain", "CBTRL_DOMAIN", o.domain, 0, 232) ||
      !numberFromEnv("--actors", "CBTRL_ACTORS", o.actors, 0, 4096)) {
    return 2;
  }
  try {
    o.network = transport::parseNetwork(network);
    if (!discovery.empty()) {
      o.discovery_servers = transport::parseDiscoveryServers(discovery);
      if (o.network == transport::Network::Local) o.network = transport::Network::Udp;  // a server is never on shared memory
    }
  } catch (const std::exception& e) {
    std::cerr << name << ": " << e.what() << std::endl;
    return 2;
  }
  o.shared_memory = !no_shared_memory;
  o.role = role;
  if (o.id.empty())
    o.id = role == Role::Actor ? "actor-" + std::to_string(o.index) : role == Role::Learner ? "learner" : "feasibility";
  if (o.run_id.empty()) o.run_id = std::filesystem::absolute(o.run_dir).lexically_normal().string();
  installStopHandlers();
  try {
    switch (role) {
      case Role::Actor:
        return runActor(o);
      case Role::Learner:
        return runLearner(o);
      case Role::Feasibility:
        return runFeasibility(o);
    }
  } catch (const std::exception& e) {
    std::cerr << name << " " << o.id << ": error: " << e.what() << std::endl;
  }
  return 1;
}

}  // namespace cbtrl::distributed
