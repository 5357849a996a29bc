// The one stage loop both schedules drive (cbtrl train feeds it the batches it
// collects, the distributed learner those it receives): budget and staleness
// accounting, the evaluation cadence, keep_best through the schedule's hook, and
// what it records; and evaluations greedy or sampled. Driven here by an ActorLoop
// in this process, no DDS.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "cbtrl/training/evaluation.h"
#include "cbtrl/training/run_recorder.h"
#include "cbtrl/training/run_setup.h"
#include "cbtrl/training/stage_loop.h"

using namespace cbtrl;
namespace fs = std::filesystem;

namespace {

training::TrainConfig shortConfig(std::vector<std::string> more = {}) {
  std::vector<std::string> set = {"num_envs=4",
                                  "rollout_steps=64",
                                  "stages[1].steps=1024",
                                  "evaluation.every=256",
                                  "evaluation.episodes=2",
                                  "evaluation.setup_episodes=0",
                                  "feasibility.hidden=[16]",
                                  "feasibility.pretrain_updates=10",
                                  "ppo.hidden=[16]",
                                  "ppo.batch_transitions=256",
                                  "ppo.epochs=1"};
  set.insert(set.end(), more.begin(), more.end());
  return training::loadTrainConfig(std::string(CBTRL_SOURCE_DIR) + "/tests/data/cbtrl_short.yaml", set);
}

fs::path freshDir(const std::string& name) {
  fs::path dir = fs::temp_directory_path() / ("cbtrl_stage_loop_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  return dir;
}

// metrics.csv rows of a stage: (controller_steps, eval_success_rate) as text.
std::vector<std::pair<long, std::string>> rows(const fs::path& metrics) {
  std::ifstream in(metrics);
  std::string line;
  std::getline(in, line);
  std::vector<std::pair<long, std::string>> out;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    if (line.back() == ',') cells.emplace_back();
    out.emplace_back(std::stol(cells.at(3)), cells.at(9));
  }
  return out;
}

}  // namespace

TEST(StageLoop, SpendsTheBudgetInOwnStepsEvaluatesEveryIntervalAndEndsTheStage) {
  const fs::path dir = freshDir("budget");
  const training::TrainConfig config = shortConfig();
  auto run = training::makeRunContext(config);
  {
    training::RunRecorder recorder(run->config, dir, run->spec.observation_names);
    const std::size_t si = 1;  // Goal, under the tree: Safety acts too, and only Goal's steps count
    actors::ActorLoop actor(run->make_env, *run->analysis, training::actorConfigFor(config, si, 3));
    training::connectActor(actor, *run);
    training::StageLoop loop(*run, recorder, si);
    EXPECT_EQ(loop.constrained(), std::vector<int>{2});
    long own = 0, own_before_last = 0, env_steps = 0;
    int batches = 0;
    while (!loop.finished()) {
      const rl::TransitionBatch batch = actor.collect(config.rollout_steps);
      own_before_last = own;
      own += loop.learner().ownSteps(batch);
      env_steps += batch.size();
      const learner::LearnerStats ls = loop.learn(batch);
      EXPECT_EQ(ls.transitions, loop.learner().ownSteps(batch)) << "a batch of the current policy has no stale steps";
      actor.setPolicyVersion(loop.learner().version());
      loop.addEpisodes({.episodes = 1, .violations = 2});
      loop.record(ls, env_steps);
      ASSERT_LT(++batches, 100) << "the stage never ended";
    }
    EXPECT_EQ(loop.summary().controller_steps, own);
    EXPECT_GE(own, 1024);
    EXPECT_LT(own_before_last, 1024) << "it ends with the first batch that reaches the budget";
    EXPECT_EQ(loop.summary().violations, 2 * batches);
    const training::StageSummary& s = loop.end(env_steps);
    EXPECT_EQ(s.env_steps, env_steps);
    EXPECT_GE(s.final_success, 0.0);
    EXPECT_EQ(s.kept_at_steps, -1) << "keep_best is off";
    EXPECT_EQ(s.setup_success, -1) << "setup_episodes 0: no set-up evaluation";
  }
  // One row a batch; an evaluation each time 256 more controller steps have passed.
  const auto r = rows(dir / "metrics.csv");
  long next = 256;
  int evaluations = 0;
  for (const auto& [steps, eval] : r) {
    const bool due = steps >= next;
    EXPECT_EQ(!eval.empty(), due) << "at " << steps << " controller steps";
    if (due) next += 256, ++evaluations;
  }
  EXPECT_EQ(evaluations, 4);
  fs::remove_all(dir);
}

