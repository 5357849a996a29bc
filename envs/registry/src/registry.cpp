#include "cbtrl/envs/registry.h"

#include <stdexcept>

#include "cbtrl/bt/name_list.h"
#include "cbtrl/envs/goal_reach_2d.h"
#include "cbtrl/envs/warehouse.h"

namespace cbtrl::envs {

std::vector<std::string> environmentNames() { return {"goal_reach_2d", "warehouse"}; }

std::unique_ptr<Environment> makeEnvironment(const std::string& name) {
  if (name == "goal_reach_2d") return std::make_unique<GoalReach2d>();
  if (name == "warehouse") return std::make_unique<Warehouse>();
  throw std::invalid_argument("unknown environment '" + name + "' (known: " + bt::nameList(environmentNames()) + ")");
}

}  // namespace cbtrl::envs
