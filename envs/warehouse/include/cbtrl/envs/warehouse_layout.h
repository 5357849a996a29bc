#pragma once
// The warehouse's fixed geometry (../shared/specs/warehouse.md): floor, walls,
// shelves, pick and delivery tables, and the forklift's route, for the training
// layout and for the evaluation layout that training never sees.

#include <array>
#include <vector>

namespace cbtrl::envs {

struct Vec2 {
  double x = 0, y = 0;
};

/// An axis-aligned static box on the floor: centre (x, y), full sizes, height.
struct FloorBox {
  double x = 0, y = 0, size_x = 0, size_y = 0, height = 0;
};

struct WarehouseLayout {
  static constexpr double kFloorX = 30, kFloorY = 18, kWallHeight = 2;
  static constexpr double kTableSize = 1.0, kTableHeight = 0.6;
  std::vector<FloorBox> shelves;
  std::array<Vec2, 3> pick_tables, delivery_tables;  ///< centres
  std::vector<Vec2> forklift_route;                  ///< a closed loop of waypoints

  /// The layout training uses. `sides_swapped`: the pick tables stand where the
  /// delivery tables do and the other way round; training draws it per episode, so
  /// that Move learns to follow where its target is, not which side it was on
  /// (docs/warehouse.md).
  static WarehouseLayout training(bool sides_swapped = false);
  /// Never used in training: the second shelf column shifted +2 in y, the
  /// forklift route mirrored in y, pick and delivery sides swapped.
  static WarehouseLayout evaluation();
};

/// Distance from a point to an oriented rectangle's footprint (0 inside).
double distanceToRectangle(Vec2 p, Vec2 centre, double yaw, double half_x, double half_y);

}  // namespace cbtrl::envs
