#include "cbtrl/distributed/network_exchange.h"

#include <charconv>

namespace cbtrl::distributed {

namespace {
constexpr std::string_view kControllerPrefix = "controller/";
constexpr std::string_view kEstimatorPrefix = "estimator/node";
constexpr std::string_view kKeptEstimatorPrefix = "kept/node";

int parseInt(std::string_view s, const std::string& owner) {
  int v = -1;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size() || v < 0) {
    throw transport::TransportError("network weights with a malformed owner '" + owner + "'");
  }
  return v;
}
}  // namespace

void publishController(transport::WeightsPublisher& out, const learner::ControllerLearner& learner, std::uint32_t stage) {
  const auto snapshots = learner.snapshots();
  for (std::size_t k = 0; k < snapshots.size(); ++k) {
    out.publish(std::string(kControllerPrefix) + learner.controller() + "/" + std::to_string(k), snapshots[k], stage);
  }
}

void publishEstimator(transport::WeightsPublisher& out, const feasibility::FeasibilityTrainer& trainer, int node,
                      std::uint32_t stage) {
  out.publish(std::string(kEstimatorPrefix) + std::to_string(node), trainer.snapshot(node), stage);
}

void publishKeptEstimator(transport::WeightsPublisher& out, int node, const nn::ParameterSnapshot& snapshot,
                          std::uint32_t stage) {
  out.publish(std::string(kKeptEstimatorPrefix) + std::to_string(node), snapshot, stage);
}

std::optional<int> keptEstimatorNode(const transport::ReceivedWeights& w) {
  const std::string_view owner = w.owner;
  if (!owner.starts_with(kKeptEstimatorPrefix)) return std::nullopt;
  return parseInt(owner.substr(kKeptEstimatorPrefix.size()), w.owner);
}

NetworkInbox::NetworkInbox(training::RunContext& run, Accept accept) : run_(run), accept_(accept) {}

bool NetworkInbox::apply(const transport::ReceivedWeights& w) {
  const std::string_view owner = w.owner;
  if (owner.starts_with(kKeptEstimatorPrefix)) return false;  // for the feasibility trainer, which takes it back
  if (owner.starts_with(kEstimatorPrefix)) {
    if (!accept_.estimators) return false;
    const int node = parseInt(owner.substr(kEstimatorPrefix.size()), w.owner);
    if (!run_.feasibility || !run_.feasibility->hasEstimator(node)) {
      throw transport::TransportError("weights for '" + w.owner + "', but this run has no estimator for node " + std::to_string(node));
    }
    auto it = estimators_.find(node);
    if (it != estimators_.end() && it->second.first >= w.snapshot.version) return false;
    try {
      run_.feasibility->load(node, w.snapshot);
    } catch (const nn::SnapshotError& e) {
      throw transport::TransportError("weights for '" + w.owner + "': " + e.what());
    }
    estimators_[node] = {w.snapshot.version, static_cast<long>(w.stage)};
    ++loads_;
    return true;
  }
  if (owner.starts_with(kControllerPrefix)) {
    if (!accept_.controllers) return false;
    const auto rest = owner.substr(kControllerPrefix.size());
    const auto slash = rest.rfind('/');
    if (slash == std::string_view::npos) throw transport::TransportError("network weights with a malformed owner '" + w.owner + "'");
    const std::string controller(rest.substr(0, slash));
    const int part = parseInt(rest.substr(slash + 1), w.owner);
    const auto learner = run_.learners.find(controller);
    if (learner == run_.learners.end()) {
      throw transport::TransportError("weights for '" + w.owner + "', but this run has no controller " + controller);
    }
    const std::size_t parts = learner->second->snapshots().size();
    if (static_cast<std::size_t>(part) >= parts) {
      throw transport::TransportError("weights for '" + w.owner + "': controller " + controller + " has " +
                                      std::to_string(parts) + " networks");
    }
    const auto loaded = policy_versions_.find(controller);
    if (loaded != policy_versions_.end() && w.snapshot.version <= loaded->second) return false;
    Pending& p = pending_[controller];
    if (p.parts.size() != parts || p.version != w.snapshot.version) {
      if (!p.parts.empty() && p.version > w.snapshot.version) return false;  // an older version than one half-received
      p = Pending{w.snapshot.version, std::vector<nn::ParameterSnapshot>(parts), std::vector<bool>(parts, false)};
    }
    p.parts[part] = w.snapshot;
    p.have[part] = true;
    for (const bool h : p.have) {
      if (!h) return false;
    }
    try {
      learner->second->load(p.parts);
    } catch (const nn::SnapshotError& e) {
      throw transport::TransportError("weights for controller " + controller + " version " + std::to_string(p.version) + ": " + e.what());
    }
    policy_versions_[controller] = p.version;
    pending_.erase(controller);
    ++loads_;
    return true;
  }
  throw transport::TransportError("network weights of unknown owner '" + w.owner + "'");
}

bool NetworkInbox::hasPolicy(const std::string& controller, std::uint64_t version) const {
  const auto it = policy_versions_.find(controller);
  return it != policy_versions_.end() && it->second >= version;
}

std::uint64_t NetworkInbox::estimatorVersion(int node) const {
  const auto it = estimators_.find(node);
  return it == estimators_.end() ? 0 : it->second.first;
}

long NetworkInbox::estimatorStage(int node) const {
  const auto it = estimators_.find(node);
  return it == estimators_.end() ? -1 : it->second.second;
}

}  // namespace cbtrl::distributed
