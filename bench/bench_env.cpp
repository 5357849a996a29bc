// Environment steps per second: the raw goal-reach-2d and warehouse steps with the BT tick, and
// the actor loop (tick, policy, estimator mask, transition record) per step.
//   ./build/bench/bench_env
#include <benchmark/benchmark.h>

#include <random>

#include "cbtrl/actors/actor_loop.h"
#include "cbtrl/btxml/xml_loader.h"
#include "cbtrl/actors/condition_map.h"
#include "cbtrl/envs/goal_reach_2d.h"
#include "cbtrl/envs/warehouse.h"
#include "cbtrl/rl/policy.h"

using namespace cbtrl;

namespace {

analysis::ConvergenceAnalysis goalReachTree() {
  return analysis::ConvergenceAnalysis(btxml::loadTreeFile(std::string(CBTRL_SOURCE_DIR) + "/trees/goal_reach_2d.xml"));
}

// env.step + valuation + memory-less tick + label of the active node's C_i.
void BM_GoalReach2dStepWithTick(benchmark::State& state) {
  const auto a = goalReachTree();
  envs::GoalReach2d env;
  std::array<float, 4> obs{};
  std::array<float, 3> rewards{};
  std::mt19937_64 rng(1);
  std::uniform_int_distribution<int> action(0, 24);
  env.reset(1, obs);
  std::uint64_t seed = 2;
  for (auto _ : state) {
    const auto r = env.step(action(rng), obs, rewards);
    const bt::Valuation v = env.conditions();  // same bit order as the tree here
    const auto t = a.tree().tick(v);
    benchmark::DoNotOptimize(t);
    benchmark::DoNotOptimize(a.label(2, v));
    if (r.terminated || r.truncated) env.reset(seed++, obs);
  }
  state.counters["steps/s"] = benchmark::Counter(1, benchmark::Counter::kIsIterationInvariantRate);
}

// The warehouse: env.step (12 Bullet sub-steps) + its conditions mapped to the
// tree's order + the memory-less tick, with uniformly random actions.
void BM_WarehouseStepWithTick(benchmark::State& state) {
  const analysis::ConvergenceAnalysis a(btxml::loadTreeFile(std::string(CBTRL_SOURCE_DIR) + "/trees/warehouse.xml"));
  envs::Warehouse env;
  const actors::ConditionMap map(env.spec(), a.tree());
  std::array<float, 37> obs{};
  std::array<float, 4> rewards{};
  std::mt19937_64 rng(1);
  std::uniform_int_distribution<int> action(0, envs::WarehouseConstants::kActions - 1);
  env.setSetup("task");
  env.reset(1, obs);
  std::uint64_t seed = 2;
  for (auto _ : state) {
    const auto r = env.step(action(rng), obs, rewards);
    const auto t = a.tree().tick(map(env.conditions()));
    benchmark::DoNotOptimize(t);
    if (r.terminated || r.truncated) env.reset(seed++, obs);
  }
  state.counters["steps/s"] = benchmark::Counter(1, benchmark::Counter::kIsIterationInvariantRate);
}

// The actor loop under CBTRL: 8 environments, PPO policies 4-64-64-25, the Goal
// node masked by a 4-128-128-25 estimator, every transition recorded.
void BM_ActorLoopCbtrl(benchmark::State& state) {
  const auto a = goalReachTree();
  rl::ActorCritic safety(rl::ActorCriticSpec{4, 25, {64, 64}}, 1), goal(rl::ActorCriticSpec{4, 25, {64, 64}}, 2);
  rl::ActorCriticPolicy sp(safety), gp(goal);
  rl::FeasibilityEstimator estimator(4, 25, rl::FeasibilityConfig{.hidden = {128, 128}}, 3);
  actors::ActorConfig c;
  c.num_envs = 8;
  c.learning_controller = "Goal";
  c.progress_constraints = state.range(0) != 0;
  actors::ActorLoop loop([] { return std::make_unique<envs::GoalReach2d>(); }, a, c);
  loop.setPolicy("Safety", &sp);
  loop.setPolicy("Goal", &gp);
  loop.setEstimator(2, &estimator, 1);
  for (auto _ : state) benchmark::DoNotOptimize(loop.collect(64).size());
  state.counters["steps/s"] = benchmark::Counter(8 * 64, benchmark::Counter::kIsIterationInvariantRate);
}

// Acts one sample at a time (Policy's default actBatch): the actor loop as it was
// before it batched, for comparison.
class OneSampleAtATime final : public rl::Policy {
 public:
  explicit OneSampleAtATime(const rl::Policy& p) : p_(p) {}
  rl::ActionChoice act(std::span<const float> o, std::span<const std::uint64_t> m, std::mt19937_64& rng,
                       bool greedy) const override {
    return p_.act(o, m, rng, greedy);
  }

 private:
  const rl::Policy& p_;
};

// The warehouse's actor loop in the Move to item set-up: 16 environments, the Move
// controller acting at every step, every transition recorded. Args: head (0: flat
// 37-256-256-6250, 1: factored 37-128-128-27), batched (0: one sample at a time),
// mask (1: a 37-128-128-42 factored estimator masks every step).
void BM_WarehouseActorLoop(benchmark::State& state) {
  const analysis::ConvergenceAnalysis a(btxml::loadTreeFile(std::string(CBTRL_SOURCE_DIR) + "/trees/warehouse.xml"));
  const bool factored = state.range(0) != 0;
  rl::ActorCriticSpec spec{37, envs::WarehouseConstants::kActions,
                           factored ? std::vector<int>{128, 128} : std::vector<int>{256, 256}, nn::Activation::Tanh,
                           factored ? std::vector<int>{5, 5, 5, 5, 5, 2} : std::vector<int>{}};
  rl::ActorCritic move(spec, 1);
  rl::ActorCriticPolicy batched(move);
  OneSampleAtATime single(batched);
  rl::FeasibilityEstimator estimator(37, envs::WarehouseConstants::kActions,
                                     rl::FeasibilityConfig{.hidden = {128, 128}, .action_factors = {25, 5, 5, 5, 2}}, 3);
  actors::ActorConfig c;
  c.num_envs = 16;
  c.setup = "MoveToItem";
  c.under_tree = false;
  c.acting_controller = "Move";
  c.acting_node = "MoveToItem";
  c.learning_controller = "Move";
  c.progress_constraints = state.range(2) != 0;
  c.mask_threshold = 0.0f;  // an untrained estimator: about half the actions, not a product set
  actors::ActorLoop loop([] { return std::make_unique<envs::Warehouse>(); }, a, c);
  loop.setPolicy("Move", state.range(1) != 0 ? static_cast<const rl::Policy*>(&batched) : &single);
  loop.setEstimator(1, &estimator, 1);
  for (auto _ : state) benchmark::DoNotOptimize(loop.collect(32).size());
  state.counters["steps/s"] = benchmark::Counter(16 * 32, benchmark::Counter::kIsIterationInvariantRate);
}

}  // namespace

BENCHMARK(BM_GoalReach2dStepWithTick);
BENCHMARK(BM_WarehouseStepWithTick);
BENCHMARK(BM_ActorLoopCbtrl)->Arg(0)->Arg(1)->ArgNames({"mask"})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_WarehouseActorLoop)
    ->Args({0, 0, 0})
    ->Args({0, 1, 0})
    ->Args({1, 0, 0})
    ->Args({1, 1, 0})
    ->Args({1, 1, 1})
    ->ArgNames({"factored", "batched", "mask"})
    ->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
