#pragma once
// The actor: several environments stepped under the behaviour tree. At each step
// the tree's active node picks the controller; under progress constraints the
// node's feasibility estimator masks the actions that would leave its convergence
// set; the transition is recorded with everything learners need. The same loop
// collects training data and runs evaluations.

#include <cstdint>
#include <functional>
#include <stdexcept>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <span>
#include <vector>

#include "cbtrl/actors/condition_map.h"
#include "cbtrl/actors/constraint_monitor.h"
#include "cbtrl/rl/policy.h"
#include "cbtrl/envs/environment.h"
#include "cbtrl/rl/feasibility.h"
#include "cbtrl/rl/transition_batch.h"

namespace cbtrl::actors {

using EnvFactory = std::function<std::unique_ptr<envs::Environment>()>;

/// runEpisodes() was asked to stop (a signal): the episodes it ran are no result.
struct EpisodesStopped : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct ActorConfig {
  int num_envs = 8;
  std::string setup = "task";  ///< the environments' start distribution
  /// true: the tree's active node picks the controller. false: `acting_controller`
  /// acts at every step (a dedicated training set-up, or standard RL without a BT).
  bool under_tree = true;
  std::string acting_controller;
  /// For a flat set-up, the node (by name) the acting controller stands in for,
  /// when it serves several; default: its first node.
  std::string acting_node;
  /// Flat set-ups: other nodes of the acting controller, each in its own set-up,
  /// that share the environments with `setup`/`acting_node` (environment i runs
  /// option i mod (1 + size), option 0 the stage's own). A controller that serves
  /// several nodes keeps practising the earlier ones instead of being overwritten.
  struct FlatSetup {
    std::string setup;
    std::string node;
  };
  std::vector<FlatSetup> rehearsals;
  /// The controller whose actions are sampled; all others act greedily (frozen).
  /// Empty: none is learning, and every controller samples unless `greedy`.
  std::string learning_controller;
  /// Controller ID -> reward channel of the environment; default: the same name.
  std::map<std::string, std::string> reward_channels;
  bool progress_constraints = false;  ///< mask with the active node's estimator
  float mask_threshold = 0.0f;
  /// Per action node (by name) a threshold of its own instead of mask_threshold.
  std::map<std::string, float> node_mask_thresholds;
  /// Reward term -> scale, given to every environment (Environment::setRewardScale):
  /// a stage's training schedule. Empty: the task's rewards.
  std::map<std::string, double> reward_scales;
  float penalty = 0.0f;            ///< BT-Penalty: subtracted when the learning node leaves its C_i
  bool greedy = false;             ///< every controller acts greedily (evaluation)
  bool record_next_masks = false;  ///< fill TransitionBatch::next_mask (DQN needs it)
  std::uint64_t seed = 0;
  int record_trajectories = 0;  ///< keep the states of the first K episodes
  /// Keep every episode's first and last state (EpisodeRecord::start_state, end_state).
  bool record_endpoints = false;
};

/// One transition that left the acting node's convergence set.
struct ViolationEvent {
  int step = 0;      ///< its index in the episode
  std::string node;  ///< the node that was active (and answers for it)
  int action = 0;
  bool mask_fallback = false;       ///< the mask allowed no action and fell back to the least-bad
  std::vector<std::string> blamed;  ///< conditions whose change broke C_i
  std::vector<float> observation;   ///< the raw (unnormalised) observation before the step
};

/// One episode: finished, or cut where it stood at the end of a stage.
struct EpisodeRecord {
  std::uint64_t id = 0;
  int steps = 0;
  bool complete = true;       ///< false: cut by takeUnfinishedEpisodes (success/timeout/failure mean nothing)
  double episode_return = 0;  ///< of the learning controller's reward (all steps if none)
  bool success = false, timeout = false, failure = false;
  int violations = 0;
  std::map<std::string, int> violations_by_condition;  ///< blamed condition -> count
  int mask_fallbacks = 0;
  std::vector<ViolationEvent> violation_events;  ///< one per violation, in order
  std::vector<double> trajectory;                ///< (state_columns..., active node) per state, if recorded
  /// The environment's state_columns when the episode began and when it ended
  /// (ActorConfig::record_endpoints; empty otherwise or for a cut episode).
  std::vector<double> start_state, end_state;
  /// Steps each node acted, by 1-based progression index (index 0: none); sized
  /// to the progression plus one.
  std::vector<int> steps_by_node;
  std::vector<int> mask_fallbacks_by_node;  ///< mask fallbacks, indexed as steps_by_node
  int end_node = 0;                         ///< the node that acted at the last step (0: none)
};

class ActorLoop {
 public:
  ActorLoop(const EnvFactory& make_env, const analysis::ConvergenceAnalysis& analysis, ActorConfig config);
  ~ActorLoop();
  ActorLoop(const ActorLoop&) = delete;
  ActorLoop& operator=(const ActorLoop&) = delete;

