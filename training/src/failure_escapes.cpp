#include "cbtrl/training/failure_escapes.h"

#include <algorithm>
#include <random>
#include <sstream>
#include <stdexcept>

#include "cbtrl/bt/name_list.h"
#include "cbtrl/rl/feasibility_mask.h"
#include "cbtrl/training/run_files.h"

namespace cbtrl::training {

namespace {

/// An open-loop program: `first` for `steps` steps, then `then` until the horizon.
struct Program {
  int first = 0, steps = 0, then = 0;
};

/// The programs from a state where the controller chose `chosen`: its other
/// factors (the warehouse's arm and suction) kept, the first two varied.
std::vector<Program> escapePrograms(const envs::EnvSpec& spec, int horizon, int chosen) {
  const std::vector<int>& f = spec.action_factors;
  const int rest = chosen - chosen % (f[0] * f[1]);
  auto action = [&](int a, int b) { return rest + a + f[0] * b; };
  std::vector<Program> programs;
  for (int b = 0; b < f[1]; ++b) {
    for (int a = 0; a < f[0]; ++a) programs.push_back({action(a, b), horizon, action(a, b)});
  }
  for (const int steps : {5, 10, 20}) {
    for (const int then : {action(f[0] - 1, f[1] - 1), action(0, 0)}) {
      for (int b = 0; b < f[1]; ++b) {
        for (int a = 0; a < f[0]; ++a) programs.push_back({action(a, b), steps, then});
      }
    }
  }
  return programs;
}

std::size_t flatStage(const TrainConfig& config, const std::string& setup) {
  for (std::size_t i = 0; i < config.stages.size(); ++i) {
    if (!config.stages[i].under_tree && config.stages[i].setup == setup) return i;
  }
  std::vector<std::string> flat;
  for (const StageConfig& s : config.stages) {
    if (!s.under_tree) flat.push_back(s.setup);
  }
  throw std::invalid_argument("no flat stage trains in set-up '" + setup +
                              "' (flat stages' set-ups: " + (flat.empty() ? "none" : bt::nameList(flat)) + ")");
}

/// One environment replaying episodes of a set-up from their seeds.
class Replayer {
 public:
  Replayer(const RunContext& run, const StageConfig& stage) : env_(run.make_env()), spec_(env_->spec()) {
    env_->setSetup(stage.setup);
    for (const auto& [term, scale] : stage.reward_scales) env_->setRewardScale(term, scale);
    raw_.resize(spec_.observation_names.size());
    obs_.resize(raw_.size());
    rewards_.resize(spec_.reward_channels.size());
  }
  void reset(std::uint64_t seed) {
    env_->reset(seed, raw_);
    envs::normaliseObservation(spec_, raw_, obs_);
  }
  envs::StepResult step(int action) {
    const envs::StepResult r = env_->step(action, raw_, rewards_);
    envs::normaliseObservation(spec_, raw_, obs_);
    return r;
  }
  /// Replays the first `steps` actions of an episode.
  void replay(std::uint64_t seed, const std::vector<int>& actions, int steps) {
    reset(seed);
    for (int j = 0; j < steps; ++j) step(actions[static_cast<std::size_t>(j)]);
  }
  const std::vector<float>& observation() const { return obs_; }
  const envs::EnvSpec& spec() const { return spec_; }

