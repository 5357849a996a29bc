// Transport figures on this host (docs/performance.md): transition-batch
// throughput actor -> learner over the local-only transport, and the latency of
// one policy-weights broadcast of the warehouse network size (37-256-256-6250).
// Baselines: the same messages through a bare Fast DDS pair (bare_dds_pair.cpp),
// and the transport and the bare pair between two processes instead of two threads.
// A plain program rather than Google Benchmark: each figure needs two DDS
// participants and a receiver thread or process.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "bare_dds_pair.h"
#include "cbtrl/transport/transport.h"

using namespace cbtrl;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

namespace {

// A batch like an actor's: 8 envs x 64 steps of goal-reach-2d (4 observations, 25 actions).
rl::TransitionBatch goalReachBatch(int n) {
  rl::TransitionBatch b;
  b.observations = 4;
  b.mask_words = 1;
  for (int i = 0; i < n; ++i) {
    b.env.push_back(static_cast<std::uint32_t>(i % 8));
    b.episode.push_back(static_cast<std::uint64_t>(i / 100));
    b.node.push_back(2);
    for (int d = 0; d < 4; ++d) {
      b.obs.push_back(0.1f * static_cast<float>(d));
      b.next_obs.push_back(0.2f * static_cast<float>(d));
    }
    b.action.push_back(i % 25);
    b.reward.push_back(-0.01f);
    b.flags.push_back(0);
    b.mask.push_back((1u << 25) - 1);
    b.next_mask.push_back((1u << 25) - 1);
    b.log_prob.push_back(-3.2f);
    b.value.push_back(0.5f);
    b.conditions.push_back(1);
    b.next_conditions.push_back(1);
    b.policy_version.push_back(1);
    b.estimator_version.push_back(1);
  }
  return b;
}

double bytesOf(const rl::TransitionBatch& b) {
  return static_cast<double>(b.size()) * (4 + 8 + 4 + 8 * 4 + 4 + 4 + 1 + 8 + 4 + 4 + 16 + 16);
}

// CBTRL_BENCH_SECURITY=DIR (scripts/make-certs.sh): both sides secured, in the
// roles that own each end, to measure what DDS Security costs.
transport::TransportOptions optionsFor(int domain, const std::string& role) {
  transport::TransportOptions o;
  o.domain_id = domain;
  if (const char* dir = std::getenv("CBTRL_BENCH_SECURITY")) {
    o.security_dir = dir;
    o.security_role = role;
    o.partition = "cbtrl-run:bench";  // the permissions grant the run partitions only
  }
  return o;
}

void transitionThroughput(int domain, int batch_transitions, int batches) {
  transport::Participant learner_side(optionsFor(domain, "learner")), actor_side(optionsFor(domain, "actor"));
  transport::TransitionSubscriber in(learner_side);
  transport::TransitionPublisher out(actor_side, "bench");
  while (out.matchedReaders() == 0) std::this_thread::sleep_for(5ms);
  rl::TransitionBatch batch = goalReachBatch(batch_transitions);  // lent to each write, as an actor does
  std::atomic<int> received{0};
  std::thread reader([&] {
    while (received < batches) {
      for (auto& r : in.take(100ms)) {  // as a consumer does: the memory goes back for the next samples
        ++received;
        in.recycle(std::move(r.batch));
      }
    }
  });
  const auto start = Clock::now();
  for (int k = 0; k < batches; ++k) out.publish(batch);
  const double publish_s = std::chrono::duration<double>(Clock::now() - start).count();
  reader.join();
  const double s = std::chrono::duration<double>(Clock::now() - start).count();
  // The writer's history is bounded (64 batches): a slow reader holds the writer back.
  std::printf("transitions: %d batches of %d: %.0f batches/s, %.2fM transitions/s, %.0f MB/s (the writer done after %.0f%%)\n",
              batches, batch_transitions, batches / s, batches * static_cast<double>(batch_transitions) / s / 1e6,
              batches * bytesOf(batch) / s / 1e6, 100 * publish_s / s);
}

// Batches per second between two processes: `write` runs in one child, `read` in
// another, and the rate is from the writer's first write (`started`) to the
// reader's last take. Each child sends its time down a pipe (steady_clock is
// CLOCK_MONOTONIC, one clock for every process here). The parent holds no DDS
// entity, so each child starts from a clean fork. Timing from the first take()
// that returned data instead once gave 2.9e10 batches/s: a single take can return
// every batch at once.
double acrossProcesses(int batches, const std::function<void(const std::function<void()>&)>& write,
                       const std::function<void()>& read) {
  auto child = [](int fd, const std::function<void(const std::function<void()>&)>& body) {
    const pid_t pid = ::fork();
    if (pid != 0) return pid;
    auto stamp = [fd] {
      const std::int64_t now = Clock::now().time_since_epoch().count();
      if (::write(fd, &now, sizeof(now)) != sizeof(now)) ::_exit(1);
    };
    try {
      body(stamp);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "bench_transport: %s\n", e.what());
      ::_exit(1);
    }
    ::_exit(0);
  };
  int start_pipe[2], end_pipe[2];
  if (::pipe(start_pipe) != 0 || ::pipe(end_pipe) != 0) throw std::runtime_error("pipe failed");
  const pid_t writer = child(start_pipe[1], write);
  const pid_t reader = child(end_pipe[1], [&](const std::function<void()>& stamp) {
    read();
    stamp();
  });
  std::int64_t started = 0, ended = 0;
  const bool got = ::read(start_pipe[0], &started, sizeof(started)) == sizeof(started) &&
                   ::read(end_pipe[0], &ended, sizeof(ended)) == sizeof(ended);
  int writer_status = 0, reader_status = 0;
  ::waitpid(writer, &writer_status, 0);
  ::waitpid(reader, &reader_status, 0);
  for (const int fd : {start_pipe[0], start_pipe[1], end_pipe[0], end_pipe[1]}) ::close(fd);
  if (!got || writer_status != 0 || reader_status != 0) throw std::runtime_error("a process of the pair failed");
  return batches / std::chrono::duration<double>(Clock::duration(ended - started)).count();
}

