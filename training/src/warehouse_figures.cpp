// The warehouse's top-down figure: the layout (walls, shelves, pick and delivery
// tables), the forklift's route, and the recorded evaluation episodes, the base's
// path coloured by the node that acted, with where the forklift was at the end.
#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <fstream>
#include <map>
#include <stdexcept>
#include <string>

#include "cbtrl/envs/warehouse.h"
#include "cbtrl/report/canvas.h"
#include "cbtrl/report/line_plot.h"
#include "cbtrl/training/figures.h"
#include "cbtrl/training/run_files.h"

namespace cbtrl::training {

namespace {
using report::Canvas;
using report::Color;
const Color kInk{40, 40, 40};

void drawLayout(Canvas& c, const report::Frame& f, const envs::WarehouseLayout& layout) {
  const auto box = [&](double cx, double cy, double sx, double sy, Color fill) {
    c.fillRect(static_cast<int>(f.px(cx - sx / 2)), static_cast<int>(f.py(cy + sy / 2)), static_cast<int>(f.px(cx + sx / 2)),
               static_cast<int>(f.py(cy - sy / 2)), fill);
  };
  for (const auto& s : layout.shelves) box(s.x, s.y, s.size_x, s.size_y, {170, 170, 170});
  const double t = envs::WarehouseLayout::kTableSize;
  for (const auto& p : layout.pick_tables) box(p.x, p.y, t, t, {150, 190, 235});
  for (const auto& d : layout.delivery_tables) box(d.x, d.y, t, t, {160, 220, 170});
  const auto& route = layout.forklift_route;
  for (std::size_t i = 0; i < route.size(); ++i) {
    const auto& a = route[i];
    const auto& b = route[(i + 1) % route.size()];
    c.line(f.px(a.x), f.py(a.y), f.px(b.x), f.py(b.y), {230, 170, 60}, 1);
  }
  c.rect(static_cast<int>(f.px(0)), static_cast<int>(f.py(envs::WarehouseLayout::kFloorY)),
         static_cast<int>(f.px(envs::WarehouseLayout::kFloorX)), static_cast<int>(f.py(0)), kInk);
}
}  // namespace

void writeWarehouseTrajectories(const std::filesystem::path& path, const EvalResult& result, bool evaluation_layout,
                                const std::vector<std::string>& node_names, const std::string& title) {
  constexpr int kColumns = 18;  // Warehouse::logState: base x, y, yaw, arm (3), grasp, item (3), forklift x, y, yaw, 5 conditions
  Canvas c(1040, 720);
  const report::Frame f{60, 50, 1000, 614, 0, envs::WarehouseLayout::kFloorX, 0, envs::WarehouseLayout::kFloorY};
  drawLayout(c, f, evaluation_layout ? envs::WarehouseLayout::evaluation() : envs::WarehouseLayout::training());
  report::drawAxes(c, f, "X (M)", "Y (M)");
  c.text(f.left, 16, title, kInk, 2);
  for (const auto& e : result.trajectories) {
    const auto& t = e.trajectory;  // kColumns state values and the acting node, per state
    const std::size_t stride = kColumns + 1;
    if (t.size() < stride) continue;
    for (std::size_t i = stride; i + stride <= t.size(); i += stride) {
      const int node = static_cast<int>(t[i - 1]);
      c.line(f.px(t[i - stride]), f.py(t[i - stride + 1]), f.px(t[i]), f.py(t[i + 1]), report::paletteColor(node), 2);
    }
    c.fillCircle(f.px(t[0]), f.py(t[1]), 3, kInk);
    const std::size_t last = t.size() - stride;
    const Color end = e.success ? Color{0, 150, 60} : e.failure ? Color{210, 30, 30} : Color{120, 120, 120};
    c.fillCircle(f.px(t[last]), f.py(t[last + 1]), 5, end);
    if (e.failure) {  // the forklift that stopped it
      c.circle(f.px(t[last + 10]), f.py(t[last + 11]), 6, {210, 30, 30});
    }
  }
  int y = f.bottom + 40;
  int x = f.left;
  for (std::size_t n = 0; n < node_names.size(); ++n) {
    c.fillRect(x, y, x + 14, y + 6, report::paletteColor(static_cast<int>(n) + 1));
    c.text(x + 20, y, node_names[n], kInk);
    x += 40 + report::Canvas::textWidth(node_names[n]);
  }
  y += 16;
  c.text(f.left, y, "DOT: START. END: GREEN SUCCESS, RED EMERGENCY STOP (RING: FORKLIFT), GREY TIMEOUT.", kInk);
  c.text(f.left, y + 12, "GREY: SHELVES; BLUE: PICK TABLES; GREEN: DELIVERY TABLES; ORANGE: FORKLIFT ROUTE.", kInk);
  c.writePng(path);
}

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
