#pragma once
// Everything a run is built from, made from its config: the tree and its
// analysis, the environment factory, one learner per controller and the
// feasibility trainer. Shared by `cbtrl train`, `cbtrl eval` and (later) the processes.

#include <filesystem>
#include <map>
#include <memory>
#include <string>

#include "cbtrl/actors/actor_loop.h"
#include "cbtrl/analysis/convergence.h"
#include "cbtrl/feasibility/feasibility_trainer.h"
#include "cbtrl/feasibility/transition_log.h"
#include "cbtrl/learner/controller_learner.h"
#include "cbtrl/training/train_config.h"

namespace cbtrl::training {

struct RunContext {
  TrainConfig config;
  std::unique_ptr<analysis::ConvergenceAnalysis> analysis;
  actors::EnvFactory make_env;
  envs::EnvSpec spec;
  std::map<std::string, std::unique_ptr<learner::ControllerLearner>> learners;  ///< by controller ID
  std::map<std::string, std::unique_ptr<rl::Policy>> scripted;                  ///< hand-written controllers, by ID
  std::unique_ptr<feasibility::FeasibilityTrainer> feasibility;                 ///< null for standard RL
};

/// The actor set-up of stage `stage` (0-based) of the config: who acts, who
/// learns, masks for CBTRL, the penalty for BT-Penalty.
actors::ActorConfig actorConfigFor(const TrainConfig& config, std::size_t stage, std::uint64_t seed);
/// The seed of a stage's actor in a single-process run.
std::uint64_t stageSeed(std::uint64_t seed, std::size_t stage);
/// The nodes of stage `stage` that have a feasibility estimator (none for standard
/// RL): the stage's node of a flat set-up that names one, else every node of its
/// controller. Their estimators are trained, and mask, in that stage.
std::vector<int> constrainedNodes(const RunContext& run, std::size_t stage);
/// The mask threshold of the action node at progression index `node` (its own, or the config's).
float maskThresholdOf(const RunContext& run, int node);

/// Gives an actor the run's policies and estimators.
void connectActor(actors::ActorLoop& actor, const RunContext& run);
/// The policies only (an actor that never masks need not read the estimators).
void connectPolicies(actors::ActorLoop& actor, const RunContext& run);

/// Resolves a relative path against the working directory, then against the
/// config file's directory and its parents (so configs/x/y.yaml can name trees/z.xml).
std::filesystem::path resolvePath(const std::string& path, const std::string& config_source);

std::unique_ptr<RunContext> makeRunContext(const TrainConfig& config);

/// What a prior dataset added to the feasibility trainer.
struct PriorDataset {
  std::string path;  ///< empty: none configured
  long batches = 0, transitions = 0;
  std::uint64_t torn_bytes = 0;  ///< a torn last record skipped (the writer crashed)
  /// The log named its environment and observation transform and they matched; false
  /// for a log of format 1 or 2, which records neither (loaded with a warning).
  bool identity_checked = false;
};
/// What this run's transitions are (environment, sizes, the observation transform
/// the actors apply): written into the logs it makes, required of those it reads.
feasibility::DatasetIdentity datasetIdentity(const RunContext& run);
/// Adds config.feasibility.prior_dataset (if set) to run.feasibility. Throws if the
/// method has no estimators or the log cannot be read (the error names the file).
PriorDataset loadPriorDataset(RunContext& run);

/// Node indices (1-based) of a controller; {0} for one the tree does not use.
std::set<int> nodesOf(const analysis::ConvergenceAnalysis& analysis, const std::string& controller);

}  // namespace cbtrl::training
