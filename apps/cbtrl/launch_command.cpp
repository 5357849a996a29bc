#include "cbtrl/launch_command.h"

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>

#include <nlohmann/json.hpp>

#include "cbtrl/distributed/launcher.h"
#include "cbtrl/training/train_config.h"

namespace cbtrl::apps {

namespace {
// The process binaries are built next to cbtrl.
std::filesystem::path ownDirectory(const char* argv0) {
  std::error_code ec;
  const auto self = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) return self.parent_path();
  return std::filesystem::absolute(argv0).parent_path();
}
}  // namespace

int runLaunch(const LaunchCommandOptions& options, const char* argv0, std::ostream& out, std::ostream& err) {
  try {
    if (options.config_path.empty() == options.resume.empty()) {
      throw std::runtime_error("cbtrl launch: give either a config or --resume RUN");
    }
    const bool resume = !options.resume.empty();
    distributed::LaunchOptions o;
    o.resume = resume;
    o.config_path = options.config_path;
    o.overrides = options.overrides;
    o.actors = options.actors;
    o.seed = options.seed;
    if (resume) {
      o.run_dir = options.resume;  // the launcher checks it holds a stopped run, then reads its config
    } else {
      const training::TrainConfig config = training::loadTrainConfig(options.config_path, options.overrides);
      const std::uint64_t seed = options.seed.value_or(config.seed);
      o.run_dir = options.out_dir.empty() ? "runs/" + config.env + "/" + training::toString(config.method) + "-seed" +
                                                std::to_string(seed) + "-distributed"
                                          : options.out_dir;
    }
    o.domain = options.domain.value_or(distributed::domainFor(o.run_dir));
    o.profiles = options.profiles;
    o.security_dir = options.security.empty() ? "" : std::filesystem::absolute(options.security).string();
    o.stall_seconds = options.stall_seconds;
    o.feasibility_restarts = std::max(options.feasibility_restarts, options.restarts);
    o.actor_restarts = std::max(options.actor_restarts, options.restarts);
    o.learner_restarts = std::max(options.learner_restarts, options.restarts);
    o.bin_dir = ownDirectory(argv0);
    o.progress = !options.quiet;
    o.shared_memory = !options.no_shared_memory;
    // The launch refuses a run directory that holds files; the view's is created empty.
    if (!resume && options.serve.port && std::filesystem::exists(o.run_dir) && !std::filesystem::is_empty(o.run_dir)) {
      return distributed::launch(o);  // says what is there
    }
    const auto live_view = startLiveView(options.serve, o.run_dir.string(), "cbtrl launch", err);
    const int code = distributed::launch(o);
    if (code == 0) {
      std::ifstream in(o.run_dir / "eval.md");
      out << in.rdbuf() << "\n";
      std::ifstream summary_file(o.run_dir / "train_summary.json");
      const auto summary = nlohmann::json::parse(summary_file);
      for (const auto& [controller, s] : summary.at("controllers").items()) {
        out << controller << ": " << s.at("controller_steps") << " controller steps, " << s.at("violations")
            << " violations during training\n";
      }
      out << "wall time " << summary.at("wall_seconds") << " s; run directory " << o.run_dir.string() << "\n";
    }
    return code;
  } catch (const std::exception& e) {
    err << "cbtrl launch: error: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace cbtrl::apps
