#pragma once
// How far ahead a run's masks see the violations in a dataset of transitions (the
// run's own log or another run's): for each constrained node, the share of its
// states k steps before a transition that left C_i at which the mask U_i still
// allowed an action (it should close in time for an escape), beside the share of
// its states in episodes that never left C_i at which it allowed one (it should
// stay open), and the share at which it allowed the action taken. For any environment: no ground truth needed, unlike
// goal_reach_2d::checkEstimator. The warehouse's Move mask, for one, closed 1 to 2 s
// before the forklift came near (docs/results/warehouse).

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cbtrl/analysis/convergence.h"
#include "cbtrl/rl/transition_batch.h"
#include "cbtrl/training/run_setup.h"

namespace cbtrl::training {

struct ForesightOptions {
  std::vector<int> lead_steps = {1, 2, 5, 10, 20, 30, 50};  ///< k = 1: the state the violating step left
  int clean_stride = 7;                                     ///< every n-th state of an episode is a candidate clean state
  long max_clean_states = 20000;                            ///< per node; the first ones found
};

struct NodeForesight {
  int node = 0;  ///< 1-based progression index
  std::string name;
  float threshold = 0;
  long violations = 0;       ///< transitions under the node that left C_i
  long clean_states = 0;     ///< checked states under the node in episodes where it never left C_i
  double clean_open = 0;     ///< share of those where some action reached the threshold
  double clean_allowed = 0;  ///< mean share of actions allowed there
  /// Transitions under the node that ended their episode without leaving C_i (a
  /// set-up's goal reached, a placement), and the share of them whose action the
  /// mask allowed: a mask that refuses the finishing move (a release) shows here.
  long finishes = 0;
  double finish_taken = 0;
  std::vector<long> lead_states;  ///< per lead: states under the node k steps before a violation
  std::vector<double> lead_open;  ///< per lead: share of those where the mask still allowed an action
  /// per lead: share where it allowed the action the data took there (at k = 1 the
  /// violating action itself: a violation the action chose, a drop, shows here
  /// and not in lead_open)
  std::vector<double> lead_taken;
};

struct ForesightCheck {
  std::string dataset;
  long transitions = 0, episodes = 0;
  std::vector<int> lead_steps;
  std::vector<NodeForesight> nodes;  ///< constrained nodes that acted in the dataset
};

/// Q_node(x, ·) into `q` (one value per action).
using QFunction = std::function<void(int node, std::span<const float> x, std::span<float> q)>;

/// Streams batches in dataset order and keeps what the check needs of each running
/// episode (keyed by producer and environment slot), so a dataset of any length
/// goes through in bounded memory.
class ForesightScanner {
 public:
  /// `constrained`: nodes with an estimator; `thresholds`: their mask thresholds, alike.
  ForesightScanner(const analysis::ConvergenceAnalysis& analysis, std::vector<int> constrained, std::vector<float> thresholds,
                   int actions, QFunction q, ForesightOptions options = {});
  ~ForesightScanner();
  ForesightScanner(const ForesightScanner&) = delete;
  ForesightScanner& operator=(const ForesightScanner&) = delete;

  /// Throws std::invalid_argument, and takes nothing of it, for a batch that does not
  /// fit (TransitionBatch::problem: lengths, sizes, actions, nodes, non-finite
  /// values) or whose observation size differs from the batches before it.
  void add(const std::string& producer, const rl::TransitionBatch& batch);
  /// Episodes still running count as they stand (their clean states are checked).
  ForesightCheck finish();

 private:
  struct Episode;
  struct Tally;
  void endEpisode(Episode& e);
  /// Whether Q_node(x, .) allows some action; `allowed`: the share it allows; `taken`:
  /// whether it allows that action.
  bool open(int position, std::span<const float> x, double* allowed, int action = -1, bool* taken = nullptr);

  const analysis::ConvergenceAnalysis& analysis_;
  std::vector<int> constrained_;
  std::vector<float> thresholds_;
  int actions_;
  int observations_ = -1;  // of the first batch; every later one must match
  QFunction q_;
  ForesightOptions options_;
  int max_lead_;
  std::vector<float> q_values_;
  std::vector<Tally> tallies_;                                                          // by position in constrained_
  std::map<std::pair<std::string, std::uint32_t>, std::unique_ptr<Episode>> episodes_;  // by producer and slot
  long transitions_ = 0, finished_episodes_ = 0;
};

/// The check of a run's estimators (loaded into run.feasibility) over the transition
/// log at `dataset`, which must hold the run's kind of data (its header's identity).
ForesightCheck checkMaskForesight(RunContext& run, const std::filesystem::path& dataset, const ForesightOptions& options = {});

nlohmann::ordered_json toJson(const ForesightCheck& check);
std::string toMarkdown(const ForesightCheck& check);

}  // namespace cbtrl::training
