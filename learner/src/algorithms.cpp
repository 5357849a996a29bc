#include "cbtrl/learner/algorithms.h"

#include <array>
#include <stdexcept>

namespace cbtrl::learner {

namespace {

std::unique_ptr<ControllerLearner> makePpo(const LearnerRequest& r, const LearnerSettings& s) {
  return makePpoLearner(r.controller, r.nodes, r.observations, r.actions, r.action_factors, s.ppo, r.seed);
}

std::unique_ptr<ControllerLearner> makeDqn(const LearnerRequest& r, const LearnerSettings& s) {
  return makeDqnLearner(r.controller, r.nodes, r.observations, r.actions, s.dqn, r.seed);
}

constexpr std::array kAlgorithms = {
    Algorithm{.name = "ppo", .on_policy = true, .needs_next_masks = false, .make = makePpo},
    Algorithm{.name = "dqn", .on_policy = false, .needs_next_masks = true, .make = makeDqn},
};

}  // namespace

std::span<const Algorithm> algorithms() { return kAlgorithms; }

std::string algorithmNames() {
  std::string names;
  for (const Algorithm& a : kAlgorithms) names += (names.empty() ? "" : ", ") + std::string(a.name);
  return names;
}

const Algorithm& algorithm(std::string_view name) {
  for (const Algorithm& a : kAlgorithms) {
    if (a.name == name) return a;
  }
  throw std::invalid_argument("algorithm '" + std::string(name) + "' is not one of " + algorithmNames());
}

}  // namespace cbtrl::learner
