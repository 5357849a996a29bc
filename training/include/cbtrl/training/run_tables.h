#pragma once
// Reading a directory of runs, DIR/<method>/seed*/ (what `cbtrl summarize` and an
// environment's table of them read): the methods, each one's runs in seed order,
// their JSON files, and means ± sd over seeds.

#include <filesystem>
#include <initializer_list>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace cbtrl::training {

/// One figure over seeds.
struct SeedStat {
  std::vector<double> values;
  void add(double x) { values.push_back(x); }
  /// "mean ± sd" of the values times `scale` (the sample sd; 0 for one value),
  /// with one decimal, or none for precision 0; "-" without values.
  std::string str(double scale = 1, int precision = 3) const;
};

/// A run's JSON file, keys in their order (train_summary.json lists its stages
/// in training order); std::runtime_error naming the file if missing or malformed.
nlohmann::ordered_json readRunJson(const std::filesystem::path& path);

/// A comma-separated table a run wrote (eval_episodes.csv): its header's column
/// names and its rows of cells, every row as wide as the header.
struct CsvTable {
  std::vector<std::string> columns;
  std::vector<std::vector<std::string>> rows;
  /// The index of a column; std::runtime_error naming the file and column if absent.
  std::size_t column(const std::string& name) const;
  /// Row `row`'s cell in `column` as a number; std::runtime_error naming the file,
  /// line and column if it is not one.
  double number(std::size_t row, std::size_t column) const;
  std::string path;
};
/// Reads one (a regular file of at most 256 MB); std::runtime_error naming the file
/// and line of a row whose width differs from the header's.
CsvTable readRunCsv(const std::filesystem::path& path);

/// DIR/<method>/*/ that hold `file`, seed2 before seed10.
std::vector<std::filesystem::path> runsOf(const std::filesystem::path& method_dir, const char* file);

/// The method directories of DIR: the known ones in `known` order, then any other
/// directory holding runs (a variant such as cbtrl_ppo), by name.
std::vector<std::string> methodsIn(const std::filesystem::path& dir, std::initializer_list<const char*> known);

/// The `env:` of the first resolved config.yaml among DIR/<method>/*/, or empty.
std::string runsEnvironment(const std::filesystem::path& dir);

}  // namespace cbtrl::training