TEST(StageLoop, StaleTransitionsDoNotCountAndTheKeptPolicyGoesBackThroughTheSchedulesHook) {
  const fs::path dir = freshDir("kept");
  const training::TrainConfig config = shortConfig({"evaluation.keep_best=true", "ppo.max_policy_lag=0"});
  auto run = training::makeRunContext(config);
  training::RunRecorder recorder(run->config, dir, run->spec.observation_names);
  const std::size_t si = 1;
  actors::ActorLoop actor(run->make_env, *run->analysis, training::actorConfigFor(config, si, 4));
  training::connectActor(actor, *run);
  int restored = 0;
  double offered_best = -1;
  training::StageHooks hooks;
  hooks.restore_kept = [&](const training::BestPolicy& best, learner::ControllerLearner& learner) {
    ++restored;
    offered_best = best.success();
    return best.restorePolicy(learner);
  };
  int reads = 0;
  hooks.before_estimators_read = [&] { ++reads; };
  training::StageLoop loop(*run, recorder, si, hooks);
  // A batch acted by a policy one version behind: with a lag of 0 none of it counts.
  rl::TransitionBatch old = actor.collect(config.rollout_steps);
  long env_steps = old.size();
  {
    rl::TransitionBatch first = actor.collect(config.rollout_steps);
    env_steps += first.size();
    while (loop.learner().version() == 0) {  // until the first update (a PPO batch of 256 own steps)
      const auto ls = loop.learn(first);
      loop.record(ls, env_steps);
      first = actor.collect(config.rollout_steps);
    }
  }
  const long before = loop.summary().controller_steps;
  const learner::LearnerStats stale = loop.learn(old);
  EXPECT_EQ(stale.transitions, 0);
  EXPECT_EQ(stale.dropped_stale, loop.learner().ownSteps(old));
  EXPECT_GT(stale.dropped_stale, 0);
  EXPECT_EQ(loop.summary().controller_steps, before);
  while (!loop.finished()) {
    actor.setPolicyVersion(loop.learner().version());
    const rl::TransitionBatch batch = actor.collect(config.rollout_steps);
    env_steps += batch.size();
    loop.record(loop.learn(batch), env_steps);
  }
  const int evaluations = reads;
  EXPECT_GE(evaluations, 3) << "the schedule is told before each evaluation reads the estimators";
  const training::StageSummary& s = loop.end(env_steps);
  EXPECT_EQ(restored, 1);
  EXPECT_EQ(reads, evaluations + 1) << "and before keep_best reads them at the end";
  EXPECT_EQ(s.kept_success, offered_best);
  EXPECT_GE(s.kept_at_steps, 256);
  fs::remove_all(dir);
}

// evaluation.deterministic: greedy evaluations act with each controller's most
// probable action; sampled ones (false) draw from the policies, so the same
// untrained policies walk other paths. Both repeat for their seed.
TEST(Evaluation, GreedyByDefaultAndSampledWhenNotDeterministic) {
  training::EvalOptions options;
  options.episodes = 4;
  options.record_trajectories = 4;
  auto paths = [&](training::RunContext& run) {
    std::vector<std::vector<double>> out;
    for (const auto& e : training::evaluate(run, options).trajectories) out.push_back(e.trajectory);
    return out;
  };
  auto greedy_run = training::makeRunContext(shortConfig());
  ASSERT_TRUE(greedy_run->config.eval_deterministic);
  const auto greedy = paths(*greedy_run);
  ASSERT_EQ(greedy.size(), 4u);
  ASSERT_FALSE(greedy.front().empty());
  EXPECT_EQ(paths(*greedy_run), greedy);
  auto sampled_run = training::makeRunContext(shortConfig({"evaluation.deterministic=false"}));
  const auto sampled = paths(*sampled_run);
  EXPECT_EQ(paths(*sampled_run), sampled) << "seeded: a sampled evaluation repeats too";
  ASSERT_EQ(sampled.size(), greedy.size());
  for (std::size_t k = 0; k < greedy.size(); ++k) {
    ASSERT_FALSE(sampled[k].empty());
    EXPECT_EQ(sampled[k][0], greedy[k][0]) << "episode " << k << " starts where it starts";
    EXPECT_NE(sampled[k], greedy[k]) << "episode " << k << ": the samples walk another path";
  }
}

