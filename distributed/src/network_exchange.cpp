#include "cbtrl/distributed/network_exchange.h"

#include <algorithm>
#include <charconv>
#include <cmath>

namespace cbtrl::distributed {

namespace {
constexpr std::string_view kControllerPrefix = "controller/";
constexpr std::string_view kEstimatorPrefix = "estimator/node";
constexpr std::string_view kKeptEstimatorPrefix = "kept/node";

// A non-negative decimal index, the whole of `s`; nullopt otherwise.
std::optional<int> indexOf(std::string_view s) {
  int v = -1;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size() || v < 0) return std::nullopt;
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
  return indexOf(owner.substr(kKeptEstimatorPrefix.size()));
}

NetworkInbox::NetworkInbox(training::RunContext& run, Accept accept, Rejections& rejections)
    : run_(run), accept_(accept), rejections_(rejections) {}

bool NetworkInbox::reject(const transport::ReceivedWeights& w, const std::string& reason) {
  rejections_.add(w.owner, "weights version " + std::to_string(w.snapshot.version), reason);
  return false;
}

bool NetworkInbox::apply(const transport::ReceivedWeights& w) {
  const std::string_view owner = w.owner;
  if (owner.starts_with(kKeptEstimatorPrefix)) return false;  // for the feasibility trainer, which takes it back
  if (w.stage >= run_.config.stages.size()) {
    return reject(w, "stage " + std::to_string(w.stage) + " of a run with " + std::to_string(run_.config.stages.size()));
  }
  const auto& values = w.snapshot.values;
  if (!std::all_of(values.begin(), values.end(), [](float v) { return std::isfinite(v); })) {
    return reject(w, "a parameter that is not finite");
  }
  if (owner.starts_with(kEstimatorPrefix)) {
    if (!accept_.estimators) return false;
    const std::optional<int> node = indexOf(owner.substr(kEstimatorPrefix.size()));
    if (!node) return reject(w, "a malformed owner");
    if (!run_.feasibility || !run_.feasibility->hasEstimator(*node)) {
      return reject(w, "this run has no estimator for node " + std::to_string(*node));
    }
    auto it = estimators_.find(*node);
    if (it != estimators_.end() && it->second.first >= w.snapshot.version) return false;
    try {
      run_.feasibility->load(*node, w.snapshot);
    } catch (const nn::SnapshotError& e) {
      return reject(w, e.what());
    }
    estimators_[*node] = {w.snapshot.version, static_cast<long>(w.stage)};
    ++loads_;
    return true;
  }
  if (owner.starts_with(kControllerPrefix)) {
    if (!accept_.controllers) return false;
    const auto rest = owner.substr(kControllerPrefix.size());
    const auto slash = rest.rfind('/');
    if (slash == std::string_view::npos) return reject(w, "a malformed owner");
    const std::string controller(rest.substr(0, slash));
    const std::optional<int> part = indexOf(rest.substr(slash + 1));
    if (!part) return reject(w, "a malformed owner");
    const auto learner = run_.learners.find(controller);
    if (learner == run_.learners.end()) return reject(w, "this run has no controller " + controller);
    const std::size_t parts = learner->second->snapshots().size();
    if (static_cast<std::size_t>(*part) >= parts) {
      return reject(w, "controller " + controller + " has " + std::to_string(parts) + " networks");
    }
    const auto loaded = policy_versions_.find(controller);
    if (loaded != policy_versions_.end() && w.snapshot.version <= loaded->second) return false;
    Pending& p = pending_[controller];
    if (p.parts.size() != parts || p.version != w.snapshot.version) {
      if (!p.parts.empty() && p.version > w.snapshot.version) return false;  // an older version than one half-received
      p = Pending{w.snapshot.version, std::vector<nn::ParameterSnapshot>(parts), std::vector<bool>(parts, false)};
    }
    p.parts[*part] = w.snapshot;
    p.have[*part] = true;
    for (const bool h : p.have) {
      if (!h) return false;
    }
    try {
      learner->second->load(p.parts);
    } catch (const nn::SnapshotError& e) {
      pending_.erase(controller);
      return reject(w, "version " + std::to_string(w.snapshot.version) + " of controller " + controller + ": " + e.what());
    }
    policy_versions_[controller] = p.version;
    pending_.erase(controller);
    ++loads_;
    return true;
  }
  return reject(w, "an unknown owner");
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
