#include "cbtrl/rl/feasibility.h"

#include <algorithm>
#include <barrier>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <thread>

#include "cbtrl/rl/schedule.h"

namespace cbtrl::rl {

TransitionStore::TransitionStore(int observations) : observations_(observations) {
  if (observations <= 0) throw std::invalid_argument("TransitionStore: observations must be positive");
}

void TransitionStore::add(std::span<const float> x, int action, std::span<const float> next_x, bool terminal,
                          std::uint64_t conditions, std::uint64_t next_conditions) {
  const auto fail = [](const std::string& what) { throw std::invalid_argument("TransitionStore::add: " + what); };
  if (static_cast<int>(x.size()) != observations_ || static_cast<int>(next_x.size()) != observations_) {
    fail("observation sizes " + std::to_string(x.size()) + "/" + std::to_string(next_x.size()) + ", expected " +
         std::to_string(observations_));
  }
  if (action < 0) fail("negative action");
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!std::isfinite(x[i]) || !std::isfinite(next_x[i])) fail("observation value " + std::to_string(i) + " is not finite");
  }
  x_.insert(x_.end(), x.begin(), x.end());
  next_x_.insert(next_x_.end(), next_x.begin(), next_x.end());
  actions_.push_back(action);
  terminal_.push_back(terminal ? 1 : 0);
  conditions_.push_back(conditions);
  next_conditions_.push_back(next_conditions);
}

std::span<const float> TransitionStore::observation(int i) const {
  return {x_.data() + static_cast<std::size_t>(i) * observations_, static_cast<std::size_t>(observations_)};
}
std::span<const float> TransitionStore::nextObservation(int i) const {
  return {next_x_.data() + static_cast<std::size_t>(i) * observations_, static_cast<std::size_t>(observations_)};
}

std::size_t TransitionStore::bytesPerTransition(int observations) {
  return 2 * sizeof(float) * static_cast<std::size_t>(observations) + sizeof(int) + sizeof(std::uint8_t) +
         2 * sizeof(std::uint64_t);
}

FeasibilityDataset::FeasibilityDataset(int observations) : own_(std::make_shared<TransitionStore>(observations)), store_(own_) {}

FeasibilityDataset::FeasibilityDataset(std::shared_ptr<const TransitionStore> store) : store_(std::move(store)) {
  if (!store_) throw std::invalid_argument("FeasibilityDataset: no store");
}

void FeasibilityDataset::add(std::span<const float> x, int action, std::span<const float> next_x, int label, int next_label,
                             bool terminal, bool operating) {
  if (!own_) throw std::logic_error("FeasibilityDataset::add: the store is shared; add to it and label() the rows");
  if ((label != 1 && label != -1) || (next_label != 1 && next_label != -1)) {
    throw std::invalid_argument("FeasibilityDataset::add: labels must be +1 or -1");
  }
  own_->add(x, action, next_x, terminal);
  appendLabels(label, next_label);
  if (operating) operating_.push_back(size() - 1);
}

void FeasibilityDataset::label(int label, int next_label, bool operating) {
  if (size() >= store_->size()) throw std::logic_error("FeasibilityDataset::label: every row of the store is labelled");
  if ((label != 1 && label != -1) || (next_label != 1 && next_label != -1)) {
    throw std::invalid_argument("FeasibilityDataset::label: labels must be +1 or -1");
  }
  appendLabels(label, next_label);
  if (operating) operating_.push_back(size() - 1);
}

void FeasibilityDataset::appendLabels(int label, int next_label) {
  labels_.push_back(static_cast<std::int8_t>(label));
  next_labels_.push_back(static_cast<std::int8_t>(next_label));
  const int row = static_cast<int>(labels_.size()) - 1;
  if (label != next_label) boundary_.push_back(row);
  if (label == 1 && next_label == 1 && store_->terminal(row)) finishing_.push_back(row);
}

namespace {

// `conditioned` with fewer than two factors is refused by feasibilityConfigError first.
int headOutputs(int actions, const std::vector<int>& factors, bool conditioned) {
  if (factors.empty()) return actions;
  long product = 1;
  int sum = 0;
  for (const int n : factors) {
    if (n < 2) throw std::invalid_argument("FeasibilityConfig::action_factors: every factor must be at least 2");
    product *= n;
    sum += n;
  }
  if (product != actions) {
    throw std::invalid_argument("FeasibilityConfig::action_factors: their product is " + std::to_string(product) +
                                ", the environment has " + std::to_string(actions) + " actions");
  }
  return conditioned ? (sum - factors.back()) * factors.back() : sum;
}

}  // namespace

