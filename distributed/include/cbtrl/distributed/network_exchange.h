#pragma once
// How a run's networks travel as NetworkWeights: a controller's k-th network as
// "controller/<ID>/<k>", a node's estimator as "estimator/node<N>". The inbox
// loads what arrives into a process's RunContext, a controller only once all its
// networks of one version are there.
//
// With evaluation.keep_best the learner sends the estimator that masked a stage's
// best policy back to the feasibility trainer as "kept/node<N>"; the trainer, the
// one writer of estimator versions, loads it as its next version and publishes it
// as usual. Inboxes ignore "kept/" networks.

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "cbtrl/distributed/rejections.h"
#include "cbtrl/training/run_setup.h"
#include "cbtrl/transport/transport.h"

namespace cbtrl::distributed {

void publishController(transport::WeightsPublisher& out, const learner::ControllerLearner& learner, std::uint32_t stage);
void publishEstimator(transport::WeightsPublisher& out, const feasibility::FeasibilityTrainer& trainer, int node,
                      std::uint32_t stage);

void publishKeptEstimator(transport::WeightsPublisher& out, int node, const nn::ParameterSnapshot& snapshot, std::uint32_t stage);
/// The node of a "kept/node<N>" network; nullopt for any other owner.
std::optional<int> keptEstimatorNode(const transport::ReceivedWeights& weights);

class NetworkInbox {
 public:
  struct Accept {
    bool controllers = true;
    bool estimators = true;
  };
  /// Networks that do not fit the run are counted in `rejections`.
  NetworkInbox(training::RunContext& run, Accept accept, Rejections& rejections);

  /// Loads the network if it completes a newer version; false if it was ignored.
  /// A network that does not fit the run (an unknown owner, a wrong shape, a value
  /// that is not finite, a stage the run does not have) is dropped and counted
  /// under its owner: what is loaded is unchanged.
  bool apply(const transport::ReceivedWeights& weights);

  /// A version of the controller at least this new has been loaded.
  bool hasPolicy(const std::string& controller, std::uint64_t version) const;
  /// Newest loaded estimator version; 0 if none.
  std::uint64_t estimatorVersion(int node) const;
  /// The stage of the newest loaded estimator of the node; -1 if none yet.
  long estimatorStage(int node) const;
  /// Loaded versions so far, all networks (for the checks of the integration test).
  std::uint64_t loads() const { return loads_; }

 private:
  bool reject(const transport::ReceivedWeights& weights, const std::string& reason);

  training::RunContext& run_;
  Accept accept_;
  Rejections& rejections_;
  struct Pending {
    std::uint64_t version = 0;
    std::vector<nn::ParameterSnapshot> parts;
    std::vector<bool> have;
  };
  std::map<std::string, Pending> pending_;
  std::map<std::string, std::uint64_t> policy_versions_;
  std::map<int, std::pair<std::uint64_t, long>> estimators_;  // node -> (version, stage)
  std::uint64_t loads_ = 0;
};

}  // namespace cbtrl::distributed
