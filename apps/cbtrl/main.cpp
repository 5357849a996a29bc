// cbtrl: the command-line front end. Wiring only; each command lives in its own file.
#include <CLI/CLI.hpp>

#include <iostream>

#include "cbtrl/analyze_command.h"
#include "cbtrl/check_estimator_command.h"
#include "cbtrl/env_commands.h"
#ifdef CBTRL_WITH_DISTRIBUTED
#include "cbtrl/launch_command.h"
#endif
#include "cbtrl/summarize_command.h"
#include "cbtrl/train_command.h"
#include "cbtrl/view_command.h"
#include "cbtrl/training/registered_environments.h"

namespace {
// --serve PORT and --bind ADDR, as `cbtrl train`, `cbtrl launch` and `cbtrl view` take them.
void addServeOptions(CLI::App* cmd, std::optional<int>& port, std::string& bind, const char* what) {
  cmd->add_option("--serve", port,
                  std::string("Serve the live view ") + what + " on this port (0: any free port; the URL is printed)")
      ->check(CLI::Range(0, 65535));
  cmd->add_option("--bind", bind, "Address the live view listens on (default 127.0.0.1, this host only)");
}
int runCli(int argc, char** argv) {
  CLI::App app{"cbtrl: behaviour-tree controllers learned with progress constraints"};
  app.require_subcommand(1);

  cbtrl::apps::AnalyzeOptions analyze;
  std::string state;
  auto* cmd = app.add_subcommand("analyze", "Convergence analysis of a BehaviorTree.CPP v4 XML tree");
  cmd->add_option("tree", analyze.tree_path, "Tree file (BTCPP_format 4)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--state", state, "Evaluate at this assignment, e.g. \"Safe=1,AtGoal=0\"");
  cmd->add_flag("--json", analyze.json, "Print JSON");
  cmd->add_option("--progression", analyze.progression, "Intended order of the action nodes, by name")->delimiter(',');
  cmd->add_option("--main-tree", analyze.main_tree, "Override main_tree_to_execute");

  cbtrl::apps::TrainOptions train;
  std::uint64_t train_seed = 0;
  auto* train_cmd = app.add_subcommand("train", "Train a run from a YAML config (configs/<env>/<method>.yaml)");
  train_cmd->add_option("config", train.config_path, "Config file")->required()->check(CLI::ExistingFile);
  train_cmd
      ->add_option(
          "--set", train.overrides,
          "Override a config value (repeatable): KEY=VALUE with dotted keys and list indices, e.g. --set ppo.learning_rate=1e-4 "
          "--set stages[1].steps=50000; checked like the file's keys and kept in the run's config.yaml")
      ->allow_extra_args(false);
  train_cmd->add_option("--seed", train_seed, "Override the config's seed");
  train_cmd->add_option("--out", train.out_dir, "Run directory (default runs/<env>/<method>-seed<N>)");
  train_cmd->add_flag("--quiet", train.quiet, "No progress line");
  addServeOptions(train_cmd, train.serve.port, train.serve.bind, "while the run trains");

#ifdef CBTRL_WITH_DISTRIBUTED
  cbtrl::apps::LaunchCommandOptions launch;
  std::uint64_t launch_seed = 0;
  auto* launch_cmd =
      app.add_subcommand("launch",
                         "Train a run with the distributed system on this machine: a learner, a feasibility trainer and N actors "
                         "as separate processes on one DDS domain");
  auto* launch_config =
      launch_cmd->add_option("config", launch.config_path, "Config file (not with --resume)")->check(CLI::ExistingFile);
  auto* launch_resume =
      launch_cmd
          ->add_option("--resume", launch.resume,
                       "Go on with the stopped run in this directory (Ctrl-C, a failure): its config.yaml, the learner "
                       "from the last finished stage, the trainer from its log, actors under new ids")
          ->check(CLI::ExistingDirectory);
  launch_config->excludes(launch_resume);
  launch_cmd->add_option("--actors", launch.actors, "Actor processes")->check(CLI::Range(1, 64));
  launch_cmd
      ->add_option("--domain", launch.domain,
                   "DDS domain id, 0..232 (default: one of 1..232 derived from the run directory, not 0, the "
                   "default of every other DDS application; runs sharing one are kept apart by their run ids, as "
                   "DDS partitions)")
      ->check(CLI::Range(0, 232));
  launch_cmd
      ->add_option("--stall-timeout", launch.stall_seconds,
                   "Seconds a stage may go without transitions before the run fails with an error (0: no limit)")
      ->check(CLI::NonNegativeNumber);
  launch_cmd
      ->add_option("--feasibility-restarts", launch.feasibility_restarts,
                   "Start a feasibility trainer that dies again, up to this many times; it goes on from its "
                   "dataset and checkpoints (default 0: its death ends the run)")
      ->check(CLI::NonNegativeNumber);
  launch_cmd
      ->add_option("--actor-restarts", launch.actor_restarts,
                   "Start each actor that dies again, up to this many times, as <id>.r<k>: the consumers stop waiting "
                   "for the dead one, whose unsent batches are lost (default 0: its death ends the run)")
      ->check(CLI::NonNegativeNumber);
  launch_cmd
      ->add_option("--learner-restarts", launch.learner_restarts,
                   "Start a learner that dies again, up to this many times; it goes on from the last finished "
                   "stage (progress.json and the checkpoints) and trains the stage it died in again from its start "
                   "(default 0: its death ends the run)")
      ->check(CLI::NonNegativeNumber);
  launch_cmd
      ->add_option("--restarts", launch.restarts,
                   "At least this many restarts for every role: --learner-restarts, --feasibility-restarts and "
                   "--actor-restarts each take the larger of theirs and this")
      ->check(CLI::NonNegativeNumber);
  launch_cmd
      ->add_option(
          "--set", launch.overrides,
          "Override a config value (repeatable): KEY=VALUE with dotted keys and list indices, e.g. --set ppo.learning_rate=1e-4 "
          "--set stages[1].steps=50000; checked like the file's keys and kept in the run's config.yaml")
      ->allow_extra_args(false);
  launch_cmd->add_option("--seed", launch_seed, "Override the config's seed");
  launch_cmd->add_option("--out", launch.out_dir, "Run directory (default runs/<env>/<method>-seed<N>-distributed)");
  launch_cmd->add_option("--profiles", launch.profiles, "Fast DDS XML profiles (default: this host only)")
      ->check(CLI::ExistingFile);
  launch_cmd
      ->add_option("--security", launch.security,
                   "DDS Security: a directory made by scripts/make-certs.sh; only participants with its CA's "
                   "certificates join, topics are encrypted, each role writes only its topics (docs/security.md)")
      ->check(CLI::ExistingDirectory);
  launch_cmd->add_flag("--quiet", launch.quiet, "No progress lines");
  launch_cmd->add_flag("--no-shared-memory", launch.no_shared_memory,
                       "Every process talks UDP over 127.0.0.1 only: the network path, measured on one host");
  addServeOptions(launch_cmd, launch.serve.port, launch.serve.bind, "while the run trains");

#endif

  cbtrl::apps::EvalCommandOptions eval;
  auto* eval_cmd = app.add_subcommand("eval", "Evaluate a run on the full task and write eval.json / eval.md");
  eval_cmd->add_option("run", eval.run_dir, "Run directory")->required()->check(CLI::ExistingDirectory);
  eval_cmd->add_option("--episodes", eval.episodes, "Episodes")->check(CLI::PositiveNumber);
  eval_cmd->add_option("--seed", eval.seed, "Seed of the evaluation episodes");
  eval_cmd->add_flag("--with-pc", eval.with_pc, "Apply the progress constraints (the run's estimators) at evaluation");
  eval_cmd->add_option("--setup", eval.setup,
                       "Another set-up of the environment to evaluate the full task in (results go to eval_<setup>.json)");

  cbtrl::apps::CheckEstimatorOptions check;
  auto* check_cmd =
      app.add_subcommand("check-estimator",
                         "Check a goal-reach-2d run's feasibility estimator against the task's true feasibility "
                         "(estimator_check.json / .md), or any run's masks against the violations in a dataset (--dataset)");
  check_cmd->add_option("run", check.run_dir, "Run directory")->required()->check(CLI::ExistingDirectory);
  check_cmd->add_option("--episodes", check.episodes, "Greedy evaluation episodes whose states are checked")
      ->check(CLI::PositiveNumber);
  check_cmd->add_option("--states", check.states, "Uniform states per region")->check(CLI::PositiveNumber);
  check_cmd->add_option("--seed", check.seed, "Seed of the episodes and the states");
  check_cmd->add_flag("--json", check.json, "Print JSON");
  check_cmd
      ->add_option("--dataset", check.dataset,
                   "Instead, for any environment: how far ahead the run's masks see the violations in this transition "
                   "log (mask_foresight.json / .md; default for other environments: RUN/feasibility/transitions.log)")
      ->check(CLI::ExistingFile);
  check_cmd
      ->add_option("--escapes", check.escapes_setup,
                   "Instead: run the controller of this flat set-up (masked as it trained) and test, for each failure, "
                   "whether short open-loop programs k steps before would have avoided it and whether the mask allowed "
                   "them (escapes_<set-up>.json / .md; --episodes, --seed)")
      ->excludes("--dataset");
  check_cmd->add_option("--horizon", check.horizon, "With --escapes: steps an escape must last")->check(CLI::PositiveNumber);

  std::string info_env;
  bool info_json = false;
  auto* info_cmd = app.add_subcommand("env-info", "Describe an environment");
  info_cmd->add_option("env", info_env, "Environment name")->required();
  info_cmd->add_flag("--json", info_json, "Print JSON");

  cbtrl::apps::RolloutOptions rollout;
  auto* rollout_cmd = app.add_subcommand("rollout", "Replay action indices from the start state and print CSV");
  rollout_cmd->add_option("--env", rollout.env, "Environment name")->required();
  rollout_cmd->add_option("--seed", rollout.seed, "Seed of the start state")->required();
  rollout_cmd->add_option("--actions", rollout.actions_path, "File of action indices, one a line")->required();
  rollout_cmd->add_option("--tree", rollout.tree, "Tree for the active column (default trees/<env>.xml)");
  rollout_cmd->add_option("--reward", rollout.reward, "Reward channel (default Goal)");

  cbtrl::apps::ViewOptions view;
  auto* view_cmd = app.add_subcommand("view", "Serve the live view of a run directory, running or finished, until Ctrl-C");
  view_cmd->add_option("run", view.run_dir, "Run directory")->required()->check(CLI::ExistingDirectory);
  addServeOptions(view_cmd, view.serve.port, view.serve.bind, "(default port 8765)");

  std::string summary_dir;
  auto* summary_cmd = app.add_subcommand("summarize", "Table of runs DIR/<method>/seed*/ (mean ± sd over seeds)");
  summary_cmd->add_option("dir", summary_dir, "Directory of runs")->required()->check(CLI::ExistingDirectory);
  std::string summary_figures;
  summary_cmd->add_option("--figures", summary_figures,
                          "Also write each stage's training curves per method (PNG) into this directory");

  CLI11_PARSE(app, argc, argv);

  if (cmd->parsed()) {
    if (cmd->count("--state")) analyze.state = state;
    return cbtrl::apps::runAnalyze(analyze, std::cout, std::cerr);
  }
  if (train_cmd->parsed()) {
    if (train_cmd->count("--seed")) train.seed = train_seed;
    return cbtrl::apps::runTrain(train, std::cout, std::cerr);
  }
#ifdef CBTRL_WITH_DISTRIBUTED
  if (launch_cmd->parsed()) {
    if (launch_cmd->count("--seed")) launch.seed = launch_seed;
    return cbtrl::apps::runLaunch(launch, argv[0], std::cout, std::cerr);
  }
#endif
  if (eval_cmd->parsed()) return cbtrl::apps::runEval(eval, std::cout, std::cerr);
  if (check_cmd->parsed()) return cbtrl::apps::runCheckEstimator(check, std::cout, std::cerr);
  if (info_cmd->parsed()) return cbtrl::apps::runEnvInfo(info_env, info_json, std::cout, std::cerr);
  if (view_cmd->parsed()) return cbtrl::apps::runView(view, std::cout, std::cerr);
  if (summary_cmd->parsed()) return cbtrl::apps::runSummarize(summary_dir, std::cout, std::cerr, summary_figures);
  if (rollout_cmd->parsed()) return cbtrl::apps::runRollout(rollout, std::cout, std::cerr);
  return 1;
}
}  // namespace

// An error no command caught (a refused allocation, say) is still a message and exit code 1, not std::terminate.
int main(int argc, char** argv) {
  try {
    cbtrl::training::registerEnvironments();
    return runCli(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "cbtrl: error: " << e.what() << std::endl;
    return 1;
  }
}
