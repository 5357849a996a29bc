#include "cbtrl/training/environments.h"

#include <mutex>
#include <stdexcept>

#include "cbtrl/bt/name_list.h"

namespace cbtrl::training {

namespace {
struct Registry {
  std::mutex mutex;
  std::vector<std::unique_ptr<EnvironmentEntry>> entries;  // stable addresses: environment() hands out references
};
Registry& registry() {
  static Registry r;
  return r;
}
}  // namespace

void registerEnvironment(EnvironmentEntry entry) {
  if (entry.name.empty() || !entry.make) throw std::logic_error("an environment is registered with a name and a factory");
  Registry& r = registry();
  std::lock_guard lock(r.mutex);
  for (const auto& e : r.entries) {
    if (e->name == entry.name) throw std::logic_error("the environment '" + entry.name + "' is registered twice");
  }
  r.entries.push_back(std::make_unique<EnvironmentEntry>(std::move(entry)));
}

const EnvironmentEntry& environment(const std::string& name) {
  Registry& r = registry();
  std::lock_guard lock(r.mutex);
  for (const auto& e : r.entries) {
    if (e->name == name) return *e;
  }
  std::vector<std::string> known;
  for (const auto& e : r.entries) known.push_back(e->name);
  throw std::invalid_argument("unknown environment '" + name +
                              "' (known: " + (known.empty() ? std::string("none registered") : bt::nameList(known)) + ")");
}

std::vector<std::string> environmentNames() {
  Registry& r = registry();
  std::lock_guard lock(r.mutex);
  std::vector<std::string> names;
  for (const auto& e : r.entries) names.push_back(e->name);
  return names;
}

}  // namespace cbtrl::training
