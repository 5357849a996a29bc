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

}  // namespace

BENCHMARK(BM_GoalReach2dStepWithTick);
BENCHMARK(BM_WarehouseStepWithTick);
BENCHMARK(BM_ActorLoopCbtrl)->Arg(0)->Arg(1)->ArgNames({"mask"})->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
