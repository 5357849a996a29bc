#include "cbtrl/training/registered_environments.h"

#include <mutex>

#include "cbtrl/training/goal_reach_2d/environment.h"
#include "cbtrl/training/warehouse/environment.h"

namespace cbtrl::training {

void registerEnvironments() {
  static std::once_flag once;
  std::call_once(once, [] {
    // One line per environment (docs/architecture.md, "Adding an environment").
    registerEnvironment(goal_reach_2d::environmentEntry());
    registerEnvironment(warehouse::environmentEntry());
  });
}

}  // namespace cbtrl::training
