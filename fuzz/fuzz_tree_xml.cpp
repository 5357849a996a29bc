// The BehaviorTree.CPP v4 XML loader on arbitrary text: a tree, or a TreeError
// that names the source. A tree it accepts ticks without throwing.
#include "cbtrl/btxml/xml_loader.h"
#include "cbtrl/bt/errors.h"
#include "fuzz_target.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view xml(reinterpret_cast<const char*>(data), size);
  try {
    // Includes resolve against a directory that does not exist: an include is an
    // error, never a read of this machine's files.
    cbtrl::bt::Tree tree = cbtrl::btxml::loadTreeString(xml, "fuzz.xml", {}, "/nonexistent-fuzz-dir");
    for (const cbtrl::bt::Valuation v : {0ULL, ~0ULL, 0x5555555555555555ULL}) {
      const cbtrl::bt::TickResult r = tree.tick(v);
      if (r.active_action >= static_cast<int>(tree.actions().size())) cbtrl::fuzz::fail("tick: active action out of range");
    }
  } catch (const cbtrl::bt::TreeError& e) {
    cbtrl::fuzz::requireNamed(e, "fuzz.xml");
  }
  return 0;
}
