#include "cbtrl/env_commands.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <fstream>
#include <ostream>
#include <sstream>

#include "cbtrl/actors/condition_map.h"
#include "cbtrl/analysis/convergence.h"
#include "cbtrl/btxml/xml_loader.h"
#include "cbtrl/io/bounded_file.h"
#include "cbtrl/training/environments.h"
#include "cbtrl/training/run_setup.h"

namespace cbtrl::apps {

int runEnvInfo(const std::string& env_name, bool json, std::ostream& out, std::ostream& err) {
  try {
    const auto env = training::environment(env_name).make();
    const envs::EnvSpec& s = env->spec();
    nlohmann::ordered_json j;
    j["name"] = s.name;
    j["observation_size"] = s.observation_names.size();
    j["observation_names"] = s.observation_names;
    j["observation_offset"] = s.observation_offset;
    j["observation_scale"] = s.observation_scale;
    if (!s.observation_clip.empty()) j["observation_clip"] = s.observation_clip;
    j["actions"] = s.actions;
    j["action_decoding"] = s.action_decoding;
    j["conditions"] = s.conditions;
    j["reward_channels"] = s.reward_channels;
    j["setups"] = s.setups;
    j["max_episode_steps"] = s.max_episode_steps;
    if (json) {
      out << j.dump(2) << "\n";
    } else {
      for (const auto& [k, v] : j.items()) out << k << ": " << v.dump() << "\n";
    }
    return 0;
  } catch (const std::exception& e) {
    err << "cbtrl env-info: " << e.what() << "\n";
    return 1;
  }
}

int runRollout(const RolloutOptions& o, std::ostream& out, std::ostream& err) {
  try {
    auto env = training::environment(o.env).make();
    const envs::EnvSpec& spec = env->spec();
    const std::string tree_path = training::resolvePath(o.tree.empty() ? "trees/" + o.env + ".xml" : o.tree, "./x").string();
    const analysis::ConvergenceAnalysis analysis(btxml::loadTreeFile(tree_path));
    const actors::ConditionMap to_tree(spec, analysis.tree());
    const auto active = [&] {
      const auto* node = analysis.activeAt(to_tree(env->conditions()));
      return node ? node->name : std::string();
    };
    std::string channel = o.reward;
    if (channel.empty()) {
      channel = std::find(spec.reward_channels.begin(), spec.reward_channels.end(), "Goal") != spec.reward_channels.end()
                    ? "Goal"
                    : spec.reward_channels.front();
    }
    const auto ch = std::find(spec.reward_channels.begin(), spec.reward_channels.end(), channel);
    if (ch == spec.reward_channels.end()) throw std::runtime_error("environment " + o.env + " has no reward '" + channel + "'");
    const auto reward_index = static_cast<std::size_t>(ch - spec.reward_channels.begin());

    std::istringstream in(io::readRegularFile(o.actions_path, io::kMaxTextInputBytes, "an actions file"));
    std::vector<float> obs(spec.observation_names.size()), rewards(spec.reward_channels.size());
    std::vector<double> state(spec.state_columns.size());
    env->setSetup("task");
    env->reset(o.seed, obs);

    out << "t";
    for (const auto& c : spec.state_columns) out << "," << c;
    out << ",action,reward,terminated,truncated,active\n";
    out.precision(9);
    const auto row = [&](int t, const std::string& action, const std::string& reward, bool term, bool trunc) {
      env->logState(state);
      out << t;
      for (const double v : state) out << "," << v;
      out << "," << action << "," << reward << "," << (term ? 1 : 0) << "," << (trunc ? 1 : 0) << "," << active() << "\n";
    };
    row(0, "", "", false, false);
    std::string line;
    int line_no = 0, t = 0;
    while (std::getline(in, line)) {
      ++line_no;
      const auto first = line.find_first_not_of(" \t\r");
      if (first == std::string::npos || line[first] == '#') continue;
      std::size_t used = 0;
      int a = -1;
      try {
        a = std::stoi(line.substr(first), &used);
      } catch (const std::exception&) {
        throw std::runtime_error(o.actions_path + ":" + std::to_string(line_no) + ": '" + line + "' is not an action index");
      }
      if (line.find_first_not_of(" \t\r", first + used) != std::string::npos || a < 0 || a >= spec.actions) {
        throw std::runtime_error(o.actions_path + ":" + std::to_string(line_no) + ": '" + line +
                                 "' is not an action index in [0, " + std::to_string(spec.actions) + ")");
      }
      const envs::StepResult r = env->step(a, obs, rewards);
      ++t;
      std::ostringstream rew;
      rew.precision(9);
      rew << rewards[reward_index];
      row(t, std::to_string(a), rew.str(), r.terminated, r.truncated);
      if (r.terminated || r.truncated) break;
    }
    return 0;
  } catch (const std::exception& e) {
    err << "cbtrl rollout: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace cbtrl::apps
