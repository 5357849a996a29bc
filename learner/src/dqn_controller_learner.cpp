#include "cbtrl/learner/controller_learner.h"

namespace cbtrl::learner {

namespace {

class DqnControllerLearner final : public ControllerLearner {
 public:
  DqnControllerLearner(const std::string& controller, std::set<int> nodes, int observations, int actions,
                       const DqnLearnerSettings& settings, std::uint64_t seed)
      : ControllerLearner(controller, std::move(nodes)),
        dqn_(observations, actions, settings.dqn, seed),
        policy_(dqn_.network(), epsilon_),
        rng_(seed ^ 0xD1B54A32D192ED03ULL) {}

  const rl::Policy& policy() const override { return policy_; }
  std::uint64_t version() const override { return version_; }

  // Every own transition goes to the replay with the mask its node allows at x';
  // a cut (control passed to another node) bootstraps like a truncation.
  LearnerStats learn(const rl::TransitionBatch& batch, float progress) override {
    LearnerStats stats;
    setActingProgress(progress);
    int steps = 0;  // gradient steps on this batch, and the means of their figures
    double loss = 0, mean_q = 0;
    for (int i = 0; i < batch.size(); ++i) {
      if (!nodes_.count(batch.node[i])) continue;
      ++stats.transitions;
      const std::optional<rl::DqnStats> step =
          dqn_.observe(batch.observation(i), batch.action[i], batch.reward[i], batch.nextObservation(i), batch.terminated(i),
                       batch.nextMaskOf(i), rng_);
      if (!step) continue;
      ++steps;
      loss += step->loss;
      mean_q += step->mean_q;
    }
    if (steps > 0) stats.metrics = {{"td_loss", loss / steps}, {"q_values", mean_q / steps}};
    // One version per batch consumed, whether it held own transitions or a
    // gradient step was taken (before learning_starts): the version counts the
    // batches learned from, by which the actor processes pace themselves, and the
    // behaviour (epsilon) moved anyway.
    stats.updated = true;
    ++version_;
    return stats;
  }

  void setActingProgress(float progress) override { epsilon_ = dqn_.epsilon(static_cast<long>(progress * 1e6f), 1'000'000L); }

  std::vector<nn::ParameterSnapshot> snapshots() const override { return {dqn_.network().snapshot(version_)}; }

  void load(const std::vector<nn::ParameterSnapshot>& s) override {
    if (s.size() != 1) throw nn::SnapshotError("a DQN controller has 1 network, got " + std::to_string(s.size()));
    dqn_.network().load(s[0]);
    dqn_.updateTarget();
    version_ = s[0].version;
  }

 private:
  rl::DqnLearner dqn_;
  float epsilon_ = 1.0f;
  rl::QPolicy policy_;
  std::mt19937_64 rng_;
  std::uint64_t version_ = 0;
};

}  // namespace

void DqnLearnerSettings::fields(SettingsFields& f) {
  f.field("hidden", dqn.hidden, kLayerWidthRange);
  f.field("learning_rate", dqn.learning_rate, kLearningRateRange);
  f.field("gamma", dqn.gamma, kDiscountRange);
  f.field("batch_size", dqn.batch_size, ValueRange{1, 1e6});
  f.field("buffer_size", dqn.buffer_size, ValueRange{1, 1e8});
  f.field("learning_starts", dqn.learning_starts, kNonNegativeRange);
  f.field("train_frequency", dqn.train_frequency, ValueRange{1, 1e9});
  f.field("target_update_interval", dqn.target_update_interval, ValueRange{1, 1e9});
  f.field("tau", dqn.tau, ValueRange{0, 1, true, false});
  f.field("exploration_fraction", dqn.exploration_fraction, kProbabilityRange);
  f.field("exploration_initial", dqn.exploration_initial, kProbabilityRange);
  f.field("exploration_final", dqn.exploration_final, kProbabilityRange);
  f.field("max_grad_norm", dqn.max_grad_norm, kNonNegativeRange);
  f.field("double_q", dqn.double_q);
  f.field("huber_loss", dqn.huber_loss);
}

std::unique_ptr<ControllerLearner> makeDqnLearner(const std::string& controller, std::set<int> nodes, int observations,
                                                  int actions, const DqnLearnerSettings& settings, std::uint64_t seed) {
  return std::make_unique<DqnControllerLearner>(controller, std::move(nodes), observations, actions, settings, seed);
}

}  // namespace cbtrl::learner
