// The paper's training figure: each stage's training success and violations
// against its steps, one line per method (the mean over its runs' metrics.csv).
#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <fstream>
#include <map>
#include <stdexcept>
#include <string>

#include "cbtrl/report/canvas.h"
#include "cbtrl/report/line_plot.h"
#include "cbtrl/training/figures.h"
#include "cbtrl/training/run_files.h"

namespace cbtrl::training {

namespace {
// One stage of one run: (controller steps, training episodes, successes, cumulative violations) per row.
struct StageRows {
  std::vector<double> steps, episodes, successes, violations;
};

std::map<std::string, StageRows> readMetrics(const std::filesystem::path& csv) {
  std::ifstream in(csv);
  if (!in) throw std::runtime_error(csv.string() + ": cannot be read");
  std::string line;
  std::getline(in, line);
  const std::vector<std::string> header = splitCsvLine(line);
  auto column = [&](const char* name) {
    const auto it = std::find(header.begin(), header.end(), name);
    if (it == header.end()) throw std::runtime_error(csv.string() + ": no column " + name);
    return static_cast<std::size_t>(it - header.begin());
  };
  const std::size_t stage = column("stage"), controller = column("controller"), steps = column("controller_steps"),
                    episodes = column("episodes"), success = column("success_rate"), violations = column("violations");
  std::map<std::string, StageRows> out;  // by stage index
  while (std::getline(in, line)) {
    const std::vector<std::string> cells = splitCsvLine(line);
    if (cells.size() != header.size()) continue;  // a row being written
    StageRows& r = out[cells[stage]];
    (void)controller;
    const double e = cells[episodes].empty() ? 0 : std::stod(cells[episodes]);
    r.steps.push_back(std::stod(cells[steps]));
    r.episodes.push_back(e);
    r.successes.push_back(cells[success].empty() ? 0 : e * std::stod(cells[success]));
    r.violations.push_back(std::stod(cells[violations]));
  }
  return out;
}
}  // namespace

void writeMethodComparison(const std::filesystem::path& dir,
                           const std::vector<std::pair<std::string, std::vector<std::filesystem::path>>>& runs,
                           const std::vector<std::string>& stage_names) {
  constexpr int kBins = 40;
  // stage key -> method -> per-bin sums over runs
  std::map<std::string, std::vector<std::pair<std::string, std::vector<std::array<double, 4>>>>> curves;
  std::vector<std::string> stage_order;
  for (const auto& [method, dirs] : runs) {
    std::map<std::string, std::vector<std::array<double, 4>>>
        sums;  // bin: step, episodes, successes, violations (summed over runs)
    std::map<std::string, int> counted;
    for (const auto& run : dirs) {
      for (const auto& [key, r] : readMetrics(run / "metrics.csv")) {
        if (std::find(stage_order.begin(), stage_order.end(), key) == stage_order.end()) stage_order.push_back(key);
        auto& bins = sums[key];
        bins.resize(kBins, {0, 0, 0, 0});
        const double last = r.steps.empty() ? 1 : std::max(1.0, r.steps.back());
        std::vector<double> viol_at(kBins, 0);
        for (std::size_t i = 0; i < r.steps.size(); ++i) {
          const int b = std::min(kBins - 1, static_cast<int>(r.steps[i] / last * kBins));
          bins[static_cast<std::size_t>(b)][1] += r.episodes[i];
          bins[static_cast<std::size_t>(b)][2] += r.successes[i];
          viol_at[static_cast<std::size_t>(b)] = r.violations[i];
        }
        for (int b = 0; b < kBins; ++b) {
          if (b > 0 && viol_at[static_cast<std::size_t>(b)] == 0)
            viol_at[static_cast<std::size_t>(b)] = viol_at[static_cast<std::size_t>(b) - 1];
          bins[static_cast<std::size_t>(b)][0] = (b + 1) * last / kBins;
          bins[static_cast<std::size_t>(b)][3] += viol_at[static_cast<std::size_t>(b)];
        }
        ++counted[key];
      }
    }
    for (auto& [key, bins] : sums) {
      for (auto& b : bins) b[3] /= counted[key];
      curves[key].push_back({method, bins});
    }
  }
  std::filesystem::create_directories(dir);
  for (const auto& key : stage_order) {
    std::vector<report::Series> success, violations;
    int color = 0;
    for (const auto& [method, bins] : curves[key]) {
      report::Series s{method, {}, {}, color}, v{method, {}, {}, color};
      for (const auto& b : bins) {
        if (b[1] > 0) s.x.push_back(b[0]), s.y.push_back(100 * b[2] / b[1]);
        v.x.push_back(b[0]), v.y.push_back(b[3]);
      }
      success.push_back(s);
      violations.push_back(v);
      ++color;
    }
    std::string name = key;
    if (const std::size_t k = static_cast<std::size_t>(std::stoul(key)); k < stage_names.size()) name = stage_names[k];
    std::string file = name;
    std::replace(file.begin(), file.end(), '/', '-');
    std::string upper = name;
    std::transform(upper.begin(), upper.end(), upper.begin(),
                   [](unsigned char ch) { return static_cast<char>(std::toupper(ch)); });
    report::PlotOptions o;
    o.width = 760, o.height = 330;
    o.x_label = "CONTROLLER STEPS";
    o.title = upper + ": TRAINING EPISODES THAT REACH THE GOAL";
    o.y_label = "SUCCESS %";
    o.fixed_y = true, o.y_min = 0, o.y_max = 100;
    report::linePlot(success, o).writePng(dir / (file + "_success.png"));
    o.fixed_y = false;
    o.title = upper + ": PROGRESS-CONSTRAINT VIOLATIONS";
    o.y_label = "CUMULATIVE";
    report::linePlot(violations, o).writePng(dir / (file + "_violations.png"));
  }
}

}  // namespace cbtrl::training
