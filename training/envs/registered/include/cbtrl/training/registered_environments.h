#pragma once
// The environments of this project's programs. Each program calls this once
// before it builds a run (training::environment(name) finds nothing otherwise).

namespace cbtrl::training {

/// Registers every environment below; a second call does nothing.
void registerEnvironments();

}  // namespace cbtrl::training
