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
  int node = 0;       // active node at the current state
  int flat_node = 0;  // flat set-up: the node the acting controller stands in for (0: not in the tree)
  EpisodeRecord episode;
  bool record = false;
  bool idle = false;  // runEpisodes: no episode left for this environment
  // This step's decisions (decide, maskSlots, actSlots).
  int accounting_node = 0, acting_node = 0, controller = -1;
  bool greedy = false, fallback = false;
  rl::ActionChoice choice;
};

ActorLoop::ActorLoop(const EnvFactory& make_env, const analysis::ConvergenceAnalysis& analysis, ActorConfig config)
    : analysis_(analysis), monitor_(analysis), config_(std::move(config)) {
  if (config_.num_envs <= 0) throw std::invalid_argument("ActorLoop: num_envs must be positive");
  for (int i = 0; i < config_.num_envs; ++i) {
    auto slot = std::make_unique<Slot>();
    slot->env = make_env();
    slot->index = i;
    slot->rng.seed(mix(config_.seed ^ mix(static_cast<std::uint64_t>(i) + 1)));
    all_slots_.push_back(slot.get());
    slots_.push_back(std::move(slot));
  }
  spec_ = slots_.front()->env->spec();
  mask_words_ = (spec_.actions + 63) / 64;

  conditions_ = std::make_unique<ConditionMap>(spec_, analysis_.tree());
  if (config_.under_tree && !config_.rehearsals.empty()) throw std::invalid_argument("ActorLoop: rehearsals need a flat set-up");
  std::vector<ActorConfig::FlatSetup> options{{config_.setup, config_.acting_node}};
  options.insert(options.end(), config_.rehearsals.begin(), config_.rehearsals.end());
  std::vector<int> option_nodes;
  option_nodes.reserve(options.size());
  for (const auto& o : options) option_nodes.push_back(config_.under_tree ? 0 : flatNode(o.node));
  node_of_action_.assign(analysis_.tree().actions().size(), 0);
  for (const auto& n : analysis_.progression()) node_of_action_[n.action] = n.index;
  threshold_of_node_.assign(analysis_.progression().size() + 1, config_.mask_threshold);
  for (const auto& [name, threshold] : config_.node_mask_thresholds) {
    const auto& nodes = analysis_.progression();
    const auto it = std::find_if(nodes.begin(), nodes.end(), [&name = name](const auto& n) { return n.name == name; });
    if (it == nodes.end())
      throw std::invalid_argument("ActorLoop: node_mask_thresholds names '" + name + "', which is no action node of the tree");
    threshold_of_node_[static_cast<std::size_t>(it->index)] = threshold;
  }

  // Every controller that can act, by index, each with its reward channel.
  auto addController = [&](const std::string& c) {
    const int known = controllerIndex(c);
    if (known >= 0) return known;
    controllers_.push_back(c);
    return static_cast<int>(controllers_.size()) - 1;
  };
  controller_of_node_.assign(analysis_.progression().size() + 1, -1);
  for (const auto& n : analysis_.progression()) controller_of_node_[n.index] = addController(n.controller);
  if (!config_.acting_controller.empty()) acting_controller_ = addController(config_.acting_controller);
  learning_controller_ = controllerIndex(config_.learning_controller);
  policies_.assign(controllers_.size(), nullptr);
  for (const auto& c : controllers_) {
    const auto named = config_.reward_channels.find(c);
    const std::string channel = named == config_.reward_channels.end() ? c : named->second;
    const auto it = std::find(spec_.reward_channels.begin(), spec_.reward_channels.end(), channel);
    reward_channel_.push_back(it == spec_.reward_channels.end() ? -1 : static_cast<int>(it - spec_.reward_channels.begin()));
  }
  estimators_.assign(analysis_.progression().size() + 1, {nullptr, 0});
  for (auto& s : slots_) {
    const auto option = static_cast<std::size_t>(s->index) % options.size();
    s->env->setSetup(options[option].setup);
    for (const auto& [term, scale] : config_.reward_scales) s->env->setRewardScale(term, scale);
    s->flat_node = option_nodes[option];
    const auto n = static_cast<std::size_t>(observationSize());
    s->raw.resize(n), s->obs.resize(n), s->next_raw.resize(n), s->next_obs.resize(n);
    s->rewards.resize(spec_.reward_channels.size());
    s->mask.resize(mask_words_), s->next_mask.resize(mask_words_);
    s->state.resize(spec_.state_columns.size());
    startEpisode(*s, episodes_started_++);
  }
}

ActorLoop::~ActorLoop() = default;

int ActorLoop::controllerIndex(const std::string& controller) const {
  const auto it = std::find(controllers_.begin(), controllers_.end(), controller);
  return it == controllers_.end() ? -1 : static_cast<int>(it - controllers_.begin());
}

