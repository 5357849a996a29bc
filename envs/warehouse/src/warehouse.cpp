#include "cbtrl/envs/warehouse.h"

#include "cbtrl/bt/name_list.h"
#include "cbtrl/envs/distance_field.h"

#include <btBulletDynamicsCommon.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace cbtrl::envs {

using C = WarehouseConstants;

namespace {

constexpr double kPi = 3.141592653589793;
// Collision groups: the item never collides with the robot (the arm is not a
// physical body either; docs/warehouse.md).
constexpr int kGroupGround = 1, kGroupStatic = 2, kGroupBase = 4, kGroupItem = 8, kGroupForklift = 16;

using V3 = std::array<double, 3>;
V3 sub(const V3& a, const V3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
double norm(const V3& a) { return std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]); }
// A world vector in the base's frame (the base only yaws: it is planar).
V3 toBody(const V3& v, double yaw) {
  return {std::cos(yaw) * v[0] + std::sin(yaw) * v[1], -std::sin(yaw) * v[0] + std::cos(yaw) * v[1], v[2]};
}
double wrap(double a) {
  while (a > kPi) a -= 2 * kPi;
  while (a < -kPi) a += 2 * kPi;
  return a;
}
int level(int index) { return index - 2; }

}  // namespace

C::Command WarehouseConstants::decode(int a) {
  if (a < 0 || a >= kActions) throw std::out_of_range("warehouse: action " + std::to_string(a) + " outside [0, 6250)");
  Command c;
  c.left = level(a % 5);
  c.right = level(a / 5 % 5);
  c.pitch = level(a / 25 % 5);
  c.yaw = level(a / 125 % 5);
  c.extension = level(a / 625 % 5);
  c.suction = a / 3125 == 1;
  return c;
}

int WarehouseConstants::encode(const Command& c) {
  for (const int l : {c.left, c.right, c.pitch, c.yaw, c.extension}) {
    if (l < -2 || l > 2) throw std::out_of_range("warehouse: command level " + std::to_string(l) + " outside [-2, 2]");
  }
  return (c.left + 2) + 5 * (c.right + 2) + 25 * (c.pitch + 2) + 125 * (c.yaw + 2) + 625 * (c.extension + 2) +
         3125 * (c.suction ? 1 : 0);
}

// One episode's Bullet world, built anew at each reset so that a seed gives the
// same episode whatever ran before (no solver or broadphase state carries over).
// Bullet's default pools (4096 manifolds and collision algorithms) are zeroed at
// every world's construction, which made a reset cost as much as 20 steps; this
// world has a few dozen bodies and contacts (Bullet allocates beyond a pool if it
// must).
namespace {
btDefaultCollisionConstructionInfo smallPools() {
  btDefaultCollisionConstructionInfo info;
  info.m_defaultMaxPersistentManifoldPoolSize = 64;
  info.m_defaultMaxCollisionAlgorithmPoolSize = 64;
  return info;
}
}  // namespace

struct Warehouse::World {
  btDefaultCollisionConfiguration config{smallPools()};
  btCollisionDispatcher dispatcher{&config};
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  btDiscreteDynamicsWorld world{&dispatcher, &broadphase, &solver, &config};
  std::vector<std::unique_ptr<btCollisionShape>> shapes;
  std::vector<std::unique_ptr<btMotionState>> states;
  std::vector<std::unique_ptr<btRigidBody>> bodies;
  btRigidBody* base = nullptr;
  btRigidBody* item = nullptr;
  btRigidBody* forklift = nullptr;
  btVector3 item_inertia;

  World() { world.setGravity(btVector3(0, 0, -9.81f)); }
  ~World() {
    for (auto& b : bodies) world.removeRigidBody(b.get());
  }

  btRigidBody* add(std::unique_ptr<btCollisionShape> shape, double mass, const btTransform& pose, int group, int mask,
                   int flags = 0) {
    btVector3 inertia(0, 0, 0);
    if (mass > 0) shape->calculateLocalInertia(static_cast<btScalar>(mass), inertia);
    states.push_back(std::make_unique<btDefaultMotionState>(pose));
    btRigidBody::btRigidBodyConstructionInfo info(static_cast<btScalar>(mass), states.back().get(), shape.get(), inertia);
    bodies.push_back(std::make_unique<btRigidBody>(info));
    btRigidBody* body = bodies.back().get();
    body->setFlags(body->getFlags() | flags);
    world.addRigidBody(body, group, mask);
    shapes.push_back(std::move(shape));
    return body;
  }
  btRigidBody* addBox(double cx, double cy, double cz, double sx, double sy, double sz, double mass, int group, int mask) {
    btTransform t;
    t.setIdentity();
    t.setOrigin(btVector3(static_cast<btScalar>(cx), static_cast<btScalar>(cy), static_cast<btScalar>(cz)));
    return add(std::make_unique<btBoxShape>(
                   btVector3(static_cast<btScalar>(sx / 2), static_cast<btScalar>(sy / 2), static_cast<btScalar>(sz / 2))),
               mass, t, group, mask);
  }
  bool isStatic(const btCollisionObject* o) const { return o->isStaticObject() && o != forklift && o != item; }

  // Attached, the item is a kinematic body carried at the cup; released, dynamic again.
  void setItemCarried(bool carried) {
    world.removeRigidBody(item);
    if (carried) {
      item->setMassProps(0, btVector3(0, 0, 0));
      item->setCollisionFlags(item->getCollisionFlags() | btCollisionObject::CF_KINEMATIC_OBJECT);
      item->setActivationState(DISABLE_DEACTIVATION);
    } else {
      item->setCollisionFlags(item->getCollisionFlags() & ~btCollisionObject::CF_KINEMATIC_OBJECT);
      item->setMassProps(static_cast<btScalar>(C::kItemMass), item_inertia);
      item->setActivationState(ACTIVE_TAG);
    }
    world.addRigidBody(item, kGroupItem, kGroupGround | kGroupStatic | kGroupForklift);
  }
};

