#include "cbtrl/learner/algorithms.h"

#include <mutex>
#include <sstream>
#include <stdexcept>

namespace cbtrl::learner {

std::string ValueRange::describe() const {
  auto num = [](double v) {
    std::ostringstream o;
    o << v;
    return o.str();
  };
  return std::string(lo_open ? "(" : "[") + num(lo) + ", " + num(hi) + (hi_open ? ")" : "]");
}

namespace {

template <class S>
std::unique_ptr<AlgorithmSettings> defaults() {
  return std::make_unique<S>();
}

std::unique_ptr<ControllerLearner> makePpo(const LearnerRequest& r, const AlgorithmSettings& s) {
  return makePpoLearner(r.controller, r.nodes, r.observations, r.actions, r.action_factors,
                        dynamic_cast<const PpoLearnerSettings&>(s), r.seed);
}

std::unique_ptr<ControllerLearner> makeDqn(const LearnerRequest& r, const AlgorithmSettings& s) {
  return makeDqnLearner(r.controller, r.nodes, r.observations, r.actions, dynamic_cast<const DqnLearnerSettings&>(s), r.seed);
}

struct Registry {
  std::mutex mutex;
  std::vector<std::unique_ptr<Algorithm>> entries;  // stable addresses: algorithm() hands out references

  void add(Algorithm a) {
    if (a.name.empty() || !a.make || !a.default_settings) {
      throw std::logic_error("an algorithm is registered with a name, its settings and a factory");
    }
    for (const auto& e : entries) {
      if (e->name == a.name) throw std::logic_error("the algorithm '" + a.name + "' is registered twice");
    }
    entries.push_back(std::make_unique<Algorithm>(std::move(a)));
  }
};

Registry& registry() {
  static Registry* r = [] {
    auto* made = new Registry;  // never destroyed: references to its entries outlive static destruction order
    // The built-in algorithms, one line each.
    made->add({.name = "ppo",
               .on_policy = true,
               .needs_next_masks = false,
               .default_settings = defaults<PpoLearnerSettings>,
               .make = makePpo,
               .metrics = {{"approx_kl", "losses/approx_kl"},
                           {"entropy", "losses/entropy"},
                           {"clip_fraction", "losses/clipfrac"},
                           {"policy_loss", "losses/policy_loss"},
                           {"value_loss", "losses/value_loss"},
                           {"explained_variance", "losses/explained_variance"}}});
    made->add({.name = "dqn",
               .on_policy = false,
               .needs_next_masks = true,
               .default_settings = defaults<DqnLearnerSettings>,
               .make = makeDqn,
               .metrics = {{"td_loss", "losses/td_loss"}, {"q_values", "losses/q_values"}}});
    return made;
  }();
  return *r;
}

}  // namespace

void registerAlgorithm(Algorithm algorithm) {
  Registry& r = registry();
  std::lock_guard lock(r.mutex);
  r.add(std::move(algorithm));
}

std::vector<const Algorithm*> algorithms() {
  Registry& r = registry();
  std::lock_guard lock(r.mutex);
  std::vector<const Algorithm*> all;
  for (const auto& e : r.entries) all.push_back(e.get());
  return all;
}

std::string algorithmNames() {
  std::string names;
  for (const Algorithm* a : algorithms()) names += (names.empty() ? "" : ", ") + a->name;
  return names;
}

const Algorithm& algorithm(std::string_view name) {
  for (const Algorithm* a : algorithms()) {
    if (a->name == name) return *a;
  }
  throw std::invalid_argument("algorithm '" + std::string(name) + "' is not one of " + algorithmNames());
}

std::vector<MetricName> algorithmMetrics() {
  std::vector<MetricName> all;
  for (const Algorithm* a : algorithms()) {
    for (const MetricName& m : a->metrics) {
      bool known = false;
      for (const MetricName& k : all) known = known || k.column == m.column;
      if (!known) all.push_back(m);
    }
  }
  return all;
}

LearnerSettings::LearnerSettings() {
  for (const Algorithm* a : algorithms()) settings_.emplace_back(a->name, a->default_settings());
}

LearnerSettings::LearnerSettings(const LearnerSettings& other) {
  for (const auto& [name, s] : other.settings_) settings_.emplace_back(name, s->clone());
}

LearnerSettings& LearnerSettings::operator=(const LearnerSettings& other) {
  if (this != &other) *this = LearnerSettings(other);
  return *this;
}

LearnerSettings::~LearnerSettings() = default;

AlgorithmSettings& LearnerSettings::of(std::string_view algorithm) {
  return const_cast<AlgorithmSettings&>(static_cast<const LearnerSettings&>(*this).of(algorithm));
}

const AlgorithmSettings& LearnerSettings::of(std::string_view algorithm) const {
  for (const auto& [name, s] : settings_) {
    if (name == algorithm) return *s;
  }
  throw std::invalid_argument("no settings of the algorithm '" + std::string(algorithm) + "' (registered after they were made?)");
}

std::vector<std::string> LearnerSettings::names() const {
  std::vector<std::string> all;
  for (const auto& [name, s] : settings_) all.push_back(name);
  return all;
}

}  // namespace cbtrl::learner
