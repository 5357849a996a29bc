// The algorithm registry, used as a newcomer would: an algorithm defined here and
// nowhere in the project (a gradient bandit, Sutton & Barto 2.8: action
// preferences moved by each reward against the running mean, the observation
// ignored), with its own settings section, registered with one call. No shared
// file is edited: the config reads, checks and writes its section, the run makes
// its learner, and `cbtrl train`'s Trainer trains it and records its figure.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include "../support/line_walk.h"
#include "cbtrl/learner/algorithms.h"
#include "cbtrl/training/environments.h"
#include "cbtrl/training/run_files.h"
#include "cbtrl/training/run_setup.h"
#include "cbtrl/training/trainer.h"

using namespace cbtrl;

namespace {

struct BanditSettings : learner::SettingsOf<BanditSettings> {
  float step_size = 0.1f;
  float temperature = 1.0f;
  void fields(learner::SettingsFields& f) override {
    f.field("step_size", step_size, learner::ValueRange{0, 10, true, false});
    f.field("temperature", temperature, learner::ValueRange{0, 100, true, false});
  }
};

class BanditPolicy final : public rl::Policy {
 public:
  BanditPolicy(const std::vector<float>& preferences, const float& temperature)
      : preferences_(preferences), temperature_(temperature) {}
  rl::ActionChoice act(std::span<const float>, std::span<const std::uint64_t> mask, std::mt19937_64& rng,
                       bool greedy) const override {
    std::vector<double> weights(preferences_.size());
    for (std::size_t a = 0; a < weights.size(); ++a) {
      const bool allowed = mask.empty() || (mask[a / 64] >> (a % 64) & 1);
      weights[a] = allowed ? std::exp(preferences_[a] / temperature_) : 0.0;
    }
    rl::ActionChoice c;
    c.action = greedy ? static_cast<int>(std::max_element(weights.begin(), weights.end()) - weights.begin())
                      : std::discrete_distribution<int>(weights.begin(), weights.end())(rng);
    double total = 0;
    for (const double w : weights) total += w;
    c.log_prob = static_cast<float>(std::log(weights[static_cast<std::size_t>(c.action)] / total));
    return c;
  }

 private:
  const std::vector<float>& preferences_;
  const float& temperature_;
};

class BanditLearner final : public learner::ControllerLearner {
 public:
  BanditLearner(const learner::LearnerRequest& r, const BanditSettings& s)
      : ControllerLearner(r.controller, r.nodes),
        settings_(s),
        preferences_(static_cast<std::size_t>(r.actions), 0.0f),
        policy_(preferences_, settings_.temperature) {}

  const rl::Policy& policy() const override { return policy_; }
  learner::LearnerStats learn(const rl::TransitionBatch& batch, float) override {
    learner::LearnerStats stats;
    for (int i = 0; i < batch.size(); ++i) {
      if (!nodes_.count(batch.node[i])) continue;
      ++stats.transitions;
      const float reward = batch.reward[static_cast<std::size_t>(i)];
      mean_reward_ += (reward - mean_reward_) / static_cast<float>(++seen_);
      // The policy's gradient for a softmax: the taken action up, every action down by its probability.
      const float p_taken = std::exp(batch.log_prob[static_cast<std::size_t>(i)]);
      const float move = settings_.step_size * (reward - mean_reward_);
      for (std::size_t a = 0; a < preferences_.size(); ++a) {
        preferences_[a] -= move * p_taken / static_cast<float>(preferences_.size());
      }
      preferences_[static_cast<std::size_t>(batch.action[i])] += move;
    }
    stats.updated = true;
    ++version_;
    stats.metrics = {{"bandit_mean_reward", mean_reward_}};
    return stats;
  }
  std::uint64_t version() const override { return version_; }
  std::vector<nn::ParameterSnapshot> snapshots() const override { return {{version_, "bandit", preferences_}}; }
  void load(const std::vector<nn::ParameterSnapshot>& s) override {
    if (s.size() != 1 || s[0].signature != "bandit" || s[0].values.size() != preferences_.size()) {
      throw nn::SnapshotError("not a bandit's preferences");
    }
    preferences_ = s[0].values;
    version_ = s[0].version;
  }

 private:
  BanditSettings settings_;
  std::vector<float> preferences_;
  BanditPolicy policy_;
  float mean_reward_ = 0;
  long seen_ = 0;
  std::uint64_t version_ = 0;
};

void registerOnce() {
  static const bool done = [] {
    learner::registerAlgorithm(
        {.name = "bandit",
         .on_policy = false,
         .needs_next_masks = false,
         .default_settings = []() -> std::unique_ptr<learner::AlgorithmSettings> { return std::make_unique<BanditSettings>(); },
         .make = [](const learner::LearnerRequest& r,
                    const learner::AlgorithmSettings& s) -> std::unique_ptr<learner::ControllerLearner> {
           return std::make_unique<BanditLearner>(r, dynamic_cast<const BanditSettings&>(s));
         },
         .metrics = {{"bandit_mean_reward", "charts/bandit_mean_reward"}}});
    training::EnvironmentEntry walk;
    walk.name = "line_walk_bandit";
    walk.make = [] { return std::make_unique<test::LineWalk>(); };
    training::registerEnvironment(walk);
    return true;
  }();
  (void)done;
}

const char* kConfig = R"(
method: btrl
env: line_walk_bandit
tree: line_walk.xml
algorithm: bandit
num_envs: 4
rollout_steps: 32
stages:
  - {controller: Walk, steps: 6000}
bandit: {step_size: 0.5}
evaluation: {episodes: 5, every: 100000, final_episodes: 20, setup_episodes: 0, deterministic: false}
)";

}  // namespace

