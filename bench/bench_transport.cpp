// Transport figures on this host (docs/performance.md): transition-batch
// throughput actor -> learner over the local-only transport, and the latency of
// one policy-weights broadcast of the warehouse network size (37-256-256-6250).
// A plain program rather than Google Benchmark: each figure needs two DDS
// participants and a receiver thread.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <thread>
#include <vector>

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

void transitionThroughput(int domain, int batch_transitions, int batches) {
  transport::TransportOptions o;
  o.domain_id = domain;
  transport::Participant learner_side(o), actor_side(o);
  transport::TransitionSubscriber in(learner_side);
  transport::TransitionPublisher out(actor_side, "bench");
  while (out.matchedReaders() == 0) std::this_thread::sleep_for(5ms);
  const rl::TransitionBatch batch = goalReachBatch(batch_transitions);
  std::atomic<int> received{0};
  std::thread reader([&] {
    while (received < batches) received += static_cast<int>(in.take(100ms).size());
  });
  const auto start = Clock::now();
  for (int k = 0; k < batches; ++k) out.publish(batch);
  reader.join();
  const double s = std::chrono::duration<double>(Clock::now() - start).count();
  std::printf("transitions: %d batches of %d: %.0f batches/s, %.2fM transitions/s, %.0f MB/s\n", batches, batch_transitions,
              batches / s, batches * static_cast<double>(batch_transitions) / s / 1e6, batches * bytesOf(batch) / s / 1e6);
}

void weightsLatency(int domain, int repeats) {
  transport::TransportOptions o;
  o.domain_id = domain;
  transport::Participant learner_side(o), actor_side(o);
  transport::WeightsPublisher out(learner_side);
  transport::WeightsSubscriber in(actor_side);
  const std::size_t params = 37 * 256 + 256 + 256 * 256 + 256 + 256 * 6250 + 6250;
  nn::ParameterSnapshot s{1, "mlp 37-256t-256t-6250i", std::vector<float>(params, 0.5f)};
  std::this_thread::sleep_for(500ms);  // discovery
  std::vector<double> ms;
  for (int r = 0; r < repeats; ++r) {
    s.version = static_cast<std::uint64_t>(r + 1);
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

int main() {
  const int domain = 230 + static_cast<int>(::getpid() % 2);
  transitionThroughput(domain, 512, 2000);
  transitionThroughput(domain, 64, 5000);
  weightsLatency(domain, 20);
  return 0;
}
