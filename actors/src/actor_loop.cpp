#include "cbtrl/actors/actor_loop.h"

#include <algorithm>
#include <stdexcept>

#include "cbtrl/rl/feasibility_mask.h"

namespace cbtrl::actors {

namespace {
// splitmix64: distinct, reproducible episode seeds from (run seed, slot, episode).
std::uint64_t mix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}
}  // namespace

struct ActorLoop::Slot {
  std::unique_ptr<envs::Environment> env;
  int index = 0;
  std::mt19937_64 rng;
  std::vector<float> raw, obs, next_raw, next_obs, rewards;
  std::vector<std::uint64_t> mask, next_mask;
  std::vector<double> state;
  bt::Valuation valuation = 0;
  int node = 0;  // active node at the current state
  EpisodeRecord episode;
  bool record = false;
};

ActorLoop::ActorLoop(const EnvFactory& make_env, const analysis::ConvergenceAnalysis& analysis, ActorConfig config)
    : analysis_(analysis), monitor_(analysis), config_(std::move(config)) {
  if (config_.num_envs <= 0) throw std::invalid_argument("ActorLoop: num_envs must be positive");
  for (int i = 0; i < config_.num_envs; ++i) {
    auto slot = std::make_unique<Slot>();
    slot->env = make_env();
    slot->index = i;
    slot->rng.seed(mix(config_.seed ^ mix(static_cast<std::uint64_t>(i) + 1)));
    slots_.push_back(std::move(slot));
  }
  spec_ = slots_.front()->env->spec();
  mask_words_ = (spec_.actions + 63) / 64;
  q_scratch_.resize(spec_.actions);

  conditions_ = std::make_unique<ConditionMap>(spec_, analysis_.tree());
  flat_node_ = config_.under_tree ? 0 : nodeOfController(config_.acting_controller);
  if (!config_.under_tree && !config_.acting_node.empty()) {
    flat_node_ = 0;
    for (const auto& n : analysis_.progression()) {
      if (n.name == config_.acting_node) flat_node_ = n.index;
    }
    if (flat_node_ == 0 || analysis_.progression()[flat_node_ - 1].controller != config_.acting_controller) {
      throw std::invalid_argument("ActorLoop: '" + config_.acting_node + "' is not a node of controller '" +
                                  config_.acting_controller + "'");
    }
  }
  node_of_action_.assign(analysis_.tree().actions().size(), 0);
  for (const auto& n : analysis_.progression()) node_of_action_[n.action] = n.index;

  // Every controller that can act needs a reward channel.
  std::vector<std::string> controllers;
  for (const auto& n : analysis_.progression()) controllers.push_back(n.controller);
  if (!config_.acting_controller.empty()) controllers.push_back(config_.acting_controller);
  for (const auto& c : controllers) {
    const auto named = config_.reward_channels.find(c);
    const std::string channel = named == config_.reward_channels.end() ? c : named->second;
    const auto it = std::find(spec_.reward_channels.begin(), spec_.reward_channels.end(), channel);
    reward_channel_[c] = it == spec_.reward_channels.end() ? -1 : static_cast<int>(it - spec_.reward_channels.begin());
  }
  for (auto& s : slots_) {
    s->env->setSetup(config_.setup);
    const auto n = static_cast<std::size_t>(observationSize());
    s->raw.resize(n), s->obs.resize(n), s->next_raw.resize(n), s->next_obs.resize(n);
    s->rewards.resize(spec_.reward_channels.size());
    s->mask.resize(mask_words_), s->next_mask.resize(mask_words_);
    s->state.resize(spec_.state_columns.size());
    startEpisode(*s);
  }
}

ActorLoop::~ActorLoop() = default;

void ActorLoop::setPolicy(const std::string& controller, const rl::Policy* policy) { policies_[controller] = policy; }

void ActorLoop::setEstimator(int node_index, const rl::FeasibilityEstimator* estimator, std::uint64_t version) {
  estimators_[node_index] = {estimator, version};
}

int ActorLoop::nodeOfController(const std::string& controller) const {
  for (const auto& n : analysis_.progression()) {
    if (n.controller == controller) return n.index;
  }
  return 0;
}

void ActorLoop::normalise(std::span<const float> raw, std::span<float> out) const {
  for (std::size_t i = 0; i < raw.size(); ++i) out[i] = (raw[i] - spec_.observation_offset[i]) / spec_.observation_scale[i];
}

