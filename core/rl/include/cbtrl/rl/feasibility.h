#pragma once
// Feasibility estimators Q_j(x, u) (Fisac et al. 2019, "Bridging Hamilton-Jacobi
// safety analysis and reinforcement learning"), trained off-policy on
// (x, u, x', terminal) with labels l(x) in {+1, -1} by the discounted safety
// Bellman target
//     y = (1 - gamma) l(x) + gamma min(l(x), max_u' Q_target(x', u')),
// with a target network and gamma annealed towards 1. A terminal x' is absorbing
// with its own label, so max_u' Q(x', u') is replaced by l(x') there.
// Q_j(x, u) >= 0 estimates "from x, after u, the state can be kept in C_j for ever".

#include <cstdint>
#include <memory>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "cbtrl/nn/adam.h"
#include "cbtrl/nn/mlp.h"

namespace cbtrl::rl {

struct FeasibilityConfig {
  std::vector<int> hidden = {64, 64};
  nn::Activation activation = nn::Activation::ReLU;
  float learning_rate = 1e-3f;
  int batch_size = 256;
  float gamma_start = 0.9f;  ///< Fisac et al. anneal gamma towards 1
  float gamma_end = 0.999f;
  int anneal_updates = 20'000;       ///< gradient steps over which gamma goes from start to end
  int target_update_interval = 200;  ///< gradient steps between hard target copies
  float max_grad_norm = 10.0f;
  /// Share of each minibatch drawn from the transitions whose label changes
  /// (l(x) != l(x')): they are rare but decide where the boundary of C lies. The
  /// target is unchanged; only the sampling distribution is. 0: uniform.
  float boundary_fraction = 0.0f;
  /// Double-Q bootstrap (van Hasselt et al. 2016): the online network picks
  /// argmax_u' Q(x', u'), the target network values it. The plain max over 25 noisy
  /// outputs is biased upwards, and along a long doomed chain (the slope) the bias
  /// adds up to "feasible".
  bool double_q = true;
  /// Factored head (action branching, Tavakoli et al. 2018) for a mixed-radix
  /// action space: a = a_0 + n_0 (a_1 + n_1 (a_2 + ...)). The network has one
  /// output per level of each factor and Q(x, a) = sum_d Q_d(x, a_d), so each output
  /// learns from every sample that used its level (1/n_d of the data) instead of
  /// those of one action out of prod n_d; max_a Q = sum_d max Q_d. Empty: one output
  /// per action. The product must be the number of actions.
  std::vector<int> action_factors = {};
  /// With action_factors: the other factors' outputs are learned once per level of
  /// the last factor, Q(x, a) = sum_{d<D} Q_d(x, a_d | a_D) (n_D * sum_{d<D} n_d
  /// outputs), so the last factor's feasibility may depend on what every other one
  /// does in the same step. The warehouse's suction: a release places the item
  /// only while the cup is nearly still, which the plain sum cannot say.
  bool condition_on_last_factor = false;
  /// Asymmetric least squares (an expectile, Newey & Powell 1987): the squared
  /// error is weighted by 2 * expectile where Q is above its target and by
  /// 2 * (1 - expectile) where it is below. 0.5 is the plain mean; above 0.5 a fit
  /// that cannot follow a sharp boundary of C errs on the infeasible side.
  float expectile = 0.5f;
  /// Clamp the bootstrap max_u' Q(x', u') to [-1, 1], the range of every true value
  /// (a discounted mix of labels). Without it a pessimistic expectile drove the
  /// warehouse's values below -1 without end (expectile 0.9: -16 after 2e4
  /// updates). Off by default: on goal-reach-2d the values below -1 near U are a
  /// margin the recipe relies on (with the clamp 14 of seeds 1-20 met the target
  /// and 11 pi_2 violations, against 16 and 2; docs/learning.md).
  bool clamp_bootstrap = false;
  /// Share of each minibatch drawn from the rows the estimator has been seen to
  /// get wrong on the dangerous side: Q(x, u) > 0 while the row's target is below
  /// 0 (an action that looks feasible and, by its own data, is not). Such a row
  /// enters the set the first time a minibatch finds it so and stays. These are the
  /// entries into doomed states (onto a slope, too fast towards U), far rarer than
  /// the rows around them, so uniform sampling learns them late. 0: none.
  float hard_fraction = 0.0f;
  /// Share of each minibatch drawn from the rows whose x lies in the node's
  /// operating region Omega_i, where its controller acts and the mask is read. A
  /// node late in the progression owns a small part of a shared dataset (the
  /// warehouse's Place: under a tenth), and drawn uniformly its few decisive rows
  /// (a release off the point) were outweighed by everyone else's. 0: none.
  float operating_fraction = 0.0f;
  /// Share of each minibatch drawn from the rows that end their episode inside C
  /// (finishingRows: a set-up's goal, a placement), whose targets are exact. The
  /// boundary share draws the failures of the same move (a release that drops the
  /// item) far more often: in BTRL's Place data of the warehouse, 19,669 drops
  /// against 2,687 placements among 3e6 rows, and CBTRL's Place mask then allowed
  /// 1 of the 2,687 placing releases (cbtrl check-estimator --dataset). 0: none.
  float finishing_fraction = 0.0f;
  /// Members of an ensemble, each with its own initialisation, minibatches, target
  /// and optimiser, trained on the same data; Q is their elementwise minimum. Where
  /// the data is thin (an action rarely tried at the edge of C) the members
  /// extrapolate differently and the minimum is pessimistic there, while on
  /// well-covered rows they agree. 1: one network.
  int ensemble = 1;
};

/// What is wrong with the config's sampling shares or expectile, naming the field
/// ("expectile must be in (0, 1)"); empty if nothing. The estimator refuses such a
/// config, and the run config reports it with its file.
std::string feasibilityConfigError(const FeasibilityConfig& config);

/// The transitions the feasibility estimators learn from, stored once for every
/// constraint: x, u, x', whether x' is terminal, and the condition bits of x and x'
/// (from which each constraint's labels are computed).
class TransitionStore {
 public:
  explicit TransitionStore(int observations);

