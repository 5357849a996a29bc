#include "cbtrl/envs/warehouse_layout.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace cbtrl::envs {

namespace {
// Shelves 8 x 1 x 2 at y = 4.5, 9, 13.5 in the columns x in [5, 13] and [17, 25].
std::vector<FloorBox> shelfRows(double second_column_shift) {
  std::vector<FloorBox> s;
  for (const double y : {4.5, 9.0, 13.5}) {
    s.push_back({9.0, y, 8.0, 1.0, 2.0});
    s.push_back({21.0, y + second_column_shift, 8.0, 1.0, 2.0});
  }
  return s;
}

// Up and down the middle of the cross-aisle (x = 15, y 6.75 to 11.25), with legs
// into the two middle aisles of the first column: it crosses every straight path
// between the pick and the delivery area, and its 3.7 m reach covers the cross-aisle
// from y 1.8 to 16.2, leaving the outer edges of the bottom and top aisles as the
// ways round. (An earlier route also swept the bottom and top aisles: no way across
// was ever safe but by timing, and BTRL stopped in 88% of evaluation episodes
// against the paper's 19%; docs/warehouse.md.)
std::vector<Vec2> route() { return {{15, 6.75}, {9.5, 6.75}, {15, 6.75}, {15, 11.25}, {9.5, 11.25}, {15, 11.25}}; }
}  // namespace

WarehouseLayout WarehouseLayout::training(bool sides_swapped) {
  WarehouseLayout l;
  l.shelves = shelfRows(0.0);
  l.pick_tables = {Vec2{2, 3}, Vec2{2, 9}, Vec2{2, 15}};
  l.delivery_tables = {Vec2{28, 3}, Vec2{28, 9}, Vec2{28, 15}};
  if (sides_swapped) std::swap(l.pick_tables, l.delivery_tables);
  l.forklift_route = route();
  return l;
}

WarehouseLayout WarehouseLayout::evaluation() {
  WarehouseLayout l;
  l.shelves = shelfRows(2.0);
  l.pick_tables = {Vec2{28, 3}, Vec2{28, 9}, Vec2{28, 15}};
  l.delivery_tables = {Vec2{2, 3}, Vec2{2, 9}, Vec2{2, 15}};
  for (const Vec2 w : route()) l.forklift_route.push_back({w.x, kFloorY - w.y});
  return l;
}

double distanceToRectangle(Vec2 p, Vec2 c, double yaw, double half_x, double half_y) {
  const double dx = p.x - c.x, dy = p.y - c.y;
  const double lx = std::cos(yaw) * dx + std::sin(yaw) * dy, ly = -std::sin(yaw) * dx + std::cos(yaw) * dy;
  const double ox = std::max(0.0, std::abs(lx) - half_x), oy = std::max(0.0, std::abs(ly) - half_y);
  return std::hypot(ox, oy);
}

}  // namespace cbtrl::envs
