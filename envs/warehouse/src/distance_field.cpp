#include "cbtrl/envs/distance_field.h"

#include "cbtrl/envs/warehouse.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <queue>
#include <stdexcept>
#include <string>

namespace cbtrl::envs {

namespace {

using Entry = std::pair<double, std::size_t>;  // distance, cell
using MinHeap = std::priority_queue<Entry, std::vector<Entry>, std::greater<>>;

// The 8 neighbours of a cell and their step lengths in cells.
constexpr int kDx[8] = {1, -1, 0, 0, 1, 1, -1, -1};
constexpr int kDy[8] = {0, 0, 1, -1, 1, -1, 1, -1};
const double kStep[8] = {1, 1, 1, 1, std::sqrt(2.0), std::sqrt(2.0), std::sqrt(2.0), std::sqrt(2.0)};

}  // namespace

double distanceToRoute(const WarehouseLayout& layout, Vec2 p) {
  const auto& route = layout.forklift_route;
  double nearest = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < route.size(); ++i) {
    const Vec2 a = route[i], b = route[(i + 1) % route.size()];
    const double vx = b.x - a.x, vy = b.y - a.y, length2 = vx * vx + vy * vy;
    const double t = length2 > 0 ? std::clamp(((p.x - a.x) * vx + (p.y - a.y) * vy) / length2, 0.0, 1.0) : 0.0;
    nearest = std::min(nearest, std::hypot(p.x - a.x - t * vx, p.y - a.y - t * vy));
  }
  return nearest;
}

bool inForkliftZone(const WarehouseLayout& layout, Vec2 p) {
  return distanceToRoute(layout, p) < DistanceField::kForkliftZoneReach;
}

DistanceField::DistanceField(const WarehouseLayout& layout, Vec2 target, double reach, double zone_cost) {
  if (!std::isfinite(zone_cost) || zone_cost < 0) throw std::invalid_argument("DistanceField: zone_cost must be finite and >= 0");
  nx_ = static_cast<int>(std::lround(WarehouseLayout::kFloorX / kCell)) + 1;
  ny_ = static_cast<int>(std::lround(WarehouseLayout::kFloorY / kCell)) + 1;
  const std::size_t cells = static_cast<std::size_t>(nx_) * static_cast<std::size_t>(ny_);
  const double half_table = WarehouseLayout::kTableSize / 2;
  free_.assign(cells, 1);
  std::vector<double> weight(cells, 1.0);  // the cost of a metre at each cell
  distance_.assign(cells, std::numeric_limits<double>::infinity());
  std::vector<double> seed(cells, std::numeric_limits<double>::infinity());
  for (int iy = 0; iy < ny_; ++iy) {
    for (int ix = 0; ix < nx_; ++ix) {
      const Vec2 p{ix * kCell, iy * kCell};
      const std::size_t c = static_cast<std::size_t>(iy) * nx_ + ix;
      bool blocked = p.x < kClearance || p.y < kClearance || p.x > WarehouseLayout::kFloorX - kClearance ||
                     p.y > WarehouseLayout::kFloorY - kClearance;
      for (const auto& s : layout.shelves) {
        blocked = blocked || distanceToRectangle(p, {s.x, s.y}, 0, s.size_x / 2, s.size_y / 2) < kClearance;
      }
      for (const auto* tables : {&layout.pick_tables, &layout.delivery_tables}) {
        for (const Vec2 t : *tables) blocked = blocked || distanceToRectangle(p, t, 0, half_table, half_table) < kClearance;
      }
      free_[c] = blocked ? 0 : 1;
      if (zone_cost > 0 && inForkliftZone(layout, p)) weight[c] = 1 + zone_cost;
      // Near the target the straight line is the free path.
      const double d = distanceToRectangle(p, target, 0, half_table, half_table);
      if (d <= reach + kSeedRadius) seed[c] = std::max(0.0, d - reach);
    }
  }
  // Free cells: Dijkstra from the seeded ones, never cutting an obstacle's corner.
  MinHeap heap;
  for (std::size_t c = 0; c < cells; ++c) {
    if (free_[c] && std::isfinite(seed[c])) {
      distance_[c] = seed[c];
      heap.push({seed[c], c});
    }
  }
  auto relax = [&](bool over_free) {
    while (!heap.empty()) {
      const auto [d, c] = heap.top();
      heap.pop();
      if (d > distance_[c]) continue;
      const int ix = static_cast<int>(c % static_cast<std::size_t>(nx_)),
                iy = static_cast<int>(c / static_cast<std::size_t>(nx_));
      for (int k = 0; k < 8; ++k) {
        const int jx = ix + kDx[k], jy = iy + kDy[k];
        if (jx < 0 || jy < 0 || jx >= nx_ || jy >= ny_) continue;
        const std::size_t n = static_cast<std::size_t>(jy) * nx_ + jx;
        if ((free_[n] != 0) != over_free) continue;
        if (over_free && k >= 4) {  // a diagonal step needs both side cells free
          if (!free_[static_cast<std::size_t>(iy) * nx_ + jx] || !free_[static_cast<std::size_t>(jy) * nx_ + ix]) continue;
        }
        // An edge costs the mean of its two cells' weights; the way out of geometry is plain length.
        const double nd = d + kStep[k] * kCell * (over_free ? 0.5 * (weight[c] + weight[n]) : 1.0);
        if (nd < distance_[n]) {
          distance_[n] = nd;
          heap.push({nd, n});
        }
      }
    }
  };
  relax(true);
  // Blocked cells (the base pressed against geometry): the way out to the nearest
  // free cell plus its distance; next to the target, the straight line.
  for (std::size_t c = 0; c < cells; ++c) {
    if (free_[c]) {
      if (std::isfinite(distance_[c])) heap.push({distance_[c], c});
    } else if (std::isfinite(seed[c])) {
      distance_[c] = seed[c];
    }
  }
  relax(false);
}