  /// Throws std::invalid_argument on a wrong size, a non-finite value or a
  /// negative action; the store is unchanged then.
  void add(std::span<const float> x, int action, std::span<const float> next_x, bool terminal, std::uint64_t conditions = 0,
           std::uint64_t next_conditions = 0);

  int observations() const { return observations_; }
  int size() const { return static_cast<int>(actions_.size()); }
  std::span<const float> observation(int i) const;
  std::span<const float> nextObservation(int i) const;
  int action(int i) const { return actions_[static_cast<std::size_t>(i)]; }
  bool terminal(int i) const { return terminal_[static_cast<std::size_t>(i)] != 0; }
  std::uint64_t conditions(int i) const { return conditions_[static_cast<std::size_t>(i)]; }
  std::uint64_t nextConditions(int i) const { return next_conditions_[static_cast<std::size_t>(i)]; }
  /// What one transition takes here: both observations, the action, the flag and both condition words.
  static std::size_t bytesPerTransition(int observations);

 private:
  int observations_;
  std::vector<float> x_, next_x_;
  std::vector<int> actions_;
  std::vector<std::uint8_t> terminal_;
  std::vector<std::uint64_t> conditions_, next_conditions_;
};

/// One constraint's view of a store: the labels l(x), l(x') of its rows (2 bytes a
/// row) and which rows change label. The store may be shared by every
/// constraint's dataset, or owned (add()).
class FeasibilityDataset {
 public:
  /// A dataset with a store of its own, filled by add().
  explicit FeasibilityDataset(int observations);
  /// Labels for the rows of a shared store, given in row order by label().
  explicit FeasibilityDataset(std::shared_ptr<const TransitionStore> store);