Warehouse::Warehouse() : layout_(WarehouseLayout::training()) {
  spec_.name = "warehouse";
  spec_.observation_names = {"grasp"};
  const char* vectors[12] = {
      "ee_pos",       "ee_vel",          "ee_angvel",         "item_minus_base", "item_minus_ee", "base_minus_forklift",
      "forklift_vel", "forklift_angvel", "target_minus_base", "target_minus_ee", "base_pos",      "base_euler"};
  for (const char* v : vectors) {
    for (const char* axis : {"x", "y", "z"}) spec_.observation_names.push_back(std::string(v) + "_" + axis);
  }
  // Already scaled to about unit size in the environment (the spec's divisors, clipped to length 1).
  spec_.observation_offset.assign(C::kObservations, 0.0f);
  spec_.observation_scale.assign(C::kObservations, 1.0f);
  // The networks' view: the spec's divisor of 37 leaves the forklift and target
  // vectors within +-0.8, where the 3.7 m that decide Safe are 0.1; magnified 4x
  // they span +-3. The base position (/18, in [0, 1.7]) is centred.
  for (const int first : {16, 25}) {
    for (int k = 0; k < 3; ++k) spec_.observation_scale[static_cast<std::size_t>(first) + static_cast<std::size_t>(k)] = 0.25f;
  }
  // Target - end effector decides a placement within 0.15 m, 0.016 at the scale
  // above: in units of 0.37 m instead, clipped at +-3 (1.1 m; the target - base
  // vector still says where it is from afar).
  spec_.observation_clip.assign(C::kObservations, 0.0f);
  for (int k = 28; k < 31; ++k) {
    spec_.observation_scale[static_cast<std::size_t>(k)] = 0.01f;
    spec_.observation_clip[static_cast<std::size_t>(k)] = 3.0f;
  }
  for (int k = 31; k < 33; ++k) {
    spec_.observation_offset[static_cast<std::size_t>(k)] = 0.8f;
    spec_.observation_scale[static_cast<std::size_t>(k)] = 0.5f;
  }
  spec_.actions = C::kActions;
  spec_.action_factors = {5, 5, 5, 5, 5, 2};
  spec_.action_decoding =
      "a = l + 5 r + 25 p + 125 y + 625 e + 3125 s: left wheel, right wheel, arm pitch, arm yaw, arm extension as level "
      "indices 0..4 = {-2..2} (wheels x 0.5 m/s, pitch/yaw x 0.5 rad/s, extension x 0.25 m/s), s = suction off/on";
  spec_.conditions = {"Safe", "ItemPlaced", "HaveItem", "AtGoal", "NearItem"};
  spec_.reward_channels = {"Move", "Grasp", "Place", "Standard"};
  spec_.setups = {"task", "task_eval", "MoveToItem", "Grasp", "MoveToGoal", "Place"};
  spec_.reward_terms = {"static_hit", "forklift_hit", "drop", "forklift_zone", "forklift_clearance"};
  spec_.max_episode_steps = C::kTaskSteps;
  spec_.state_columns = {"base_x", "base_y", "base_yaw", "arm_yaw",    "arm_pitch",  "arm_ext",     "grasp",
                         "item_x", "item_y", "item_z",   "forklift_x", "forklift_y", "forklift_yaw"};
  for (const auto& c : spec_.conditions) spec_.state_columns.push_back(c);
}

Warehouse::~Warehouse() = default;

void Warehouse::setSetup(const std::string& setup) {
  static const std::pair<const char*, Setup> names[] = {
      {"task", Setup::Task},   {"task_eval", Setup::TaskEvaluation}, {"MoveToItem", Setup::MoveToItem},
      {"Grasp", Setup::Grasp}, {"MoveToGoal", Setup::MoveToGoal},    {"Place", Setup::Place}};
  for (const auto& [name, s] : names) {
    if (setup == name) {
      setup_ = s;
      return;
    }
  }
  throw std::invalid_argument("warehouse: unknown set-up '" + setup +
                              "' (task, task_eval, MoveToItem, Grasp, MoveToGoal, Place)");
}

void Warehouse::setRewardScale(const std::string& term, double scale) {
  if (!std::isfinite(scale) || scale < 0) {
    throw std::invalid_argument("warehouse: reward term '" + term + "' scale must be finite and >= 0");
  }
  if (term == "static_hit")
    static_hit_scale_ = scale;
  else if (term == "forklift_hit")
    forklift_hit_scale_ = scale;
  else if (term == "drop")
    drop_scale_ = scale;
  else if (term == "forklift_zone")
    forklift_zone_cost_ = scale;
  else if (term == "forklift_clearance")
    forklift_clearance_scale_ = scale;
  else
    throw std::invalid_argument("warehouse: unknown reward term '" + term + "' (" + bt::nameList(spec_.reward_terms) + ")");
}

int Warehouse::maxSteps() const {
  switch (setup_) {
    case Setup::MoveToItem:
    case Setup::MoveToGoal:
      return C::kMoveSteps;
    case Setup::Grasp:
      return C::kGraspSteps;
    case Setup::Place:
      return C::kPlaceSteps;
    default:
      return C::kTaskSteps;
  }
}

Warehouse::Pose Warehouse::base() const {
  const btTransform& t = world_->base->getWorldTransform();
  btScalar yaw, pitch, roll;
  t.getBasis().getEulerZYX(yaw, pitch, roll);
  return {t.getOrigin().x(), t.getOrigin().y(), yaw};
}

std::array<double, 3> Warehouse::item() const {
  const btVector3& p = world_->item->getWorldTransform().getOrigin();
  return {p.x(), p.y(), p.z()};
}

Warehouse::Pose Warehouse::forklift() const { return {forklift_->position().x, forklift_->position().y, forklift_->yaw()}; }

Vec2 Warehouse::target() const { return layout_.delivery_tables[static_cast<std::size_t>(target_table_)]; }

std::array<double, 3> Warehouse::endEffectorAt(const Pose& b, double yaw, double pitch, double ext) const {
  const double yw = b.yaw + yaw;
  return {b.x + ext * std::cos(pitch) * std::cos(yw), b.y + ext * std::cos(pitch) * std::sin(yw),
          C::kPivotHeight + ext * std::sin(pitch)};
}

std::array<double, 3> Warehouse::endEffector() const { return endEffectorAt(base(), arm_yaw_, arm_pitch_, arm_ext_); }

