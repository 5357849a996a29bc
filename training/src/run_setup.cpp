#include "cbtrl/training/run_setup.h"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <stdexcept>

#include "cbtrl/bt/name_list.h"
#include "cbtrl/btxml/xml_loader.h"
#include "cbtrl/feasibility/transition_log.h"
#include "cbtrl/learner/algorithms.h"
#include "cbtrl/training/environments.h"

namespace cbtrl::training {

std::filesystem::path resolvePath(const std::string& path, const std::string& config_source) {
  std::filesystem::path p(path);
  if (p.is_absolute() || std::filesystem::exists(p)) return p;
  for (auto dir = std::filesystem::absolute(config_source).parent_path(); !dir.empty(); dir = dir.parent_path()) {
    if (std::filesystem::exists(dir / p)) return dir / p;
    if (dir == dir.parent_path()) break;
  }
  return p;
}

std::set<int> nodesOf(const analysis::ConvergenceAnalysis& analysis, const std::string& controller) {
  std::set<int> nodes;
  for (const auto& n : analysis.progression()) {
    if (n.controller == controller) nodes.insert(n.index);
  }
  if (nodes.empty()) nodes.insert(0);
  return nodes;
}

feasibility::DatasetIdentity datasetIdentity(const RunContext& run) {
  // FNV-1a over the transform's float bits: any change of an offset, scale or clip
  // is another fingerprint.
  std::uint64_t hash = 14695981039346656037ull;
  const auto mix = [&](const std::vector<float>& values) {
    for (const float v : values) {
      std::uint32_t bits = 0;
      std::memcpy(&bits, &v, sizeof bits);
      for (int k = 0; k < 4; ++k) hash = (hash ^ ((bits >> (8 * k)) & 0xffu)) * 1099511628211ull;
    }
    hash = (hash ^ 0xffu) * 1099511628211ull;  // a separator: lengths count
  };
  mix(run.spec.observation_offset);
  mix(run.spec.observation_scale);
  mix(run.spec.observation_clip);
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(hash));
  return {run.spec.name, static_cast<int>(run.spec.observation_names.size()), run.spec.actions, hex};
}

PriorDataset loadPriorDataset(RunContext& run) {
  PriorDataset prior;
  const std::string& configured = run.config.feasibility.prior_dataset;
  if (configured.empty()) return prior;
  if (!run.feasibility) {
    throw std::runtime_error(run.config.source + ": feasibility.prior_dataset is set, but method " + toString(run.config.method) +
                             " has no estimators");
  }
  prior.path = std::filesystem::absolute(resolvePath(configured, run.config.source)).lexically_normal().string();
  feasibility::DatasetIdentity found;
  prior.torn_bytes = feasibility::readTransitionLog(
      prior.path,
      [&](feasibility::LoggedBatch&& r) {
        if (r.batch.observations != static_cast<int>(run.spec.observation_names.size())) {
          throw std::runtime_error(prior.path + ": batch " + std::to_string(prior.batches) + " has " +
                                   std::to_string(r.batch.observations) + " observations, environment " + run.config.env +
                                   " has " + std::to_string(run.spec.observation_names.size()));
        }
        try {
          run.feasibility->add(r.batch);
        } catch (const std::invalid_argument& e) {
          throw std::runtime_error(prior.path + ": batch " + std::to_string(prior.batches) + " (actor " + r.actor +
                                   ", sequence " + std::to_string(r.sequence) + "): " + e.what() +
                                   "; nothing of the prior dataset is used");
        }
        ++prior.batches;
        prior.transitions += r.batch.size();
      },
      nullptr, datasetIdentity(run), &found);
  prior.identity_checked = found.known();
  if (!prior.identity_checked) {
    std::cerr << "warning: " << prior.path << ": an older log that records neither its environment nor its observation "
              << "transform; its sizes fit " << run.config.env << ", but what its observations mean is not checked\n";
  }
  return prior;
}