std::string feasibilityConfigError(const FeasibilityConfig& config) {
  if (!(config.boundary_fraction >= 0 && config.hard_fraction >= 0 && config.operating_fraction >= 0 &&
        config.finishing_fraction >= 0 &&
        config.boundary_fraction + config.hard_fraction + config.operating_fraction + config.finishing_fraction <= 1)) {
    return "boundary_fraction, hard_fraction, operating_fraction and finishing_fraction must be >= 0 with a sum <= 1";
  }
  if (!(config.expectile > 0 && config.expectile < 1)) return "expectile must be in (0, 1)";
  if (config.ensemble < 1) return "ensemble must be at least 1";
  if (config.condition_on_last_factor && config.action_factors.size() < 2) {
    return "condition_on_last_factor needs at least two action_factors";
  }
  return {};
}

FeasibilityEstimator::Member::Member(const nn::MlpSpec& spec, std::uint64_t seed, const nn::AdamConfig& adam_config)
    : network(spec, seed), target(network), adam(network.parameters().size(), adam_config) {}

FeasibilityEstimator::FeasibilityEstimator(int observations, int actions, const FeasibilityConfig& config, std::uint64_t seed)
    : config_(config), actions_(actions) {
  if (const std::string error = feasibilityConfigError(config_); !error.empty()) {
    throw std::invalid_argument("FeasibilityConfig: " + error);
  }
  const nn::MlpSpec spec =
      nn::mlpSpec(observations, config.hidden, headOutputs(actions, config.action_factors, config.condition_on_last_factor),
                  config.activation, 1.0f);
  const nn::AdamConfig adam{config.learning_rate, 0.9f, 0.999f, 1e-8f, config.max_grad_norm};
  members_.reserve(static_cast<std::size_t>(config.ensemble));
  // Member 0 takes the seed itself, so that a single estimator is what it always was.
  for (int k = 0; k < config.ensemble; ++k) members_.emplace_back(spec, k == 0 ? seed : seed ^ (0x9E3779B97F4A7C15ull * k), adam);
  scratch_.resize(members_.size());
  factors_ = config_.action_factors.empty() ? std::vector<int>{actions} : config_.action_factors;
  if (config_.condition_on_last_factor) {
    blocks_ = factors_.back();
    factors_.pop_back();
  }
  block_actions_ = actions / blocks_;
  for (const int n : factors_) {
    factor_offsets_.push_back(block_outputs_);
    block_outputs_ += n;
  }
}

std::string FeasibilityEstimator::signature() const {
  const std::string& one = members_.front().network.signature();
  return members_.size() == 1 ? one : "ensemble " + std::to_string(members_.size()) + ": " + one;
}

nn::ParameterSnapshot FeasibilityEstimator::snapshot(std::uint64_t version) const {
  nn::ParameterSnapshot out{version, signature(), {}};
  for (const Member& m : members_)
    out.values.insert(out.values.end(), m.network.parameters().begin(), m.network.parameters().end());
  return out;
}

void FeasibilityEstimator::load(const nn::ParameterSnapshot& snapshot) {
  if (snapshot.signature != signature()) {
    throw nn::SnapshotError("parameters for '" + snapshot.signature + "' cannot load into estimator '" + signature() + "'");
  }
  const std::size_t per_member = members_.front().network.parameters().size();
  if (snapshot.values.size() != per_member * members_.size()) {
    throw nn::SnapshotError("estimator '" + signature() + "' has " + std::to_string(per_member * members_.size()) +
                            " parameters, got " + std::to_string(snapshot.values.size()));
  }
  // Check every value before changing any member, so that a bad snapshot leaves all as they were.
  for (std::size_t i = 0; i < snapshot.values.size(); ++i) {
    if (!std::isfinite(snapshot.values[i])) {
      throw nn::SnapshotError("parameter " + std::to_string(i) + " of estimator '" + signature() + "' is not finite");
    }
  }
  const std::string& one = members_.front().network.signature();
  for (std::size_t k = 0; k < members_.size(); ++k) {
    Member& m = members_[k];
    m.network.loadParameters(std::span(snapshot.values).subspan(k * per_member, per_member), one);
    // Training goes on against the loaded values, not a target of other parameters
    // (a restarted trainer's target would be its fresh initialisation).
    std::copy(m.network.parameters().begin(), m.network.parameters().end(), m.target.parameters().begin());
  }
}

namespace {
constexpr const char* kTrainingStateSignature = "feasibility training state 1";
}

