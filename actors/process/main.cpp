// cbtrl-actor: see cbtrl/distributed/process.h and docs/distributed.md.
#include "cbtrl/distributed/process.h"

int main(int argc, char** argv) { return cbtrl::distributed::processMain(cbtrl::distributed::Role::Actor, argc, argv); }
