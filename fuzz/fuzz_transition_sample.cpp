// A TransitionBatch sample from the network (CDR bytes, as a DataReader gets
// them): decoded and size-checked as the subscriber does, or a TransportError.
// What it accepts then goes through the run's own check (TransitionBatch::problem)
// as the learner's and the trainer's gate does.
#include "cbtrl/transport/transport.h"
#include "fuzz_target.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const cbtrl::transport::ReceivedTransitions r = cbtrl::transport::decodeTransitionSample(std::span(data, size));
    (void)r.batch.problem(4, 25, 2);     // goal-reach-2d's sizes
    (void)r.batch.problem(37, 6250, 5);  // the warehouse's
  } catch (const cbtrl::transport::TransportError& e) {
    if (std::string_view(e.what()).empty()) cbtrl::fuzz::fail("a TransportError without a message");
  }
  return 0;
}
