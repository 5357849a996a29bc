#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "cbtrl/learner/controller_learner.h"
#include "cbtrl/rl/gae.h"
#include "cbtrl/rl/running_stats.h"
#include "cbtrl/rl/schedule.h"

namespace cbtrl::learner {

namespace {

std::vector<int> headFactors(const std::string& head, const std::vector<int>& action_factors, int actions) {
  if (head == "flat") return {};
  if (head != "factored") throw std::invalid_argument("ppo.head '" + head + "' is not one of flat, factored");
  if (action_factors.empty()) {
    throw std::invalid_argument("ppo.head is factored, but the environment's " + std::to_string(actions) +
                                " actions are not a product of factors");
  }
  return action_factors;
}

class PpoControllerLearner final : public ControllerLearner {
 public:
  PpoControllerLearner(const std::string& controller, std::set<int> nodes, int observations, int actions,
                       const std::vector<int>& action_factors, const PpoLearnerSettings& settings, std::uint64_t seed)
      : ControllerLearner(controller, std::move(nodes)),
        settings_(settings),
        learner_(rl::ActorCriticSpec{observations, actions, settings.hidden, nn::Activation::Tanh,
                                     headFactors(settings.head, action_factors, actions)},
                 settings.ppo, seed),
        policy_(learner_.model()),
        actions_(actions) {
    resetPending();
    setActingProgress(0);
  }

  const rl::Policy& policy() const override { return policy_; }
  std::uint64_t version() const override { return version_; }

  void setActingProgress(float progress) override {
    learner_.model().setExploration(
        rl::linearSchedule(settings_.exploration_initial, settings_.exploration_final, progress, settings_.exploration_fraction));
  }

  LearnerStats learn(const rl::TransitionBatch& batch, float progress) override {
    LearnerStats stats;
    setActingProgress(progress);
    // This controller's steps, per environment in time order (a batch interleaves them).
    std::vector<std::vector<int>> per_env;
    for (int i = 0; i < batch.size(); ++i) {
      if (!nodes_.count(batch.node[i])) continue;
      if (batch.policy_version[i] + static_cast<std::uint64_t>(settings_.max_policy_lag) < version_) {
        ++stats.dropped_stale;
        continue;
      }
      const std::uint32_t e = batch.env[i];
      if (per_env.size() <= e) per_env.resize(e + 1);
      per_env[e].push_back(i);
      ++stats.transitions;
    }
    // Segments end at a flag or at the batch end; V after a non-terminal end is
    // bootstrapped from x' with the current value network.
    struct Segment {
      std::span<const int> steps;
      float bootstrap;
    };
    std::vector<Segment> segments;
    nn::MlpCache cache;
    for (const auto& steps : per_env) {
      std::size_t start = 0;
      for (std::size_t j = 0; j < steps.size(); ++j) {
        const int i = steps[j];
        const bool last = j + 1 == steps.size();
        const bool consecutive = !last && batch.episode[steps[j + 1]] == batch.episode[i] && !batch.segmentEnds(i);
        if (consecutive) continue;
        float bootstrap = 0;
        if (!batch.terminated(i)) {
          const auto next = batch.nextObservation(i);
          const Eigen::Map<const nn::Matrix> x(next.data(), batch.observations, 1);
          bootstrap = learner_.model().value().forward(x, cache)(0, 0);
        }
        segments.push_back({std::span(steps).subspan(start, j + 1 - start), bootstrap});
        start = j + 1;
      }
    }
    float reward_scale = 1.0f;
    if (settings_.normalise_rewards) {
      // Gymnasium's NormalizeReward: rewards divided by the running standard
      // deviation of the discounted return, accumulated along each segment.
      for (const Segment& seg : segments) {
        double discounted = 0;
        for (const int i : seg.steps) {
          discounted = settings_.ppo.gamma * discounted + batch.reward[static_cast<std::size_t>(i)];
          return_stats_.add(discounted);
        }
      }
      reward_scale = static_cast<float>(1.0 / std::sqrt(return_stats_.variance() + 1e-8));
    }
    for (const Segment& seg : segments) appendSegment(batch, seg.steps, seg.bootstrap, reward_scale);
    if (pending_.size() >= settings_.batch_transitions) {
      if (settings_.anneal_learning_rate) {
        learner_.setLearningRate(settings_.ppo.learning_rate * std::max(0.0f, 1.0f - progress));
      }
      pending_.observations = Eigen::Map<const nn::Matrix>(pending_obs_.data(), learner_.model().observations(), pending_.size());
      const rl::PpoStats u = learner_.update(pending_);
      stats.metrics = {{"approx_kl", u.approx_kl},         {"entropy", u.entropy},
                       {"clip_fraction", u.clip_fraction}, {"policy_loss", u.policy_loss},
                       {"value_loss", u.value_loss},       {"explained_variance", u.explained_variance}};
      stats.updated = true;
      ++version_;
      resetPending();
    }
    return stats;
  }

