#include "cbtrl/distributed/trainer_restart_state.h"

#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "cbtrl/io/bounded_file.h"
#include "cbtrl/training/run_files.h"

namespace cbtrl::distributed {

void writeRestartState(const std::filesystem::path& path, const RestartState& st) {
  nlohmann::ordered_json j;
  j["stage"] = st.stage;
  j["versions"] = nlohmann::ordered_json::object();  // also before the first publication
  for (const auto& [node, v] : st.versions) j["versions"][std::to_string(node)] = v;
  j["held"] = st.held;
  j["checkpoint_stage"] = st.checkpoint_stage;
  training::writeFileAtomically(path, j.dump() + "\n");
}

RestartState readRestartState(const std::filesystem::path& path) {
  RestartState st;
  if (!std::filesystem::exists(path)) return st;
  try {
    const auto j = nlohmann::json::parse(io::readRegularFile(path, 1 << 20, "a feasibility trainer's restart state"));
    st.stage = j.at("stage").get<long>();
    for (const auto& [node, v] : j.at("versions").items()) st.versions[std::stoi(node)] = v.get<std::uint64_t>();
    for (const auto& node : j.at("held")) st.held.insert(node.get<int>());
    st.checkpoint_stage = j.at("checkpoint_stage").get<long>();
  } catch (const std::exception& e) {
    throw std::runtime_error(path.string() + ": not a feasibility trainer's restart state: " + e.what());
  }
  return st;
}

}  // namespace cbtrl::distributed