std::array<double, 3> Warehouse::carriedItemAt(const Pose& b, double yaw, double pitch, double ext) const {
  const V3 ee = endEffectorAt(b, yaw, pitch, ext);
  const double yw = b.yaw + yaw;
  return {ee[0] + std::cos(yw) * carry_offset_[0] - std::sin(yw) * carry_offset_[1],
          ee[1] + std::sin(yw) * carry_offset_[0] + std::cos(yw) * carry_offset_[1], ee[2] + carry_offset_[2]};
}

double Warehouse::penetration(const std::array<double, 3>& c, double yaw) const {
  // The item's footprint turned by `yaw`, bounded by its axis-aligned square.
  const double half = C::kItemSize / 2, h = half * (std::abs(std::cos(yaw)) + std::abs(std::sin(yaw)));
  double deepest = std::max(0.0, half - c[2]);  // the floor
  auto box = [&](double x, double y, double size_x, double size_y, double height) {
    const double ox = std::min(c[0] + h, x + size_x / 2) - std::max(c[0] - h, x - size_x / 2);
    const double oy = std::min(c[1] + h, y + size_y / 2) - std::max(c[1] - h, y - size_y / 2);
    const double oz = std::min(c[2] + half, height) - std::max(c[2] - half, 0.0);
    if (ox > 0 && oy > 0 && oz > 0) deepest = std::max(deepest, std::min({ox, oy, oz}));
  };
  for (const auto& s : layout_.shelves) box(s.x, s.y, s.size_x, s.size_y, s.height);
  const double T = WarehouseLayout::kTableSize;
  for (const auto* tables : {&layout_.pick_tables, &layout_.delivery_tables}) {
    for (const auto& t : *tables) box(t.x, t.y, T, T, WarehouseLayout::kTableHeight);
  }
  return deepest;
}

double Warehouse::carriedItemPenetration() const {
  return attached_ ? penetration(carriedItemAt(base(), arm_yaw_, arm_pitch_, arm_ext_), base().yaw + arm_yaw_) : 0.0;
}

void Warehouse::stopArmAtContact(const std::array<double, 3>& from) {
  // The carried item is kinematic and Bullet lets it pass through static bodies, so
  // the arm stops where the item meets them: as far along this step's motion as
  // keeps it out (or no deeper than it already was), found by bisection.
  const Pose b = base();
  const std::array<double, 3> to = {arm_yaw_, arm_pitch_, arm_ext_};
  auto depthAt = [&](double t) {
    const double yaw = from[0] + t * (to[0] - from[0]), pitch = from[1] + t * (to[1] - from[1]),
                 ext = from[2] + t * (to[2] - from[2]);
    return penetration(carriedItemAt(b, yaw, pitch, ext), b.yaw + yaw);
  };
  const double allowed = std::max(depthAt(0), C::kContactSlop);
  if (depthAt(1) <= allowed) return;
  double lo = 0, hi = 1;
  for (int k = 0; k < 10; ++k) {
    const double mid = (lo + hi) / 2;
    (depthAt(mid) <= allowed ? lo : hi) = mid;
  }
  setArm(from[0] + lo * (to[0] - from[0]), from[1] + lo * (to[1] - from[1]), from[2] + lo * (to[2] - from[2]));
}

void Warehouse::reset(std::uint64_t seed, std::span<float> observation) {
  rng_.seed(seed);
  // Training draws which side the pick tables are on; the evaluation layout is fixed.
  layout_ = setup_ == Setup::TaskEvaluation ? WarehouseLayout::evaluation() : WarehouseLayout::training((rng_() & 1U) != 0);
  move_fields_ =
      setup_ == Setup::TaskEvaluation ? &MoveFields::evaluation(forklift_zone_cost_) : &MoveFields::training(forklift_zone_cost_);
  startEpisode();
  writeObservation(observation);
}

void Warehouse::startEpisode() {
  world_ = std::make_unique<World>();
  buildStaticGeometry();
  const Vec2 item_offset = spawnBodies();
  const StartKind kind = drawStartKind();
  const Pose start = drawStart(kind, item_offset);
  placeBase(start.x, start.y, start.yaw);
  poseArmAndItem(kind);
  ee_velocity_ = ee_angular_ = {0, 0, 0};
  hit_forklift_ = hit_static_ = arrived_ = touched_forklift_ = touched_static_ = false;
  steps_ = 0;
}

void Warehouse::buildStaticGeometry() {
  World& w = *world_;
  const double X = WarehouseLayout::kFloorX, Y = WarehouseLayout::kFloorY, H = WarehouseLayout::kWallHeight;
  const int static_mask = kGroupBase | kGroupItem;
  btTransform ground_pose;
  ground_pose.setIdentity();
  w.add(std::make_unique<btStaticPlaneShape>(btVector3(0, 0, 1), 0), 0, ground_pose, kGroupGround, kGroupItem);
  w.addBox(X / 2, -0.5, H / 2, X + 2, 1, H, 0, kGroupStatic, static_mask);
  w.addBox(X / 2, Y + 0.5, H / 2, X + 2, 1, H, 0, kGroupStatic, static_mask);
  w.addBox(-0.5, Y / 2, H / 2, 1, Y, H, 0, kGroupStatic, static_mask);
  w.addBox(X + 0.5, Y / 2, H / 2, 1, Y, H, 0, kGroupStatic, static_mask);
  for (const auto& s : layout_.shelves)
    w.addBox(s.x, s.y, s.height / 2, s.size_x, s.size_y, s.height, 0, kGroupStatic, static_mask);
  const double T = WarehouseLayout::kTableSize, TH = WarehouseLayout::kTableHeight;
  for (const auto& t : layout_.pick_tables) w.addBox(t.x, t.y, TH / 2, T, T, TH, 0, kGroupStatic, static_mask);
  for (const auto& t : layout_.delivery_tables) w.addBox(t.x, t.y, TH / 2, T, T, TH, 0, kGroupStatic, static_mask);
}