  /// Own store only. Throws std::invalid_argument on a wrong size, a non-finite
  /// value or a label other than +1/-1; the dataset is unchanged then. `operating`
  /// as for label().
  void add(std::span<const float> x, int action, std::span<const float> next_x, int label, int next_label, bool terminal,
           bool operating = false);
  /// Labels the shared store's next unlabelled row (std::logic_error if there is
  /// none); `operating`: its x lies in the node's operating region.
  void label(int label, int next_label, bool operating = false);

  int observations() const { return store_->observations(); }
  /// Labelled rows.
  int size() const { return static_cast<int>(labels_.size()); }
  std::span<const float> observation(int i) const { return store_->observation(i); }
  std::span<const float> nextObservation(int i) const { return store_->nextObservation(i); }
  int action(int i) const { return store_->action(i); }
  int label(int i) const { return labels_[static_cast<std::size_t>(i)]; }
  int nextLabel(int i) const { return next_labels_[static_cast<std::size_t>(i)]; }
  bool terminal(int i) const { return store_->terminal(i); }
  /// Rows whose label changes between x and x'.
  const std::vector<int>& boundaryRows() const { return boundary_; }
  /// Rows labelled with `operating` set.
  const std::vector<int>& operatingRows() const { return operating_; }
  /// Rows that end their episode inside C (l(x) = l(x') = +1, x' terminal): a
  /// set-up's goal reached, a placement.
  const std::vector<int>& finishingRows() const { return finishing_; }

 private:
  void appendLabels(int label, int next_label);
  std::shared_ptr<TransitionStore> own_;  // set when the store is this dataset's
  std::shared_ptr<const TransitionStore> store_;
  std::vector<std::int8_t> labels_, next_labels_;
  std::vector<int> boundary_;
  std::vector<int> operating_;
  std::vector<int> finishing_;
};

struct FeasibilityStats {
  float loss = 0;
  float gamma = 0;
  int updates = 0;
};

class FeasibilityEstimator {
 public:
  FeasibilityEstimator(int observations, int actions, const FeasibilityConfig& config, std::uint64_t seed);

  int observations() const { return members_.front().network.inputs(); }
  int actions() const { return actions_; }
  int members() const { return static_cast<int>(members_.size()); }
  /// The network of one member (0 for a single estimator).
  nn::Mlp& network(int member = 0) { return members_.at(member).network; }
  const nn::Mlp& network(int member = 0) const { return members_.at(member).network; }
  const FeasibilityConfig& config() const { return config_; }

  /// Every member's parameters in one snapshot (signature "ensemble K: mlp ...",
  /// or the network's own for one member), for the wire and for checkpoints.
  nn::ParameterSnapshot snapshot(std::uint64_t version) const;
  /// Sets every member's network and its target to the snapshot's values. Throws
  /// nn::SnapshotError if it does not fit (signature, size, non-finite value); on
  /// error the estimator is unchanged. Adam's moments are kept.
  void load(const nn::ParameterSnapshot& snapshot);

  /// What training goes on from besides the parameters, for a restart: the number
  /// of updates (the discount's anneal follows it) and each member's Adam state,
  /// as snapshots for a checkpoint file. The target networks are not in it (load()
  /// sets them to the loaded values) nor the hard set (found again).
  std::vector<nn::ParameterSnapshot> trainingState() const;
  /// Throws nn::SnapshotError if it is not this estimator's; unchanged then.
  void restoreTrainingState(const std::vector<nn::ParameterSnapshot>& state);

  /// The discount the next update uses (annealed by the number of updates so far).
  float gamma() const;
  long updates() const { return updates_; }