void ActorLoop::setPolicy(const std::string& controller, const rl::Policy* policy) {
  const int c = controllerIndex(controller);
  if (c >= 0) policies_[static_cast<std::size_t>(c)] = policy;  // a controller this loop never runs needs none
}

void ActorLoop::setEstimator(int node_index, const rl::FeasibilityEstimator* estimator, std::uint64_t version) {
  if (node_index < 1 || node_index >= static_cast<int>(estimators_.size())) {
    throw std::invalid_argument("ActorLoop::setEstimator: node " + std::to_string(node_index) + " is not in the tree");
  }
  estimators_[static_cast<std::size_t>(node_index)] = {estimator, version};
}

int ActorLoop::flatNode(const std::string& node) const {
  if (node.empty()) return nodeOfController(config_.acting_controller);
  for (const auto& n : analysis_.progression()) {
    if (n.name == node) {
      if (n.controller == config_.acting_controller) return n.index;
      break;
    }
  }
  throw std::invalid_argument("ActorLoop: '" + node + "' is not a node of controller '" + config_.acting_controller + "'");
}

int ActorLoop::nodeOfController(const std::string& controller) const {
  for (const auto& n : analysis_.progression()) {
    if (n.controller == controller) return n.index;
  }
  return 0;
}

void ActorLoop::normalise(std::span<const float> raw, std::span<float> out) const { envs::normaliseObservation(spec_, raw, out); }

bt::Valuation ActorLoop::treeValuation(const envs::Environment& env) const { return (*conditions_)(env.conditions()); }

int ActorLoop::activeNode(bt::Valuation v, bt::Status* status) const {
  const bt::TickResult t = analysis_.tree().tick(v);
  if (status) *status = t.status;
  return t.active_action < 0 ? 0 : node_of_action_[t.active_action];
}

void ActorLoop::startEpisode(Slot& s, std::uint64_t id) {
  s.episode = EpisodeRecord{};
  s.episode.id = id;
  s.episode.steps_by_node.assign(analysis_.progression().size() + 1, 0);
  s.episode.mask_fallbacks_by_node.assign(analysis_.progression().size() + 1, 0);
  s.record = id < static_cast<std::uint64_t>(std::max(0, config_.record_trajectories));
  s.idle = false;
  const std::uint64_t slot_part = seed_by_episode_ ? 0 : static_cast<std::uint64_t>(s.index) << 40;
  s.env->reset(mix(config_.seed ^ mix(slot_part ^ id)), s.raw);
  normalise(s.raw, s.obs);
  s.valuation = treeValuation(*s.env);
  s.node = activeNode(s.valuation, nullptr);
  if (config_.record_endpoints) {
    s.env->logState(s.state);
    s.episode.start_state = s.state;
  }
}

void ActorLoop::allowAll(std::span<std::uint64_t> mask) const {
  std::fill(mask.begin(), mask.end(), ~std::uint64_t{0});
  if (spec_.actions % 64) mask.back() = (std::uint64_t{1} << (spec_.actions % 64)) - 1;
}

// Who acts: the tree's active node, or the one controller of a flat set-up. A
// flat set-up's controller answers for its own node's constraint (and is masked
// by it); one the tree does not know (standard RL) for that of the node the tree
// would run.
void ActorLoop::decide(Slot& s) const {
  s.accounting_node = s.flat_node > 0 ? s.flat_node : s.node;
  if (config_.under_tree && s.accounting_node == 0) throw std::logic_error("ActorLoop: no action runs at the current state");
  s.acting_node = config_.under_tree ? s.accounting_node : s.flat_node;
  s.controller = config_.under_tree ? controller_of_node_[static_cast<std::size_t>(s.acting_node)] : acting_controller_;
  if (!policies_[static_cast<std::size_t>(s.controller)]) {
    throw std::logic_error("ActorLoop: no policy for controller '" + controllers_[static_cast<std::size_t>(s.controller)] + "'");
  }
  s.greedy = config_.greedy || (learning_controller_ >= 0 && s.controller != learning_controller_);
}