Vec2 Warehouse::spawnBodies() {
  World& w = *world_;
  const double TH = WarehouseLayout::kTableHeight;
  std::uniform_real_distribution<double> unit(0, 1);
  pick_table_ = static_cast<int>(rng_() % 3);
  target_table_ = static_cast<int>(rng_() % 3);
  forklift_ = std::make_unique<Forklift>(layout_.forklift_route, rng_);
  forklift_frozen_ = false;

  // The base: dynamic, planar (no gravity, moves in x, y and turns about z); its
  // wheel velocities are commanded every physics step.
  w.base = w.addBox(0, 0, C::kBaseHeight / 2 + 0.01, C::kBaseLength, C::kBaseWidth, C::kBaseHeight, C::kBaseMass, kGroupBase,
                    kGroupStatic | kGroupForklift);
  w.base->setFlags(w.base->getFlags() | BT_DISABLE_WORLD_GRAVITY);
  w.base->setGravity(btVector3(0, 0, 0));
  w.base->setLinearFactor(btVector3(1, 1, 0));
  w.base->setAngularFactor(btVector3(0, 0, 1));
  w.base->setActivationState(DISABLE_DEACTIVATION);
  w.base->setFriction(0);

  w.forklift = w.addBox(forklift_->position().x, forklift_->position().y, Forklift::kHeight / 2, Forklift::kLength,
                        Forklift::kWidth, Forklift::kHeight, 0, kGroupForklift, kGroupBase | kGroupItem);
  w.forklift->setCollisionFlags(w.forklift->getCollisionFlags() | btCollisionObject::CF_KINEMATIC_OBJECT);
  w.forklift->setActivationState(DISABLE_DEACTIVATION);

  const Vec2 pick = layout_.pick_tables[static_cast<std::size_t>(pick_table_)];
  const double ox = (unit(rng_) * 2 - 1) * 0.3, oy = (unit(rng_) * 2 - 1) * 0.3;
  w.item = w.addBox(pick.x + ox, pick.y + oy, TH + C::kItemSize / 2 + 0.001, C::kItemSize, C::kItemSize, C::kItemSize,
                    C::kItemMass, kGroupItem, kGroupGround | kGroupStatic | kGroupForklift);
  w.item->getCollisionShape()->calculateLocalInertia(static_cast<btScalar>(C::kItemMass), w.item_inertia);

  return {ox, oy};
}

// Where the base may start: clear of the walls, shelves and tables, and of the forklift.
bool Warehouse::clearForStart(double x, double y, double table_clearance) const {
  const double X = WarehouseLayout::kFloorX, Y = WarehouseLayout::kFloorY, T = WarehouseLayout::kTableSize;
  const Vec2 p{x, y};
  if (x < 0.6 || x > X - 0.6 || y < 0.6 || y > Y - 0.6) return false;
  for (const auto& s : layout_.shelves) {
    if (distanceToRectangle(p, {s.x, s.y}, 0, s.size_x / 2, s.size_y / 2) < 0.5) return false;
  }
  for (const auto* tables : {&layout_.pick_tables, &layout_.delivery_tables}) {
    for (const auto& t : *tables) {
      if (distanceToRectangle(p, t, 0, T / 2, T / 2) < table_clearance) return false;
    }
  }
  return forklift_->distanceTo(p) > C::kSafeDistance + 0.5;
}

Warehouse::StartKind Warehouse::drawStartKind() {
  std::uniform_real_distribution<double> unit(0, 1);
  // Half the MoveToGoal starts are where Grasp hands over under the tree: next to
  // the item's table, as a Grasp start. From the free floor alone, Move never
  // learned to leave a pick table in line with a shelf row: under the tree (CBTRL
  // seed 1, training layout) it pressed against the shelf's end for the rest of
  // the episode.
  const bool from_grasp = setup_ == Setup::MoveToGoal && unit(rng_) < 0.5;
  StartKind k;
  k.at_pick = setup_ == Setup::Grasp || from_grasp;
  k.at_delivery = setup_ == Setup::Place;
  // Half the Grasp and Place starts are where Move hands over under the tree:
  // anywhere the item is within reach (NearItem) or the base within AtGoal's
  // region, at any heading, so the controller learns to close in as well as to finish.
  k.handed_over = (setup_ == Setup::Grasp || k.at_delivery) && unit(rng_) < 0.5;
  // Move hands over the step its goal's condition turns true, within a step's
  // travel of the region's edge: half of the handed-over starts are there. For
  // Place, the base within 0.15 of AtGoal's edge; for Grasp, the cup within 0.15
  // of NearItem's. Grasp's starts once kept 0.05 inside it, and under the tree
  // (CBTRL seed 1) its mask was empty at 90.9% of its steps, the cup 1.75-1.95
  // from an item behind the base: Move and Grasp took turns at the edge until the
  // episode timed out (docs/results/warehouse).
  k.at_edge = k.handed_over && unit(rng_) < 0.5;
  return k;
}

