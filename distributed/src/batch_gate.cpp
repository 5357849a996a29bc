#include "cbtrl/distributed/batch_gate.h"

namespace cbtrl::distributed {

RunShape shapeOf(const training::RunContext& run) {
  RunShape s;
  s.observations = static_cast<int>(run.spec.observation_names.size());
  s.actions = run.spec.actions;
  s.nodes = static_cast<int>(run.analysis->progression().size());
  s.environments = run.config.num_envs;
  s.stages = static_cast<int>(run.config.stages.size());
  return s;
}

BatchGate::BatchGate(RunShape shape, std::string consumer, std::ostream& log)
    : shape_(shape), rejections_(std::move(consumer), log) {}

bool BatchGate::admit(const std::string& from, std::uint64_t sequence, std::uint32_t stage, const rl::TransitionBatch& batch) {
  std::string reason;
  if (stage >= static_cast<std::uint32_t>(shape_.stages)) {
    reason = "stage " + std::to_string(stage) + " of a run with " + std::to_string(shape_.stages);
  } else {
    reason = batch.problem(shape_.observations, shape_.actions, shape_.nodes);
  }
  if (reason.empty()) {
    for (std::size_t i = 0; i < batch.env.size(); ++i) {
      if (batch.env[i] >= static_cast<std::uint32_t>(shape_.environments)) {
        reason = "transition " + std::to_string(i) + ": environment " + std::to_string(batch.env[i]) + " of an actor with " +
                 std::to_string(shape_.environments);
        break;
      }
    }
  }
  if (reason.empty()) return true;
  rejections_.add(from, "batch " + std::to_string(sequence), reason);
  return false;
}

}  // namespace cbtrl::distributed