std::vector<nn::ParameterSnapshot> FeasibilityEstimator::trainingState() const {
  std::vector<nn::ParameterSnapshot> out;
  out.push_back({static_cast<std::uint64_t>(updates_), kTrainingStateSignature, {}});
  for (const Member& m : members_) {
    nn::ParameterSnapshot adam{m.adam.steps(), "adam of " + m.network.signature(), {}};
    adam.values.assign(m.adam.firstMoments().begin(), m.adam.firstMoments().end());
    adam.values.insert(adam.values.end(), m.adam.secondMoments().begin(), m.adam.secondMoments().end());
    out.push_back(std::move(adam));
  }
  return out;
}

void FeasibilityEstimator::restoreTrainingState(const std::vector<nn::ParameterSnapshot>& state) {
  if (state.size() != members_.size() + 1 || state.front().signature != kTrainingStateSignature) {
    throw nn::SnapshotError("not the training state of estimator '" + signature() + "' (" + std::to_string(members_.size()) +
                            " members)");
  }
  const std::size_t n = members_.front().network.parameters().size();
  for (std::size_t k = 0; k < members_.size(); ++k) {
    const nn::ParameterSnapshot& adam = state[k + 1];
    if (adam.signature != "adam of " + members_[k].network.signature() || adam.values.size() != 2 * n) {
      throw nn::SnapshotError("the training state of member " + std::to_string(k) + " does not fit estimator '" + signature() +
                              "'");
    }
  }
  // Every optimiser is checked by a copy first, so that a bad one leaves all unchanged.
  std::vector<nn::Adam> restored;
  for (std::size_t k = 0; k < members_.size(); ++k) {
    const std::span<const float> values = state[k + 1].values;
    nn::Adam adam = members_[k].adam;
    try {
      adam.restore(state[k + 1].version, values.first(n), values.subspan(n));
    } catch (const std::invalid_argument& e) {
      throw nn::SnapshotError("the training state of member " + std::to_string(k) + ": " + e.what());
    }
    restored.push_back(std::move(adam));
  }
  for (std::size_t k = 0; k < members_.size(); ++k) members_[k].adam = std::move(restored[k]);
  updates_ = static_cast<long>(state.front().version);
}

float FeasibilityEstimator::value(const nn::Matrix& outputs, int a, int j) const {
  float v = 0;
  forEachOutputOf(a, [&](int row) { v += outputs(row, j); });
  return v;
}

void FeasibilityEstimator::expand(const nn::Matrix& outputs, int j, std::span<float> q) const {
  // Mixed radix, first factor fastest: fill each block by multiplying up one factor at a time.
  for (int b = 0; b < blocks_; ++b) {
    const std::span<float> block = q.subspan(static_cast<std::size_t>(b) * static_cast<std::size_t>(block_actions_),
                                             static_cast<std::size_t>(block_actions_));
    const int base = b * block_outputs_;
    std::size_t filled = 1;
    block[0] = 0;
    for (std::size_t d = 0; d < factors_.size(); ++d) {
      const int n = factors_[d];
      for (int k = n - 1; k >= 0; --k) {
        const float v = outputs(base + factor_offsets_[d] + k, j);
        for (std::size_t i = 0; i < filled; ++i) block[k * filled + i] = block[i] + v;
      }
      filled *= static_cast<std::size_t>(n);
    }
  }
}

float FeasibilityEstimator::maxValue(const nn::Matrix& choose, const nn::Matrix& value_of, int j) const {
  // The sum's max is the sum of the factors' maxes within a block; the best block wins.
  float best_choice = -std::numeric_limits<float>::infinity(), best_value = 0;
  for (int b = 0; b < blocks_; ++b) {
    float choice = 0, v = 0;
    for (std::size_t d = 0; d < factors_.size(); ++d) {
      const Eigen::Index first = b * block_outputs_ + factor_offsets_[d];
      Eigen::Index k = 0;
      choice += choose.col(j).segment(first, factors_[d]).maxCoeff(&k);
      v += value_of(first + k, j);
    }
    if (choice > best_choice) best_choice = choice, best_value = v;
  }
  return best_value;
}

float FeasibilityEstimator::gamma() const {
  const float progress =
      config_.anneal_updates > 0 ? static_cast<float>(updates_) / static_cast<float>(config_.anneal_updates) : 1.0f;
  return discountAnnealing(config_.gamma_start, config_.gamma_end, progress);
}

