#include "cbtrl/training/run_progress.h"

#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "cbtrl/io/bounded_file.h"
#include "cbtrl/training/run_files.h"

namespace cbtrl::training {

namespace {

// The controller, the figures train_summary.json has too, and what a resumed run
// needs besides (train_summary.json nests these under kept_best and setup_eval).
nlohmann::ordered_json toJson(const StageSummary& s) {
  nlohmann::ordered_json j = {{"controller", s.controller}};
  j.update(stageFigures(s));
  j["kept_success"] = s.kept_success;
  j["kept_at_steps"] = s.kept_at_steps;
  j["setup_success"] = s.setup_success;
  j["setup_episodes"] = s.setup_episodes;
  return j;
}

StageSummary stageFromJson(const nlohmann::json& j) {
  StageSummary s;
  s.controller = j.at("controller").get<std::string>();
  readStageFigures(j, s);
  s.kept_success = j.at("kept_success").get<double>();
  s.kept_at_steps = j.at("kept_at_steps").get<long>();
  s.setup_success = j.at("setup_success").get<double>();
  s.setup_episodes = j.at("setup_episodes").get<int>();
  return s;
}

}  // namespace

void writeRunProgress(const std::filesystem::path& run_dir, const RunProgress& p) {
  nlohmann::ordered_json j;
  j["stages_done"] = p.stages_done;
  j["env_steps"] = p.env_steps;
  j["wall_seconds"] = p.wall_seconds;
  j["batches_from_an_earlier_stage"] = p.batches_from_an_earlier_stage;
  j["batches_counted"] = p.batches_counted;
  j["stages"] = nlohmann::ordered_json::array();
  for (const StageSummary& s : p.stages) j["stages"].push_back(toJson(s));
  writeFileAtomically(run_dir / "progress.json", j.dump(2) + "\n");
}

std::optional<RunProgress> readRunProgress(const std::filesystem::path& run_dir, const TrainConfig& config) {
  const std::filesystem::path path = run_dir / "progress.json";
  if (!std::filesystem::exists(path)) return std::nullopt;
  RunProgress p;
  try {
    const auto j = nlohmann::json::parse(io::readRegularFile(path, 1 << 20, "a run's progress record"));
    p.stages_done = j.at("stages_done").get<std::size_t>();
    p.env_steps = j.at("env_steps").get<long>();
    p.wall_seconds = j.at("wall_seconds").get<double>();
    p.batches_from_an_earlier_stage = j.at("batches_from_an_earlier_stage").get<long>();
    p.batches_counted = j.at("batches_counted").get<std::map<std::string, std::uint64_t>>();
    for (const auto& s : j.at("stages")) p.stages.push_back(stageFromJson(s));
  } catch (const std::exception& e) {
    throw std::runtime_error(path.string() + ": not a run's progress record: " + e.what());
  }
  if (p.stages.size() != p.stages_done || p.stages_done > config.stages.size()) {
    throw std::runtime_error(path.string() + ": " + std::to_string(p.stages_done) + " stages done and " +
                             std::to_string(p.stages.size()) + " stage summaries, for a config of " +
                             std::to_string(config.stages.size()) + " stages");
  }
  for (std::size_t i = 0; i < p.stages.size(); ++i) {
    if (p.stages[i].controller != config.stages[i].controller) {
      throw std::runtime_error(path.string() + ": stage " + std::to_string(i) + " trained " + p.stages[i].controller +
                               ", the config's stage " + std::to_string(i) + " trains " + config.stages[i].controller);
    }
  }
  if (p.env_steps < 0 || !(p.wall_seconds >= 0) || p.batches_from_an_earlier_stage < 0) {
    throw std::runtime_error(path.string() + ": negative or non-finite totals");
  }
  return p;
}

}  // namespace cbtrl::training