void ActorLoop::maskSlots(std::span<Slot* const> slots) {
  for (Slot* s : slots) {
    allowAll(s->mask);
    s->fallback = false;
  }
  if (!config_.progress_constraints) return;
  const int obs = observationSize();
  for (std::size_t node = 1; node < estimators_.size(); ++node) {
    const rl::FeasibilityEstimator* estimator = estimators_[node].first;
    if (!estimator) continue;
    group_.clear();
    for (Slot* s : slots) {
      if (s->acting_node == static_cast<int>(node)) group_.push_back(s);
    }
    if (group_.empty()) continue;
    batch_obs_.resize(obs, static_cast<Eigen::Index>(group_.size()));
    for (std::size_t j = 0; j < group_.size(); ++j) {
      batch_obs_.col(static_cast<Eigen::Index>(j)) = Eigen::Map<const Eigen::VectorXf>(group_[j]->obs.data(), obs);
    }
    estimator->qValues(batch_obs_, batch_q_);
    for (std::size_t j = 0; j < group_.size(); ++j) {
      Slot& s = *group_[j];
      const std::span<const float> q(batch_q_.col(static_cast<Eigen::Index>(j)).data(), static_cast<std::size_t>(spec_.actions));
      s.fallback = rl::feasibilityMask(q, threshold_of_node_[node], s.mask).fallback;
      if (s.fallback) {
        ++s.episode.mask_fallbacks;
        ++s.episode.mask_fallbacks_by_node[node];
      }
    }
  }
}

void ActorLoop::actSlots(std::span<Slot* const> slots) {
  const int obs = observationSize();
  for (std::size_t c = 0; c < controllers_.size(); ++c) {
    group_.clear();
    for (Slot* s : slots) {
      if (s->controller == static_cast<int>(c)) group_.push_back(s);
    }
    if (group_.empty()) continue;
    const auto n = group_.size();
    batch_obs_.resize(obs, static_cast<Eigen::Index>(n));
    batch_masks_.resize(n);
    batch_rngs_.resize(n);
    batch_choices_.resize(n);
    for (std::size_t j = 0; j < n; ++j) {
      batch_obs_.col(static_cast<Eigen::Index>(j)) = Eigen::Map<const Eigen::VectorXf>(group_[j]->obs.data(), obs);
      batch_masks_[j] = group_[j]->mask;
      batch_rngs_[j] = &group_[j]->rng;
    }
    // Every slot of one controller has the same greediness (it depends on the controller).
    policies_[c]->actBatch(batch_obs_, batch_masks_, batch_rngs_, group_.front()->greedy, batch_choices_);
    for (std::size_t j = 0; j < n; ++j) group_[j]->choice = batch_choices_[j];
  }
}

void ActorLoop::recordViolation(Slot& s, bt::Valuation next) {
  ++s.episode.violations;
  ViolationEvent event;
  event.step = s.episode.steps;
  event.node = analysis_.progression()[static_cast<std::size_t>(s.accounting_node) - 1].name;
  event.action = s.choice.action;
  event.mask_fallback = s.fallback;
  event.observation = s.raw;
  for (const int k : monitor_.blame(s.accounting_node, s.valuation, next)) {
    const std::string& condition = analysis_.tree().conditions()[static_cast<std::size_t>(k)];
    ++s.episode.violations_by_condition[condition];
    event.blamed.push_back(condition);
  }
  s.episode.violation_events.push_back(std::move(event));
}

