#pragma once
// The warehouse (../shared/specs/warehouse.md) on Bullet: a differential-drive
// mobile manipulator collects an item from a pick table and places it on a
// delivery table while a forklift drives through the aisles. 37 observations,
// 6250 = 5^5 * 2 actions (mixed radix), conditions Safe, ItemPlaced, HaveItem,
// AtGoal, NearItem. docs/warehouse.md documents every index, scale and choice.

#include <array>
#include <memory>
#include <random>

#include "cbtrl/envs/environment.h"
#include "cbtrl/envs/forklift.h"
#include "cbtrl/envs/warehouse_layout.h"

namespace cbtrl::envs {

struct MoveFields;

struct WarehouseConstants {
  static constexpr int kObservations = 37;
  static constexpr int kActions = 6250;
  static constexpr double kDt = 0.1;    ///< control step (10 Hz)
  static constexpr int kSubsteps = 12;  ///< physics at 120 Hz
  static constexpr double kBaseLength = 0.6, kBaseWidth = 0.5, kBaseHeight = 0.3, kBaseMass = 20, kTrack = 0.5;
  static constexpr double kWheelSpeedStep = 0.5;  ///< m/s per level
  static constexpr double kPivotHeight = 0.5;
  static constexpr double kYawMax = 3.141592653589793, kPitchMin = -1.0, kPitchMax = 1.0, kExtMin = 0.2, kExtMax = 1.0;
  static constexpr double kJointRateStep = 0.5, kExtRateStep = 0.25;  ///< rad/s, m/s per level
  static constexpr double kItemSize = 0.3, kItemMass = 1.0;
  static constexpr double kSuctionReach = 0.05;  ///< cup to the item's surface
  static constexpr double kSafeDistance = 3.7, kNearItem = 1.95, kAtGoal = 1.5, kPlacedTolerance = 0.15;
  /// Clearance beyond Safe's distance over which forklift_clearance's potential
  /// rises: the 4 s a robot at 1 m/s needs to get out of a 2 m/s forklift's way.
  static constexpr double kClearanceReach = 4.0;
  /// ItemPlaced's "rests": released at table height no faster than this, an item
  /// stops within about 6 cm (docs/warehouse.md), so the release itself places it.
  static constexpr double kPlacedSpeed = 0.5;
  /// How far a carried item may reach into a table, shelf or the floor before it stops the arm.
  static constexpr double kContactSlop = 0.002;
  static constexpr int kMoveSteps = 600, kGraspSteps = 200, kPlaceSteps = 200, kTaskSteps = 5000;

  /// The five joint/wheel levels in {-2..2} and suction of action a.
  struct Command {
    int left = 0, right = 0, pitch = 0, yaw = 0, extension = 0;
    bool suction = false;
  };
  static Command decode(int action);
  static int encode(const Command& command);
};

class Warehouse final : public Environment {
 public:
  enum Condition : int { kSafe = 0, kItemPlaced = 1, kHaveItem = 2, kAtGoal = 3, kNearItem = 4 };
  enum Reward : int { kMoveReward = 0, kGraspReward = 1, kPlaceReward = 2, kStandardReward = 3 };
  enum class Setup { Task, TaskEvaluation, MoveToItem, Grasp, MoveToGoal, Place };

  Warehouse();
  ~Warehouse() override;

  const EnvSpec& spec() const override { return spec_; }
  void setSetup(const std::string& setup) override;
  void reset(std::uint64_t seed, std::span<float> observation) override;
  StepResult step(int action, std::span<float> observation, std::span<float> rewards) override;
  bt::Valuation conditions() const override;
  void logState(std::span<double> values) const override;
  int elapsedSteps() const override { return steps_; }
  /// "static_hit" (Move's -0.1 on hitting static geometry), "forklift_hit" (its -0.4)
  /// or "drop" (Place's -0.25 for letting the item go away from the placing point);
  /// "forklift_zone" and "forklift_clearance" are shaping terms of Move's that are
  /// off (0) by default (docs/warehouse.md).
  void setRewardScale(const std::string& term, double scale) override;

  // The state, in the warehouse frame (for tests and plots).
  struct Pose {
    double x = 0, y = 0, yaw = 0;
  };
  Pose base() const;
  std::array<double, 3> armJoints() const { return {arm_yaw_, arm_pitch_, arm_ext_}; }  ///< yaw, pitch, extension
  /// How deep the carried item reaches into the floor, a table or a shelf (0: clear, or nothing carried).
  double carriedItemPenetration() const;
  std::array<double, 3> endEffector() const;
  std::array<double, 3> item() const;
  Pose forklift() const;
  bool attached() const { return attached_; }
  const WarehouseLayout& layout() const { return layout_; }
  Vec2 target() const;  ///< the centre of the target delivery table
  int maxSteps() const;
  /// Contacts during the last step (a hit, penalised in Move, is a contact that
  /// the step before did not have).
  bool hitForklift() const { return hit_forklift_; }
  bool hitStatic() const { return hit_static_; }

