#pragma once
// What run control and statistics from the network must satisfy before a process
// acts on them (batches: BatchGate; weights: NetworkInbox). Each returns an empty
// string for a message that fits the run, else the reason, for the log.

#include <optional>
#include <string>
#include <vector>

#include "cbtrl/distributed/batch_gate.h"
#include "cbtrl/distributed/rejections.h"
#include "cbtrl/training/train_config.h"
#include "cbtrl/transport/transport.h"

namespace cbtrl::distributed {

/// A stage of the config, its controller as the learning one, and policy versions
/// of controllers the config trains.
std::string controlProblem(const transport::RunControl& control, const training::TrainConfig& config);

/// The newest of `received` (oldest first) that is of run `run_id` and fits the
/// config; those of the run that do not fit are counted in `rejected`.
std::optional<transport::RunControl> newestValidControl(std::vector<transport::RunControl>&& received, const std::string& run_id,
                                                        const training::TrainConfig& config, Rejections& rejected);

/// A stage of the run, finite numbers, no more successes than episodes,
/// per-stage violations for no more stages than the run has, and active nodes
/// and node step counts of the run's action nodes (0..shape.nodes) and slots.
std::string statsProblem(const transport::ProcessStats& stats, const RunShape& shape);

}  // namespace cbtrl::distributed
