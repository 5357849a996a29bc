#pragma once
// Reads a run's metrics.csv for the checks of evaluation.keep_best.

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace cbtrl::testing {

struct BestEvaluation {
  double success = -1;         ///< the best periodic evaluation of the controller's stage
  long controller_steps = -1;  ///< when it was first made; -1 if the stage was never evaluated
};

inline BestEvaluation bestEvaluation(const std::string& metrics_csv, const std::string& controller) {
  std::ifstream in(metrics_csv);
  std::string line;
  std::getline(in, line);  // header: stage, controller, env_steps, controller_steps, ..., eval_success_rate (10th)
  BestEvaluation best;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream row(line);
    for (std::string c; std::getline(row, c, ',');) cells.push_back(c);
    if (cells.size() < 10 || cells[1] != controller || cells[9].empty()) continue;
    if (const double e = std::stod(cells[9]); e > best.success) best = {e, std::stol(cells[3])};
  }
  return best;
}

}  // namespace cbtrl::testing