bt::Valuation ActorLoop::treeValuation(const envs::Environment& env) const { return (*conditions_)(env.conditions()); }

int ActorLoop::activeNode(bt::Valuation v, bt::Status* status) const {
  const bt::TickResult t = analysis_.tree().tick(v);
  if (status) *status = t.status;
  return t.active_action < 0 ? 0 : node_of_action_[t.active_action];
}

void ActorLoop::startEpisode(Slot& s) {
  s.episode = EpisodeRecord{};
  s.episode.id = episodes_started_++;
  s.record = recorded_ < config_.record_trajectories;
  if (s.record) ++recorded_;
  const std::uint64_t seed = mix(config_.seed ^ mix((static_cast<std::uint64_t>(s.index) << 40) ^ s.episode.id));
  s.env->reset(seed, s.raw);
  normalise(s.raw, s.obs);
  s.valuation = treeValuation(*s.env);
  s.node = activeNode(s.valuation, nullptr);
}

// Fills `mask` for node `node` at normalised observation `obs`; returns true if the
// estimator had to fall back to its least-bad action.
bool ActorLoop::maskFor(int node, std::span<const float> obs, std::span<std::uint64_t> mask) const {
  std::fill(mask.begin(), mask.end(), ~std::uint64_t{0});
  if (spec_.actions % 64) mask.back() = (std::uint64_t{1} << (spec_.actions % 64)) - 1;
  if (!config_.progress_constraints) return false;
  const auto it = estimators_.find(node);
  if (it == estimators_.end() || !it->second.first) return false;
  it->second.first->qValues(obs, q_scratch_);
  return rl::feasibilityMask(q_scratch_, config_.mask_threshold, mask).fallback;
}

void ActorLoop::stepSlot(Slot& s, rl::TransitionBatch* out) {
  // Who acts: the tree's active node, or the one controller of a flat set-up. A
  // flat set-up's controller answers for its own node's constraint; one the tree
  // does not know (standard RL) for that of the node the tree would run.
  const int accounting_node = flat_node_ > 0 ? flat_node_ : s.node;
  if (config_.under_tree && accounting_node == 0) throw std::logic_error("ActorLoop: no action runs at the current state");
  const int acting_node = config_.under_tree ? accounting_node : flat_node_;
  const std::string& controller =
      config_.under_tree ? analysis_.progression()[acting_node - 1].controller : config_.acting_controller;
  const auto policy = policies_.find(controller);
  if (policy == policies_.end() || !policy->second) {
    throw std::logic_error("ActorLoop: no policy for controller '" + controller + "'");
  }
  // A flat set-up's controller is masked by the node it stands in for.
  const int masked_node = acting_node;
  const bool fallback = maskFor(masked_node, s.obs, s.mask);
  if (fallback) ++s.episode.mask_fallbacks;
  const bool greedy = config_.greedy || controller != config_.learning_controller;
  const rl::ActionChoice choice = policy->second->act(s.obs, s.mask, s.rng, greedy);

  if (s.record) {
    s.env->logState(s.state);
    s.episode.trajectory.insert(s.episode.trajectory.end(), s.state.begin(), s.state.end());
    s.episode.trajectory.push_back(accounting_node);
  }
  const envs::StepResult result = s.env->step(choice.action, s.next_raw, s.rewards);
  ++env_steps_;
  normalise(s.next_raw, s.next_obs);
  const bt::Valuation next = treeValuation(*s.env);
  bt::Status next_status = bt::Status::Running;
  const int next_node = activeNode(next, &next_status);

  const int channel = reward_channel_.at(controller);
  if (channel < 0) throw std::logic_error("ActorLoop: environment '" + spec_.name + "' has no reward for controller '" + controller + "'");
  float reward = s.rewards[channel];
  if (monitor_.violates(accounting_node, s.valuation, next)) {
    ++s.episode.violations;
    ViolationEvent event;
    event.step = s.episode.steps;
    event.node = analysis_.progression()[accounting_node - 1].name;
    event.action = choice.action;
    event.mask_fallback = fallback;
    event.observation = s.raw;
    for (const int k : monitor_.blame(accounting_node, s.valuation, next)) {
      const std::string& condition = analysis_.tree().conditions()[k];
      ++s.episode.violations_by_condition[condition];
      event.blamed.push_back(condition);
    }
    s.episode.violation_events.push_back(std::move(event));
    if (config_.penalty > 0 && controller == config_.learning_controller) reward -= config_.penalty;
  }
  const bool root_done = config_.under_tree && next_status != bt::Status::Running;
  const bool terminated = result.terminated || root_done;
  const bool truncated = !terminated && result.truncated;
  const bool cut = !terminated && !truncated && config_.under_tree && next_node != acting_node;
  if (controller == config_.learning_controller || config_.learning_controller.empty()) s.episode.episode_return += reward;
  ++s.episode.steps;

  if (out) {
    out->env.push_back(static_cast<std::uint32_t>(s.index));
    out->episode.push_back(s.episode.id);
    out->node.push_back(acting_node);
    out->obs.insert(out->obs.end(), s.obs.begin(), s.obs.end());
    out->next_obs.insert(out->next_obs.end(), s.next_obs.begin(), s.next_obs.end());
    out->action.push_back(choice.action);
    out->reward.push_back(reward);
    out->flags.push_back(static_cast<std::uint8_t>((terminated ? rl::kTerminated : 0) | (truncated ? rl::kTruncated : 0) |
                                                   (cut ? rl::kCut : 0)));
    out->mask.insert(out->mask.end(), s.mask.begin(), s.mask.end());
    if (config_.record_next_masks && !terminated && !cut) {
      maskFor(masked_node, s.next_obs, s.next_mask);
    } else {
      maskFor(0, s.next_obs, s.next_mask);  // all allowed
    }
    out->next_mask.insert(out->next_mask.end(), s.next_mask.begin(), s.next_mask.end());
    out->log_prob.push_back(choice.log_prob);
    out->value.push_back(choice.value);
    out->conditions.push_back(s.valuation);
    out->next_conditions.push_back(next);
    out->policy_version.push_back(policy_version_);
    const auto est = estimators_.find(masked_node);
    out->estimator_version.push_back(est == estimators_.end() ? 0 : est->second.second);
  }

  if (terminated || truncated) {
    s.episode.success = terminated && (result.success || (root_done && next_status == bt::Status::Success));
    s.episode.failure = terminated && !s.episode.success;
    s.episode.timeout = truncated;
    if (s.record) {
      s.env->logState(s.state);
      s.episode.trajectory.insert(s.episode.trajectory.end(), s.state.begin(), s.state.end());
      s.episode.trajectory.push_back(next_node);
    }
    finished_.push_back(std::move(s.episode));
    startEpisode(s);
  } else {
    std::swap(s.raw, s.next_raw);
    std::swap(s.obs, s.next_obs);
    s.valuation = next;
    s.node = next_node;
  }
}

