#include "cbtrl/check_estimator_command.h"

#include <filesystem>
#include <ostream>
#include <stdexcept>

#include "cbtrl/training/environments.h"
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
    auto write = [&](const std::string& stem, const nlohmann::ordered_json& j, const std::string& md) {
      const std::string json = j.dump(2) + "\n";
      training::writeFileAtomically(dir / (stem + ".json"), json);
      training::writeFileAtomically(dir / (stem + ".md"), md);
      out << (options.json ? json : md);
    };
    auto report = [&](const std::string& stem, const auto& check) {
      write(stem, training::toJson(check), training::toMarkdown(check));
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
    const training::EnvironmentEntry& env = training::environment(config.env);
    if (dataset.empty() && !env.check_estimator) {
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
    const training::DiagnosticReport check = env.check_estimator(*run, options.episodes, options.states, options.seed);
    write("estimator_check", check.json, check.markdown);
    return 0;
  } catch (const std::exception& e) {
    err << "cbtrl check-estimator: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace cbtrl::apps
