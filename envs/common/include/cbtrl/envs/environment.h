#pragma once
// The environment interface, in the style of Gymnasium (reset(seed) -> observation;
// step(action) -> observation, reward, terminated, truncated) and of EnvPool's
// small C++ base. One environment instance is single-threaded; run several for
// parallelism. Both goal-reach-2d and the warehouse implement it.

#include <algorithm>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "cbtrl/bt/status.h"

namespace cbtrl::envs {

/// What an environment is: sizes, names and the conditions it can evaluate.
struct EnvSpec {
  std::string name;
  std::vector<std::string> observation_names;
  /// Networks see (observation - offset) / scale: about unit size, documented per env.
  std::vector<float> observation_offset;
  std::vector<float> observation_scale;
  /// Then clipped to [-clip, clip] where clip > 0: a fine scale for what matters
  /// near (the warehouse's target - end effector) that saturates far away. Empty: none.
  std::vector<float> observation_clip;
  int actions = 0;
  std::string action_decoding;  ///< how an action index maps to a command
  /// The action space as a mixed-radix product a = a_0 + n_0 (a_1 + n_1 (...)),
  /// first factor fastest (goal-reach-2d: {5, 5}; the warehouse: {5, 5, 5, 5, 5, 2});
  /// empty if it is not one. Factored policy heads need it.
  std::vector<int> action_factors;
  std::vector<std::string> conditions;  ///< bit k of conditions() is conditions[k]
  /// Reward functions by name: one per controller set-up ("Safety", "Goal", ...) and
  /// "Standard" for flat RL without a BT. step() fills one reward per name.
  std::vector<std::string> reward_channels;
  /// Start distributions by name: "task" (the full task) and dedicated training
  /// set-ups of controllers (goal-reach-2d: "Safety").
  std::vector<std::string> setups;
  /// Reward terms a training stage may scale (setRewardScale), by name; empty: none.
  std::vector<std::string> reward_terms;
  int max_episode_steps = 0;
  /// Columns of logState() for rollouts (goal-reach-2d: x, y, vx, vy).
  std::vector<std::string> state_columns;
};

/// The networks' view of a raw observation: (raw - offset) / scale, clipped where
/// the spec clips. `out` has raw's size.
inline void normaliseObservation(const EnvSpec& spec, std::span<const float> raw, std::span<float> out) {
  for (std::size_t i = 0; i < raw.size(); ++i) {
    float v = (raw[i] - spec.observation_offset[i]) / spec.observation_scale[i];
    if (i < spec.observation_clip.size() && spec.observation_clip[i] > 0) {
      v = std::clamp(v, -spec.observation_clip[i], spec.observation_clip[i]);
    }
    out[i] = v;
  }
}

struct StepResult {
  bool terminated = false;  ///< the task ended (goal reached, or an emergency stop)
  bool truncated = false;   ///< the time limit ended the episode
  bool success = false;     ///< with terminated: the task was achieved
};

class Environment {
 public:
  virtual ~Environment() = default;
  virtual const EnvSpec& spec() const = 0;

  /// Selects the start distribution used by the following resets.
  virtual void setSetup(const std::string& setup) = 0;
  /// Starts an episode; writes the observation (spec().observation_names.size()).
  virtual void reset(std::uint64_t seed, std::span<float> observation) = 0;
  /// Applies an action index in [0, spec().actions); writes the next observation and
  /// one reward per spec().reward_channels. Out-of-range actions throw.
  virtual StepResult step(int action, std::span<float> observation, std::span<float> rewards) = 0;

  /// The conditions of the current state, bit k = spec().conditions[k].
  virtual bt::Valuation conditions() const = 0;
  /// The current state for logging, one value per spec().state_columns.
  virtual void logState(std::span<double> values) const = 0;
  /// Steps taken in the current episode.
  virtual int elapsedSteps() const = 0;
  /// Multiplies the reward term `term` (one of spec().reward_terms) by `scale` >= 0
  /// from the next step on, for a training schedule (the warehouse's Move trains
  /// without its -0.1 for hitting a wall: docs/warehouse.md). 1 is the task's reward.
  /// Throws std::invalid_argument for another name or a scale that is negative or
  /// not finite.
  virtual void setRewardScale(const std::string& term, double scale) {
    (void)scale;
    throw std::invalid_argument(spec().name + " has no reward term '" + term + "' to scale");
  }
};

}  // namespace cbtrl::envs