  /// Policies by controller ID; estimators by 1-based node index. Not owned.
  void setPolicy(const std::string& controller, const rl::Policy* policy);
  void setEstimator(int node_index, const rl::FeasibilityEstimator* estimator, std::uint64_t version);
  void setPolicyVersion(std::uint64_t version) { policy_version_ = version; }

  /// Steps every environment `steps_per_env` times and returns the transitions.
  rl::TransitionBatch collect(int steps_per_env);
  /// Runs episodes 0 .. episodes-1 to their end, in parallel over the
  /// environments, and returns them in that order. Episode k starts from a state
  /// that depends on the seed and k only, so the same episodes are run whatever
  /// the number of environments (short episodes are not favoured: all finish).
  /// `stop`, asked between steps, ends the run early: EpisodesStopped.
  std::vector<EpisodeRecord> runEpisodes(int episodes, const std::function<bool()>& stop = {});
  /// Episodes finished since the last call.
  std::vector<EpisodeRecord> takeFinishedEpisodes();
  /// Ends every running episode where it stands (the end of a stage) and returns
  /// those that took a step, marked incomplete, so that their violations are
  /// counted too; the environments start new episodes.
  std::vector<EpisodeRecord> takeUnfinishedEpisodes();

  const envs::EnvSpec& envSpec() const { return spec_; }
  int observationSize() const { return static_cast<int>(spec_.observation_names.size()); }
  long envSteps() const { return env_steps_; }
  /// 1-based index of the first node using the controller, 0 if none.
  int nodeOfController(const std::string& controller) const;
  int environments() const { return static_cast<int>(slots_.size()); }

 private:
  struct Slot;
  // One control step of a set of slots, in phases, so that the networks see every
  // slot that needs them at once: who acts (decide), the estimators' masks for all
  // slots of a node (maskSlots), the policies' actions for all slots of a
  // controller (actSlots), then each environment's step (advance).
  void stepSlots(std::span<Slot* const> slots, rl::TransitionBatch* out);
  void decide(Slot& s) const;
  void maskSlots(std::span<Slot* const> slots);
  void actSlots(std::span<Slot* const> slots);
  void advance(Slot& s, rl::TransitionBatch* out);
  void recordViolation(Slot& s, bt::Valuation next);
  void startEpisode(Slot& s, std::uint64_t id);
  void normalise(std::span<const float> raw, std::span<float> out) const;
  bt::Valuation treeValuation(const envs::Environment& env) const;
  int activeNode(bt::Valuation v, bt::Status* status) const;
  void allowAll(std::span<std::uint64_t> mask) const;
  int controllerIndex(const std::string& controller) const;
  /// A flat set-up's node by name (empty: the acting controller's first node; 0
  /// if it is not in the tree); throws if it is not one of the acting controller's.
  int flatNode(const std::string& node) const;

  const analysis::ConvergenceAnalysis& analysis_;
  ConstraintMonitor monitor_;
  ActorConfig config_;
  envs::EnvSpec spec_;
  std::unique_ptr<ConditionMap> conditions_;
  std::vector<int> node_of_action_;       // tree action -> 1-based progression index
  std::vector<float> threshold_of_node_;  // the mask threshold by progression index
  // Controllers by index, resolved at construction: the tree's, then a flat set-up's own.
  std::vector<std::string> controllers_;
  std::vector<int> controller_of_node_;  // 1-based node -> controller index
  int acting_controller_ = -1;           // a flat set-up's controller
  int learning_controller_ = -1;
  std::vector<const rl::Policy*> policies_;  // by controller index
  std::vector<int> reward_channel_;          // by controller index; -1: the environment has none
  std::vector<std::pair<const rl::FeasibilityEstimator*, std::uint64_t>> estimators_;  // by node
  std::vector<std::unique_ptr<Slot>> slots_;
  std::vector<Slot*> all_slots_;
  std::vector<EpisodeRecord> finished_;
  std::uint64_t policy_version_ = 0;
  long env_steps_ = 0;
  std::uint64_t episodes_started_ = 0;
  bool seed_by_episode_ = false;  // runEpisodes: an episode's start depends on its index only
  int run_episodes_ = -1;         // runEpisodes: how many; -1 while collecting
  int next_run_episode_ = 0;
  int mask_words_ = 0;
  // Batch scratch.
  std::vector<Slot*> group_;
  nn::Matrix batch_obs_, batch_q_;
  std::vector<std::span<const std::uint64_t>> batch_masks_;
  std::vector<std::mt19937_64*> batch_rngs_;
  std::vector<rl::ActionChoice> batch_choices_;
  std::vector<float> next_q_;  // the estimator at x' (DQN's next-state masks)
};

}  // namespace cbtrl::actors
