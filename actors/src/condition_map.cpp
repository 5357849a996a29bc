#include "cbtrl/actors/condition_map.h"

#include <algorithm>
#include <stdexcept>

namespace cbtrl::actors {

ConditionMap::ConditionMap(const envs::EnvSpec& spec, const bt::Tree& tree) {
  for (const auto& c : tree.conditions()) {
    const auto it = std::find(spec.conditions.begin(), spec.conditions.end(), c);
    if (it == spec.conditions.end()) {
      throw std::invalid_argument("tree '" + tree.name() + "' uses condition '" + c + "', which environment '" + spec.name +
                                  "' does not provide");
    }
    env_bit_.push_back(static_cast<int>(it - spec.conditions.begin()));
  }
}

bt::Valuation ConditionMap::operator()(bt::Valuation env_bits) const {
  bt::Valuation v = 0;
  for (std::size_t k = 0; k < env_bit_.size(); ++k) {
    if ((env_bits >> env_bit_[k]) & 1U) v |= bt::Valuation{1} << k;
  }
  return v;
}

}  // namespace cbtrl::actors
