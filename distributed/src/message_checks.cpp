#include "cbtrl/distributed/message_checks.h"
#include "cbtrl/distributed/run_end.h"

#include <algorithm>
#include <cmath>

namespace cbtrl::distributed {

std::string controlProblem(const transport::RunControl& c, const training::TrainConfig& config) {
  if (c.stage >= config.stages.size()) {
    return "stage " + std::to_string(c.stage) + " of a run with " + std::to_string(config.stages.size());
  }
  if (c.learning_controller != config.stages[c.stage].controller) {
    return "learning controller '" + c.learning_controller.substr(0, 64) + "' in stage " + std::to_string(c.stage) +
           ", which trains " + config.stages[c.stage].controller;
  }
  for (const auto& [controller, version] : c.policy_versions) {
    const bool trained =
        std::any_of(config.stages.begin(), config.stages.end(),
                    [&controller = controller](const training::StageConfig& s) { return s.controller == controller; });
    if (!trained) return "a policy version of '" + controller.substr(0, 64) + "', which this run does not train";
  }
  return {};
}

std::optional<transport::RunControl> newestValidControl(std::vector<transport::RunControl>&& received, const std::string& run_id,
                                                        const training::TrainConfig& config, Rejections& rejected) {
  std::optional<transport::RunControl> newest;
  for (auto& c : received) {
    if (c.run != run_id) continue;  // another run's (a partition keeps them apart; this is the second check)
    if (const std::string problem = controlProblem(c, config); !problem.empty()) {
      rejected.add("run control", "stage " + std::to_string(c.stage), problem);
      continue;
    }
    newest = std::move(c);
  }
  return newest;
}

std::string statsProblem(const transport::ProcessStats& s, const RunShape& shape) {
  if (s.stage >= static_cast<std::uint32_t>(shape.stages)) {
    return "stage " + std::to_string(s.stage) + " of a run with " + std::to_string(shape.stages);
  }
  if (!std::isfinite(s.episode_return_sum) || !std::isfinite(s.steps_per_second) || !std::isfinite(s.eval_success)) {
    return "a number that is not finite";
  }
  if (s.successes > s.episodes) {
    return std::to_string(s.successes) + " successes in " + std::to_string(s.episodes) + " episodes";
  }
  if (s.violations_by_stage.size() > static_cast<std::size_t>(shape.stages)) {
    return "violations of " + std::to_string(s.violations_by_stage.size()) + " stages in a run with " +
           std::to_string(shape.stages);
  }
  // The live view draws these per node and per slot: they must name the run's nodes and slots.
  if (shape.environments > 0 && s.active_nodes.size() > static_cast<std::size_t>(shape.environments)) {
    return "active nodes of " + std::to_string(s.active_nodes.size()) + " environment slots, an actor runs " +
           std::to_string(shape.environments);
  }
  for (const std::int32_t node : s.active_nodes) {
    if (node < 0 || node > shape.nodes) {
      return "active node " + std::to_string(node) + " in a tree of " + std::to_string(shape.nodes) + " action nodes";
    }
  }
  if (s.node_steps.size() > static_cast<std::size_t>(shape.nodes) + 1) {
    return "steps of " + std::to_string(s.node_steps.size()) + " nodes in a tree of " + std::to_string(shape.nodes) +
           " action nodes";
  }
  if (!s.supersedes.empty() && (s.supersedes == s.process || !isActorName(s.supersedes) || s.supersedes.size() > 128)) {
    return "it supersedes '" + s.supersedes.substr(0, 128) + "', which cannot be another actor";
  }
  return {};
}

}  // namespace cbtrl::distributed
