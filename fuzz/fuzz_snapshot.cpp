// Network parameter snapshots (weights on the wire and in checkpoints) from
// arbitrary bytes: a snapshot, or a SnapshotError. A snapshot it accepts encodes
// back to exactly the bytes it was read from.
#include <span>
#include <vector>

#include "cbtrl/nn/parameter_snapshot.h"
#include "fuzz_target.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  cbtrl::nn::ParameterSnapshot s;
  try {
    s = cbtrl::nn::decodeSnapshot(std::span(data, size));
  } catch (const cbtrl::nn::SnapshotError& e) {
    if (std::string_view(e.what()).empty()) cbtrl::fuzz::fail("a SnapshotError without a message");
    return 0;
  }
  const std::vector<std::uint8_t> encoded = cbtrl::nn::encodeSnapshot(s);
  if (encoded.size() != size || !std::equal(encoded.begin(), encoded.end(), data)) {
    cbtrl::fuzz::fail("a decoded snapshot encodes to other bytes");
  }
  return 0;
}
