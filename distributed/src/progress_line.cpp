#include "cbtrl/distributed/progress_line.h"

#include <algorithm>
#include <sstream>

#include "cbtrl/distributed/run_end.h"

namespace cbtrl::distributed {

std::string ProgressLine::line(const std::map<std::string, transport::ProcessStats>& all, double seconds) {
  std::ostringstream line;
  const auto learner = all.find("learner");
  if (learner != all.end()) {
    const auto& s = learner->second;
    const std::size_t stage = std::min<std::size_t>(s.stage, config_.stages.size() - 1);
    line << "stage " << s.stage + 1 << "/" << config_.stages.size() << " " << config_.stages[stage].controller << " "
         << s.controller_steps << "/" << s.stage_steps << " steps";
    if (s.eval_success >= 0) line << "  eval success " << s.eval_success;
    line << "  violations " << s.violations << "  policy v" << s.policy_version;
  } else {
    line << "starting";
  }
  const auto feas = all.find("feasibility");
  if (feas != all.end())
    line << "  estimator v" << feas->second.estimator_version << " (" << feas->second.env_steps << " transitions)";
  double actor_steps = 0;
  int reporting = 0;
  std::ostringstream silent;
  for (const auto& [id, s] : all) {
    if (!isActorName(id)) continue;
    actor_steps += static_cast<double>(s.env_steps);
    const auto h = heard_.find(id);
    const double quiet = h == heard_.end() ? 0.0 : seconds - h->second;
    if (quiet > kSilentAfterSeconds && !s.finished) {  // a finished actor has said its last
      silent << (silent.tellp() > 0 ? ", " : "") << id << " silent " << static_cast<long>(quiet) << " s";
    } else {
      ++reporting;
    }
  }
  // The rate since the previous line; the first line has none to compare with.
  const double rate = last_seconds_ >= 0 && seconds > last_seconds_
                          ? std::max(0.0, actor_steps - last_actor_steps_) / (seconds - last_seconds_)
                          : 0.0;
  last_seconds_ = seconds;
  last_actor_steps_ = actor_steps;
  line << "  actors " << reporting << "/" << actors_;
  if (silent.tellp() > 0) line << " (" << silent.str() << ")";
  line << " at " << static_cast<long>(rate) << " env steps/s";
  return line.str();
}

}  // namespace cbtrl::distributed
