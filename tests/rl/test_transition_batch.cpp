// The one list of a TransitionBatch's arrays (rl::forEachArray): what clear(),
// reserve() and the length check of problem() walk.
#include <gtest/gtest.h>

#include <set>
#include <string>

#include "cbtrl/rl/transition_batch.h"

using namespace cbtrl;

namespace {

// n transitions of 3 observation values and 1 mask word, every array filled.
rl::TransitionBatch filled(int n) {
  rl::TransitionBatch b;
  b.observations = 3;
  b.mask_words = 1;
  rl::forEachArray(b, [&](const char*, auto& array, rl::ArrayWidth w) {
    array.assign(static_cast<std::size_t>(n) * rl::valuesPerTransition(b, w), {});
  });
  for (auto& m : b.mask) m = 1;  // action 0 allowed: the batch is valid
  return b;
}

}  // namespace

TEST(TransitionBatch, EveryArrayIsListedOnceAndAShortOneIsNamedByTheCheck) {
  std::set<std::string> names;
  int arrays = 0;
  rl::TransitionBatch b = filled(4);
  rl::forEachArray(b, [&](const char* name, auto&, rl::ArrayWidth) {
    names.insert(name);
    ++arrays;
  });
  EXPECT_EQ(arrays, 16);
  EXPECT_EQ(names.size(), 16u);
  ASSERT_EQ(b.problem(3, 5, 2), "");
  for (const std::string& name : names) {
    rl::TransitionBatch shortened = filled(4);
    rl::forEachArray(shortened, [&](const char* n, auto& array, rl::ArrayWidth) {
      if (n == name) array.pop_back();
    });
    const std::string problem = shortened.problem(3, 5, 2);
    // The actions count the transitions: one fewer, and the first other array is named.
    const std::string named = name == "action" ? "env has 4 values, not 3" : name + " has";
    EXPECT_NE(problem.find(named), std::string::npos) << name << ": " << problem;
  }
}

TEST(TransitionBatch, ClearEmptiesAndReserveSizesEveryArray) {
  rl::TransitionBatch b = filled(6);
  b.clear();
  rl::forEachArray(b, [&](const char* name, const auto& array, rl::ArrayWidth) { EXPECT_TRUE(array.empty()) << name; });
  b.reserve(100);
  rl::forEachArray(b, [&](const char* name, const auto& array, rl::ArrayWidth w) {
    EXPECT_GE(array.capacity(), 100 * rl::valuesPerTransition(b, w)) << name;
  });
  EXPECT_EQ(b.observations, 3) << "the sizes stay";
}
