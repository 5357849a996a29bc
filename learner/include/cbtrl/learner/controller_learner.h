#pragma once
// Trains one controller on the transitions of the nodes it acts for. The same
// class runs inside the single-process trainer and (later) the learner process.

#include <cstdint>
#include <memory>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "cbtrl/learner/algorithm_settings.h"
#include "cbtrl/nn/parameter_snapshot.h"
#include "cbtrl/rl/dqn.h"
#include "cbtrl/rl/policy.h"
#include "cbtrl/rl/ppo.h"
#include "cbtrl/rl/transition_batch.h"

namespace cbtrl::learner {

struct LearnerStats {
  int transitions = 0;    ///< of this controller in the batch
  int dropped_stale = 0;  ///< older than max_policy_lag versions
  bool updated = false;   ///< a new version was made
  /// The algorithm's own figures of the update(s) on this batch, by the metric
  /// names its Algorithm entry lists (algorithms.h); empty where it did not update.
  std::vector<std::pair<std::string, double>> metrics;
};

struct PpoLearnerSettings : SettingsOf<PpoLearnerSettings> {
  rl::PpoConfig ppo;
  std::vector<int> hidden = {64, 64};
  /// The policy head: "flat" (one logit per action) or "factored" (one logit per
  /// level of each factor of the environment's product action space; policy_head.h).
  std::string head = "flat";
  int batch_transitions = 2048;  ///< own transitions gathered before an update
  bool anneal_learning_rate = true;
  int max_policy_lag = 1;  ///< drop transitions acted by a policy more than this many versions old
  /// Divide rewards by the running standard deviation of the discounted return
  /// (Gymnasium's NormalizeReward, Stable-Baselines3's VecNormalize): returns of
  /// order 1 whatever the reward's scale (the warehouse's are 1e-3 a step).
  bool normalise_rewards = false;
  /// Behaviour exploration (ActorCritic::setExploration): epsilon goes linearly
  /// from exploration_initial to exploration_final over the first
  /// exploration_fraction of the stage, as DQN's. 0: act from pi alone.
  float exploration_initial = 0, exploration_final = 0, exploration_fraction = 0.5f;

  void fields(SettingsFields& f) override;
  std::string error() const override;
  long transitionsPerUpdate() const override { return batch_transitions; }
};

struct DqnLearnerSettings : SettingsOf<DqnLearnerSettings> {
  rl::DqnConfig dqn;

  void fields(SettingsFields& f) override;
};

class ControllerLearner {
 public:
  virtual ~ControllerLearner() = default;
  const std::string& controller() const { return controller_; }
  /// Node indices whose transitions this controller learns from.
  const std::set<int>& nodes() const { return nodes_; }
  /// Transitions of the batch acted by this controller's nodes.
  long ownSteps(const rl::TransitionBatch& batch) const {
    long n = 0;
    for (const std::int32_t node : batch.node) n += static_cast<long>(nodes_.count(node));
    return n;
  }

  virtual const rl::Policy& policy() const = 0;
  /// Consumes this controller's transitions; `progress` in [0, 1] drives schedules.
  virtual LearnerStats learn(const rl::TransitionBatch& batch, float progress) = 0;
  /// Where an acting copy of this learner (an actor process, which never calls
  /// learn) is in the stage, in [0, 1]: sets the schedules that shape behaviour,
  /// such as DQN's exploration rate. A no-op for learners whose policy is the
  /// weights alone.
  virtual void setActingProgress(float /*progress*/) {}
  virtual std::uint64_t version() const = 0;
  virtual std::vector<nn::ParameterSnapshot> snapshots() const = 0;
  /// Throws nn::SnapshotError on a snapshot that does not fit; the learner is unchanged then.
  virtual void load(const std::vector<nn::ParameterSnapshot>& snapshots) = 0;

 protected:
  ControllerLearner(std::string controller, std::set<int> nodes) : controller_(std::move(controller)), nodes_(std::move(nodes)) {}
  std::string controller_;
  std::set<int> nodes_;
};

/// `action_factors`: the environment's product structure (empty if none); a
/// factored head needs it (std::invalid_argument otherwise).
std::unique_ptr<ControllerLearner> makePpoLearner(const std::string& controller, std::set<int> nodes, int observations,
                                                  int actions, const std::vector<int>& action_factors,
                                                  const PpoLearnerSettings& settings, std::uint64_t seed);
std::unique_ptr<ControllerLearner> makeDqnLearner(const std::string& controller, std::set<int> nodes, int observations,
                                                  int actions, const DqnLearnerSettings& settings, std::uint64_t seed);

}  // namespace cbtrl::learner