// The transport's participants: its built-in local settings (with or without
// shared memory), or those of an XML profile (`profiles`, as the bare pair's).
struct Settings {
  bool shared_memory = true;
  std::string profiles;
  std::string label;
};

void transitionThroughputAcrossProcesses(int domain, int batch_transitions, int batches, const Settings& settings) {
  const double rate = acrossProcesses(
      batches,
      [&](const std::function<void()>& started) {
        transport::TransportOptions o;
        o.domain_id = domain;
        o.shared_memory = settings.shared_memory;
        o.profiles_file = settings.profiles;
        transport::Participant actor_side(o);
        transport::TransitionPublisher out(actor_side, "bench");
        while (out.matchedReaders() == 0) std::this_thread::sleep_for(5ms);
        rl::TransitionBatch batch = goalReachBatch(batch_transitions);  // lent to each write, as an actor does
        started();
        for (int k = 0; k < batches; ++k) out.publish(batch);
        out.waitForAcknowledgments(60s);
      },
      [&] {
        transport::TransportOptions o;
        o.domain_id = domain;
        o.shared_memory = settings.shared_memory;
        o.profiles_file = settings.profiles;
        transport::Participant learner_side(o);
        transport::TransitionSubscriber in(learner_side);
        for (int received = 0; received < batches;) {
          for (auto& r : in.take(100ms)) {
            ++received;
            in.recycle(std::move(r.batch));
          }
        }
      });
  std::printf("transitions, separate processes%s: %d batches of %d: %.0f batches/s, %.2fM transitions/s\n",
              settings.label.c_str(), batches, batch_transitions, rate, rate * batch_transitions / 1e6);
}

