// Linked into the test programs that build runs: they register the project's
// environments before any test, as the project's programs do first in main().
#include "cbtrl/training/registered_environments.h"

namespace {
[[maybe_unused]] const bool kRegistered = (cbtrl::training::registerEnvironments(), true);
}  // namespace