// eval.json's by_node: the share of steps each node acted and where episodes
// ended, checked against the recorded trajectories' per-state active nodes.
TEST(Evaluation, CountsTheStepsEachNodeActedAndTheNodeEachEpisodeEndedIn) {
  training::EvalOptions options;
  options.episodes = 6;
  options.record_trajectories = 6;
  auto run = training::makeRunContext(shortConfig());
  const training::EvalResult r = training::evaluate(*run, options);
  ASSERT_EQ(r.trajectories.size(), 6u);
  std::map<std::string, long> steps;
  std::map<std::string, int> ended;
  long total = 0;
  const auto& nodes = run->analysis->progression();
  for (const auto& e : r.trajectories) {
    const std::size_t width = e.trajectory.size() / static_cast<std::size_t>(e.steps + 1);
    ASSERT_EQ(width * static_cast<std::size_t>(e.steps + 1), e.trajectory.size());
    std::string last;
    for (int t = 0; t < e.steps; ++t) {
      const int node = static_cast<int>(e.trajectory[static_cast<std::size_t>(t + 1) * width - 1]);
      ASSERT_GE(node, 1);
      last = nodes.at(static_cast<std::size_t>(node) - 1).name;
      ++steps[last];
    }
    ++ended[last];
    total += e.steps;
  }
  ASSERT_FALSE(r.by_node.empty());
  double pct = 0;
  int episodes = 0;
  for (const auto& n : r.by_node) {
    EXPECT_NEAR(n.steps_pct, 100.0 * static_cast<double>(steps[n.node]) / static_cast<double>(total), 1e-9) << n.node;
    EXPECT_EQ(n.successes + n.timeouts + n.failures, ended[n.node]) << n.node;
    pct += n.steps_pct;
    episodes += n.successes + n.timeouts + n.failures;
  }
  EXPECT_NEAR(pct, 100.0, 1e-9);
  EXPECT_EQ(episodes, 6);
  const auto json = training::toJson(r);
  ASSERT_TRUE(json.contains("by_node"));
  EXPECT_EQ(json["by_node"].size(), r.by_node.size());
  EXPECT_NE(training::toMarkdown(r).find("| node acting | % of steps |"), std::string::npos);
}

// Every episode's row: its outcome and end node as the rates count them, its first
// and last state those of its recorded trajectory; eval_episodes.csv has one
// line each with start_ and end_ columns for every state column.
TEST(Evaluation, ListsEveryEpisodeWithTheStatesItBeganAndEndedIn) {
  training::EvalOptions options;
  options.episodes = 6;
  options.record_trajectories = 6;
  auto run = training::makeRunContext(shortConfig());
  const training::EvalResult r = training::evaluate(*run, options);
  ASSERT_EQ(r.episode_outcomes.size(), 6u);
  ASSERT_EQ(r.trajectories.size(), 6u);
  const std::size_t columns = r.state_columns.size();
  ASSERT_EQ(r.state_columns, (std::vector<std::string>{"x", "y", "vx", "vy"}));
  int successes = 0;
  for (std::size_t i = 0; i < 6; ++i) {
    const training::EpisodeOutcome& o = r.episode_outcomes[i];
    const actors::EpisodeRecord& e = r.trajectories[i];
    EXPECT_EQ(o.steps, e.steps);
    EXPECT_EQ(o.outcome, e.success ? "success" : e.timeout ? "timeout" : "failure");
    successes += o.outcome == "success";
    const std::size_t width = columns + 1;  // the trajectory adds the active node
    ASSERT_EQ(e.trajectory.size(), width * static_cast<std::size_t>(e.steps + 1));
    ASSERT_EQ(o.start_state.size(), columns);
    ASSERT_EQ(o.end_state.size(), columns);
    for (std::size_t k = 0; k < columns; ++k) {
      EXPECT_EQ(o.start_state[k], e.trajectory[k]) << i << " " << r.state_columns[k];
      EXPECT_EQ(o.end_state[k], e.trajectory[static_cast<std::size_t>(e.steps) * width + k]) << i << " " << r.state_columns[k];
    }
    EXPECT_NE(o.start_state, o.end_state) << i;
  }
  EXPECT_NEAR(r.success_rate, successes / 6.0, 1e-12);
  std::istringstream csv(training::episodesCsv(r));
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line, "episode,outcome,steps,end_node,return,violations,start_x,start_y,start_vx,start_vy,end_x,end_y,end_vx,end_vy");
  int lines = 0;
  while (std::getline(csv, line)) {
    EXPECT_EQ(std::count(line.begin(), line.end(), ','), 13) << line;
    EXPECT_EQ(line.rfind(std::to_string(lines) + "," + r.episode_outcomes[static_cast<std::size_t>(lines)].outcome + ",", 0), 0u)
        << line;
    ++lines;
  }
  EXPECT_EQ(lines, 6);
}