FeasibilityStats FeasibilityEstimator::train(const FeasibilityDataset& data, int updates, std::mt19937_64& rng) {
  if (data.observations() != observations()) {
    throw std::invalid_argument("FeasibilityEstimator::train: dataset observations have " + std::to_string(data.observations()) +
                                " values, the estimator takes " + std::to_string(observations()));
  }
  FeasibilityStats stats;
  if (data.size() == 0 || updates <= 0) return stats;
  if (data.size() < static_cast<int>(is_hard_.size())) is_hard_.clear(), hard_rows_.clear(), checked_rows_ = 0;
  is_hard_.resize(static_cast<std::size_t>(data.size()), 0);
  checkNewRows(data);
  const float members = static_cast<float>(members_.size());
  if (members_.size() == 1) {
    for (int u = 0; u < updates; ++u) {
      stats.loss += trainStep(members_[0], scratch_[0], data, rng);
      joinHardRows(scratch_[0]);
      finishUpdate();
    }
  } else {
    // One thread per member, in step: every member makes update u from the same
    // hard set and discount, then the rows they found join the set in member
    // order and the targets are copied when due, so a run reproduces its numbers.
    // Each member draws its minibatches from its own stream, seeded here.
    for (Scratch& sc : scratch_) sc.rng.seed(rng());
    std::vector<float> losses(members_.size(), 0.0f);
    auto after_update = [&]() noexcept {
      for (std::size_t k = 0; k < members_.size(); ++k) joinHardRows(scratch_[k]);
      finishUpdate();
      for (const float l : losses) stats.loss += l / members;
    };
    std::barrier sync(static_cast<std::ptrdiff_t>(members_.size()), after_update);
    auto work = [&](std::size_t k) {
      for (int u = 0; u < updates; ++u) {
        losses[k] = trainStep(members_[k], scratch_[k], data, scratch_[k].rng);
        sync.arrive_and_wait();
      }
    };
    std::vector<std::jthread> threads;
    for (std::size_t k = 1; k < members_.size(); ++k) threads.emplace_back(work, k);
    work(0);
  }
  stats.loss /= static_cast<float>(updates);
  stats.gamma = gamma();
  stats.updates = updates;
  return stats;
}

void FeasibilityEstimator::checkNewRows(const FeasibilityDataset& data) {
  for (; checked_rows_ < data.size(); ++checked_rows_) {
    if (data.action(checked_rows_) >= actions()) {
      throw std::invalid_argument("FeasibilityEstimator::train: row " + std::to_string(checked_rows_) + " has action " +
                                  std::to_string(data.action(checked_rows_)) + ", the estimator has " +
                                  std::to_string(actions()));
    }
  }
}

void FeasibilityEstimator::joinHardRows(Scratch& s) {
  for (const int i : s.found_hard) {
    if (is_hard_[static_cast<std::size_t>(i)]) continue;  // found by an earlier member or twice in one minibatch
    is_hard_[static_cast<std::size_t>(i)] = 1;
    hard_rows_.push_back(i);
  }
  s.found_hard.clear();
}

void FeasibilityEstimator::finishUpdate() {
  ++updates_;
  if (updates_ % config_.target_update_interval == 0) {
    for (Member& m : members_)
      std::copy(m.network.parameters().begin(), m.network.parameters().end(), m.target.parameters().begin());
  }
}