bool DistanceField::free(Vec2 p) const {
  const int ix = std::clamp(static_cast<int>(std::lround(p.x / kCell)), 0, nx_ - 1);
  const int iy = std::clamp(static_cast<int>(std::lround(p.y / kCell)), 0, ny_ - 1);
  return free_[static_cast<std::size_t>(iy) * nx_ + ix] != 0;
}

double DistanceField::operator()(Vec2 p) const {
  const double fx = std::clamp(p.x / kCell, 0.0, nx_ - 1.0), fy = std::clamp(p.y / kCell, 0.0, ny_ - 1.0);
  const int ix = std::min(static_cast<int>(fx), nx_ - 2), iy = std::min(static_cast<int>(fy), ny_ - 2);
  const double tx = fx - ix, ty = fy - iy;
  return (1 - ty) * ((1 - tx) * at(ix, iy) + tx * at(ix + 1, iy)) + ty * ((1 - tx) * at(ix, iy + 1) + tx * at(ix + 1, iy + 1));
}

namespace {
MoveFields makeFields(const WarehouseLayout& layout, double zone_cost) {
  MoveFields f;
  for (const auto* tables : {&layout.pick_tables, &layout.delivery_tables}) {
    for (const Vec2 t : *tables) {
      f.tables.push_back(t);
      f.to_table.emplace_back(layout, t, 0.0, zone_cost);
      f.to_goal_region.emplace_back(layout, t, WarehouseConstants::kAtGoal, zone_cost);
    }
  }
  return f;
}

// One set of fields per layout and zone cost, made on first use (environments
// are made on several threads).
const MoveFields& cachedFields(bool evaluation, double zone_cost) {
  static std::mutex mutex;
  static std::map<std::pair<bool, double>, std::unique_ptr<const MoveFields>> made;
  std::lock_guard lock(mutex);
  auto& slot = made[{evaluation, zone_cost}];
  if (!slot) {
    slot = std::make_unique<const MoveFields>(
        makeFields(evaluation ? WarehouseLayout::evaluation() : WarehouseLayout::training(), zone_cost));
  }
  return *slot;
}
}  // namespace

const DistanceField& MoveFields::towards(Vec2 table, bool goal_region) const {
  for (std::size_t i = 0; i < tables.size(); ++i) {
    if (std::abs(tables[i].x - table.x) < 1e-9 && std::abs(tables[i].y - table.y) < 1e-9) {
      return goal_region ? to_goal_region[i] : to_table[i];
    }
  }
  throw std::invalid_argument("MoveFields: no table at (" + std::to_string(table.x) + ", " + std::to_string(table.y) + ")");
}

const MoveFields& MoveFields::training(double zone_cost) { return cachedFields(false, zone_cost); }

const MoveFields& MoveFields::evaluation(double zone_cost) { return cachedFields(true, zone_cost); }

}  // namespace cbtrl::envs
