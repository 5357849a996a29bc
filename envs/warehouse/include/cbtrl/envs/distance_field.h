#pragma once
// Free-path distances over the warehouse's static layout: the length of the
// shortest path for the base's centre around walls, shelves and tables (inflated
// by the base's clearance) to a target region, on a grid of the floor (Dijkstra,
// 8-connected), read back with bilinear interpolation. Move's reward potential
// uses it instead of the straight line, which runs through shelves
// (docs/warehouse.md). Optionally a metre within the forklift route's reach costs
// more than one outside it, so that the potential leads round the forklift's
// zone along the walls (Move's reward term forklift_zone).

#include <vector>

#include "cbtrl/envs/warehouse_layout.h"

namespace cbtrl::envs {

class DistanceField {
 public:
  static constexpr double kCell = 0.1;        ///< grid spacing, m
  static constexpr double kClearance = 0.35;  ///< the base's centre keeps this far from static geometry, m
  static constexpr double kSeedRadius = 1.0;  ///< cells this near the target start from their straight-line distance
  /// The forklift's zone: points nearer its route than this. Safe's 3.7 m from
  /// the footprint, plus the footprint's half length (1.25) and a margin of 0.35.
  static constexpr double kForkliftZoneReach = 5.3;

  /// Distances to the region within `reach` of the axis-aligned footprint of
  /// `target` (a table: kTableSize square): 0 inside it. A metre of free floor in
  /// the forklift's zone counts 1 + zone_cost.
  DistanceField(const WarehouseLayout& layout, Vec2 target, double reach, double zone_cost = 0);

  /// The free-path distance from p (clamped to the floor). A point in the
  /// inflated obstacles (the base pressed against a shelf) has the distance of the
  /// free cells next to it plus the way out.
  double operator()(Vec2 p) const;
  /// Whether the grid cell at p is free of the inflated static geometry.
  bool free(Vec2 p) const;

 private:
  double at(int ix, int iy) const { return distance_[static_cast<std::size_t>(iy) * nx_ + static_cast<std::size_t>(ix)]; }
  int nx_ = 0, ny_ = 0;
  std::vector<double> distance_;
  std::vector<unsigned char> free_;
};

/// The fields of one layout's geometry for Move, for each of its six tables (the
/// pick tables, then the delivery tables): to the table itself (Move to item, reach
/// 0) and to its AtGoal region (Move to goal, reach kAtGoal). Built once per layout
/// and zone cost and shared (read-only) by every environment of the process; the
/// training layout's two table assignments share its geometry.
struct MoveFields {
  std::vector<Vec2> tables;
  std::vector<DistanceField> to_table, to_goal_region;
  /// The field to the table at `table` (one of the six).
  const DistanceField& towards(Vec2 table, bool goal_region) const;
  static const MoveFields& training(double zone_cost = 0);
  static const MoveFields& evaluation(double zone_cost = 0);
};

/// The distance from p to the layout's forklift route (a closed loop of its waypoints).
double distanceToRoute(const WarehouseLayout& layout, Vec2 p);
/// Whether p is in the forklift's zone: nearer than kForkliftZoneReach to the route.
bool inForkliftZone(const WarehouseLayout& layout, Vec2 p);

}  // namespace cbtrl::envs
