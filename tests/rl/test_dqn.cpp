#include <gtest/gtest.h>

#include "cbtrl/rl/dqn.h"
#include "toy_problems.h"

using namespace cbtrl;
using namespace cbtrl::rl;
using cbtrl::testing::Chain;
using cbtrl::testing::MaskedBandit;

namespace {

std::vector<float> qAt(const nn::Mlp& net, const std::vector<float>& x) {
  nn::MlpCache cache;
  const Eigen::Map<const nn::Matrix> in(x.data(), static_cast<Eigen::Index>(x.size()), 1);
  const nn::Matrix& q = net.forward(in, cache);
  return {q.data(), q.data() + q.size()};
}

std::vector<std::uint64_t> maskBits(int actions, const std::vector<int>& allowed) {
  std::vector<std::uint64_t> bits((actions + 63) / 64, 0);
  for (int a : allowed) bits[a >> 6] |= std::uint64_t{1} << (a & 63);
  return bits;
}

}  // namespace

TEST(Dqn, ExplorationSamplesOnlyAllowedActions) {
  DqnLearner dqn(2, 5, DqnConfig{}, 1);
  std::mt19937_64 rng(2);
  const auto mask = maskBits(5, {1, 4});
  int counts[5] = {};
  for (int i = 0; i < 4000; ++i) ++counts[dqn.act(std::vector<float>{1, 0}, mask, 1.0f, rng)];
  EXPECT_EQ(counts[0] + counts[2] + counts[3], 0);
  EXPECT_NEAR(counts[1] / 4000.0, 0.5, 0.05);
}

TEST(Dqn, ContextualBanditLearnsTheBestAllowedArm) {
  using B = MaskedBandit;
  DqnConfig config;
  config.hidden = {16};
  config.learning_rate = 3e-3f;
  config.learning_starts = 64;
  config.train_frequency = 1;
  config.target_update_interval = 100;
  DqnLearner dqn(B::kContexts, B::kArms, config, 4);
  std::mt19937_64 rng(6);
  const int steps = 3000;
  for (int step = 0; step < steps; ++step) {
    const int context = step % B::kContexts;
    std::vector<int> allowed;
    for (int a = 0; a < B::kArms; ++a) {
      if (B::allowed(context, a)) allowed.push_back(a);
    }
    const auto mask = maskBits(B::kArms, allowed);
    const auto x = B::observation(context);
    const int a = dqn.act(x, mask, dqn.epsilon(step, steps), rng);
    ASSERT_TRUE(B::allowed(context, a));
    dqn.observe(x, a, B::reward(context, a, rng), x, /*terminated=*/true, mask, rng);
  }
  for (int context = 0; context < B::kContexts; ++context) {
    std::vector<int> allowed;
    for (int a = 0; a < B::kArms; ++a) {
      if (B::allowed(context, a)) allowed.push_back(a);
    }
    EXPECT_EQ(dqn.act(B::observation(context), maskBits(B::kArms, allowed), 0.0f, rng), B::kBestAllowed[context]);
    const auto q = qAt(dqn.network(), B::observation(context));
    EXPECT_NEAR(q[B::kBestAllowed[context]], B::kMeans[context][B::kBestAllowed[context]], 0.1f);
  }
}

TEST(Dqn, ChainMdpIsSolvedToTheOptimalPolicy) {
  DqnConfig config;
  config.hidden = {32};
  config.learning_rate = 1e-3f;
  config.learning_starts = 200;
  config.train_frequency = 1;
  config.target_update_interval = 200;
  config.exploration_fraction = 0.3f;
  DqnLearner dqn(Chain::kStates, Chain::kActions, config, 8);
  std::mt19937_64 rng(10);
  const int steps = 6000;
  int state = 0, t = 0;
  for (int step = 0; step < steps; ++step) {
    const auto x = Chain::observation(state);
    const int a = dqn.act(x, {}, dqn.epsilon(step, steps), rng);
    const int next = Chain::next(state, a);
    dqn.observe(x, a, Chain::reward(next), Chain::observation(next), Chain::terminal(next), {}, rng);
    ++t;
    if (Chain::terminal(next) || t == Chain::kLimit) {
      state = 0, t = 0;
    } else {
      state = next;
    }
  }
  for (int s = 0; s + 1 < Chain::kStates; ++s) {
    EXPECT_EQ(dqn.act(Chain::observation(s), {}, 0.0f, rng), 1) << "state " << s;
  }
  // Q*(s, right) = sum of the discounted path rewards: checks the values, not just the order.
  double expected = 1.0;
  for (int s = Chain::kStates - 2; s >= 0; --s) {
    EXPECT_NEAR(qAt(dqn.network(), Chain::observation(s))[1], expected, 0.1) << "state " << s;
    expected = -0.05 + 0.99 * expected;
  }
}

// A: action 0 -> B (reward 0), action 1 -> end (reward 2). B: action 0 pays 10 but is
// forbidden in B from now on; action 1 pays 1. The replay holds (B, 0) from before
// the constraint. With the next-state mask, Q(A, 0) = 0.99 * 1 < 2; a learner that
// forgets it bootstraps from the forbidden 10 and prefers the wrong action in A.
TEST(Dqn, TheBootstrapMaxUsesTheNextStateMask) {
  const std::vector<float> a_obs = {1, 0}, b_obs = {0, 1};
  for (const bool with_mask : {true, false}) {
    DqnConfig config;
    config.hidden = {16};
    config.learning_rate = 3e-3f;
    config.batch_size = 16;
    config.target_update_interval = 1;
    config.double_q = true;
    DqnLearner dqn(2, 2, config, 3);
    const auto b_mask = maskBits(2, {1});
    dqn.replay().add(b_obs, 0, 10.0f, b_obs, true);
    dqn.replay().add(b_obs, 1, 1.0f, b_obs, true);
    dqn.replay().add(a_obs, 0, 0.0f, b_obs, false,
                     with_mask ? std::span<const std::uint64_t>(b_mask) : std::span<const std::uint64_t>{});
    dqn.replay().add(a_obs, 1, 2.0f, a_obs, true);
    std::mt19937_64 rng(1);
    for (int i = 0; i < 3000; ++i) {
      dqn.train(rng);
      if (i % 20 == 0) dqn.updateTarget();
    }
    const auto q = qAt(dqn.network(), a_obs);
    if (with_mask) {
      EXPECT_NEAR(q[0], 0.99, 0.15);
      EXPECT_EQ(dqn.act(a_obs, {}, 0.0f, rng), 1);
    } else {
      EXPECT_NEAR(q[0], 9.9, 0.5) << "without the mask the forbidden reward leaks in";
    }
  }
}
