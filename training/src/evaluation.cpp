#include "cbtrl/training/evaluation.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>

#include "cbtrl/training/run_files.h"

namespace cbtrl::training {

namespace {
// Conditions a learned node's convergence set depends on: the columns of the table.
std::set<std::string> constraintConditions(const RunContext& run) {
  std::set<std::string> names;
  const auto& a = *run.analysis;
  for (const auto& node : a.progression()) {
    if (!run.learners.count(node.controller)) continue;
    for (int k = 0; k < static_cast<int>(a.tree().conditions().size()); ++k) {
      if (node.convergence.dependsOn(k)) names.insert(a.tree().conditions()[k]);
    }
  }
  return names;
}

// A 1-based progression index's node name; "(none)" for 0 (no node acted).
std::string nodeName(const analysis::ConvergenceAnalysis& a, int index) {
  return index > 0 && index <= static_cast<int>(a.progression().size())
             ? a.progression()[static_cast<std::size_t>(index) - 1].name
             : "(none)";
}

std::vector<NodeOutcome> outcomesByNode(const analysis::ConvergenceAnalysis& a,
                                        const std::vector<actors::EpisodeRecord>& episodes) {
  std::vector<NodeOutcome> nodes(a.progression().size() + 1);
  for (std::size_t k = 0; k < nodes.size(); ++k) nodes[k].node = nodeName(a, static_cast<int>(k));
  std::vector<long> steps(nodes.size(), 0), fallbacks(nodes.size(), 0);
  long total = 0;
  for (const auto& e : episodes) {
    for (std::size_t k = 0; k < e.steps_by_node.size() && k < steps.size(); ++k) steps[k] += e.steps_by_node[k];
    for (std::size_t k = 0; k < e.mask_fallbacks_by_node.size() && k < steps.size(); ++k)
      fallbacks[k] += e.mask_fallbacks_by_node[k];
    total += e.steps;
    NodeOutcome& end = nodes.at(static_cast<std::size_t>(e.end_node));
    end.successes += e.success;
    end.timeouts += e.timeout;
    end.failures += e.failure;
  }
  std::vector<NodeOutcome> out;
  for (std::size_t k = 0; k < nodes.size(); ++k) {
    if (steps[k] == 0 && nodes[k].successes + nodes[k].timeouts + nodes[k].failures == 0) continue;
    nodes[k].steps_pct = total > 0 ? 100.0 * static_cast<double>(steps[k]) / static_cast<double>(total) : 0.0;
    nodes[k].fallback_pct = steps[k] > 0 ? 100.0 * static_cast<double>(fallbacks[k]) / static_cast<double>(steps[k]) : 0.0;
    out.push_back(nodes[k]);
  }
  return out;
}
}  // namespace

EvalOptions periodicEvalOptions(const TrainConfig& config) {
  EvalOptions eo;
  eo.episodes = config.eval_episodes;
  eo.seed = config.seed + 99991;
  eo.with_pc = config.method == Method::Cbtrl;
  return eo;
}

EvalOptions finalEvalOptions(const TrainConfig& config) {
  EvalOptions eo;
  eo.episodes = config.final_eval_episodes;
  eo.with_pc = config.method == Method::Cbtrl;
  eo.record_trajectories = 20;
  return eo;
}

EvalOptions setupEvalOptions(const TrainConfig& config, std::size_t stage) {
  EvalOptions eo;
  eo.episodes = config.setup_eval_episodes;
  eo.seed = config.seed + 7 * (stage + 1);
  eo.with_pc = config.method == Method::Cbtrl;
  eo.stage = static_cast<int>(stage);
  return eo;
}

EvalResult evaluate(RunContext& run, const EvalOptions& options) {
  const auto& config = run.config;
  actors::ActorConfig ac;
  ac.num_envs = std::min(config.eval_envs, std::max(1, options.episodes));
  ac.setup = options.setup.empty() ? config.eval_setup : options.setup;
  ac.greedy = config.eval_deterministic;
  ac.seed = options.seed;
  ac.record_trajectories = options.record_trajectories;
  ac.record_endpoints = true;
  ac.progress_constraints = options.with_pc && run.feasibility != nullptr;
  ac.mask_threshold = config.feasibility.threshold;
  ac.node_mask_thresholds = config.feasibility.node_thresholds;
  if (options.stage >= 0) {
    const StageConfig& stage = config.stages.at(static_cast<std::size_t>(options.stage));
    ac.setup = options.setup.empty() ? stage.setup : options.setup;
    ac.under_tree = false;
    ac.acting_controller = stage.controller;
    ac.acting_node = config.method == Method::Standard ? "" : stage.node;
  } else if (config.method == Method::Standard) {
    ac.under_tree = false;
    ac.acting_controller = config.stages.front().controller;
  }
  for (const auto& s : config.stages) ac.reward_channels[s.controller] = s.reward;
  actors::ActorLoop actor(run.make_env, *run.analysis, ac);
  if (ac.progress_constraints)
    connectActor(actor, run);
  else
    connectPolicies(actor, run);  // the estimators may be training on another thread
  const auto episodes = actor.runEpisodes(options.episodes, options.stop);

  EvalResult r;
  r.method = toString(config.method);
  r.with_pc = ac.progress_constraints;
  r.episodes = static_cast<int>(episodes.size());
  for (const auto& name : constraintConditions(run)) r.violations[name] = {};
  double sum = 0, sq = 0;
  int successes = 0, timeouts = 0, failures = 0;
  std::map<std::string, int> episodes_with;
  for (const auto& e : episodes) {
    successes += e.success;
    timeouts += e.timeout;
    failures += e.failure;
    if (e.success) {
      sum += e.steps;
      sq += static_cast<double>(e.steps) * e.steps;
    }
    for (const auto& [name, count] : e.violations_by_condition) {
      r.violations[name].count += count;
      ++episodes_with[name];
    }
    r.mask_fallbacks += e.mask_fallbacks;
  }
  const double n = std::max(1, r.episodes);
  r.success_rate = successes / n;
  r.timeout_rate = timeouts / n;
  r.failure_rate = failures / n;
  if (successes > 0) {
    r.steps_mean = sum / successes;
    r.steps_sd = successes > 1 ? std::sqrt(std::max(0.0, (sq - sum * sum / successes) / (successes - 1))) : 0.0;
  }
  for (auto& [name, v] : r.violations) v.episodes_pct = 100.0 * episodes_with[name] / n;
  r.by_node = outcomesByNode(*run.analysis, episodes);
  r.env_steps = actor.envSteps();
  for (int i = 0; i < options.record_trajectories && i < r.episodes; ++i) r.trajectories.push_back(episodes[i]);
  r.state_columns = actor.envSpec().state_columns;
  r.episode_outcomes.reserve(episodes.size());
  for (const auto& e : episodes) {
    EpisodeOutcome o;
    o.outcome = e.success ? "success" : e.timeout ? "timeout" : "failure";
    o.steps = e.steps;
    o.end_node = nodeName(*run.analysis, e.end_node);
    o.episode_return = e.episode_return;
    o.violations = e.violations;
    o.start_state = e.start_state;
    o.end_state = e.end_state;
    r.episode_outcomes.push_back(std::move(o));
  }
  return r;
}

nlohmann::json toJson(const EvalResult& r) {
  nlohmann::ordered_json j;
  j["method"] = r.method;
  j["with_pc"] = r.with_pc;
  j["episodes"] = r.episodes;
  j["success_rate"] = r.success_rate;
  j["timeout_rate"] = r.timeout_rate;
  j["failure_rate"] = r.failure_rate;
  j["steps_to_complete"] = {{"mean", r.steps_mean}, {"sd", r.steps_sd}};
  nlohmann::ordered_json v = nlohmann::ordered_json::object();
  for (const auto& [name, s] : r.violations) v[name] = {{"count", s.count}, {"episodes_pct", s.episodes_pct}};
  j["violations"] = v;
  j["mask_fallbacks"] = r.mask_fallbacks;
  j["env_steps"] = r.env_steps;
  nlohmann::ordered_json nodes = nlohmann::ordered_json::object();
  for (const auto& n : r.by_node) {
    nodes[n.node] = {{"steps_pct", n.steps_pct},
                     {"ended_success", n.successes},
                     {"ended_timeout", n.timeouts},
                     {"ended_failure", n.failures},
                     {"mask_fallback_pct", n.fallback_pct}};
  }
  j["by_node"] = nodes;
  return j;
}

std::vector<std::string> violationColumns(const std::set<std::string>& conditions) {
  std::vector<std::string> order;
  for (const char* n : {"HaveItem", "NearItem", "AtGoal", "Safe"}) {
    if (conditions.count(n)) order.push_back(n);
  }
  for (const auto& name : conditions) {
    if (std::find(order.begin(), order.end(), name) == order.end()) order.push_back(name);
  }
  return order;
}

std::vector<std::string> violationColumns(const EvalResult& r) {
  std::set<std::string> names;
  for (const auto& [name, v] : r.violations) names.insert(name);
  return violationColumns(names);
}

std::string toMarkdown(const EvalResult& r) {
  std::ostringstream s;
  const std::vector<std::string> columns = violationColumns(r);
  s << "| method | steps to complete | success | timeout | failure |";
  for (const auto& name : columns) s << ' ' << name << " viol. |";
  s << "\n|---|---|---|---|---|";
  for (std::size_t i = 0; i < r.violations.size(); ++i) s << "---|";
  // CBTRL's masks are its method, not "w. pc" (which is the others' evaluation with them).
  s << "\n| " << r.method << (r.with_pc && r.method != "cbtrl" ? " w. pc" : "") << " | " << formatNumber(r.steps_mean, 4) << " ± "
    << formatNumber(r.steps_sd, 3) << " | " << formatNumber(100 * r.success_rate, 4) << "% | "
    << formatNumber(100 * r.timeout_rate, 4) << "% | " << formatNumber(100 * r.failure_rate, 4) << "% |";
  for (const auto& name : columns) {
    const ViolationStat& v = r.violations.at(name);
    s << ' ' << v.count << " (" << formatNumber(v.episodes_pct, 3) << "%) |";
  }
  s << "\n\n" << r.episodes << " episodes; violations as count of transitions (% of episodes with one).\n";
  if (!r.by_node.empty()) {
    s << "\n| node acting | % of steps | episodes ending there: success | timeout | failure |"
      << (r.with_pc ? " mask empty (% of its steps) |\n|---|---|---|---|---|---|\n" : "\n|---|---|---|---|---|\n");
    for (const auto& n : r.by_node) {
      s << "| " << n.node << " | " << formatNumber(n.steps_pct, 3) << " | " << n.successes << " | " << n.timeouts << " | "
        << n.failures << " |";
      if (r.with_pc) s << ' ' << formatNumber(n.fallback_pct, 3) << " |";
      s << '\n';
    }
  }
  return s.str();
}

std::string episodesCsv(const EvalResult& r) {
  std::ostringstream s;
  s.precision(6);
  s << "episode,outcome,steps,end_node,return,violations";
  for (const char* when : {"start_", "end_"})
    for (const auto& c : r.state_columns) s << ',' << when << c;
  s << '\n';
  for (std::size_t i = 0; i < r.episode_outcomes.size(); ++i) {
    const EpisodeOutcome& o = r.episode_outcomes[i];
    s << i << ',' << o.outcome << ',' << o.steps << ',' << o.end_node << ',' << o.episode_return << ',' << o.violations;
    for (const auto* state : {&o.start_state, &o.end_state}) {
      for (std::size_t k = 0; k < r.state_columns.size(); ++k) {
        s << ',';
        if (k < state->size()) s << (*state)[k];
      }
    }
    s << '\n';
  }
  return s.str();
}

}  // namespace cbtrl::training
