// Forward+backward of the policy networks, beside a bare Eigen GEMM of the same
// FLOPs, so the share of what Eigen itself reaches on this machine is visible.
//   ./build/bench/bench_nn --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>

#include <cmath>

#include "cbtrl/nn/adam.h"
#include "cbtrl/nn/mlp.h"
#include "cbtrl/rl/masked_categorical.h"

using namespace cbtrl;

namespace {

nn::MlpSpec specOf(int in, int hidden, int out) { return nn::MlpSpec{.inputs = in, .hidden = {hidden, hidden}, .outputs = out}; }

void setCounters(benchmark::State& state, double flops_per_iteration, int batch) {
  state.counters["samples/s"] = benchmark::Counter(static_cast<double>(batch), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["GFLOP/s"] = benchmark::Counter(flops_per_iteration / 1e9, benchmark::Counter::kIsIterationInvariantRate);
}

// args: inputs, hidden, outputs, batch
void BM_MlpForwardBackward(benchmark::State& state) {
  const int in = static_cast<int>(state.range(0)), hidden = static_cast<int>(state.range(1)),
            out = static_cast<int>(state.range(2)), batch = static_cast<int>(state.range(3));
  nn::Mlp net(specOf(in, hidden, out), 1);
  const nn::Matrix x = nn::Matrix::Random(in, batch);
  const nn::Matrix d_out = nn::Matrix::Random(out, batch);
  nn::MlpCache cache;
  for (auto _ : state) {
    net.forward(x, cache);
    net.zeroGradients();
    net.backward(cache, d_out);
    benchmark::DoNotOptimize(net.gradients().data());
  }
  setCounters(state, net.flopsPerSample() * batch, batch);
}

// A single GEMM M x K times K x N with N chosen so that 2 M K N equals the MLP's
// FLOPs for the same arguments.
void BM_EigenGemmSameFlops(benchmark::State& state) {
  const int in = static_cast<int>(state.range(0)), hidden = static_cast<int>(state.range(1)),
            out = static_cast<int>(state.range(2)), batch = static_cast<int>(state.range(3));
  const nn::Mlp net(specOf(in, hidden, out), 1);
  const double flops = net.flopsPerSample() * batch;
  const int m = out, k = hidden;
  const int n = static_cast<int>(std::lround(flops / (2.0 * m * k)));
  const nn::Matrix a = nn::Matrix::Random(m, k), b = nn::Matrix::Random(k, n);
  nn::Matrix c(m, n);
  for (auto _ : state) {
    c.noalias() = a * b;
    benchmark::DoNotOptimize(c.data());
  }
  setCounters(state, 2.0 * m * k * n, batch);
}

// One observation, forward only: what an actor pays per step.
void BM_MlpForwardOneSample(benchmark::State& state) {
  const int in = static_cast<int>(state.range(0)), hidden = static_cast<int>(state.range(1)),
            out = static_cast<int>(state.range(2));
  const nn::Mlp net(specOf(in, hidden, out), 1);
  const nn::Matrix x = nn::Matrix::Random(in, 1);
  nn::MlpCache cache;
  for (auto _ : state) benchmark::DoNotOptimize(net.forward(x, cache).data());
  state.counters["samples/s"] = benchmark::Counter(1, benchmark::Counter::kIsIterationInvariantRate);
}

// Masked log-softmax over 6250 actions with a third of them masked.
void BM_MaskedLogSoftmax(benchmark::State& state) {
  const int actions = static_cast<int>(state.range(0)), batch = static_cast<int>(state.range(1));
  const nn::Matrix logits = nn::Matrix::Random(actions, batch);
  rl::ActionMasks masks(actions, batch);
  for (int b = 0; b < batch; ++b) {
    for (int a = b % 3; a < actions; a += 3) masks.set(b, a, false);
  }
  nn::Matrix log_probs;
  for (auto _ : state) {
    rl::maskedLogSoftmax(logits, &masks, log_probs);
    benchmark::DoNotOptimize(log_probs.data());
  }
  state.counters["samples/s"] = benchmark::Counter(batch, benchmark::Counter::kIsIterationInvariantRate);
}

}  // namespace

// One Adam step (gradient norm, clipping, moments, update) over the parameters
// of the warehouse policy (37-256-256-6250: 1.68M) or the goal-reach one.
void BM_AdamStep(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  std::vector<float> params(n, 0.1f), grads(n);
  for (std::size_t i = 0; i < n; ++i) grads[i] = 1e-3f * static_cast<float>(i % 97) - 0.04f;
  nn::Adam adam(n, nn::AdamConfig{});
  for (auto _ : state) benchmark::DoNotOptimize(adam.step(params, grads));
  state.counters["params/s"] = benchmark::Counter(static_cast<double>(n), benchmark::Counter::kIsIterationInvariantRate);
}

BENCHMARK(BM_MlpForwardBackward)->Args({37, 256, 6250, 256})->Args({4, 64, 25, 256})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_EigenGemmSameFlops)->Args({37, 256, 6250, 256})->Args({4, 64, 25, 256})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MlpForwardOneSample)->Args({37, 256, 6250})->Args({4, 64, 25})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_MaskedLogSoftmax)->Args({6250, 256})->Args({25, 256})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_AdamStep)->Arg(1681770)->Arg(6425)->Unit(benchmark::kMicrosecond);
BENCHMARK_MAIN();