float FeasibilityEstimator::trainStep(Member& m, Scratch& s, const FeasibilityDataset& data, std::mt19937_64& rng) {
  const int b = std::min(config_.batch_size, data.size());
  const int obs = observations();
  std::uniform_int_distribution<int> pick(0, data.size() - 1);
  const auto& boundary = data.boundaryRows();
  const int from_boundary = boundary.empty() ? 0 : static_cast<int>(config_.boundary_fraction * static_cast<float>(b));
  std::uniform_int_distribution<std::size_t> pick_boundary(0, boundary.empty() ? 0 : boundary.size() - 1);
  const int from_hard = static_cast<int>(config_.hard_fraction * static_cast<float>(b));
  const auto& operating = data.operatingRows();
  const int from_operating = operating.empty() ? 0 : static_cast<int>(config_.operating_fraction * static_cast<float>(b));
  std::uniform_int_distribution<std::size_t> pick_operating(0, operating.empty() ? 0 : operating.size() - 1);
  const auto& finishing = data.finishingRows();
  const int from_finishing = finishing.empty() ? 0 : static_cast<int>(config_.finishing_fraction * static_cast<float>(b));
  std::uniform_int_distribution<std::size_t> pick_finishing(0, finishing.empty() ? 0 : finishing.size() - 1);
  const int first_finishing = from_boundary + from_hard + from_operating;  // the shares fill the minibatch in this order
  std::vector<int>& idx = s.rows;
  idx.resize(static_cast<std::size_t>(b));
  s.x.resize(obs, b);
  s.next_x.resize(obs, b);
  for (int j = 0; j < b; ++j) {
    if (j < from_boundary) {
      idx[j] = boundary[pick_boundary(rng)];
    } else if (j < from_boundary + from_hard && !hard_rows_.empty()) {
      idx[j] = hard_rows_[std::uniform_int_distribution<std::size_t>(0, hard_rows_.size() - 1)(rng)];
    } else if (j >= from_boundary + from_hard && j < first_finishing) {
      idx[j] = operating[pick_operating(rng)];
    } else if (j >= first_finishing && j < first_finishing + from_finishing) {
      idx[j] = finishing[pick_finishing(rng)];
    } else {
      idx[j] = pick(rng);
    }
    s.x.col(j) = Eigen::Map<const Eigen::VectorXf>(data.observation(idx[j]).data(), obs);
    s.next_x.col(j) = Eigen::Map<const Eigen::VectorXf>(data.nextObservation(idx[j]).data(), obs);
  }
  const float g = gamma();
  const nn::Matrix& q = m.network.forward(s.x, s.cache);
  const nn::Matrix& q_next = m.target.forward(s.next_x, s.target_cache);
  const nn::Matrix* q_next_online = config_.double_q ? &m.network.forward(s.next_x, s.online_next_cache) : nullptr;
  s.d_q.setZero(m.network.outputs(), b);
  float loss = 0;
  for (int j = 0; j < b; ++j) {
    const int i = idx[j];
    const float l = static_cast<float>(data.label(i));
    // max_u' Q(x', u'); double-Q picks with the online network and values with the target.
    const float v_max = maxValue(q_next_online ? *q_next_online : q_next, q_next, j);
    const float v_bootstrap = config_.clamp_bootstrap ? std::clamp(v_max, -1.0f, 1.0f) : v_max;  // FeasibilityConfig
    // A terminal x' is absorbing: its value is the fixed point of the target, its label.
    // Otherwise the bootstrap is capped by x''s own label: the exact V satisfies
    // V(x') <= l(x'), so a step out of C gets its target -1 + 2(1 - gamma) at once
    // instead of the network's (smooth, too high) guess just past the boundary.
    const float next_label = static_cast<float>(data.nextLabel(i));
    const float v_next = data.terminal(i) ? next_label : std::min(next_label, v_bootstrap);
    const float y = (1 - g) * l + g * std::min(l, v_next);
    const int a = data.action(i);
    const float q_a = value(q, a, j);
    const float diff = q_a - y;
    if (from_hard > 0 && y < 0 && q_a > 0 && !is_hard_[i]) s.found_hard.push_back(i);
    const float w = 2 * (diff > 0 ? config_.expectile : 1 - config_.expectile);
    loss += w * diff * diff;
    // The gradient reaches the outputs that make up Q(x, a).
    forEachOutputOf(a, [&](int row) { s.d_q(row, j) = 2 * w * diff / static_cast<float>(b); });
  }
  m.network.zeroGradients();
  m.network.backward(s.cache, s.d_q);
  m.adam.step(m.network.parameters(), m.network.gradients());
  return loss / static_cast<float>(b);
}

void FeasibilityEstimator::qValues(const nn::ConstMatrixRef& x, nn::Matrix& out) const {
  out.resize(actions_, x.cols());
  for (std::size_t k = 0; k < members_.size(); ++k) {
    const nn::Matrix& head = members_[k].network.forward(x, query_cache_);
    nn::Matrix& dst = k == 0 ? out : member_out_;
    dst.resize(actions_, head.cols());
    for (Eigen::Index j = 0; j < head.cols(); ++j)
      expand(head, static_cast<int>(j), {dst.col(j).data(), static_cast<std::size_t>(actions_)});
    if (k > 0) out = out.cwiseMin(member_out_);
  }
}

void FeasibilityEstimator::qValues(std::span<const float> x, std::span<float> out) const {
  if (static_cast<int>(x.size()) != observations() || static_cast<int>(out.size()) != actions()) {
    throw std::invalid_argument("FeasibilityEstimator::qValues: wrong observation or output size");
  }
  const Eigen::Map<const nn::Matrix> in(x.data(), observations(), 1);
  expand(members_.front().network.forward(in, query_cache_), 0, out);
  if (members_.size() == 1) return;
  member_q_.resize(out.size());
  for (std::size_t k = 1; k < members_.size(); ++k) {
    expand(members_[k].network.forward(in, query_cache_), 0, member_q_);
    for (std::size_t a = 0; a < out.size(); ++a) out[a] = std::min(out[a], member_q_[a]);
  }
}

}  // namespace cbtrl::rl
