#pragma once
// Names listed in an error message, "a, b, c": the known conditions, actions,
// environments, set-ups or terms beside the one that was not found.

#include <string>

namespace cbtrl::bt {

template <class Names>
std::string nameList(const Names& names) {
  std::string out;
  for (const auto& n : names) {
    if (!out.empty()) out += ", ";
    out += n;
  }
  return out;
}

}  // namespace cbtrl::bt
