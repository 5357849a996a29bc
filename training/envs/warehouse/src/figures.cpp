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
#include "cbtrl/training/evaluation.h"
#include "cbtrl/training/warehouse/figures.h"

namespace cbtrl::training::warehouse {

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

void writeTrajectories(const std::filesystem::path& path, const EvalResult& result, bool evaluation_layout,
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

}  // namespace cbtrl::training::warehouse