TEST(NewAlgorithm, ItsSettingsSectionIsReadCheckedAndWrittenLikeTheBuiltIns) {
  registerOnce();
  const training::TrainConfig c = training::parseTrainConfig(kConfig, "bandit.yaml");
  EXPECT_FLOAT_EQ(c.algorithm_settings.as<BanditSettings>("bandit").step_size, 0.5f);
  EXPECT_FLOAT_EQ(c.algorithm_settings.as<BanditSettings>("bandit").temperature, 1.0f) << "the default";
  // The resolved config carries the section, and reads back the same.
  const std::string yaml = training::toYaml(c);
  EXPECT_NE(yaml.find("bandit:\n  step_size: 0.5\n  temperature: 1"), std::string::npos) << yaml;
  const training::TrainConfig back = training::parseTrainConfig(yaml, "resolved.yaml");
  EXPECT_EQ(training::toYaml(back), yaml);
  // Its fields are checked as every other setting is: range, type, unknown keys, --set.
  auto errorOf = [](const std::string& text, const std::vector<std::string>& overrides = {}) {
    try {
      training::parseTrainConfig(text, "bandit.yaml", overrides);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  std::string text = kConfig;
  const std::string section = "bandit: {step_size: 0.5}";
  auto with = [&](const std::string& replacement) {
    std::string t = text;
    return t.replace(t.find(section), section.size(), replacement);
  };
  EXPECT_EQ(errorOf(with("bandit: {step_size: 0}")), "bandit.yaml:10: bandit.step_size must be in (0, 10], not 0");
  EXPECT_EQ(errorOf(with("bandit: {step_size: fast}")), "bandit.yaml:10: bandit.step_size has the wrong type");
  EXPECT_EQ(errorOf(with("bandit: {arms: 3}")), "bandit.yaml:10: bandit.arms is not a known setting");
  EXPECT_EQ(errorOf(kConfig, {"bandit.temperature=-1"}), "bandit.yaml: --set bandit.temperature must be in (0, 100], not -1");
  EXPECT_FLOAT_EQ(training::parseTrainConfig(kConfig, "b.yaml", {"bandit.temperature=2"})
                      .algorithm_settings.as<BanditSettings>("bandit")
                      .temperature,
                  2.0f);
}

TEST(NewAlgorithm, ANameIsRegisteredOnceAndAnEntryNeedsItsFactories) {
  registerOnce();
  const std::vector<const learner::Algorithm*> before = learner::algorithms();
  learner::Algorithm twice = learner::algorithm("bandit");
  EXPECT_THROW(learner::registerAlgorithm(twice), std::logic_error);
  learner::Algorithm without_settings = twice;
  without_settings.name = "bandit2";
  without_settings.default_settings = nullptr;
  EXPECT_THROW(learner::registerAlgorithm(without_settings), std::logic_error);
  learner::Algorithm nameless = twice;
  nameless.name.clear();
  EXPECT_THROW(learner::registerAlgorithm(nameless), std::logic_error);
  EXPECT_EQ(learner::algorithms(), before);
  EXPECT_EQ(learner::algorithmNames().rfind("ppo, dqn", 0), 0u) << "the built-in ones first";
}

TEST(NewAlgorithm, TrainsOnceRegisteredAndItsFigureIsInTheMetrics) {
  registerOnce();
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("cbtrl-bandit-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "line_walk.xml") << test::kLineWalkTree;
  const training::TrainConfig config = training::parseTrainConfig(kConfig, (dir / "config.yaml").string());
  const auto run = training::makeRunContext(config);
  ASSERT_NE(dynamic_cast<BanditLearner*>(run->learners.at("Walk").get()), nullptr) << "the run makes the registered learner";

  const training::TrainSummary summary = training::Trainer(config, dir / "run").run();
  EXPECT_EQ(summary.final_eval.episodes, 20);
  // Forward is the one action whose reward ever exceeds the mean (+1 at x = 5):
  // a uniform policy reaches 5 in 30 steps about a third of the time.
  EXPECT_GE(summary.final_eval.success_rate, 0.9);
  std::ifstream in(dir / "run" / "metrics.csv");
  std::string line;
  std::getline(in, line);
  const std::vector<std::string> header = training::splitCsvLine(line);
  auto columnOf = [&](const std::string& name) {
    return static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  };
  const std::size_t column = columnOf("bandit_mean_reward"), other = columnOf("approx_kl");
  ASSERT_LT(column, header.size());
  ASSERT_LT(other, header.size());
  int rows = 0, filled = 0, others = 0;
  while (std::getline(in, line)) {
    const std::vector<std::string> cells = training::splitCsvLine(line);
    ASSERT_EQ(cells.size(), header.size()) << line;
    ++rows;
    filled += !cells[column].empty();
    others += !cells[other].empty();
  }
  EXPECT_GT(rows, 0);
  EXPECT_EQ(filled, rows) << "a figure on every row (the bandit updates on every batch)";
  EXPECT_EQ(others, 0) << "another algorithm's columns stay empty";
  std::filesystem::remove_all(dir);
}