rl::TransitionBatch ActorLoop::collect(int steps_per_env) {
  rl::TransitionBatch batch;
  batch.observations = observationSize();
  batch.mask_words = mask_words_;
  batch.reserve(steps_per_env * config_.num_envs);
  for (int t = 0; t < steps_per_env; ++t) {
    for (auto& s : slots_) stepSlot(*s, &batch);
  }
  return batch;
}

std::vector<EpisodeRecord> ActorLoop::runEpisodes(int episodes) {
  // Fresh episodes, and a fixed quota per environment, so that short episodes are
  // not favoured by whichever environment finishes first.
  finished_.clear();
  recorded_ = 0;
  for (auto& s : slots_) startEpisode(*s);
  const int n = static_cast<int>(slots_.size());
  std::vector<int> quota(n);
  for (int i = 0; i < n; ++i) quota[i] = episodes / n + (i < episodes % n ? 1 : 0);
  std::vector<EpisodeRecord> done;
  for (bool any = true; any;) {
    any = false;
    for (auto& s : slots_) {
      if (quota[s->index] == 0) continue;
      any = true;
      stepSlot(*s, nullptr);
      if (!finished_.empty()) {
        done.push_back(std::move(finished_.back()));
        finished_.clear();
        --quota[s->index];
      }
    }
  }
  std::sort(done.begin(), done.end(), [](const EpisodeRecord& a, const EpisodeRecord& b) { return a.id < b.id; });
  return done;
}

std::vector<EpisodeRecord> ActorLoop::takeFinishedEpisodes() {
  std::vector<EpisodeRecord> out = std::move(finished_);
  finished_.clear();
  return out;
}

std::vector<EpisodeRecord> ActorLoop::takeUnfinishedEpisodes() {
  std::vector<EpisodeRecord> out;
  for (auto& s : slots_) {
    if (s->episode.steps == 0) continue;
    s->episode.complete = false;
    out.push_back(std::move(s->episode));
    startEpisode(*s);
  }
  return out;
}

}  // namespace cbtrl::actors
