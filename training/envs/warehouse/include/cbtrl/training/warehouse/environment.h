#pragma once
// The warehouse as training registers it: the environment and its top-down figure.

#include "cbtrl/training/environments.h"

namespace cbtrl::training::warehouse {

EnvironmentEntry environmentEntry();

}  // namespace cbtrl::training::warehouse