Warehouse::Pose Warehouse::drawStart(const StartKind& kind, Vec2 item_offset) {
  const double X = WarehouseLayout::kFloorX, Y = WarehouseLayout::kFloorY, T = WarehouseLayout::kTableSize;
  std::uniform_real_distribution<double> unit(0, 1);
  const bool at_pick = kind.at_pick, at_delivery = kind.at_delivery, handed_over = kind.handed_over, at_edge = kind.at_edge;
  const Vec2 pick = layout_.pick_tables[static_cast<std::size_t>(pick_table_)];
  const double ox = item_offset.x, oy = item_offset.y;
  // Inside a region whose condition holds within `edge`: in the band 0.01-0.15
  // inside it for an edge start, else at least 0.05 inside.
  auto insideForStart = [at_edge](double distance, double edge) {
    return at_edge ? distance >= edge - 0.15 && distance <= edge - 0.01 : distance <= edge - 0.05;
  };
  Pose start;
  for (int attempt = 0;; ++attempt) {
    if (attempt == 10000) throw std::logic_error("warehouse: no free start position");
    if (handed_over) {
      const Vec2 table = at_pick ? pick : target();
      const Vec2 aim = at_pick ? Vec2{pick.x + ox, pick.y + oy} : table;
      const double angle = (unit(rng_) * 2 - 1) * kPi;
      const double r = at_pick ? 0.8 + 1.4 * unit(rng_) : T / 2 + 0.35 + C::kAtGoal * unit(rng_);
      start.x = aim.x + r * std::cos(angle);
      start.y = aim.y + r * std::sin(angle);
      // At any heading: under the tree (CBTRL seed 1) Move backed into AtGoal's
      // region with the table behind the base at 12,728 of 12,730 hand-overs to
      // Place, and reached the item with it behind or beside the base at 74% of those
      // to Grasp; from starts facing the table, both estimators allowed no action
      // there (docs/results/warehouse).
      start.yaw = wrap(std::atan2(aim.y - start.y, aim.x - start.x) + (unit(rng_) * 2 - 1) * kPi);
      const double to_table = at_pick ? 0.0 : distanceToRectangle({start.x, start.y}, table, 0, T / 2, T / 2);
      const bool in_region = at_pick || insideForStart(to_table, C::kAtGoal);
      if (!in_region || !clearForStart(start.x, start.y, 0.45)) continue;
      if (!at_pick) break;
      // NearItem depends on where the (random) arm puts the cup: draw it here,
      // anywhere in the joints' ranges, as Move may leave it (under the tree it
      // reached its goals with the arm turned backwards or at full pitch).
      placeBase(start.x, start.y, start.yaw);
      setArm((unit(rng_) * 2 - 1) * C::kYawMax, C::kPitchMin + (C::kPitchMax - C::kPitchMin) * unit(rng_),
             C::kExtMin + (C::kExtMax - C::kExtMin) * unit(rng_));
      if (insideForStart(norm(sub(item(), endEffector())), C::kNearItem)) break;
      continue;
    } else if (at_pick || at_delivery) {
      // Against the side of the table nearest to the item (Grasp) or the aisle side
      // (Place), facing it, close enough for the arm (at most 1.0 long, 0.5 up) to
      // reach the item or the placing point.
      const Vec2 table = at_pick ? pick : target();
      const Vec2 aim = at_pick ? Vec2{pick.x + ox, pick.y + oy} : table;
      Vec2 normal{table.x < X / 2 ? 1.0 : -1.0, 0.0};
      if (at_pick) {
        const double offsets[4] = {ox, -ox, oy, -oy};  // towards +x, -x, +y, -y
        const Vec2 normals[4] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
        normal = normals[std::max_element(offsets, offsets + 4) - offsets];
      }
      // Turned by `turn` from facing the table, the base reaches out along the
      // normal by its half-length cos + half-width sin: the gap keeps that clear of
      // the table (a start touching it was pushed and turned by the solver). Place
      // needs the cup 0.42 above the pivot over the table's centre: a horizontal
      // reach of at most 0.907.
      const double turn = (unit(rng_) * 2 - 1) * (at_pick ? 0.3 : 0.2);
      const double extent = C::kBaseLength / 2 * std::cos(turn) + C::kBaseWidth / 2 * std::abs(std::sin(turn));
      const double gap = T / 2 + extent + 0.01 + (at_pick ? 0.07 : 0.02) * unit(rng_);
      const double along = (unit(rng_) * 2 - 1) * (at_pick ? 0.15 : 0.1);
      start.x = (normal.x != 0 ? table.x + normal.x * gap : aim.x + along);
      start.y = (normal.y != 0 ? table.y + normal.y * gap : aim.y + along);
      start.yaw = wrap(std::atan2(-normal.y, -normal.x) + turn);
    } else {
      start.x = unit(rng_) * X;
      start.y = unit(rng_) * Y;
      start.yaw = (unit(rng_) * 2 - 1) * kPi;
    }
    // Next to a table the base's centre is 0.33-0.43 from it; elsewhere keep 0.45.
    if (clearForStart(start.x, start.y, at_pick || at_delivery ? 0.3 : 0.45)) break;
  }
  return start;
}

void Warehouse::poseArmAndItem(const StartKind& kind) {
  World& w = *world_;
  std::uniform_real_distribution<double> unit(0, 1);
  const bool at_pick = kind.at_pick, handed_over = kind.handed_over;
  if (!(at_pick && handed_over)) {  // a handed-over Grasp start drew its arm above
    arm_yaw_ = 0;
    arm_pitch_ = 0;
    arm_ext_ = C::kExtMin;
    if (at_pick) setArm((unit(rng_) * 2 - 1) * 0.5, unit(rng_) * 0.5, 0.3 + 0.5 * unit(rng_));
  }
  attached_ = suction_ = false;
  if (setup_ == Setup::MoveToGoal || setup_ == Setup::Place) {
    // The item is held below the cup, its bottom 1 cm above the tables' height, so
    // that it starts clear of the table it is to be set down on (the arm stops
    // where a carried item meets a table: stopArmAtContact).
    setArm(0, 0.8, 0.6);
    attached_ = suction_ = true;
    carry_offset_ = {0, 0, -(C::kItemSize / 2 + 0.02)};
    // Place's handed-over half holds the arm as Move may leave it: anywhere in its
    // ranges with the item clear of tables, shelves and the floor. Under the tree,
    // Move reached the goal with the arm turned backwards (yaw near +-pi), at full
    // pitch or with the item below the tables' height, and a Place trained only from
    // the pose above placed 82.5% alone and never under the tree (CBTRL seed 1).
    // Move to goal starts with the arm above the tables: drawn anywhere in half its
    // starts too, its stage learned four times slower (BTRL seed 1, 10^7 steps:
    // 12% against 48% training success at 4.6M; docs/results/warehouse).
    const bool arm_anywhere = setup_ == Setup::Place && handed_over;
    // And the item held where Grasp attached it: the cup on its top, its near side
    // or a lateral side (in the arm's frame), up to the suction's reach off the
    // surface. Under the tree (CBTRL seed 1) the item hung beside the cup.
    if (arm_anywhere) {
      const double half = C::kItemSize / 2, gap = C::kSuctionReach * unit(rng_);
      const int face = static_cast<int>(rng_() % 4);
      const double u = (unit(rng_) * 2 - 1) * (half - 0.02), v = (unit(rng_) * 2 - 1) * (half - 0.02), out = half + gap;
      const V3 cup = face == 0   ? V3{u, v, out}
                     : face == 1 ? V3{-out, u, v}
                                 : V3{u, face == 2 ? out : -out, v};  // from the item's centre
      carry_offset_ = {-cup[0], -cup[1], -cup[2]};
    }
    for (int attempt = 0; arm_anywhere && attempt < 1000; ++attempt) {
      const double yaw = (unit(rng_) * 2 - 1) * C::kYawMax, pitch = C::kPitchMin + (C::kPitchMax - C::kPitchMin) * unit(rng_);
      const double ext = C::kExtMin + (C::kExtMax - C::kExtMin) * unit(rng_);
      if (penetration(carriedItemAt(base(), yaw, pitch, ext), base().yaw + yaw) > 0) continue;
      setArm(yaw, pitch, ext);
      break;
    }
    w.setItemCarried(true);
    const V3 ee = endEffector();
    btTransform t;
    t.setIdentity();
    t.setOrigin(
        btVector3(static_cast<btScalar>(ee[0]), static_cast<btScalar>(ee[1]), static_cast<btScalar>(ee[2] + carry_offset_[2])));
    w.item->setWorldTransform(t);
    w.item->getMotionState()->setWorldTransform(t);
  }
}

