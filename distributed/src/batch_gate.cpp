#include "cbtrl/distributed/batch_gate.h"

namespace cbtrl::distributed {

namespace {
// Sender names end up in logs and JSON keys: keep them short and printable.
std::string printable(const std::string& name) {
  std::string out;
  for (const char c : name.substr(0, 64)) out += (c >= 32 && c < 127) ? c : '?';
  return out;
}
}  // namespace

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
    : shape_(shape), consumer_(std::move(consumer)), log_(log) {}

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
  ++rejected_;
  const std::string sender = printable(from);
  // A flood of invented sender names must not grow the table without bound.
  const bool known = senders_.count(sender) > 0;
  Sender& s = known || senders_.size() < 256 ? senders_[sender] : senders_["(other senders)"];
  if (s.rejected++ == 0) {
    s.first_reason = reason;
    log_ << consumer_ << ": dropped batch " << sequence << " from '" << sender << "': " << reason
         << " (later ones from it are only counted)" << std::endl;
  }
  return false;
}

nlohmann::ordered_json BatchGate::toJson() const {
  nlohmann::ordered_json j = nlohmann::ordered_json::object();
  for (const auto& [sender, s] : senders_) j[sender] = {{"rejected", s.rejected}, {"first_reason", s.first_reason}};
  return j;
}

}  // namespace cbtrl::distributed
