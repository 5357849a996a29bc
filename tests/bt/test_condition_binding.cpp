#include <gtest/gtest.h>

#include "cbtrl/bt/condition_binding.h"
#include "cbtrl/bt/node_catalog.h"

using namespace cbtrl::bt;

namespace {
struct Point {
  double x, y;
};
}  // namespace

TEST(ConditionRegistry, EvaluatesPredicatesInTheTreesConditionOrder) {
  TreeBuilder b;
  const int fb = b.add(NodeKind::Fallback);
  b.addChild(fb, b.add(NodeKind::Condition, "Right"));
  const int act = b.add(NodeKind::Action, "Move");
  b.setSuccessIf(act, "Up");
  b.addChild(fb, act);
  const Tree tree = std::move(b).build();

  ConditionRegistry<Point> registry;
  registry.add("Up", [](const Point& p) { return p.y > 0; });
  registry.add("Right", [](const Point& p) { return p.x > 0; });
  registry.add("Unused", [](const Point&) { return true; });
  const auto bound = registry.bind(tree);
  EXPECT_EQ(bound.evaluate({1, -1}), Valuation{1});  // Right is bit 0
  EXPECT_EQ(bound.evaluate({-1, 1}), Valuation{2});  // Up is bit 1
  EXPECT_EQ(tree.tick(bound.evaluate({-1, -1})).active_action, 0);
  EXPECT_EQ(tree.tick(bound.evaluate({-1, 1})).status, Status::Success);
}

TEST(ConditionRegistry, AMissingPredicateIsNamed) {
  TreeBuilder b("Main", "main.xml");
  b.add(NodeKind::Condition, "Safe");
  const Tree tree = std::move(b).build();
  ConditionRegistry<Point> registry;
  try {
    registry.bind(tree);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("'Safe'"), std::string::npos);
  }
}

TEST(NodeCatalog, KindsAreKeptAndConflictsRejected) {
  NodeCatalog catalog;
  catalog.registerCondition("Safe");
  catalog.registerAction("Goal");
  catalog.registerAction("Goal");  // same kind again: fine
  EXPECT_EQ(catalog.kindOf("Safe"), NodeKind::Condition);
  EXPECT_EQ(catalog.kindOf("Goal"), NodeKind::Action);
  EXPECT_FALSE(catalog.kindOf("Other").has_value());
  EXPECT_THROW(catalog.registerAction("Safe"), std::logic_error);
}
