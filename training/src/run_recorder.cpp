#include "cbtrl/training/run_recorder.h"

#include <algorithm>
#include <cmath>

#include "cbtrl/io/bounded_file.h"
#include "cbtrl/learner/algorithms.h"
#include "cbtrl/report/tensorboard.h"
#include "cbtrl/training/environments.h"

namespace cbtrl::training {

namespace {

// The run's own columns, then every algorithm's figures (empty in a row where
// the run's algorithm did not update, or is another one).
const std::vector<std::string> kOwnColumns = {"stage",          "controller",        "env_steps",      "controller_steps",
                                              "wall_seconds",   "episodes",          "episode_return", "success_rate",
                                              "violations",     "eval_success_rate", "policy_version", "estimator_version",
                                              "estimator_loss", "feasibility_gamma", "mask_fallbacks"};
std::vector<std::string> metricsColumns() {
  std::vector<std::string> c = kOwnColumns;
  for (const learner::MetricName& m : learner::algorithmMetrics()) c.push_back(m.column);
  return c;
}

// A resumed run's metrics.csv: the rows of its finished stages, written back
// without those of the stage its predecessor died in. Returns the kept rows.
std::vector<std::vector<std::string>> keepMetricsOfFinishedStages(const std::filesystem::path& path, std::size_t stages_done) {
  std::vector<std::vector<std::string>> kept;
  const std::vector<std::string> columns = metricsColumns();
  std::string text = std::filesystem::exists(path) ? io::readRegularFile(path, 1ull << 30, "a run's metrics") : "";
  std::string out;
  std::size_t line_no = 0;
  for (std::size_t at = 0; at < text.size();) {
    const std::size_t end = std::min(text.find('\n', at), text.size());
    const std::string_view line(text.data() + at, end - at);
    at = end + 1;
    ++line_no;
    std::vector<std::string> fields = splitCsvLine(line);
    if (line_no == 1) {
      if (fields != columns) throw std::runtime_error(path.string() + ":1: not the header of a run's metrics");
      continue;
    }
    if (fields.size() != columns.size()) continue;  // a row torn by the predecessor's death
    std::size_t stage = 0;
    try {
      stage = std::stoul(fields[0]);
    } catch (const std::exception&) {
      throw std::runtime_error(path.string() + ":" + std::to_string(line_no) + ": stage \"" + fields[0] + "\" is not a number");
    }
    if (stage >= stages_done) continue;
    out.append(line).append("\n");
    kept.push_back(std::move(fields));
  }
  std::string header;
  for (std::size_t i = 0; i < columns.size(); ++i) header += (i ? "," : "") + columns[i];
  writeFileAtomically(path, header + "\n" + out);
  return kept;
}

double numberOr(const std::string& field, double empty) { return field.empty() ? empty : std::stod(field); }

}  // namespace

RunRecorder::RunRecorder(const TrainConfig& config, std::filesystem::path run_dir, std::vector<std::string> observation_names,
                         const RunProgress* resume)
    : config_(config),
      run_dir_((std::filesystem::create_directories(run_dir), std::move(run_dir))),
      start_(std::chrono::steady_clock::now()),
      violations_(run_dir_ / "violations.csv", std::move(observation_names)),
      // A resumed run keeps the TensorBoard points of its finished stages only, as metrics.csv does.
      tensorboard_(std::make_unique<report::TensorBoardWriter>(
          run_dir_ / "tensorboard", resume ? std::optional<std::int64_t>(resume->env_steps) : std::nullopt)) {
  const std::filesystem::path metrics = run_dir_ / "metrics.csv";
  if (!resume) {
    metrics_.emplace(metrics, metricsColumns());
  } else {
    for (const auto& row : keepMetricsOfFinishedStages(metrics, resume->stages_done)) {
      const std::string name = stageName(config_, std::stoul(row[0]));
      if (curves_.empty() || curves_.back().controller != name) beginStage(name);
      try {
        curves_.back().points.push_back(
            {std::stol(row[3]), numberOr(row[6], std::nan("")), numberOr(row[9], -1), std::stol(row[8])});
      } catch (const std::exception&) {
        throw std::runtime_error(metrics.string() + ": a row of stage " + row[0] +
                                 " whose steps, return or violations are not numbers");
      }
    }
    metrics_.emplace(CsvWriter::appending(metrics, metricsColumns()));
    summary_.stages = resume->stages;
    earlier_seconds_ = resume->wall_seconds;
  }
  writeFileAtomically(run_dir_ / "config.yaml", toYaml(config_));
}

RunRecorder::~RunRecorder() = default;

double RunRecorder::elapsedSeconds() const {
  return earlier_seconds_ + std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

EpisodeTotals EpisodeTotals::of(const std::vector<actors::EpisodeRecord>& episodes) {
  EpisodeTotals t;
  for (const auto& e : episodes) {
    t.violations += e.violations;  // an episode cut at the end of a stage counts its violations, nothing else
    if (!e.complete) continue;
    ++t.episodes;
    t.successes += e.success;
    t.mask_fallbacks += e.mask_fallbacks;
    t.return_sum += e.episode_return;
  }
  return t;
}

void RunRecorder::beginStage(const std::string& name) { curves_.push_back({name, {}}); }

void RunRecorder::recordViolations(std::size_t stage, long env_steps, const std::vector<actors::EpisodeRecord>& episodes) {
  violations_.record(stage, stageName(config_, stage), env_steps, episodes);
}

void RunRecorder::record(const StepRecord& step) {
  const std::string& controller = config_.stages.at(step.stage).controller;
  const std::string name = stageName(config_, step.stage);
  if (curves_.empty() || curves_.back().controller != name) beginStage(name);
  const long n = step.episodes.episodes;
  const double ret = step.episodes.return_sum, successes = static_cast<double>(step.episodes.successes);
  const long fallbacks = step.episodes.mask_fallbacks;
  const double per = static_cast<double>(std::max(1L, n));
  const bool has_eval = step.eval_success >= 0;
  curves_.back().points.push_back({step.controller_steps, n ? ret / per : std::nan(""), step.eval_success, step.violations});
  std::vector<std::string> row = {std::to_string(step.stage),
                                  controller,
                                  std::to_string(step.env_steps),
                                  std::to_string(step.controller_steps),
                                  formatNumber(elapsedSeconds()),
                                  std::to_string(n),
                                  n ? formatNumber(ret / per) : "",
                                  n ? formatNumber(successes / per) : "",
                                  std::to_string(step.violations),
                                  has_eval ? formatNumber(step.eval_success) : "",
                                  std::to_string(step.policy_version),
                                  std::to_string(step.estimator_version),
                                  step.estimator ? formatNumber(step.estimator->loss) : "",
                                  step.estimator ? formatNumber(step.estimator->gamma) : "",
                                  std::to_string(fallbacks)};
  const std::vector<std::string> columns = metricsColumns();
  row.resize(columns.size());
  if (step.learner) {
    for (const auto& [metric, value] : step.learner->metrics) {
      const auto at = std::find(columns.begin() + static_cast<std::ptrdiff_t>(kOwnColumns.size()), columns.end(), metric);
      if (at == columns.end()) throw std::logic_error("a learner reported the metric '" + metric + "', which no algorithm lists");
      row[static_cast<std::size_t>(at - columns.begin())] = formatNumber(value);
    }
  }
  metrics_->row(row);
  // The same scalars for TensorBoard against the run's env steps, under the names
  // CleanRL and Stable-Baselines3 write (charts/episodic_return, losses/approx_kl,
  // losses/td_loss, ...), so that runs compare with theirs; the stages follow one
  // another on that axis, and charts/stage says which one a point is of.
  auto& tb = *tensorboard_;
  tb.scalar("charts/stage", step.env_steps, static_cast<double>(step.stage));
  if (n) {
    tb.scalar("charts/episodic_return", step.env_steps, ret / per);
    tb.scalar("charts/success_rate", step.env_steps, successes / per);
    tb.scalar("charts/mask_fallbacks_per_episode", step.env_steps, static_cast<double>(fallbacks) / per);
  }
  tb.scalar("violations/" + name, step.env_steps, static_cast<double>(step.violations));  // cumulative in the stage
  if (has_eval) tb.scalar("eval/success_rate", step.env_steps, step.eval_success);
  if (step.estimator) {
    tb.scalar("feasibility/estimator_loss", step.env_steps, step.estimator->loss);
    tb.scalar("feasibility/gamma", step.env_steps, step.estimator->gamma);
  }
  if (step.learner) {
    const std::vector<learner::MetricName> names = learner::algorithmMetrics();
    for (const auto& [metric, value] : step.learner->metrics) {
      for (const learner::MetricName& m : names) {
        if (m.column == metric) tb.scalar(m.tag, step.env_steps, value);
      }
    }
  }
}

void RunRecorder::endStage(const StageSummary& stage) {
  summary_.stages.push_back(stage);
  tensorboard_->flush();
}

RunProgress RunRecorder::progress(std::size_t stages_done, long env_steps, long batches_from_an_earlier_stage,
                                  std::map<std::string, std::uint64_t> batches_counted) const {
  RunProgress p;
  p.batches_counted = std::move(batches_counted);
  p.stages_done = stages_done;
  p.env_steps = env_steps;
  p.wall_seconds = elapsedSeconds();
  p.batches_from_an_earlier_stage = batches_from_an_earlier_stage;
  p.stages.assign(summary_.stages.begin(),
                  summary_.stages.begin() + static_cast<std::ptrdiff_t>(std::min(stages_done, summary_.stages.size())));
  return p;
}

void RunRecorder::raiseStageViolations(std::size_t stage, long violations) {
  long& count = summary_.stages.at(stage).violations;
  count = std::max(count, violations);
}

TrainSummary RunRecorder::finish(RunContext& run, long env_steps, const std::function<bool()>& stop) {
  // A controller trained again later: its earlier stages' set-ups once more, with the final policy.
  for (std::size_t i = 0; i < summary_.stages.size() && config_.setup_eval_episodes > 0; ++i) {
    const auto& stages = config_.stages;
    const bool trained_later = std::any_of(stages.begin() + static_cast<std::ptrdiff_t>(i) + 1, stages.end(),
                                           [&](const StageConfig& s) { return s.controller == stages[i].controller; });
    if (trained_later && !stages[i].under_tree) {
      EvalOptions eo = setupEvalOptions(config_, i);
      eo.stop = stop;
      summary_.stages[i].setup_success_at_end = evaluate(run, eo).success_rate;
    }
  }
  EvalOptions final_options = finalEvalOptions(config_);
  final_options.stop = stop;
  summary_.final_eval = evaluate(run, final_options);
  tensorboard_->scalar("final_eval/success_rate", env_steps, summary_.final_eval.success_rate);
  tensorboard_->scalar("final_eval/failure_rate", env_steps, summary_.final_eval.failure_rate);
  tensorboard_->flush();
  summary_.wall_seconds = elapsedSeconds();
  summary_.env_steps = env_steps;
  writeFileAtomically(run_dir_ / "train_summary.json", summary_.toJson(run.config).dump(2) + "\n");
  writeFileAtomically(run_dir_ / "eval.json", toJson(summary_.final_eval).dump(2) + "\n");
  writeFileAtomically(run_dir_ / "eval.md", toMarkdown(summary_.final_eval));
  writeFileAtomically(run_dir_ / "eval_episodes.csv", episodesCsv(summary_.final_eval));
  const std::string title = toString(config_.method) + " seed " + std::to_string(config_.seed);
  writeLearningCurves(run_dir_ / "plots", curves_, title);
  const EnvironmentEntry& env = environment(config_.env);
  if (env.evaluation_figure) {
    env.evaluation_figure({run_dir_ / "plots" / "trajectories.png", config_.eval_setup, run.analysis->progressionNames(),
                           title + ": EVALUATION EPISODES"},
                          summary_.final_eval);
  }
  if (env.run_figures) env.run_figures(run_dir_ / "plots", run, title);
  return summary_;
}

}  // namespace cbtrl::training
