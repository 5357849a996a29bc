#pragma once
// The environments a program can train on, by name, with what training does with
// each beyond the Environment interface: its figures and its own diagnostics.
// training/ knows no concrete environment; a program registers them before it
// builds a run (cbtrl::environments' registerEnvironments(), one line per
// environment: docs/architecture.md, "Adding an environment").

#include <cstdint>
#include <filesystem>
#include <functional>
#include <iosfwd>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cbtrl/envs/environment.h"

namespace cbtrl::training {

struct EvalResult;
struct RunContext;

/// What an evaluation figure is drawn for.
struct EvaluationFigure {
  std::filesystem::path path;                  ///< the PNG to write
  std::string setup;                           ///< the evaluation's start distribution ("task_eval", ...)
  std::vector<std::string> progression_names;  ///< the tree's nodes, 1-based in the recorded episodes
  std::string title;
};

/// A diagnostic's result: RUN/<stem>.json and .md.
struct DiagnosticReport {
  nlohmann::ordered_json json;
  std::string markdown;
};

struct EnvironmentEntry {
  std::string name;
  std::function<std::unique_ptr<envs::Environment>()> make;
  /// Optional: the recorded episodes of an evaluation drawn over the environment.
  std::function<void(const EvaluationFigure&, const EvalResult&)> evaluation_figure;
  /// Optional: more figures of a finished run into its plots/ (goal-reach-2d: the
  /// learned feasibility over the arena).
  std::function<void(const std::filesystem::path& plots, RunContext&, const std::string& title)> run_figures;
  /// Optional: the run's estimators against the environment's true feasibility
  /// (`cbtrl check-estimator RUN` without --dataset), over `episodes` episodes
  /// from `seed` and `states` uniform states a region.
  std::function<DiagnosticReport(RunContext&, int episodes, int states, std::uint64_t seed)> check_estimator;
  /// Optional, for the live view: a node's learned feasibility V = max_u Q over a
  /// columns x rows grid of the environment's layout ("values", row-major, with
  /// what to draw beside them), and its mask at one raw state ("actions", each with
  /// "q" and "allowed"; "allowed", "fallback"). A request they cannot answer (a state
  /// off the layout) throws std::invalid_argument naming what is wrong.
  std::function<nlohmann::ordered_json(RunContext&, int node, int columns, int rows)> feasibility_map;
  std::function<nlohmann::ordered_json(RunContext&, int node, std::span<const double> state)> feasibility_mask;
  /// Optional, for `cbtrl summarize DIR` over runs of the environment
  /// (DIR/<method>/seed*/, run_tables.h): its own Markdown table instead of the
  /// generic one (the warehouse: the paper's Table I).
  std::function<void(const std::filesystem::path& dir, std::ostream& out)> summary_table;
};

/// Adds an environment; a second one of the same name is refused (std::logic_error).
void registerEnvironment(EnvironmentEntry entry);
/// The registered environment of that name; std::invalid_argument naming the known ones.
const EnvironmentEntry& environment(const std::string& name);
/// The registered names, in the order of registration.
std::vector<std::string> environmentNames();

}  // namespace cbtrl::training
