#include "cbtrl/training/figures.h"

#include <algorithm>
#include <cmath>

#include "cbtrl/report/canvas.h"
#include "cbtrl/report/line_plot.h"

namespace cbtrl::training {

using report::Canvas;
using report::Color;

namespace {
const report::Color kInk{40, 40, 40};
}  // namespace

void writeLearningCurves(const std::filesystem::path& dir, const std::vector<StageCurve>& stages, const std::string& title) {
  std::vector<report::Series> ret, success, violations;
  int color = 0;
  for (const auto& s : stages) {
    report::Series r{s.controller, {}, {}, color}, e{s.controller, {}, {}, color}, v{s.controller, {}, {}, color};
    for (const auto& p : s.points) {
      if (std::isfinite(p.episode_return))
        r.x.push_back(static_cast<double>(p.controller_steps)), r.y.push_back(p.episode_return);
      if (p.eval_success >= 0) e.x.push_back(static_cast<double>(p.controller_steps)), e.y.push_back(100 * p.eval_success);
      v.x.push_back(static_cast<double>(p.controller_steps)), v.y.push_back(static_cast<double>(p.violations));
    }
    ret.push_back(r);
    if (!e.x.empty()) success.push_back(e);
    violations.push_back(v);
    ++color;
  }
  const int w = 760, h = 330;
  report::PlotOptions o;
  o.width = w;
  o.height = h;
  o.x_label = "CONTROLLER STEPS";
  o.title = title + ": TRAINING EPISODE RETURN";
  o.y_label = "RETURN";
  report::linePlot(ret, o).writePng(dir / "return.png");
  o.title = title + ": EVALUATION SUCCESS (FULL TASK)";
  o.y_label = "SUCCESS %";
  o.fixed_y = true, o.y_min = 0, o.y_max = 100;
  report::linePlot(success, o).writePng(dir / "success.png");
  o.fixed_y = false;
  o.title = title + ": PROGRESS-CONSTRAINT VIOLATIONS";
  o.y_label = "CUMULATIVE";
  report::linePlot(violations, o).writePng(dir / "violations.png");
}

}  // namespace cbtrl::training