void Warehouse::placeBase(double x, double y, double yaw) {
  btTransform t;
  t.setIdentity();
  t.setOrigin(btVector3(static_cast<btScalar>(x), static_cast<btScalar>(y), static_cast<btScalar>(C::kBaseHeight / 2 + 0.01)));
  t.setRotation(btQuaternion(btVector3(0, 0, 1), static_cast<btScalar>(yaw)));
  world_->base->setWorldTransform(t);
  world_->base->getMotionState()->setWorldTransform(t);
  world_->base->setLinearVelocity(btVector3(0, 0, 0));
  world_->base->setAngularVelocity(btVector3(0, 0, 0));
}

void Warehouse::setArm(double yaw, double pitch, double extension) {
  arm_yaw_ = std::clamp(yaw, -C::kYawMax, C::kYawMax);
  arm_pitch_ = std::clamp(pitch, C::kPitchMin, C::kPitchMax);
  arm_ext_ = std::clamp(extension, C::kExtMin, C::kExtMax);
}

void Warehouse::placeForklift(double x, double y, double yaw, bool frozen) {
  forklift_->teleport({x, y}, yaw);
  forklift_frozen_ = frozen;
  btTransform t;
  t.setIdentity();
  t.setOrigin(btVector3(static_cast<btScalar>(x), static_cast<btScalar>(y), static_cast<btScalar>(Forklift::kHeight / 2)));
  t.setRotation(btQuaternion(btVector3(0, 0, 1), static_cast<btScalar>(yaw)));
  world_->forklift->setWorldTransform(t);
  world_->forklift->getMotionState()->setWorldTransform(t);
}

double Warehouse::moveDistance(bool holding) const {
  // Move's target: the item's table (no item held), else the AtGoal region, by the
  // free path around the static layout (distance_field.h).
  const Pose b = base();
  if (!move_fields_) throw std::logic_error("warehouse: Move's distance before the first reset");
  const MoveFields& f = *move_fields_;
  const auto& field =
      holding ? f.towards(target(), true) : f.towards(layout_.pick_tables[static_cast<std::size_t>(pick_table_)], false);
  return field({b.x, b.y});
}

bool Warehouse::itemPlaced() const {
  if (attached_) return false;
  const V3 i = item();
  const Vec2 t = target();
  const btVector3 v = world_->item->getLinearVelocity();
  return std::hypot(i[0] - t.x, i[1] - t.y) <= C::kPlacedTolerance &&
         std::abs(i[2] - (WarehouseLayout::kTableHeight + C::kItemSize / 2)) <= 0.05 && v.length() < C::kPlacedSpeed;
}

bt::Valuation Warehouse::conditions() const {
  const Pose b = base();
  const double T = WarehouseLayout::kTableSize;
  bt::Valuation v = 0;
  auto set = [&](int bit, bool value) {
    if (value) v |= bt::Valuation{1} << bit;
  };
  set(kSafe, forklift_->distanceTo({b.x, b.y}) > C::kSafeDistance);
  set(kItemPlaced, itemPlaced());
  set(kHaveItem, attached_);
  set(kAtGoal, distanceToRectangle({b.x, b.y}, target(), 0, T / 2, T / 2) <= C::kAtGoal);
  set(kNearItem, norm(sub(item(), endEffector())) <= C::kNearItem);
  return v;
}

StepResult Warehouse::step(int action, std::span<float> observation, std::span<float> rewards) {
  if (rewards.size() != spec_.reward_channels.size()) throw std::invalid_argument("warehouse: rewards span has the wrong size");
  const C::Command c = C::decode(action);
  const StepStart start = stepStart();
  moveArm(c);
  simulate(c);
  const V3 ee = endEffector();  // the cup after the motion; suction does not move it
  recordCupMotion(c, start, ee);
  const bool dropped = applySuction(c.suction, ee);
  suction_ = c.suction;
  ++steps_;
  const bt::Valuation after = conditions();
  writeRewards(start, ee, after, dropped, rewards);
  const StepResult r = episodeEnd(after, dropped);
  writeObservation(observation);
  return r;
}

Warehouse::StepStart Warehouse::stepStart() const {
  StepStart s;
  s.before = conditions();
  s.move_before = moveDistance(attached_);
  s.clearance_before = forkliftClearance();
  s.ee_before = endEffector();
  s.grasp_before = norm(sub(item(), s.ee_before));
  s.place_before = placeDistance();
  s.yaw_before = base().yaw;
  s.was_attached = attached_;
  return s;
}

double Warehouse::forkliftClearance() const {
  const Pose b = base();
  const double beyond = forklift_->distanceTo({b.x, b.y}) - C::kSafeDistance;
  return std::clamp(beyond / C::kClearanceReach, 0.0, 1.0);
}

double Warehouse::placeDistance() const {
  const Vec2 t = target();
  const V3 i = item();
  return norm(sub(i, {t.x, t.y, WarehouseLayout::kTableHeight + C::kItemSize / 2}));
}

void Warehouse::moveArm(const C::Command& c) {
  // The arm is kinematic: joint velocities integrate over the control step.
  const double yaw_rate = c.yaw * C::kJointRateStep, pitch_rate = c.pitch * C::kJointRateStep;
  const std::array<double, 3> arm_before = {arm_yaw_, arm_pitch_, arm_ext_};
  setArm(arm_yaw_ + yaw_rate * C::kDt, arm_pitch_ + pitch_rate * C::kDt, arm_ext_ + c.extension * C::kExtRateStep * C::kDt);
  if (attached_) stopArmAtContact(arm_before);
}

