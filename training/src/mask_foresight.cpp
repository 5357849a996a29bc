#include "cbtrl/training/mask_foresight.h"

#include <algorithm>
#include <sstream>
#include <stdexcept>

#include "cbtrl/feasibility/transition_log.h"
#include "cbtrl/training/evaluation.h"
#include "cbtrl/training/run_files.h"

namespace cbtrl::training {

// The last max_lead states of an episode (a ring) and its candidate clean states.
struct ForesightScanner::Episode {
  std::uint64_t id = 0;
  long rows = 0;
  std::vector<int> ring_node, ring_action;
  std::vector<float> ring_obs;
  std::vector<int> sample_node;
  std::vector<float> sample_obs;
  std::vector<char> violated;  // by position in constrained_
};

struct ForesightScanner::Tally {
  long acted = 0, violations = 0, clean_states = 0, clean_open = 0, finishes = 0, finish_taken = 0;
  double clean_allowed = 0;
  std::vector<long> lead_states, lead_open, lead_taken;
};

ForesightScanner::ForesightScanner(const analysis::ConvergenceAnalysis& analysis, std::vector<int> constrained,
                                   std::vector<float> thresholds, int actions, QFunction q, ForesightOptions options)
    : analysis_(analysis),
      constrained_(std::move(constrained)),
      thresholds_(std::move(thresholds)),
      actions_(actions),
      q_(std::move(q)),
      options_(std::move(options)),
      q_values_(static_cast<std::size_t>(actions)) {
  if (thresholds_.size() != constrained_.size())
    throw std::invalid_argument("ForesightScanner: one threshold a constrained node");
  if (options_.lead_steps.empty() || options_.clean_stride < 1) throw std::invalid_argument("ForesightScanner: bad options");
  for (const int k : options_.lead_steps) {
    if (k < 1) throw std::invalid_argument("ForesightScanner: lead steps start at 1");
  }
  max_lead_ = *std::max_element(options_.lead_steps.begin(), options_.lead_steps.end());
  tallies_.resize(constrained_.size());
  for (Tally& t : tallies_) {
    t.lead_states.assign(options_.lead_steps.size(), 0);
    t.lead_open.assign(options_.lead_steps.size(), 0);
    t.lead_taken.assign(options_.lead_steps.size(), 0);
  }
}

ForesightScanner::~ForesightScanner() = default;

bool ForesightScanner::open(int position, std::span<const float> x, double* allowed, int action, bool* taken) {
  q_(constrained_[static_cast<std::size_t>(position)], x, q_values_);
  const float tau = thresholds_[static_cast<std::size_t>(position)];
  if (taken) *taken = q_values_.at(static_cast<std::size_t>(action)) >= tau;
  const long n = std::count_if(q_values_.begin(), q_values_.end(), [tau](float v) { return v >= tau; });
  if (allowed) *allowed = static_cast<double>(n) / static_cast<double>(actions_);
  return n > 0;
}

void ForesightScanner::endEpisode(Episode& e) {
  if (e.rows == 0) return;
  ++finished_episodes_;
  const std::size_t obs = e.sample_node.empty() ? 0 : e.sample_obs.size() / e.sample_node.size();
  for (std::size_t s = 0; s < e.sample_node.size(); ++s) {
    const int p = e.sample_node[s];
    Tally& t = tallies_[static_cast<std::size_t>(p)];
    if (e.violated[static_cast<std::size_t>(p)] || t.clean_states >= options_.max_clean_states) continue;
    double allowed = 0;
    t.clean_open += open(p, std::span<const float>(e.sample_obs).subspan(s * obs, obs), &allowed);
    t.clean_allowed += allowed;
    ++t.clean_states;
  }
  e.rows = 0;
  e.sample_node.clear();
  e.sample_obs.clear();
  std::fill(e.violated.begin(), e.violated.end(), 0);
}

void ForesightScanner::add(const std::string& producer, const rl::TransitionBatch& batch) {
  const auto& progression = analysis_.progression();
  // A log's record can be whole (its CRC right) and still not fit: check before reading it.
  const std::string problem =
      batch.problem(observations_ < 0 ? batch.observations : observations_, actions_, static_cast<int>(progression.size()));
  if (!problem.empty()) throw std::invalid_argument("a batch from " + producer + ": " + problem);
  observations_ = batch.observations;
  const std::size_t obs = static_cast<std::size_t>(batch.observations);
  for (int i = 0; i < batch.size(); ++i) {
    const std::size_t u = static_cast<std::size_t>(i);
    std::unique_ptr<Episode>& slot_episode = episodes_[{producer, batch.env[u]}];
    if (!slot_episode) {
      slot_episode = std::make_unique<Episode>();
      slot_episode->ring_node.assign(static_cast<std::size_t>(max_lead_), 0);
      slot_episode->ring_action.assign(static_cast<std::size_t>(max_lead_), 0);
      slot_episode->ring_obs.assign(static_cast<std::size_t>(max_lead_) * obs, 0.0f);
      slot_episode->violated.assign(constrained_.size(), 0);
    }
    Episode& e = *slot_episode;
    if (e.rows > 0 && e.id != batch.episode[u]) endEpisode(e);  // a new episode without an end flag seen
    e.id = batch.episode[u];
    ++transitions_;
    const int node = batch.node[u];
    const auto where = std::find(constrained_.begin(), constrained_.end(), node);
    const int p = where == constrained_.end() ? -1 : static_cast<int>(where - constrained_.begin());
    const std::span<const float> x = batch.observation(i);
    const std::size_t slot = static_cast<std::size_t>(e.rows % max_lead_);
    e.ring_node[slot] = p;
    e.ring_action[slot] = batch.action[u];
    std::copy(x.begin(), x.end(), e.ring_obs.begin() + static_cast<std::ptrdiff_t>(slot * obs));
    if (p >= 0) {
      Tally& t = tallies_[static_cast<std::size_t>(p)];
      ++t.acted;
      if (e.rows % options_.clean_stride == 0) {
        e.sample_node.push_back(p);
        e.sample_obs.insert(e.sample_obs.end(), x.begin(), x.end());
      }
      const auto& n = progression[static_cast<std::size_t>(node) - 1];
      const bool in_c = n.convergence(batch.conditions[u]), stays = n.convergence(batch.next_conditions[u]);
      if (in_c && stays && batch.terminated(i)) {
        ++t.finishes;
        bool taken = false;
        open(p, x, nullptr, batch.action[u], &taken);
        t.finish_taken += taken;
      }
      if (in_c && !stays) {
        ++t.violations;
        e.violated[static_cast<std::size_t>(p)] = 1;
        for (std::size_t l = 0; l < options_.lead_steps.size(); ++l) {
          const long back = options_.lead_steps[l] - 1;
          if (back > e.rows) continue;  // the episode is shorter
          const std::size_t s = static_cast<std::size_t>((e.rows - back) % max_lead_);
          if (e.ring_node[s] != p) continue;  // another node acted then
          ++t.lead_states[l];
          bool taken = false;
          t.lead_open[l] += open(p, std::span<const float>(e.ring_obs).subspan(s * obs, obs), nullptr, e.ring_action[s], &taken);
          t.lead_taken[l] += taken;
        }
      }
    }
    ++e.rows;
    if (batch.flags[u] & (rl::kTerminated | rl::kTruncated)) endEpisode(e);
  }
}

ForesightCheck ForesightScanner::finish() {
  for (auto& [key, e] : episodes_) endEpisode(*e);
  ForesightCheck c;
  c.transitions = transitions_;
  c.episodes = finished_episodes_;
  c.lead_steps = options_.lead_steps;
  const auto names = analysis_.progressionNames();
  for (std::size_t p = 0; p < constrained_.size(); ++p) {
    const Tally& t = tallies_[p];
    if (t.acted == 0) continue;
    NodeForesight n;
    n.node = constrained_[p];
    n.name = names[static_cast<std::size_t>(n.node) - 1];
    n.threshold = thresholds_[p];
    n.violations = t.violations;
    n.clean_states = t.clean_states;
    n.clean_open = t.clean_states ? static_cast<double>(t.clean_open) / static_cast<double>(t.clean_states) : 0;
    n.clean_allowed = t.clean_states ? t.clean_allowed / static_cast<double>(t.clean_states) : 0;
    n.finishes = t.finishes;
    n.finish_taken = t.finishes ? static_cast<double>(t.finish_taken) / static_cast<double>(t.finishes) : 0;
    n.lead_states = t.lead_states;
    for (std::size_t l = 0; l < t.lead_states.size(); ++l) {
      const double states = static_cast<double>(std::max(t.lead_states[l], 1L));
      n.lead_open.push_back(static_cast<double>(t.lead_open[l]) / states);
      n.lead_taken.push_back(static_cast<double>(t.lead_taken[l]) / states);
    }
    c.nodes.push_back(std::move(n));
  }
  return c;
}

ForesightCheck checkMaskForesight(RunContext& run, const std::filesystem::path& dataset, const ForesightOptions& options) {
  if (!run.feasibility) throw std::runtime_error("a standard-RL run has no estimators to check");
  const auto& constrained = run.feasibility->constraints();
  std::vector<float> thresholds;
  thresholds.reserve(constrained.size());
  for (const int node : constrained) thresholds.push_back(maskThresholdOf(run, node));
  const feasibility::FeasibilityTrainer& estimators = *run.feasibility;
  QFunction q = [&estimators](int node, std::span<const float> x, std::span<float> out) {
    estimators.estimator(node).qValues(x, out);
  };
  ForesightScanner scanner(*run.analysis, constrained, thresholds, run.spec.actions, std::move(q), options);
  long records = 0;
  feasibility::readTransitionLog(
      dataset,
      [&](feasibility::LoggedBatch&& b) {
        try {
          scanner.add(b.actor, b.batch);
        } catch (const std::invalid_argument& e) {
          throw std::runtime_error(dataset.string() + ": record " + std::to_string(records) + " (sequence " +
                                   std::to_string(b.sequence) + "): " + e.what());
        }
        ++records;
      },
      nullptr, datasetIdentity(run));
  ForesightCheck c = scanner.finish();
  c.dataset = dataset.string();
  return c;
}

nlohmann::ordered_json toJson(const ForesightCheck& check) {
  nlohmann::ordered_json j;
  j["dataset"] = check.dataset;
  j["transitions"] = check.transitions;
  j["episodes"] = check.episodes;
  j["lead_steps"] = check.lead_steps;
  j["nodes"] = nlohmann::ordered_json::array();
  for (const NodeForesight& n : check.nodes) {
    nlohmann::ordered_json r;
    r["node"] = n.name;
    r["threshold"] = n.threshold;
    r["violations"] = n.violations;
    r["clean_states"] = n.clean_states;
    r["clean_open"] = n.clean_open;
    r["clean_allowed"] = n.clean_allowed;
    r["finishes"] = n.finishes;
    r["finish_taken"] = n.finish_taken;
    r["lead_states"] = n.lead_states;
    r["lead_open"] = n.lead_open;
    r["lead_taken"] = n.lead_taken;
    j["nodes"].push_back(std::move(r));
  }
  return j;
}

std::string toMarkdown(const ForesightCheck& check) {
  std::ostringstream o;
  o << "Mask foresight over " << check.dataset << " (" << check.transitions << " transitions, " << check.episodes
    << " episodes): the share of a node's states at which its mask allowed an action, in episodes that never "
       "left its convergence set, and k steps before a transition that did (k = 1: the state the violating step "
       "left), and in brackets the share at which it allowed the action taken there (at k = 1 the violating "
       "action). A mask that sees a violation coming closes at small k and stays open on the left; one that "
       "refuses the violating action shows a small bracket at k = 1. \"Finishing actions allowed\": of the "
       "steps that ended an episode without leaving C_i (a set-up's goal, a placement), the share whose action "
       "the mask allowed.\n\n";
  o << "| node | threshold | violations | open where it stayed in C (states) | finishing actions allowed (steps) |";
  for (const int k : check.lead_steps) o << " k = " << k << " |";
  o << "\n|---|---|---|---|---|";
  for (std::size_t l = 0; l < check.lead_steps.size(); ++l) o << "---|";
  o << "\n";
  for (const NodeForesight& n : check.nodes) {
    o << "| " << n.name << " | " << formatNumber(n.threshold, 3) << " | " << n.violations << " | "
      << formatNumber(100 * n.clean_open, 3) << "% (" << n.clean_states << ") | " << formatNumber(100 * n.finish_taken, 3)
      << "% (" << n.finishes << ") |";
    for (std::size_t l = 0; l < n.lead_open.size(); ++l) {
      if (n.lead_states[l] == 0) {
        o << " - |";
      } else {
        o << " " << formatNumber(100 * n.lead_open[l], 3) << "% [" << formatNumber(100 * n.lead_taken[l], 3) << "%] ("
          << n.lead_states[l] << ") |";
      }
    }
    o << "\n";
  }
  return o.str();
}

}  // namespace cbtrl::training