std::unique_ptr<RunContext> makeRunContext(const TrainConfig& config) {
  auto ctx = std::make_unique<RunContext>();
  ctx->config = config;
  const auto tree_path = resolvePath(config.tree, config.source);
  ctx->config.tree = std::filesystem::absolute(tree_path).lexically_normal().string();
  ctx->analysis = std::make_unique<analysis::ConvergenceAnalysis>(btxml::loadTreeFile(tree_path));
  ctx->make_env = environment(config.env).make;
  ctx->spec = ctx->make_env()->spec();
  const int obs = static_cast<int>(ctx->spec.observation_names.size());

  std::uint64_t salt = 0;
  for (const auto& stage : config.stages) {
    if (ctx->learners.count(stage.controller)) continue;
    const std::uint64_t seed = config.seed * 1000003ULL + (++salt);
    const learner::LearnerRequest request{
        stage.controller, nodesOf(*ctx->analysis, stage.controller), obs, ctx->spec.actions, ctx->spec.action_factors, seed};
    try {
      ctx->learners[stage.controller] =
          learner::algorithm(config.algorithm).make(request, config.algorithm_settings.of(config.algorithm));
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(config.source + ": controller " + stage.controller + " (environment " + config.env +
                               "): " + e.what());
    }
  }
  for (const auto& [id, action] : config.scripted) {
    if (ctx->learners.count(id))
      throw std::runtime_error(config.source + ": controller '" + id + "' is both scripted and trained");
    if (action >= ctx->spec.actions) {
      throw std::runtime_error(config.source + ": scripted." + id + " is action " + std::to_string(action) + ", but " +
                               config.env + " has " + std::to_string(ctx->spec.actions));
    }
    ctx->scripted[id] = std::make_unique<rl::FixedActionPolicy>(action);
  }
  const auto& terms = ctx->spec.reward_terms;
  for (std::size_t i = 0; i < config.stages.size(); ++i) {
    for (const auto& [term, scale] : config.stages[i].reward_scales) {
      if (std::find(terms.begin(), terms.end(), term) != terms.end()) continue;
      const std::string known = bt::nameList(terms);
      throw std::runtime_error(config.source + ": stages[" + std::to_string(i) + "].reward_scales." + term + ": " + config.env +
                               " has no reward term of that name (" + (known.empty() ? "it has none" : "its terms: " + known) +
                               ")");
    }
  }
  for (const auto& [node, threshold] : config.feasibility.node_thresholds) {
    const auto& nodes = ctx->analysis->progression();
    if (std::none_of(nodes.begin(), nodes.end(), [&node = node](const auto& n) { return n.name == node; })) {
      throw std::runtime_error(config.source + ": feasibility.node_thresholds." + node + ": the tree " + config.tree +
                               " has no action node of that name");
    }
  }
  // Every controller the tree can run needs a policy: one without a stage is an error.
  if (config.method != Method::Standard) {
    for (const auto& n : ctx->analysis->progression()) {
      if (!ctx->learners.count(n.controller) && !ctx->scripted.count(n.controller)) {
        throw std::runtime_error(config.source + ": the tree's controller '" + n.controller + "' (node " + n.name +
                                 ") has no stage and is not scripted");
      }
    }
    ctx->feasibility = std::make_unique<feasibility::FeasibilityTrainer>(
        *ctx->analysis, obs, ctx->spec.actions, config.feasibility.estimator, config.seed * 7919ULL + 17);
  }
  return ctx;
}

actors::ActorConfig actorConfigFor(const TrainConfig& config, std::size_t stage_index, std::uint64_t seed) {
  const StageConfig& stage = config.stages.at(stage_index);
  const bool bt_method = config.method != Method::Standard;
  actors::ActorConfig ac;
  ac.num_envs = config.num_envs;
  ac.setup = stage.setup;
  ac.under_tree = bt_method && stage.under_tree;
  ac.acting_controller = ac.under_tree ? "" : stage.controller;
  ac.acting_node = ac.under_tree ? "" : stage.node;
  const std::span<const StageConfig> earlier(config.stages.data(), stage_index);
  for (const auto& node : stage.rehearse) {
    if (const StageConfig* rehearsed = rehearsedStage(earlier, stage, node)) ac.rehearsals.push_back({rehearsed->setup, node});
  }
  ac.learning_controller = stage.controller;
  for (const auto& s : config.stages) ac.reward_channels[s.controller] = s.reward;
  ac.progress_constraints = config.method == Method::Cbtrl;
  ac.mask_threshold = config.feasibility.threshold;
  ac.node_mask_thresholds = config.feasibility.node_thresholds;
  ac.reward_scales = stage.reward_scales;
  ac.penalty = config.method == Method::BtPenalty ? config.penalty : 0.0f;
  ac.record_next_masks = learner::algorithm(config.algorithm).needs_next_masks;
  ac.seed = seed;
  return ac;
}

std::uint64_t stageSeed(std::uint64_t seed, std::size_t stage) { return seed * 0x9E3779B97F4A7C15ULL + 131 * (stage + 1); }

float maskThresholdOf(const RunContext& run, int node) {
  const auto& nodes = run.analysis->progression();
  if (node < 1 || node > static_cast<int>(nodes.size()))
    throw std::invalid_argument("maskThresholdOf: no action node " + std::to_string(node));
  return run.config.feasibility.thresholdOf(nodes[static_cast<std::size_t>(node) - 1].name);
}

std::vector<int> constrainedNodes(const RunContext& run, std::size_t stage_index) {
  std::vector<int> nodes;
  if (!run.feasibility) return nodes;
  const StageConfig& stage = run.config.stages.at(stage_index);
  // A flat set-up that names its node masks with that node's estimator only
  // (and those of the nodes it rehearses).
  const bool named_nodes = !stage.under_tree && !stage.node.empty();
  for (const int node : run.learners.at(stage.controller)->nodes()) {
    if (!run.feasibility->hasEstimator(node)) continue;
    const std::string& name = run.analysis->progression()[static_cast<std::size_t>(node) - 1].name;
    if (named_nodes && name != stage.node &&
        std::find(stage.rehearse.begin(), stage.rehearse.end(), name) == stage.rehearse.end())
      continue;
    nodes.push_back(node);
  }
  // The stage's own node first: its estimator's progress is the one metrics.csv records.
  std::stable_partition(nodes.begin(), nodes.end(), [&](int node) {
    return !named_nodes || run.analysis->progression()[static_cast<std::size_t>(node) - 1].name == stage.node;
  });
  return nodes;
}

void connectPolicies(actors::ActorLoop& actor, const RunContext& run) {
  for (const auto& [id, l] : run.learners) actor.setPolicy(id, &l->policy());
  for (const auto& [id, p] : run.scripted) actor.setPolicy(id, p.get());
}

void connectActor(actors::ActorLoop& actor, const RunContext& run) {
  connectPolicies(actor, run);
  if (run.feasibility) {
    for (const int node : run.feasibility->constraints()) {
      actor.setEstimator(node, &run.feasibility->estimator(node), run.feasibility->version(node));
    }
  }
}

}  // namespace cbtrl::training