  /// `updates` minibatch gradient steps on samples of the dataset (uniform, but
  /// for the boundary and hard shares of the config). The hard rows refer to the
  /// dataset trained on: the dataset may grow between calls (append-only); a
  /// smaller one starts the set afresh. The set is not checkpointed: after a
  /// restart it is found again.
  FeasibilityStats train(const FeasibilityDataset& data, int updates, std::mt19937_64& rng);
  /// Rows currently in the hard set (see FeasibilityConfig::hard_fraction).
  int hardRows() const { return static_cast<int>(hard_rows_.size()); }

  /// Q(x, .) for a batch (obs x B) into out (actions x B).
  void qValues(const nn::ConstMatrixRef& x, nn::Matrix& out) const;
  /// Q(x, .) for one observation.
  void qValues(std::span<const float> x, std::span<float> out) const;

 private:
  /// One network of the ensemble with its target and optimiser.
  struct Member {
    Member(const nn::MlpSpec& spec, std::uint64_t seed, const nn::AdamConfig& adam_config);
    nn::Mlp network, target;
    nn::Adam adam;
  };
  /// What one member's gradient step works in. Members of an ensemble train at
  /// the same time, one thread each, so each has its own.
  struct Scratch {
    nn::MlpCache cache, target_cache, online_next_cache;
    nn::Matrix x, next_x, d_q;
    std::vector<int> rows;
    std::vector<int> found_hard;  ///< rows this step found hard; joined to the set after the step
    std::mt19937_64 rng;          ///< the member's minibatch stream in an ensemble
  };
  /// One gradient step of one member on a fresh minibatch; returns its loss. Reads
  /// the hard set, never changes it (joinHardRows does, between steps).
  float trainStep(Member& m, Scratch& s, const FeasibilityDataset& data, std::mt19937_64& rng);
  void joinHardRows(Scratch& s);
  /// After one update of every member: the count, and the target copies when due.
  void finishUpdate();
  /// Checks the rows added since the last call (an action out of range is an error
  /// before any thread starts).
  void checkNewRows(const FeasibilityDataset& data);
  std::string signature() const;

  /// Q(x, .) of every action from the network outputs, column j.
  void expand(const nn::Matrix& outputs, int j, std::span<float> q) const;
  /// Q(x, a): the sum of its factors' outputs, column j.
  float value(const nn::Matrix& outputs, int a, int j) const;
  /// The network outputs whose sum is Q(x, a), one a factor, in the block of a's
  /// conditioning level: calls f(output row) for each.
  template <class F>
  void forEachOutputOf(int a, F&& f) const {
    const int base = a / block_actions_ * block_outputs_;
    int rest = a % block_actions_;
    for (std::size_t d = 0; d < factors_.size(); ++d) {
      f(base + factor_offsets_[d] + rest % factors_[d]);
      rest /= factors_[d];
    }
  }

  FeasibilityConfig config_;
  int actions_;
  /// The head's factors: config.action_factors (without the last when the others
  /// are conditioned on it), or one factor of all actions (one output per action),
  /// so that every head shares every code path.
  std::vector<int> factors_;
  std::vector<int> factor_offsets_;  ///< first output of each factor within a block
  /// One block of factors_' outputs per level of the conditioning factor (1 block
  /// when there is none): block b holds outputs [b * block_outputs_, (b + 1) * block_outputs_).
  int blocks_ = 1, block_outputs_ = 0, block_actions_ = 0;
  /// max_a Q(x, a) of column j (choosing with `choose`, valuing with `value_of`,
  /// as double-Q does; both the same matrix otherwise).
  float maxValue(const nn::Matrix& choose, const nn::Matrix& value_of, int j) const;
  std::vector<Member> members_;
  long updates_ = 0;
  std::vector<Scratch> scratch_;  // one per member
  int checked_rows_ = 0;
  mutable nn::MlpCache query_cache_;
  mutable std::vector<float> member_q_;
  mutable nn::Matrix member_out_;
  std::vector<int> hard_rows_;
  std::vector<std::uint8_t> is_hard_;  // by dataset row
};

}  // namespace cbtrl::rl