void ActorLoop::advance(Slot& s, rl::TransitionBatch* out) {
  if (s.record) {
    s.env->logState(s.state);
    s.episode.trajectory.insert(s.episode.trajectory.end(), s.state.begin(), s.state.end());
    s.episode.trajectory.push_back(s.accounting_node);
  }
  const envs::StepResult result = s.env->step(s.choice.action, s.next_raw, s.rewards);
  ++env_steps_;
  normalise(s.next_raw, s.next_obs);
  const bt::Valuation next = treeValuation(*s.env);
  bt::Status next_status = bt::Status::Running;
  const int next_node = activeNode(next, &next_status);

  const int channel = reward_channel_[static_cast<std::size_t>(s.controller)];
  if (channel < 0) {
    throw std::logic_error("ActorLoop: environment '" + spec_.name + "' has no reward for controller '" +
                           controllers_[static_cast<std::size_t>(s.controller)] + "'");
  }
  const bool learning = s.controller == learning_controller_;
  float reward = s.rewards[static_cast<std::size_t>(channel)];
  if (monitor_.violates(s.accounting_node, s.valuation, next)) {
    recordViolation(s, next);
    if (config_.penalty > 0 && learning) reward -= config_.penalty;
  }
  const bool root_done = config_.under_tree && next_status != bt::Status::Running;
  const bool terminated = result.terminated || root_done;
  const bool truncated = !terminated && result.truncated;
  const bool cut = !terminated && !truncated && config_.under_tree && next_node != s.acting_node;
  if (learning || config_.learning_controller.empty()) s.episode.episode_return += reward;
  ++s.episode.steps;
  ++s.episode.steps_by_node[static_cast<std::size_t>(s.accounting_node)];
  s.episode.end_node = s.accounting_node;

  if (out) {
    out->env.push_back(static_cast<std::uint32_t>(s.index));
    out->episode.push_back(s.episode.id);
    out->node.push_back(s.acting_node);
    out->obs.insert(out->obs.end(), s.obs.begin(), s.obs.end());
    out->next_obs.insert(out->next_obs.end(), s.next_obs.begin(), s.next_obs.end());
    out->action.push_back(s.choice.action);
    out->reward.push_back(reward);
    out->flags.push_back(
        static_cast<std::uint8_t>((terminated ? rl::kTerminated : 0) | (truncated ? rl::kTruncated : 0) | (cut ? rl::kCut : 0)));
    out->mask.insert(out->mask.end(), s.mask.begin(), s.mask.end());
    allowAll(s.next_mask);
    const rl::FeasibilityEstimator* estimator = estimators_[static_cast<std::size_t>(s.acting_node)].first;
    if (config_.record_next_masks && config_.progress_constraints && estimator && !terminated && !cut) {
      next_q_.resize(static_cast<std::size_t>(spec_.actions));
      estimator->qValues(s.next_obs, next_q_);
      rl::feasibilityMask(next_q_, threshold_of_node_[static_cast<std::size_t>(s.acting_node)], s.next_mask);
    }
    out->next_mask.insert(out->next_mask.end(), s.next_mask.begin(), s.next_mask.end());
    out->log_prob.push_back(s.choice.log_prob);
    out->value.push_back(s.choice.value);
    out->conditions.push_back(s.valuation);
    out->next_conditions.push_back(next);
    out->policy_version.push_back(policy_version_);
    out->estimator_version.push_back(estimator ? estimators_[static_cast<std::size_t>(s.acting_node)].second : 0);
  }

  if (terminated || truncated) {
    s.episode.success = terminated && (result.success || (root_done && next_status == bt::Status::Success));
    s.episode.failure = terminated && !s.episode.success;
    s.episode.timeout = truncated;
    if (config_.record_endpoints) {
      s.env->logState(s.state);
      s.episode.end_state = s.state;
    }
    if (s.record) {
      s.env->logState(s.state);
      s.episode.trajectory.insert(s.episode.trajectory.end(), s.state.begin(), s.state.end());
      s.episode.trajectory.push_back(next_node);
    }
    finished_.push_back(std::move(s.episode));
    if (run_episodes_ < 0) {
      startEpisode(s, episodes_started_++);
    } else if (next_run_episode_ < run_episodes_) {
      startEpisode(s, static_cast<std::uint64_t>(next_run_episode_++));
    } else {
      s.idle = true;
    }
  } else {
    std::swap(s.raw, s.next_raw);
    std::swap(s.obs, s.next_obs);
    s.valuation = next;
    s.node = next_node;
  }
}

void ActorLoop::stepSlots(std::span<Slot* const> slots, rl::TransitionBatch* out) {
  for (Slot* s : slots) decide(*s);
  maskSlots(slots);
  actSlots(slots);
  for (Slot* s : slots) advance(*s, out);
}

rl::TransitionBatch ActorLoop::collect(int steps_per_env) {
  rl::TransitionBatch batch;
  batch.observations = observationSize();
  batch.mask_words = mask_words_;
  batch.reserve(steps_per_env * config_.num_envs);
  for (int t = 0; t < steps_per_env; ++t) stepSlots(all_slots_, &batch);
  return batch;
}

std::vector<EpisodeRecord> ActorLoop::runEpisodes(int episodes, const std::function<bool()>& stop) {
  finished_.clear();
  seed_by_episode_ = true;
  run_episodes_ = std::max(0, episodes);
  next_run_episode_ = 0;
  for (auto& s : slots_) {
    if (next_run_episode_ < run_episodes_) {
      startEpisode(*s, static_cast<std::uint64_t>(next_run_episode_++));
    } else {
      s->idle = true;
    }
  }
  std::vector<Slot*> active;
  bool stopped = false;
  for (;;) {
    active.clear();
    for (Slot* s : all_slots_) {
      if (!s->idle) active.push_back(s);
    }
    if (active.empty()) break;
    if (stop && stop()) {
      stopped = true;
      break;
    }
    stepSlots(active, nullptr);
  }
  std::vector<EpisodeRecord> done = std::move(finished_);
  finished_.clear();
  std::sort(done.begin(), done.end(), [](const EpisodeRecord& a, const EpisodeRecord& b) { return a.id < b.id; });
  // Back to collecting: fresh episodes, seeded by environment as before (after a stop too).
  seed_by_episode_ = false;
  run_episodes_ = -1;
  for (auto& s : slots_) startEpisode(*s, episodes_started_++);
  if (stopped) {
    throw EpisodesStopped("stopped after " + std::to_string(next_run_episode_) + " of " + std::to_string(episodes) +
                          " episodes had begun");
  }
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
    startEpisode(*s, episodes_started_++);
  }
  return out;
}

}  // namespace cbtrl::actors
