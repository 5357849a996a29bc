#include "cbtrl/train_command.h"

#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>

#include "cbtrl/training/environments.h"
#include "cbtrl/training/run_files.h"
#include "cbtrl/training/trainer.h"

namespace cbtrl::apps {

namespace {

std::atomic<bool> g_stop = false;
extern "C" void onTrainSignal(int) { g_stop = true; }

// One progress line: rewritten in place on a terminal, a new line every few
// seconds otherwise (CI logs, pipes).
class ProgressLine {
 public:
  explicit ProgressLine(std::ostream& err, bool quiet) : err_(err), quiet_(quiet), tty_(::isatty(STDERR_FILENO)) {}
  void operator()(const training::Progress& p) {
    if (p.final_evaluation_episodes > 0) {  // a long wait otherwise silent (the warehouse's 1000 episodes: 95 s)
      if (!quiet_)
        err_ << (tty_ && !controller_.empty() ? "\n" : "") << "final evaluation: " << p.final_evaluation_episodes << " episodes"
             << std::endl;
      controller_.clear();
      return;
    }
    const auto now = std::chrono::steady_clock::now();
    const double since = std::chrono::duration<double>(now - last_).count();
    const bool stage_changed = p.controller != controller_;
    if (quiet_ || (!stage_changed && since < (tty_ ? 0.25 : 5.0) && p.controller_steps < p.stage_steps)) return;
    last_ = now;
    if (stage_changed && !controller_.empty() && tty_) err_ << "\n";
    controller_ = p.controller;
    char line[256];
    std::snprintf(line, sizeof line, "[%s] steps %ld/%ld  %.0f env steps/s  success %s  violations %ld  ETA %.0fs",
                  p.controller.c_str(), p.controller_steps, p.stage_steps, p.steps_per_second,
                  p.success_rate < 0 ? "-" : (std::to_string(std::lround(p.success_rate * 100)) + "%").c_str(), p.violations,
                  std::max(0.0, p.eta_seconds));
    err_ << (tty_ ? "\r" : "") << line << (tty_ ? "\033[K" : "\n") << std::flush;
  }
  void finish() {
    if (tty_ && !controller_.empty() && !quiet_) err_ << "\n";
  }

 private:
  std::ostream& err_;
  bool quiet_, tty_;
  std::string controller_;
  std::chrono::steady_clock::time_point last_{};
};

}  // namespace

int runTrain(const TrainOptions& options, std::ostream& out, std::ostream& err) {
  try {
    training::TrainConfig config = training::loadTrainConfig(options.config_path, options.overrides);
    if (options.seed) config.seed = *options.seed;
    const std::string dir = options.out_dir.empty() ? "runs/" + config.env + "/" + training::toString(config.method) + "-seed" +
                                                          std::to_string(config.seed)
                                                    : options.out_dir;
    const auto live_view = startLiveView(options.serve, dir, "cbtrl train", err);
    ProgressLine progress(err, options.quiet);
    // Ctrl-C (or SIGTERM) ends the run after the batch in hand, its checkpoints saved.
    g_stop = false;
    struct sigaction sa {};
    sa.sa_handler = onTrainSignal;
    sigemptyset(&sa.sa_mask);
    struct sigaction old_int {
    }, old_term{};
    sigaction(SIGINT, &sa, &old_int);
    sigaction(SIGTERM, &sa, &old_term);
    training::Trainer trainer(
        config, dir, [&](const training::Progress& p) { progress(p); }, &g_stop);
    const training::TrainSummary s = trainer.run();
    sigaction(SIGINT, &old_int, nullptr);
    sigaction(SIGTERM, &old_term, nullptr);
    progress.finish();
    if (s.interrupted) {
      err << "cbtrl train: interrupted in " << s.interrupted->describe() << "; the checkpoints in " << dir
          << " hold that stage's partial policy (interrupted.json), no final evaluation\n";
      return 130;
    }
    if (s.final_evaluation_stopped) {
      err << "cbtrl train: interrupted in the final evaluation; every stage is done and its checkpoints are in " << dir
          << " (cbtrl eval " << dir << " evaluates them), no final evaluation\n";
      return 130;
    }
    out << training::toMarkdown(s.final_eval) << "\n";
    for (const auto& st : s.stages) {
      out << st.controller << ": " << st.controller_steps << " controller steps, " << st.env_steps << " env steps, "
          << st.violations << " violations during training";
      if (st.steps_to_target >= 0) out << ", reached the success target after " << st.steps_to_target << " steps";
      if (st.setup_success >= 0) {
        out << "; alone in its set-up " << training::formatNumber(100 * st.setup_success, 3) << "% of " << st.setup_episodes
            << " episodes reach its goal";
      }
      out << "\n";
    }
    out << "wall time " << training::formatNumber(s.wall_seconds, 3) << " s\n";
    out << "run directory: " << dir
        << " (metrics.csv, train_summary.json, eval.json, eval.md, eval_episodes.csv, violations.csv if any, plots/, "
           "checkpoints/)\n";
    return 0;
  } catch (const std::exception& e) {
    err << "\ncbtrl train: " << e.what() << "\n";
    return 1;
  }
}

int runEval(const EvalCommandOptions& options, std::ostream& out, std::ostream& err) {
  try {
    const std::filesystem::path dir = options.run_dir;
    auto config = training::loadTrainConfig(dir / "config.yaml");
    auto run = training::makeRunContext(config);
    training::loadCheckpoints(*run, dir);
    const std::optional<training::Interruption> interrupted = training::readInterruption(dir);
    if (interrupted) {
      err << "cbtrl eval: warning: " << dir.string() << " was interrupted in " << interrupted->describe()
          << ": its checkpoints hold that stage's partial policy\n";
    }
    training::EvalOptions eo;
    eo.episodes = options.episodes;
    eo.seed = options.seed;
    // CBTRL's masks are part of the method: its evaluation applies them, as its
    // final evaluation in training did; "w. pc" is for the other methods.
    const bool own_masks = config.method == training::Method::Cbtrl;
    eo.with_pc = options.with_pc || own_masks;
    eo.record_trajectories = 20;
    eo.setup = options.setup;
    if (options.with_pc && !run->feasibility) throw std::runtime_error("--with-pc: a standard-RL run has no estimators");
    const training::EvalResult r = training::evaluate(*run, eo);
    const std::string md = training::toMarkdown(r);
    out << md;
    nlohmann::json result = training::toJson(r);
    if (interrupted) result["interrupted"] = interrupted->toJson();
    const std::string json = result.dump(2) + "\n";
    // "w. pc" is another evaluation of the same run: it never replaces the plain one.
    const bool extra = options.with_pc && !own_masks;
    const std::string stem = std::string(extra ? "eval_with_pc" : "eval") + (options.setup.empty() ? "" : "_" + options.setup);
    training::writeFileAtomically(dir / (stem + ".json"), json);
    training::writeFileAtomically(dir / (stem + ".md"), md);
    training::writeFileAtomically(dir / (stem + "_episodes.csv"), training::episodesCsv(r));
    const std::filesystem::path figure = dir / "plots" / ("trajectories_" + stem + ".png");
    const std::string figure_title = r.method + (extra ? " W. PC" : "") + ": EVALUATION TRAJECTORIES";
    if (const auto& draw = training::environment(config.env).evaluation_figure) {
      draw({figure, options.setup.empty() ? config.eval_setup : options.setup, run->analysis->progressionNames(), figure_title},
           r);
    }
    return 0;
  } catch (const std::exception& e) {
    err << "cbtrl eval: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace cbtrl::apps
