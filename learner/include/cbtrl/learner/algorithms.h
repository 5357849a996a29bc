#pragma once
// The learning algorithms a controller can be trained with, by config name, and
// what the rest of the system needs to know of each: how to make its learner,
// whether actors pace by its updates or by the batches it consumes, whether its
// targets need the mask of the next state. Adding an algorithm is a learner class
// and one entry in algorithms.cpp (plus its settings in LearnerSettings).

#include <memory>
#include <set>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "cbtrl/learner/controller_learner.h"

namespace cbtrl::learner {

/// Every algorithm's settings, as the config gives them; each uses its own.
struct LearnerSettings {
  PpoLearnerSettings ppo;
  DqnLearnerSettings dqn;
};

/// What a learner is made for: one controller acting in `nodes`, the
/// environment's sizes (and its product structure, empty if none), a seed.
struct LearnerRequest {
  std::string controller;
  std::set<int> nodes;
  int observations = 0, actions = 0;
  std::vector<int> action_factors;
  std::uint64_t seed = 0;
};

struct Algorithm {
  std::string_view name;
  /// Learns only from data of its current policy (PPO): an actor collects its
  /// share of one update's batch per policy version. Otherwise (DQN) the learner
  /// makes a version per batch it consumes and actors keep about one batch each in flight.
  bool on_policy = false;
  /// Its targets need the allowed set at x' (DQN's max over U(x')): actors record next-state masks.
  bool needs_next_masks = false;
  /// Throws std::invalid_argument for a request it cannot serve (a factored head without factors).
  std::unique_ptr<ControllerLearner> (*make)(const LearnerRequest&, const LearnerSettings&) = nullptr;
};

std::span<const Algorithm> algorithms();
/// Throws std::invalid_argument naming the known algorithms for an unknown name.
const Algorithm& algorithm(std::string_view name);
/// "ppo, dqn": for messages.
std::string algorithmNames();

}  // namespace cbtrl::learner
