// cbtrl-learner: see cbtrl/distributed/process.h and docs/distributed.md.
#include "cbtrl/distributed/process.h"
#include "cbtrl/training/registered_environments.h"

int main(int argc, char** argv) {
  cbtrl::training::registerEnvironments();
  return cbtrl::distributed::processMain(cbtrl::distributed::Role::Learner, argc, argv);
}