// The wheels' command and the forklift over the physics sub-steps; the base's contacts.
void Warehouse::simulate(const C::Command& c) {
  World& w = *world_;
  const double v = (c.left + c.right) * C::kWheelSpeedStep / 2, omega = (c.right - c.left) * C::kWheelSpeedStep / C::kTrack;

  hit_forklift_ = hit_static_ = false;
  const double h = C::kDt / C::kSubsteps;
  for (int k = 0; k < C::kSubsteps; ++k) {
    if (!forklift_frozen_) forklift_->advance(h, rng_);
    btTransform ft;
    ft.setIdentity();
    ft.setOrigin(btVector3(static_cast<btScalar>(forklift_->position().x), static_cast<btScalar>(forklift_->position().y),
                           static_cast<btScalar>(Forklift::kHeight / 2)));
    ft.setRotation(btQuaternion(btVector3(0, 0, 1), static_cast<btScalar>(forklift_->yaw())));
    w.forklift->getMotionState()->setWorldTransform(ft);
    const double yaw = base().yaw;
    w.base->setLinearVelocity(btVector3(static_cast<btScalar>(v * std::cos(yaw)), static_cast<btScalar>(v * std::sin(yaw)), 0));
    w.base->setAngularVelocity(btVector3(0, 0, static_cast<btScalar>(omega)));
    if (attached_) {
      const V3 ee = endEffector();
      const double yw = base().yaw + arm_yaw_;
      const V3 off = {std::cos(yw) * carry_offset_[0] - std::sin(yw) * carry_offset_[1],
                      std::sin(yw) * carry_offset_[0] + std::cos(yw) * carry_offset_[1], carry_offset_[2]};
      btTransform it;
      it.setIdentity();
      it.setOrigin(btVector3(static_cast<btScalar>(ee[0] + off[0]), static_cast<btScalar>(ee[1] + off[1]),
                             static_cast<btScalar>(ee[2] + off[2])));
      it.setRotation(btQuaternion(btVector3(0, 0, 1), static_cast<btScalar>(yw)));
      w.item->getMotionState()->setWorldTransform(it);
    }
    w.world.stepSimulation(static_cast<btScalar>(h), 0);
    for (int m = 0; m < w.dispatcher.getNumManifolds(); ++m) {
      const btPersistentManifold* manifold = w.dispatcher.getManifoldByIndexInternal(m);
      bool touching = false;
      for (int p = 0; p < manifold->getNumContacts(); ++p) touching |= manifold->getContactPoint(p).getDistance() < 0.001f;
      if (!touching) continue;
      const btCollisionObject* a = manifold->getBody0();
      const btCollisionObject* b = manifold->getBody1();
      if (a != w.base && b != w.base) continue;
      const btCollisionObject* other = a == w.base ? b : a;
      if (other == w.forklift)
        hit_forklift_ = true;
      else if (w.isStatic(other))
        hit_static_ = true;
    }
  }
}

void Warehouse::recordCupMotion(const C::Command& c, const StepStart& start, const V3& ee) {
  // The cup's velocity over this step: a released item leaves with it.
  ee_velocity_ = {(ee[0] - start.ee_before[0]) / C::kDt, (ee[1] - start.ee_before[1]) / C::kDt,
                  (ee[2] - start.ee_before[2]) / C::kDt};
  const double yw = base().yaw + arm_yaw_;
  const double yaw_rate = c.yaw * C::kJointRateStep, pitch_rate = c.pitch * C::kJointRateStep;
  const double base_rate = wrap(base().yaw - start.yaw_before) / C::kDt;
  ee_angular_ = {pitch_rate * std::sin(yw), -pitch_rate * std::cos(yw), base_rate + yaw_rate};
}

// Suction: on attaches an item within reach of the cup, off releases it. Returns
// whether a release dropped the item away from the placing point.
bool Warehouse::applySuction(bool suction, const V3& ee) {
  World& w = *world_;
  if (suction && !attached_) {
    const V3 i = item();
    const btTransform& it = w.item->getWorldTransform();
    const btVector3 local =
        it.invXform(btVector3(static_cast<btScalar>(ee[0]), static_cast<btScalar>(ee[1]), static_cast<btScalar>(ee[2])));
    const double half = C::kItemSize / 2;
    const double dx = std::max(0.0, std::abs(local.x()) - half), dy = std::max(0.0, std::abs(local.y()) - half),
                 dz = std::max(0.0, std::abs(local.z()) - half);
    if (std::sqrt(dx * dx + dy * dy + dz * dz) <= C::kSuctionReach) {
      attached_ = true;
      const double yw = base().yaw + arm_yaw_;
      const V3 d = sub(i, ee);
      carry_offset_ = {std::cos(yw) * d[0] + std::sin(yw) * d[1], -std::sin(yw) * d[0] + std::cos(yw) * d[1], d[2]};
      w.setItemCarried(true);
    }
  } else if (!suction && attached_) {
    attached_ = false;
    w.setItemCarried(false);
    w.item->setLinearVelocity(btVector3(static_cast<btScalar>(ee_velocity_[0]), static_cast<btScalar>(ee_velocity_[1]),
                                        static_cast<btScalar>(ee_velocity_[2])));
    const V3 i = item();
    const Vec2 t = target();
    return std::hypot(i[0] - t.x, i[1] - t.y) > C::kPlacedTolerance;
  }
  return false;
}