 private:
  std::unique_ptr<envs::Environment> env_;
  const envs::EnvSpec& spec_;
  std::vector<float> raw_, obs_, rewards_;
};

bool failed(const envs::StepResult& r) { return r.terminated && !r.success; }

}  // namespace

EscapeCheck checkFailureEscapes(const RunContext& run, const EscapeOptions& options) {
  if (options.episodes <= 0 || options.horizon <= 0)
    throw std::invalid_argument("escape check: episodes and horizon must be > 0");
  const std::size_t stage_index = flatStage(run.config, options.setup);
  const StageConfig& stage = run.config.stages[stage_index];
  Replayer env(run, stage);
  if (env.spec().action_factors.size() < 2)
    throw std::invalid_argument(env.spec().name + ": the escape check needs an action space of at least two factors");
  const rl::Policy* policy = nullptr;
  if (const auto it = run.learners.find(stage.controller); it != run.learners.end()) policy = &it->second->policy();
  if (const auto it = run.scripted.find(stage.controller); !policy && it != run.scripted.end()) policy = it->second.get();
  if (!policy) throw std::invalid_argument("escape check: no policy for controller '" + stage.controller + "'");

  EscapeCheck c;
  c.setup = options.setup;
  c.controller = stage.controller;
  c.episodes = options.episodes;
  c.horizon = options.horizon;
  c.programs = static_cast<int>(escapePrograms(env.spec(), options.horizon, 0).size());
  for (const int k : options.lead_steps) c.leads.push_back({k});
  // The stage's own node masks, as in training (CBTRL only).
  const rl::FeasibilityEstimator* estimator = nullptr;
  int node = 0;
  if (run.config.method == Method::Cbtrl) {
    const std::vector<int> nodes = constrainedNodes(run, stage_index);
    if (!nodes.empty()) {
      node = nodes.front();
      estimator = &run.feasibility->estimator(node);
      c.node = run.analysis->progression()[static_cast<std::size_t>(node) - 1].name;
      c.threshold = maskThresholdOf(run, node);
    }
  }
  const auto actions = static_cast<std::size_t>(env.spec().actions);
  std::vector<float> q(actions);
  std::vector<std::uint64_t> mask((actions + 63) / 64);
  // The mask at the current state; false when it fell back (no action reached the threshold).
  auto maskNow = [&] {
    if (!estimator) return true;
    estimator->qValues(env.observation(), q);
    return !rl::feasibilityMask(q, c.threshold, mask).fallback;
  };
  std::mt19937_64 rng(options.seed);
  for (int e = 0; e < options.episodes; ++e) {
    const std::uint64_t seed = options.seed + static_cast<std::uint64_t>(e);
    env.reset(seed);
    std::vector<int> taken;
    std::vector<bool> open;
    std::vector<std::uint64_t> masks;  // the mask of each step, mask.size() words a step
    envs::StepResult end;
    while (!end.terminated && !end.truncated) {
      open.push_back(maskNow());
      c.mask_fallbacks += !open.back();
      if (estimator) masks.insert(masks.end(), mask.begin(), mask.end());
      const auto span_mask = estimator ? std::span<const std::uint64_t>(mask) : std::span<const std::uint64_t>{};
      taken.push_back(policy->act(env.observation(), span_mask, rng, run.config.eval_deterministic).action);
      end = env.step(taken.back());
      ++c.steps;
    }
    if (!failed(end)) {
      (end.success ? c.successes : c.timeouts) += 1;
      continue;
    }
    ++c.failures;
    const int T = static_cast<int>(taken.size()) - 1;  // the failing step
    env.replay(seed, taken, T);
    if (!failed(env.step(taken.back())))
      throw std::runtime_error(env.spec().name + ": episode of seed " + std::to_string(seed) +
                               " does not replay to its failure; the escape check needs a deterministic environment");
    for (LeadEscapes& l : c.leads) {
      const int t = T + 1 - l.lead;  // the escape replaces the actions from step t on
      if (t < 0) continue;
      ++l.failures;
      l.mask_open += open[static_cast<std::size_t>(t)];
      const std::vector<Program> programs = escapePrograms(env.spec(), options.horizon, taken[static_cast<std::size_t>(t)]);
      const Program* escape = nullptr;
      for (const Program& p : programs) {
        env.replay(seed, taken, t);
        bool ok = true;
        for (int j = 0; j < options.horizon && ok; ++j) {
          const envs::StepResult r = env.step(j < p.steps ? p.first : p.then);
          ok = !failed(r);
          if (r.terminated || r.truncated) break;
        }
        if (ok) {
          escape = &p;
          break;
        }
      }
      if (!escape) continue;
      ++l.escapable;
      if (!estimator) {
        ++l.escape_allowed;
      } else if (open[static_cast<std::size_t>(t)]) {
        const std::uint64_t word =
            masks[static_cast<std::size_t>(t) * mask.size() + (static_cast<std::size_t>(escape->first) >> 6)];
        l.escape_allowed += (word >> (escape->first & 63)) & 1;
      }
    }
  }
  return c;
}

nlohmann::ordered_json toJson(const EscapeCheck& c) {
  nlohmann::ordered_json j;
  j["setup"] = c.setup;
  j["controller"] = c.controller;
  j["node"] = c.node;
  j["threshold"] = c.threshold;
  j["episodes"] = c.episodes;
  j["horizon"] = c.horizon;
  j["programs"] = c.programs;
  j["successes"] = c.successes;
  j["timeouts"] = c.timeouts;
  j["failures"] = c.failures;
  j["steps"] = c.steps;
  j["mask_fallbacks"] = c.mask_fallbacks;
  j["leads"] = nlohmann::ordered_json::array();
  for (const LeadEscapes& l : c.leads) {
    j["leads"].push_back({{"lead", l.lead},
                          {"failures", l.failures},
                          {"escapable", l.escapable},
                          {"mask_open", l.mask_open},
                          {"escape_allowed", l.escape_allowed}});
  }
  return j;
}

std::string toMarkdown(const EscapeCheck& c) {
  std::ostringstream o;
  auto pct = [](long n, long of) {
    return of ? formatNumber(100.0 * static_cast<double>(n) / static_cast<double>(of), 3) + "%" : std::string("-");
  };
  o << c.controller << " in set-up " << c.setup << ", " << c.episodes << " episodes"
    << (c.node.empty() ? ", unmasked" : ", masked by " + c.node + " at threshold " + formatNumber(c.threshold, 3)) << ": "
    << c.successes << " reached the goal, " << c.timeouts << " timed out, " << c.failures << " failed; the mask was empty at "
    << pct(c.mask_fallbacks, c.steps) << " of " << c.steps << " steps.\n\n"
    << "k steps before each failing step, " << c.programs << " open-loop programs of the first two action factors were "
    << "tried for " << c.horizon << " steps: \"escapable\" if one of them did not fail.\n\n"
    << "| k | failures | escapable | mask open | the escape's first action allowed |\n|---|---|---|---|---|\n";
  for (const LeadEscapes& l : c.leads) {
    o << "| " << l.lead << " | " << l.failures << " | " << l.escapable << " (" << pct(l.escapable, l.failures) << ") | "
      << l.mask_open << " (" << pct(l.mask_open, l.failures) << ") | " << l.escape_allowed << " ("
      << pct(l.escape_allowed, l.escapable) << " of the escapable) |\n";
  }
  return o.str();
}

}  // namespace cbtrl::training
