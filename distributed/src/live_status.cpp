#include "cbtrl/distributed/live_status.h"

#include <algorithm>

#include "cbtrl/distributed/run_end.h"
#include "cbtrl/training/run_files.h"

namespace cbtrl::distributed {

LiveStatus::LiveStatus(const std::filesystem::path& run_dir, int nodes)
    : path_(run_dir / "live" / "processes.json"), nodes_(nodes) {}

nlohmann::ordered_json LiveStatus::update(const std::map<std::string, transport::ProcessStats>& stats,
                                          const std::vector<ProcessState>& processes, double seconds) {
  using Json = nlohmann::ordered_json;
  const auto learner = stats.find("learner");
  const auto trainer = stats.find("feasibility");
  // The base of the interval: the newest earlier snapshot at least a second old.
  constexpr double kWindow = 1.0;
  const Snapshot* base = nullptr;
  for (const Snapshot& h : history_) {
    if (h.seconds <= seconds - kWindow) base = &h;
  }
  if (!base && !history_.empty()) base = &history_.front();
  const double interval = seconds - (base ? base->seconds : 0.0);
  Snapshot now{seconds, {}};
  Json out;
  out["seconds"] = seconds;
  out["interval_seconds"] = interval;
  out["nodes"] = nodes_;
  Json list = Json::array();
  for (const ProcessState& p : processes) {
    Json j;
    j["name"] = p.name;
    j["role"] = p.name == "learner" ? "learner" : p.name == "feasibility" ? "feasibility" : "actor";
    j["pid"] = p.pid;
    j["running"] = p.running;
    if (!p.running && p.exit_code >= 0) j["exit_code"] = p.exit_code;
    const auto found = stats.find(p.name);
    j["reported"] = found != stats.end();
    if (found != stats.end()) {
      const transport::ProcessStats& s = found->second;
      j["stage"] = s.stage;
      j["env_steps"] = s.env_steps;
      j["steps_per_second"] = s.steps_per_second;
      j["policy_version"] = s.policy_version;
      j["estimator_version"] = s.estimator_version;
      j["queue_depth"] = s.queue_depth;
      j["finished"] = s.finished;
      if (isActorName(p.name)) {
        // How far the actor acts behind the newest networks (0: it has them).
        const auto behind = [](std::uint64_t newest, std::uint64_t used) { return newest > used ? newest - used : 0; };
        if (learner != stats.end() && learner->second.stage == s.stage) {
          j["policy_lag"] = behind(learner->second.policy_version, s.policy_version);
        }
        if (trainer != stats.end()) j["estimator_lag"] = behind(trainer->second.estimator_version, s.estimator_version);
        j["batches_published"] = s.batches_published;
        j["episodes"] = s.episodes;
        j["successes"] = s.successes;
        j["violations"] = s.violations;
        j["mask_fallbacks"] = s.mask_fallbacks;
        j["active_nodes"] = s.active_nodes;
        std::vector<std::uint64_t> recent(s.node_steps.size(), 0);
        const std::vector<std::uint64_t>* before = nullptr;  // its counts at the base, if it had reported by then
        if (base) {
          if (const auto found_then = base->node_steps.find(p.name); found_then != base->node_steps.end())
            before = &found_then->second;
        }
        for (std::size_t n = 0; n < s.node_steps.size(); ++n) {
          const std::uint64_t was = before && n < before->size() ? (*before)[n] : 0;
          recent[n] = s.node_steps[n] >= was ? s.node_steps[n] - was : s.node_steps[n];  // a restarted actor counts again
        }
        j["node_steps"] = s.node_steps;
        j["node_steps_interval"] = recent;
        now.node_steps[p.name] = s.node_steps;
      } else if (p.name == "learner") {
        j["controller_steps"] = s.controller_steps;
        j["stage_steps"] = s.stage_steps;
        j["eval_success"] = s.eval_success;
        j["violations"] = s.violations;
      } else {
        j["transitions"] = s.env_steps;
      }
    }
    list.push_back(std::move(j));
  }
  out["processes"] = std::move(list);
  // Keep the snapshots a later call may take as its base: those of the last window, and the newest older one.
  history_.push_back(std::move(now));
  while (history_.size() > 1 && history_[1].seconds <= seconds - kWindow) history_.erase(history_.begin());
  return out;
}

void LiveStatus::write(const std::map<std::string, transport::ProcessStats>& stats, const std::vector<ProcessState>& processes,
                       double seconds) {
  const std::string text = update(stats, processes, seconds).dump(1) + "\n";
  std::filesystem::create_directories(path_.parent_path());
  training::writeFileAtomically(path_, text);
}

}  // namespace cbtrl::distributed