  /// Test hooks: move the base, set the arm, move the forklift far away or next to a point.
  void placeBase(double x, double y, double yaw);
  void setArm(double yaw, double pitch, double extension);
  void placeForklift(double x, double y, double yaw, bool frozen);
  void writeObservation(std::span<float> observation) const;

 private:
  struct World;
  /// Which region of its set-up an episode starts in (drawn once a reset).
  struct StartKind {
    bool at_pick = false;      ///< next to the item's table (Grasp, half of Move to goal)
    bool at_delivery = false;  ///< at the target table (Place)
    bool handed_over = false;  ///< where the node before hands over, at any heading
    bool at_edge = false;      ///< a hand-over within 0.15 of the region's edge
  };
  // A reset, in the order the seed's random draws are taken.
  void startEpisode();
  void buildStaticGeometry();
  /// The forklift, the base and the item on its table; returns the item's offset from the table's centre.
  Vec2 spawnBodies();
  StartKind drawStartKind();
  Pose drawStart(const StartKind& kind, Vec2 item_offset);
  bool clearForStart(double x, double y, double table_clearance) const;
  /// The arm's start pose, and the item held where the set-up begins with it.
  void poseArmAndItem(const StartKind& kind);

  /// What a step's rewards compare with: the state as the step began.
  struct StepStart {
    bt::Valuation before = 0;
    double move_before = 0, grasp_before = 0, place_before = 0;
    double clearance_before = 0;  ///< forkliftClearance() as the step began
    std::array<double, 3> ee_before{};
    double yaw_before = 0;
    bool was_attached = false;
  };
  // A step, in order.
  StepStart stepStart() const;
  void moveArm(const WarehouseConstants::Command& c);
  void simulate(const WarehouseConstants::Command& c);
  // `ee`: the cup after this step's motion, computed once.
  void recordCupMotion(const WarehouseConstants::Command& c, const StepStart& start, const std::array<double, 3>& ee);
  bool applySuction(bool suction, const std::array<double, 3>& ee);
  void writeRewards(const StepStart& start, const std::array<double, 3>& ee, bt::Valuation after, bool dropped,
                    std::span<float> rewards);
  StepResult episodeEnd(bt::Valuation after, bool dropped) const;
  /// Place's distance: the item to the placing point on the target table.
  double placeDistance() const;
  std::array<double, 3> endEffectorAt(const Pose& base, double yaw, double pitch, double ext) const;
  /// The carried item's centre with the arm at (yaw, pitch, ext).
  std::array<double, 3> carriedItemAt(const Pose& base, double yaw, double pitch, double ext) const;
  /// How deep an item centred at `centre`, turned by `yaw`, reaches into the floor,
  /// a table or a shelf (0: clear).
  double penetration(const std::array<double, 3>& centre, double yaw) const;
  /// Cuts this step's arm motion (from `from` to the joints now set) short where the
  /// carried item would go into static geometry.
  void stopArmAtContact(const std::array<double, 3>& from);
  /// Move's distance to its target: the item's table, or AtGoal's region when `holding`.
  double moveDistance(bool holding) const;
  bool itemPlaced() const;

  EnvSpec spec_;
  Setup setup_ = Setup::Task;
  WarehouseLayout layout_;
  std::unique_ptr<World> world_;
  std::unique_ptr<Forklift> forklift_;
  std::mt19937_64 rng_;
  int target_table_ = 0, pick_table_ = 0;
  double arm_yaw_ = 0, arm_pitch_ = 0, arm_ext_ = 0.2;
  bool attached_ = false, suction_ = false, forklift_frozen_ = false;
  std::array<double, 3> carry_offset_{};  // item centre - end effector, in the arm's yaw frame
  std::array<double, 3> ee_velocity_{}, ee_angular_{};
  bool hit_forklift_ = false, hit_static_ = false, arrived_ = false;
  bool touched_forklift_ = false, touched_static_ = false;                 // contact at the previous step
  double static_hit_scale_ = 1, forklift_hit_scale_ = 1, drop_scale_ = 1;  // setRewardScale
  /// forklift_zone: the extra cost of a metre in the forklift's zone in Move's
  /// distance (distance_field.h); 0, the default, is the plain free path.
  double forklift_zone_cost_ = 0;
  const MoveFields* move_fields_ = nullptr;  ///< this episode's layout's, at forklift_zone_cost_ (set by reset)
  /// forklift_clearance: the scale of Move's potential on the base's clearance from
  /// the forklift (forkliftClearance); 0, the default, is the paper's reward.
  double forklift_clearance_scale_ = 0;
  /// The base's distance from the forklift's footprint beyond Safe's 3.7, capped
  /// at kClearanceReach and divided by it: 0 at the emergency stop, 1 far away.
  double forkliftClearance() const;
  int steps_ = 0;
};

}  // namespace cbtrl::envs
