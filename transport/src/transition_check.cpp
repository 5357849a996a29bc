#include "cbtrl/transport/transport.h"

namespace cbtrl::transport {

void checkTransitionBatch(const rl::TransitionBatch& b, const std::string& where) {
  const std::size_t n = b.action.size();
  const auto expect = [&](const char* field, std::size_t got, std::size_t want) {
    if (got != want) {
      throw TransportError(where + ": field " + field + " has " + std::to_string(got) + " values, expected " +
                           std::to_string(want) + " for " + std::to_string(n) + " transitions");
    }
  };
  if (b.observations <= 0) throw TransportError(where + ": observations must be positive");
  if (b.mask_words <= 0) throw TransportError(where + ": mask_words must be positive");
  rl::forEachArray(b, [&](const char* field, const auto& array, rl::ArrayWidth width) {
    expect(field, array.size(), n * rl::valuesPerTransition(b, width));
  });
}

}  // namespace cbtrl::transport