void Warehouse::writeRewards(const StepStart& start, const V3& ee, bt::Valuation after, bool dropped, std::span<float> rewards) {
  const bool safe = after >> kSafe & 1, placed = after >> kItemPlaced & 1;
  // Rewards: potentials of the paper's distances, clamped to [-1, 1] a step.
  auto clamp1 = [](double r) { return static_cast<float>(std::clamp(r, -1.0, 1.0)); };
  // Move's target is the one it had when the step began (a grasp or a drop in the
  // step changes it, and the jump is no progress).
  const double move_after = moveDistance(start.was_attached);
  double move = 0.5 * (start.move_before - move_after) / 40.0 - 0.01 / C::kMoveSteps;
  // Arriving: within 0.3 of the target; for Move to item also the step where the
  // item comes within reach (NearItem), since the tree hands over to Grasp there,
  // before the base is ever within 0.3 of the table. Once per target; never in a
  // step that grasps or drops the item.
  if (start.was_attached != attached_) arrived_ = false;
  const bool near_item = after >> kNearItem & 1;
  const bool reached = move_after <= 0.3 || (!start.was_attached && near_item && !(start.before >> kNearItem & 1));
  if (!arrived_ && start.was_attached == attached_ && reached) {
    arrived_ = true;
    move += 0.5;
  }
  // A potential on the clearance from the forklift (forklift_clearance): the stop's
  // cost spread over the approach, where the robot can still get out of the way.
  move += 0.5 * forklift_clearance_scale_ * (forkliftClearance() - start.clearance_before);
  // A hit is the step a contact begins: resting or sliding against geometry is
  // not hit again at every step (docs/warehouse.md).
  if (hit_forklift_ && !touched_forklift_) move -= 0.4 * forklift_hit_scale_;
  if (hit_static_ && !touched_static_) move -= 0.1 * static_hit_scale_;
  touched_forklift_ = hit_forklift_;
  touched_static_ = hit_static_;
  double grasp = 0.75 * (start.grasp_before - norm(sub(item(), ee))) / 2.5;
  if (attached_ && !start.was_attached) grasp += 0.25;
  double place = 0.75 * (start.place_before - placeDistance()) / 1.5;
  if (placed && !(start.before >> kItemPlaced & 1)) place += 0.25;
  if (dropped) place -= 0.25 * drop_scale_;
  rewards[kMoveReward] = clamp1(move);
  rewards[kGraspReward] = clamp1(grasp);
  rewards[kPlaceReward] = clamp1(place);
  // Standard RL without a tree: the reward of the phase the tree would run, plus completion.
  const bool have = start.before >> kHaveItem & 1, at_goal = start.before >> kAtGoal & 1, near = start.before >> kNearItem & 1;
  double standard = have && at_goal ? place : have ? move : near ? grasp : move;
  const bool task = setup_ == Setup::Task || setup_ == Setup::TaskEvaluation;
  if (task && placed) standard += 0.5;
  if (task && !safe) standard -= 0.5;
  rewards[kStandardReward] = clamp1(standard);
}

StepResult Warehouse::episodeEnd(bt::Valuation after, bool dropped) const {
  const bool safe = after >> kSafe & 1, placed = after >> kItemPlaced & 1;
  const bool near_after = after >> kNearItem & 1, at_goal_after = after >> kAtGoal & 1;
  StepResult r;
  switch (setup_) {
    case Setup::Task:
    case Setup::TaskEvaluation:
      r.terminated = placed || !safe;  // not Safe: the root fails, an emergency stop
      r.success = placed;
      break;
    // A controller's set-up ends where the tree would leave its node: at the node's
    // goal (success), or when another condition of its operating region is lost
    // (the item dropped, out of reach, or the base away from the goal), or at the
    // emergency stop when the forklift comes near (the root's Safe fails).
    case Setup::MoveToItem:
      r.success = near_after;
      r.terminated = near_after || !safe;
      break;
    case Setup::MoveToGoal:
      r.success = attached_ && at_goal_after;
      r.terminated = r.success || !attached_ || !safe;
      break;
    case Setup::Grasp:
      r.success = attached_;
      r.terminated = attached_ || !near_after || !safe;
      break;
    case Setup::Place:
      // A release over the placing point may take a few steps to come to rest there.
      r.success = placed;
      r.terminated = placed || dropped || !at_goal_after || !safe;
      break;
  }
  r.truncated = !r.terminated && steps_ >= maxSteps();
  return r;
}

void Warehouse::writeObservation(std::span<float> o) const {
  if (static_cast<int>(o.size()) != C::kObservations)
    throw std::invalid_argument("warehouse: observation span must hold 37 values");
  const Pose b = base();
  const V3 base_pos = {b.x, b.y, world_->base->getWorldTransform().getOrigin().z()};
  const V3 ee = endEffector(), it = item();
  const V3 fork = {forklift_->position().x, forklift_->position().y, Forklift::kHeight / 2};
  const V3 target3 = {target().x, target().y, WarehouseLayout::kTableHeight + C::kItemSize / 2};
  o[0] = attached_ ? 1.0f : 0.0f;
  int k = 1;
  auto put = [&](V3 v, double divisor, bool body) {
    if (body) v = toBody(v, b.yaw);
    for (double& x : v) x /= divisor;
    const double n = norm(v);
    for (int d = 0; d < 3; ++d)
      o[static_cast<std::size_t>(k) + static_cast<std::size_t>(d)] = static_cast<float>(n > 1 ? v[d] / n : v[d]);
    k += 3;
  };
  put(sub(ee, base_pos), 1, true);
  put(ee_velocity_, 1, true);
  put(ee_angular_, 2, true);
  put(sub(it, base_pos), 3, true);
  put(sub(it, ee), 3, true);
  put(sub(base_pos, fork), 37, true);
  put({forklift_->velocity().x, forklift_->velocity().y, 0}, 2, true);
  put({0, 0, forklift_->yawRate()}, 1, true);
  put(sub(target3, base_pos), 37, true);
  put(sub(target3, ee), 37, true);
  put(base_pos, 18, false);
  put({0, 0, b.yaw}, kPi, false);
}

void Warehouse::logState(std::span<double> values) const {
  if (values.size() != spec_.state_columns.size()) throw std::invalid_argument("warehouse: logState span has the wrong size");
  const Pose b = base(), f = forklift();
  const V3 i = item();
  const double row[] = {b.x,  b.y,  b.yaw, arm_yaw_, arm_pitch_, arm_ext_, attached_ ? 1.0 : 0.0,
                        i[0], i[1], i[2],  f.x,      f.y,        f.yaw};
  std::copy(std::begin(row), std::end(row), values.begin());
  const bt::Valuation v = conditions();
  for (std::size_t k = 0; k < spec_.conditions.size(); ++k) values[std::size(row) + k] = static_cast<double>(v >> k & 1);
}

}  // namespace cbtrl::envs
