// The two shipped trees of the paper, checked on every assignment of their conditions.
#include <gtest/gtest.h>

#include "cbtrl/analysis/convergence.h"
#include "cbtrl/btxml/xml_loader.h"

using namespace cbtrl;
using analysis::ConvergenceAnalysis;

namespace {

ConvergenceAnalysis loadShipped(const std::string& file) {
  return ConvergenceAnalysis(btxml::loadTreeFile(std::string(CBTRL_SOURCE_DIR) + "/trees/" + file));
}

// Reads condition `id` of valuation x in the tree's condition table.
struct Reader {
  const bt::Tree& tree;
  bool operator()(bt::Valuation x, const std::string& id) const {
    const int k = tree.conditionIndex(id);
    EXPECT_GE(k, 0) << id;
    return (x >> k) & 1;
  }
};

std::vector<std::string> names(const ConvergenceAnalysis& a) {
  std::vector<std::string> out;
  for (const auto& n : a.progression()) out.push_back(n.name);
  return out;
}

}  // namespace

TEST(GoalReach2dTree, RegionsAreThoseOfTheSpec) {
  const ConvergenceAnalysis a = loadShipped("goal_reach_2d.xml");
  ASSERT_EQ(names(a), (std::vector<std::string>{"Safety", "Goal"}));
  const Reader has{a.tree()};
  const auto& safety = a.progression()[0];
  const auto& goal = a.progression()[1];
  for (bt::Valuation x = 0; x < 4; ++x) {
    const bool safe = has(x, "Safe"), at_goal = has(x, "AtGoal");
    // Omega_Safety = U; Omega_Goal = not U and not G; S_0 = G minus U.
    EXPECT_EQ(safety.operating(x), !safe);
    EXPECT_EQ(goal.operating(x), safe && !at_goal);
    EXPECT_EQ(a.goalRegion()(x), safe && at_goal);
    // C_Safety = everything; C_Goal = not U.
    EXPECT_TRUE(safety.convergence(x));
    EXPECT_EQ(goal.convergence(x), safe);
    EXPECT_EQ(a.label(2, x), safe ? 1 : -1);
    EXPECT_EQ(a.activeIndex(x), !safe ? 1 : (!at_goal ? 2 : 0));
  }
  EXPECT_EQ(a.format(goal.operating), "Safe && !AtGoal");
  EXPECT_EQ(a.format(goal.convergence), "Safe");
}

TEST(WarehouseTree, ActiveLeafOnEveryAssignment) {
  const ConvergenceAnalysis a = loadShipped("warehouse.xml");
  ASSERT_EQ(names(a), (std::vector<std::string>{"MoveToItem", "Grasp", "MoveToGoal", "Place", "SelectNewItem"}));
  EXPECT_EQ(a.progression()[0].controller, "Move");
  EXPECT_EQ(a.progression()[2].controller, "Move");
  ASSERT_EQ(a.tree().conditions().size(), 5u);
  const Reader has{a.tree()};
  for (bt::Valuation x = 0; x < 32; ++x) {
    const bool safe = has(x, "Safe"), placed = has(x, "ItemPlaced"), have = has(x, "HaveItem"), at_goal = has(x, "AtGoal"),
               near = has(x, "NearItem");
    std::string expected;  // the implicit sequence, written out by hand
    if (!safe)
      expected = "";
    else if (placed)
      expected = "SelectNewItem";
    else if (have && at_goal)
      expected = "Place";
    else if (have)
      expected = "MoveToGoal";
    else if (near)
      expected = "Grasp";
    else
      expected = "MoveToItem";
    const auto* active = a.activeAt(x);
    EXPECT_EQ(active ? active->name : "", expected) << "valuation " << x;
    EXPECT_EQ(a.tree().tick(x).status, safe ? bt::Status::Running : bt::Status::Failure);
    // Exactly the active node's operating region holds.
    for (const auto& node : a.progression()) EXPECT_EQ(node.operating(x), node.name == expected);
  }
}

TEST(WarehouseTree, ConvergenceSetsAreNestedAsInThePapersRemark) {
  const ConvergenceAnalysis a = loadShipped("warehouse.xml");
  const auto& p = a.progression();
  // C_MoveToItem ⊇ C_Grasp ⊇ C_MoveToGoal ⊇ C_Place ⊇ S_0, each strictly.
  for (std::size_t i = 0; i + 1 < 4; ++i) {
    EXPECT_TRUE(p[i + 1].convergence.implies(p[i].convergence)) << p[i + 1].name << " in " << p[i].name;
    EXPECT_FALSE(p[i].convergence.implies(p[i + 1].convergence)) << p[i].name;
  }
  EXPECT_TRUE(a.goalRegion().implies(p[3].convergence));
  EXPECT_EQ(a.format(p[0].convergence), "Safe");
  const Reader has{a.tree()};
  for (bt::Valuation x = 0; x < 32; ++x) {
    const bool safe = has(x, "Safe"), placed = has(x, "ItemPlaced"), have = has(x, "HaveItem"), at_goal = has(x, "AtGoal"),
               near = has(x, "NearItem");
    EXPECT_EQ(p[0].convergence(x), safe);
    EXPECT_EQ(p[1].convergence(x), safe && (placed || have || near));
    EXPECT_EQ(p[2].convergence(x), safe && (placed || have));
    EXPECT_EQ(p[3].convergence(x), safe && (placed || (have && at_goal)));
    EXPECT_EQ(p[4].convergence(x), safe && placed);
  }
}
