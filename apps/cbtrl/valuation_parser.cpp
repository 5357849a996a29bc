#include "cbtrl/valuation_parser.h"

#include <stdexcept>
#include <string>
#include <vector>

#include "cbtrl/bt/name_list.h"

namespace cbtrl::apps {

namespace {
std::string_view trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t");
  if (first == std::string_view::npos) return {};
  return s.substr(first, s.find_last_not_of(" \t") - first + 1);
}
}  // namespace

bt::Valuation parseValuation(std::string_view text, const bt::Tree& tree) {
  const auto& conditions = tree.conditions();
  std::vector<bool> assigned(conditions.size(), false);
  bt::Valuation v = 0;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = text.find(',', start);
    const std::string_view item = trim(text.substr(start, comma == std::string_view::npos ? comma : comma - start));
    start = comma == std::string_view::npos ? text.size() + 1 : comma + 1;
    if (item.empty()) continue;
    const std::size_t eq = item.find('=');
    if (eq == std::string_view::npos) {
      throw std::runtime_error("state: '" + std::string(item) + "' is not of the form Condition=1 or Condition=0");
    }
    const std::string name(trim(item.substr(0, eq)));
    const std::string_view value = trim(item.substr(eq + 1));
    const int k = tree.conditionIndex(name);
    if (k < 0) {
      throw std::runtime_error("state: tree '" + tree.name() + "' has no condition '" + name +
                               "' (its conditions: " + bt::nameList(conditions) + ")");
    }
    if (assigned[k]) throw std::runtime_error("state: condition '" + name + "' is assigned twice");
    assigned[k] = true;
    if (value == "1" || value == "true") {
      v |= bt::Valuation{1} << k;
    } else if (value != "0" && value != "false") {
      throw std::runtime_error("state: condition '" + name + "' has value '" + std::string(value) + "'; use 1, 0, true or false");
    }
  }
  for (std::size_t k = 0; k < conditions.size(); ++k) {
    if (!assigned[k]) throw std::runtime_error("state: condition '" + conditions[k] + "' is not assigned");
  }
  return v;
}

}  // namespace cbtrl::apps
