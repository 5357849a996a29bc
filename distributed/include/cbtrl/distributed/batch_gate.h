#pragma once
// The gate every transition batch from the network passes before it is logged,
// learned from or recorded as delivered. A batch that does not fit the run
// (sizes, finite values, action, node and environment ranges, its stage) is
// dropped, counted per sender and named in the log once per sender; the run
// goes on. Dropped batches are not recorded in the delivery ledger, so a forged
// one cannot take the place of an actor's real batch of that sequence number.

#include <ostream>
#include <string>

#include <nlohmann/json.hpp>

#include "cbtrl/distributed/rejections.h"
#include "cbtrl/training/run_setup.h"
#include "cbtrl/transport/transport.h"

namespace cbtrl::distributed {

struct RunShape {
  int observations = 0;
  int actions = 0;
  int nodes = 0;         ///< action nodes of the tree (node indices 0..nodes)
  int environments = 0;  ///< slots an actor runs (env indices 0..environments-1)
  int stages = 0;
};

/// The sizes a run's batches must have.
RunShape shapeOf(const training::RunContext& run);

class BatchGate {
 public:
  BatchGate(RunShape shape, std::string consumer, std::ostream& log);
  /// True if the batch fits the run; otherwise it is counted against its sender.
  bool admit(const transport::ReceivedTransitions& r) { return admit(r.actor, r.sequence, r.stage, r.batch); }
  bool admit(const std::string& sender, std::uint64_t sequence, std::uint32_t stage, const rl::TransitionBatch& batch);
  long rejected() const { return rejections_.count(); }
  /// Per sender: how many were dropped and why the first one was.
  nlohmann::ordered_json toJson() const { return rejections_.toJson(); }

 private:
  RunShape shape_;
  Rejections rejections_;
};

}  // namespace cbtrl::distributed