// by_node's mask_fallback_pct: at a threshold no Q value reaches, every step of a
// masked node falls back and no step of an unmasked one does; the nodes' shares
// add up to the run's count.
TEST(Evaluation, CountsTheMaskFallbacksOfEachNode) {
  training::EvalOptions options;
  options.episodes = 4;
  options.with_pc = true;
  auto run = training::makeRunContext(shortConfig({"feasibility.threshold=1000"}));
  const training::EvalResult r = training::evaluate(*run, options);
  ASSERT_GT(r.mask_fallbacks, 0);
  double fallbacks = 0;
  bool masked = false, unmasked = false;
  for (const auto& n : r.by_node) {
    const bool has_estimator = n.node == "Goal";  // tests/data/cbtrl_short.yaml masks Goal only
    EXPECT_DOUBLE_EQ(n.fallback_pct, has_estimator ? 100.0 : 0.0) << n.node;
    (has_estimator ? masked : unmasked) = true;
    fallbacks += n.fallback_pct / 100.0 * n.steps_pct / 100.0 * static_cast<double>(r.env_steps);
  }
  EXPECT_TRUE(masked && unmasked);
  EXPECT_NEAR(fallbacks, static_cast<double>(r.mask_fallbacks), 1e-6);
  EXPECT_TRUE(training::toJson(r)["by_node"]["Goal"].contains("mask_fallback_pct"));
  EXPECT_NE(training::toMarkdown(r).find("mask empty (% of its steps)"), std::string::npos);
}

TEST(RunSetup, AThresholdForANodeTheTreeLacksIsAnErrorNamingIt) {
  try {
    training::makeRunContext(shortConfig({"feasibility.node_thresholds.Fly=0.5"}));
    FAIL() << "a node the tree lacks";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("feasibility.node_thresholds.Fly: the tree "), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("has no action node of that name"), std::string::npos) << e.what();
  }
  const auto run = training::makeRunContext(shortConfig({"feasibility.node_thresholds.Goal=0.25"}));
  EXPECT_FLOAT_EQ(training::maskThresholdOf(*run, 2), 0.25f);
  EXPECT_FLOAT_EQ(training::maskThresholdOf(*run, 1), run->config.feasibility.threshold);
}

TEST(RunSetup, AStagesRewardScalesMustNameTheEnvironmentsTermsAndReachItsEnvironments) {
  try {
    training::makeRunContext(shortConfig({"stages[1].reward_scales.static_hit=0"}));
    FAIL() << "goal-reach-2d has no reward term to scale";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("stages[1].reward_scales.static_hit: goal_reach_2d has no reward term of that name"),
              std::string::npos)
        << e.what();
  }
  // Past the check (a config of another environment), the actors hand the scales
  // to every environment, which refuses a term it lacks.
  const auto run = training::makeRunContext(shortConfig({}));
  training::TrainConfig config = run->config;
  config.stages[1].reward_scales = {{"static_hit", 0.0}};
  const actors::ActorConfig ac = training::actorConfigFor(config, 1, 3);
  EXPECT_EQ(ac.reward_scales, (std::map<std::string, double>{{"static_hit", 0.0}}));
  EXPECT_TRUE(training::actorConfigFor(config, 0, 3).reward_scales.empty()) << "the scales are the stage's own";
  EXPECT_THROW(actors::ActorLoop(run->make_env, *run->analysis, ac), std::invalid_argument);
}
