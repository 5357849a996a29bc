#pragma once
// The learning algorithms a controller can be trained with, by config name, and
// what the rest of the system needs to know of each: how to make its learner and
// its settings, whether actors pace by its updates or by the batches it consumes,
// whether its targets need the mask of the next state, which figures it reports.
// Adding an algorithm is a learner class with its settings struct in files of its
// own, and one registration line in algorithms.cpp (docs/architecture.md).

#include <memory>
#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "cbtrl/learner/algorithm_settings.h"
#include "cbtrl/learner/controller_learner.h"

namespace cbtrl::learner {

/// What a learner is made for: one controller acting in `nodes`, the
/// environment's sizes (and its product structure, empty if none), a seed.
struct LearnerRequest {
  std::string controller;
  std::set<int> nodes;
  int observations = 0, actions = 0;
  std::vector<int> action_factors;
  std::uint64_t seed = 0;
};

/// One figure an algorithm reports per update: its metrics.csv column and its
/// TensorBoard tag (the names CleanRL and Stable-Baselines3 write).
struct MetricName {
  std::string column, tag;
};

struct Algorithm {
  std::string name;  ///< also the config section of its settings
  /// Learns only from data of its current policy (PPO): an actor collects its
  /// share of one update's batch per policy version. Otherwise (DQN) the learner
  /// makes a version per batch it consumes and actors keep about one batch each in flight.
  bool on_policy = false;
  /// Its targets need the allowed set at x' (DQN's max over U(x')): actors record next-state masks.
  bool needs_next_masks = false;
  /// Its settings with their defaults.
  std::unique_ptr<AlgorithmSettings> (*default_settings)() = nullptr;
  /// Throws std::invalid_argument for a request it cannot serve (a factored head
  /// without factors); `settings` are of default_settings()'s type.
  std::unique_ptr<ControllerLearner> (*make)(const LearnerRequest&, const AlgorithmSettings& settings) = nullptr;
  /// The names of LearnerStats::metrics it fills.
  std::vector<MetricName> metrics;
};

/// Adds an algorithm after the built-in ones (ppo, dqn); a name given twice, or an
/// entry without its factories, is refused (std::logic_error).
void registerAlgorithm(Algorithm algorithm);
/// Every registered algorithm, in the order of registration (addresses are stable).
std::vector<const Algorithm*> algorithms();
/// Throws std::invalid_argument naming the known algorithms for an unknown name.
const Algorithm& algorithm(std::string_view name);
/// "ppo, dqn": for messages.
std::string algorithmNames();
/// Every algorithm's metric names, each column once, in the order of registration.
std::vector<MetricName> algorithmMetrics();

/// The settings of every algorithm registered when it was made, as a config gives
/// them (each algorithm reads its own); copies are deep.
class LearnerSettings {
 public:
  LearnerSettings();
  LearnerSettings(const LearnerSettings& other);
  LearnerSettings& operator=(const LearnerSettings& other);
  LearnerSettings(LearnerSettings&&) noexcept = default;
  LearnerSettings& operator=(LearnerSettings&&) noexcept = default;
  ~LearnerSettings();

  /// std::invalid_argument for an algorithm it holds no settings of.
  AlgorithmSettings& of(std::string_view algorithm);
  const AlgorithmSettings& of(std::string_view algorithm) const;
  /// The settings as their own type: of("ppo") as PpoLearnerSettings.
  template <class S>
  S& as(std::string_view algorithm) {
    return dynamic_cast<S&>(of(algorithm));
  }
  template <class S>
  const S& as(std::string_view algorithm) const {
    return dynamic_cast<const S&>(of(algorithm));
  }
  /// The algorithms, in the order of registration.
  std::vector<std::string> names() const;

 private:
  std::vector<std::pair<std::string, std::unique_ptr<AlgorithmSettings>>> settings_;
};

}  // namespace cbtrl::learner
