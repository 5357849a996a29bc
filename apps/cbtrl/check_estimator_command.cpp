#include "cbtrl/check_estimator_command.h"

#include <filesystem>
#include <ostream>
#include <stdexcept>

#include "cbtrl/training/estimator_check.h"
#include "cbtrl/training/failure_escapes.h"
#include "cbtrl/training/mask_foresight.h"
#include "cbtrl/training/run_files.h"
#include "cbtrl/training/trainer.h"

namespace cbtrl::apps {

int runCheckEstimator(const CheckEstimatorOptions& options, std::ostream& out, std::ostream& err) {
  try {
    const std::filesystem::path dir = options.run_dir;
    const auto config = training::loadTrainConfig(dir / "config.yaml");
    auto run = training::makeRunContext(config);
    training::loadCheckpoints(*run, dir);
    // Either check writes RUN/<stem>.json and .md and prints one of them.
    auto report = [&](const std::string& stem, const auto& check) {
      const std::string json = training::toJson(check).dump(2) + "\n", md = training::toMarkdown(check);
      training::writeFileAtomically(dir / (stem + ".json"), json);
      training::writeFileAtomically(dir / (stem + ".md"), md);
      out << (options.json ? json : md);
    };
    if (!options.escapes_setup.empty()) {
      training::EscapeOptions eo;
      eo.setup = options.escapes_setup;
      eo.episodes = options.episodes;
      eo.seed = options.seed;
      eo.horizon = options.horizon;
      report("escapes_" + options.escapes_setup, training::checkFailureEscapes(*run, eo));
      return 0;
    }
    std::filesystem::path dataset = options.dataset;
    if (dataset.empty() && config.env != "goal_reach_2d") {
      dataset = dir / "feasibility" / "transitions.log";
      if (!std::filesystem::exists(dataset)) {
        throw std::runtime_error("no --dataset given and " + dataset.string() +
                                 " does not exist (the run did not save its dataset: feasibility.save_dataset)");
      }
    }
    if (!dataset.empty()) {
      report("mask_foresight", training::checkMaskForesight(*run, dataset));
      return 0;
    }
    training::EstimatorCheckOptions co;
    co.episodes = options.episodes;
    co.states_per_region = options.states;
    co.seed = options.seed;
    report("estimator_check", training::checkGoalReach2dEstimator(*run, co));
    return 0;
  } catch (const std::exception& e) {
    err << "cbtrl check-estimator: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace cbtrl::apps
