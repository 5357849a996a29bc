#pragma once
// What the live view shows of a run directory, as JSON: the run, its tree with
// each action node's operating region and convergence set, the learning curves
// (metrics.csv), the processes' live status (live/processes.json, written by
// `cbtrl launch`), and for goal-reach-2d the feasibility map and the mask at a
// state from the newest estimator checkpoint. It only reads files, so it serves
// a running launch, a running `cbtrl train` and a finished run alike; a file that
// is not there yet is reported as missing, not an error.

#include <filesystem>
#include <memory>
#include <mutex>
#include <span>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

namespace cbtrl::view {

/// A request the run cannot answer (a node without an estimator, a state off the
/// arena, a map for another environment): the view's HTTP 400.
class RequestError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class RunView {
 public:
  /// Throws std::runtime_error if `run_dir` is not a directory.
  explicit RunView(std::filesystem::path run_dir);
  ~RunView();

  const std::filesystem::path& directory() const { return dir_; }

  /// env, method, stages (controller, set-up, steps, constrained nodes),
  /// train_summary.json and eval.json when written; "config": false before the
  /// run has written config.yaml.
  nlohmann::ordered_json run();
  /// The tree: nodes in pre-order with kind, name, children and, for action
  /// nodes, progression index, controller, influence and operating region and
  /// convergence set; the goal region and the progression.
  nlohmann::ordered_json tree();
  /// metrics.csv as columns and rows (numbers, null where empty), with each
  /// stage's name and the convergence sets its violations count against.
  nlohmann::ordered_json metrics();
  /// live/processes.json, or {"processes": []} with a note if there is none.
  nlohmann::ordered_json processes();
  /// goal-reach-2d: V(x, y) = max_u Q_node(x, y, 0, 0, u) on a columns x rows grid
  /// over the arena (row 0 at y = 0), from the newest checkpoint of the node's
  /// estimator, with its version and file; and the arena's regions.
  nlohmann::ordered_json feasibility(int node, int columns, int rows);
  /// goal-reach-2d: Q_node(state, u) for the 25 accelerations and which the mask
  /// allows (Q >= the run's threshold) at state = (x, y, vx, vy).
  nlohmann::ordered_json mask(int node, std::span<const double> state);

 private:
  struct Loaded;
  Loaded& loaded();  // the run's config, tree and networks; throws RequestError before config.yaml exists
  void loadNewestEstimator(Loaded& l, int node);

  std::filesystem::path dir_;
  std::mutex mutex_;  // the HTTP server answers on several threads
  std::unique_ptr<Loaded> loaded_;
  struct CachedFile {
    std::filesystem::file_time_type time{};
    std::uintmax_t size = ~std::uintmax_t{0};
    nlohmann::ordered_json json;
  };
  CachedFile metrics_cache_;
};

}  // namespace cbtrl::view