void bareTransitionThroughputAcrossProcesses(int domain, int batch_transitions, int batches, const std::string& profiles) {
  const double rate = acrossProcesses(
      batches,
      [&](const std::function<void()>& started) { bareDdsWriter(domain, batch_transitions, batches, profiles, started); },
      [&] { bareDdsReader(domain, batches, profiles); });
  std::printf("bare Fast DDS pair, separate processes: %d batches of %d: %.0f batches/s, %.2fM transitions/s\n", batches,
              batch_transitions, rate, rate * batch_transitions / 1e6);
}

void weightsLatency(int domain, int repeats) {
  transport::Participant learner_side(optionsFor(domain, "learner")), actor_side(optionsFor(domain, "actor"));
  transport::WeightsPublisher out(learner_side);
  transport::WeightsSubscriber in(actor_side);
  const std::size_t params = 37 * 256 + 256 + 256 * 256 + 256 + 256 * 6250 + 6250;
  nn::ParameterSnapshot s{1, "mlp 37-256t-256t-6250i", std::vector<float>(params, 0.5f)};
  std::this_thread::sleep_for(500ms);  // discovery
  std::vector<double> ms;
  for (int r = 0; r < repeats; ++r) {
    s.version = static_cast<std::uint64_t>(r) + 1;
    const auto start = Clock::now();
    out.publish("controller/Bench/0", s);
    for (bool got = false; !got;) {
      for (const auto& w : in.take(50ms)) got |= w.snapshot.version == s.version;
    }
    ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - start).count());
  }
  std::sort(ms.begin(), ms.end());
  std::printf("weights: %zu parameters (%.1f MB): median %.1f ms, min %.1f ms, max %.1f ms over %d broadcasts\n", params,
              static_cast<double>(params) * 4 / 1e6, ms[ms.size() / 2], ms.front(), ms.back(), repeats);
}

}  // namespace

// An exception ends the bench with std::terminate and its message: a failed measurement stops loudly.
int main(int argc, char** argv) {  // NOLINT(bugprone-exception-escape)
  // Optional: the one figure to measure (processes, processes-udp, processes-profile, bare-processes, transitions,
  // weights, bare), e.g. under perf.
  const std::string only = argc > 1 ? argv[1] : "";
  auto wanted = [&](const char* name) { return only.empty() || only == name; };
  const int domain = 230 + static_cast<int>(::getpid() % 2);  // and domain + 1 (<= 232)
  // First: these fork, and a fork must come before this process starts any DDS thread.
  // 20000 batches: 2000 took 0.2-0.6 s, where a slow start weighed too much.
  const std::string profiles = CBTRL_SOURCE_DIR "/deploy/fastdds/local_profiles.xml";
  if (wanted("processes")) transitionThroughputAcrossProcesses(domain, 512, 20000, {});
  if (wanted("processes-udp")) transitionThroughputAcrossProcesses(domain, 512, 20000, {false, "", " (UDP only)"});
  if (wanted("processes-profile")) {
    transitionThroughputAcrossProcesses(domain, 512, 20000, {true, profiles, " (the shipped XML profile)"});
  }
  if (wanted("bare-processes")) bareTransitionThroughputAcrossProcesses(domain + 1, 512, 20000, profiles);
  if (wanted("transitions")) {
    transitionThroughput(domain, 512, 2000);
    transitionThroughput(domain, 64, 5000);
  }
  if (wanted("weights")) weightsLatency(domain, 20);
  if (wanted("bare")) {  // last: loading the XML profile changes the factory's default participant QoS
    const double bare = bareDdsTransitionRate(domain + 1, 512, 2000, profiles);
    std::printf("bare Fast DDS pair: 2000 batches of 512: %.0f batches/s, %.2fM transitions/s\n", bare, bare * 512 / 1e6);
  }
  return 0;
}