  std::vector<nn::ParameterSnapshot> snapshots() const override {
    return {learner_.model().policy().snapshot(version_), learner_.model().value().snapshot(version_)};
  }

  void load(const std::vector<nn::ParameterSnapshot>& s) override {
    if (s.size() != 2) throw nn::SnapshotError("a PPO controller has 2 networks, got " + std::to_string(s.size()));
    rl::ActorCritic& model = learner_.model();
    // Check both before changing either, so that a bad pair leaves the learner unchanged.
    nn::Mlp policy_check = model.policy(), value_check = model.value();
    policy_check.load(s[0]);
    value_check.load(s[1]);
    model.policy().load(s[0]);
    model.value().load(s[1]);
    version_ = s[0].version;
  }

 private:
  void resetPending() {
    pending_ = rl::PpoBatch{};
    pending_.masks = rl::ActionMasks(actions_, 0);
    pending_obs_.clear();
  }

  // GAE over one segment; rewards scaled by reward_scale (clipped at +-10, as
  // Gymnasium's NormalizeReward, when rewards are normalised).
  void appendSegment(const rl::TransitionBatch& batch, std::span<const int> steps, float bootstrap, float reward_scale) {
    const auto n = steps.size();
    std::vector<float> rewards(n), values(n), advantages(n), returns(n);
    for (std::size_t k = 0; k < n; ++k) {
      rewards[k] = batch.reward[steps[k]];
      if (settings_.normalise_rewards) rewards[k] = std::clamp(rewards[k] * reward_scale, -10.0f, 10.0f);
      values[k] = batch.value[steps[k]];
    }
    rl::computeGae(rewards, values, bootstrap, batch.terminated(steps.back()), settings_.ppo.gamma, settings_.ppo.gae_lambda,
                   advantages, returns);
    for (std::size_t k = 0; k < n; ++k) {
      const int i = steps[k];
      const auto o = batch.observation(i);
      pending_obs_.insert(pending_obs_.end(), o.begin(), o.end());
      pending_.actions.push_back(batch.action[i]);
      pending_.masks.append(batch.maskOf(i));
      pending_.behaviour_log_probs.push_back(batch.log_prob[i]);
      pending_.values.push_back(values[k]);
      pending_.advantages.push_back(advantages[k]);
      pending_.returns.push_back(returns[k]);
    }
  }

  PpoLearnerSettings settings_;
  rl::PpoLearner learner_;
  rl::ActorCriticPolicy policy_;
  int actions_;
  rl::PpoBatch pending_;
  std::vector<float> pending_obs_;  // observations of pending_, column by column
  rl::RunningStats return_stats_;   // of the discounted return, for normalise_rewards
  std::uint64_t version_ = 0;
};

}  // namespace

void PpoLearnerSettings::fields(SettingsFields& f) {
  f.field("learning_rate", ppo.learning_rate, kLearningRateRange);
  f.field("gamma", ppo.gamma, kDiscountRange);
  f.field("gae_lambda", ppo.gae_lambda, kProbabilityRange);
  f.field("clip_coef", ppo.clip_coef, ValueRange{0, 10, true, false});
  f.field("clip_value_loss", ppo.clip_value_loss);
  f.field("entropy_coef", ppo.entropy_coef, ValueRange{0, 100});
  f.field("value_coef", ppo.value_coef, ValueRange{0, 100});
  f.field("max_grad_norm", ppo.max_grad_norm, kNonNegativeRange);
  f.field("epochs", ppo.epochs, ValueRange{1, 10000});
  f.field("minibatch_size", ppo.minibatch_size, ValueRange{1, 1e7});
  f.field("normalise_advantages", ppo.normalise_advantages);
  f.field("target_kl", ppo.target_kl, ValueRange{0, 100});
  f.field("hidden", hidden, kLayerWidthRange);
  f.field("head", head);
  f.field("batch_transitions", batch_transitions, ValueRange{1, 1e7});
  f.field("anneal_learning_rate", anneal_learning_rate);
  f.field("max_policy_lag", max_policy_lag, ValueRange{0, 1e6});
  f.field("normalise_rewards", normalise_rewards);
  f.field("exploration_initial", exploration_initial, kProbabilityRange);
  f.field("exploration_final", exploration_final, kProbabilityRange);
  f.field("exploration_fraction", exploration_fraction, kProbabilityRange);
}

std::string PpoLearnerSettings::error() const {
  if (head != "flat" && head != "factored") return "head '" + head + "' is not one of flat, factored";
  return {};
}

std::unique_ptr<ControllerLearner> makePpoLearner(const std::string& controller, std::set<int> nodes, int observations,
                                                  int actions, const std::vector<int>& action_factors,
                                                  const PpoLearnerSettings& settings, std::uint64_t seed) {
  return std::make_unique<PpoControllerLearner>(controller, std::move(nodes), observations, actions, action_factors, settings,
                                                seed);
}

}  // namespace cbtrl::learner
