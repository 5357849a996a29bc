// The feasibility estimator against an exact answer: a 1-D world with a slope from
// which every action reaches the unsafe cell only several steps later.
#include <gtest/gtest.h>

#include <limits>

#include "cbtrl/rl/feasibility.h"
#include "cbtrl/rl/feasibility_mask.h"

using namespace cbtrl;
using namespace cbtrl::rl;

namespace {

// Cells 0..9; cell 9 is unsafe (l = -1) and traps the agent; cells 6, 7, 8 are a
// slope that carries the agent one cell right whatever it does. Actions: 0 left,
// 1 stay, 2 right. From 6 the violation comes three steps later.
struct SlopeWorld {
  static constexpr int kCells = 10, kUnsafe = 9;  // actions 0, 1, 2
  static int next(int s, int a) {
    if (s == kUnsafe) return s;
    if (s >= 6) return s + 1;
    return std::clamp(s + (a - 1), 0, kCells - 1);
  }
  static int label(int s) { return s == kUnsafe ? -1 : 1; }
  static std::vector<float> observation(int s) {
    std::vector<float> x(kCells, 0.0f);
    x[s] = 1.0f;
    return x;
  }
};

// Exact feasibility by dynamic programming: V(s) = l(s) > 0 and some action keeps
// V; Q(s, a) = l(s) > 0 and V(next(s, a)).
std::vector<std::array<bool, 3>> exactFeasible() {
  std::array<bool, SlopeWorld::kCells> v{};
  for (int s = 0; s < SlopeWorld::kCells; ++s) v[s] = SlopeWorld::label(s) > 0;
  for (bool changed = true; changed;) {
    changed = false;
    for (int s = 0; s < SlopeWorld::kCells; ++s) {
      bool any = false;
      for (int a = 0; a < 3; ++a) any = any || v[SlopeWorld::next(s, a)];
      const bool nv = v[s] && any;
      changed = changed || nv != v[s];
      v[s] = nv;
    }
  }
  std::vector<std::array<bool, 3>> q(SlopeWorld::kCells);
  for (int s = 0; s < SlopeWorld::kCells; ++s) {
    for (int a = 0; a < 3; ++a) q[s][a] = SlopeWorld::label(s) > 0 && v[SlopeWorld::next(s, a)];
  }
  return q;
}

// Every (cell, action) of SlopeWorld once, with `next` the dynamics.
template <typename Next>
FeasibilityDataset slopeWorldData(int actions, Next next) {
  FeasibilityDataset data(SlopeWorld::kCells);
  for (int s = 0; s < SlopeWorld::kCells; ++s) {
    for (int a = 0; a < actions; ++a) {
      const int n = next(s, a);
      data.add(SlopeWorld::observation(s), a, SlopeWorld::observation(n), SlopeWorld::label(s), SlopeWorld::label(n), false);
    }
  }
  return data;
}

// Settings that learn SlopeWorld in 3000 updates; the whole dataset is one batch.
FeasibilityConfig slopeWorldConfig(int batch_size) {
  FeasibilityConfig config;
  config.hidden = {32, 32};
  config.learning_rate = 3e-3f;
  config.batch_size = batch_size;
  config.gamma_start = 0.9f;
  config.gamma_end = 0.99f;
  config.anneal_updates = 2000;
  config.target_update_interval = 50;
  return config;
}

// One-input estimators with a fixed discount (targets 1 and 0.1 - 0.9 = -0.8 for
// terminal success and failure): Q(x, .) after `updates` on `data`.
std::vector<float> trainedOnOneInput(const FeasibilityDataset& data, int actions, FeasibilityConfig config, std::uint64_t seed,
                                     int updates, float x, int* hard_rows = nullptr) {
  config.gamma_start = config.gamma_end = 0.9f;
  FeasibilityEstimator q(1, actions, config, seed);
  std::mt19937_64 rng(seed * 2 + 1);
  q.train(data, updates, rng);
  if (hard_rows) *hard_rows = q.hardRows();
  std::vector<float> v(static_cast<std::size_t>(actions));
  q.qValues(std::vector<float>{x}, v);
  return v;
}

}  // namespace

class FeasibilityAgainstDp : public ::testing::TestWithParam<bool> {};

TEST_P(FeasibilityAgainstDp, SignAgreesWithDynamicProgrammingIncludingTheSlope) {
  const auto truth = exactFeasible();
  // A one-step check (l(x') > 0) would call 5 -> right and the slope cells 6, 7 safe.
  ASSERT_FALSE(truth[5][2]);
  ASSERT_FALSE(truth[6][1]);
  ASSERT_TRUE(truth[5][1]);
  ASSERT_EQ(SlopeWorld::label(SlopeWorld::next(5, 2)), 1) << "the delayed violation a one-step check misses";

  const FeasibilityDataset data = slopeWorldData(3, SlopeWorld::next);
  FeasibilityConfig config = slopeWorldConfig(30);
  config.double_q = GetParam();
  FeasibilityEstimator q(SlopeWorld::kCells, 3, config, 5);
  std::mt19937_64 rng(2);
  q.train(data, 3000, rng);
  EXPECT_NEAR(q.gamma(), 0.99f, 1e-4f);

  std::vector<float> values(3);
  for (int s = 0; s < SlopeWorld::kCells; ++s) {
    q.qValues(SlopeWorld::observation(s), values);
    for (int a = 0; a < 3; ++a) {
      EXPECT_EQ(values[a] >= 0, truth[s][a]) << "cell " << s << " action " << a << " Q = " << values[a];
    }
  }
}

INSTANTIATE_TEST_SUITE_P(PlainAndDoubleQ, FeasibilityAgainstDp, ::testing::Bool(),
                         [](const ::testing::TestParamInfo<bool>& p) { return p.param ? "DoubleQ" : "PlainMax"; });

TEST(FeasibilityEstimator, AStepOutOfTheSetGetsItsTargetWhateverTheNetworkSaysThere) {
  // z is safe for ever (a self-loop, +1). x's only action leads to x', which is
  // outside C (l = -1) but a hair away from z and never itself a source: the
  // network's value there is its value at z, about +1. Bootstrapping on it would
  // give Q(x, 0) about +1; the exact value is (1 - g) + g * (-1).
  const std::vector<float> z{0.5f, 0.5f}, x{0.0f, 0.0f}, x_out{0.5f, 0.5001f};
  FeasibilityDataset data(2);
  data.add(z, 0, z, 1, 1, false);
  data.add(x, 0, x_out, 1, -1, false);
  FeasibilityConfig config;
  config.hidden = {16, 16};
  config.learning_rate = 3e-3f;
  config.batch_size = 2;
  config.gamma_start = config.gamma_end = 0.99f;
  config.target_update_interval = 20;
  for (const bool double_q : {false, true}) {
    config.double_q = double_q;
    FeasibilityEstimator q(2, 1, config, 4);
    std::mt19937_64 rng(8);
    q.train(data, 2000, rng);
    std::vector<float> v(1);
    q.qValues(x_out, v);
    ASSERT_GT(v[0], 0.5f) << "the set-up: the network generalises from z to x'";
    q.qValues(x, v);
    EXPECT_NEAR(v[0], 0.01f - 0.99f, 0.05f) << "double_q " << double_q;
  }
}

TEST(FeasibilityEstimator, AnEnsembleOfThreeAgreesWithDynamicProgrammingIncludingTheSlope) {
  const auto truth = exactFeasible();
  FeasibilityConfig config = slopeWorldConfig(30);
  config.ensemble = 3;
  FeasibilityEstimator q(SlopeWorld::kCells, 3, config, 5);
  std::mt19937_64 rng(2);
  q.train(slopeWorldData(3, SlopeWorld::next), 3000, rng);
  std::vector<float> values(3);
  for (int s = 0; s < SlopeWorld::kCells; ++s) {
    q.qValues(SlopeWorld::observation(s), values);
    for (int a = 0; a < 3; ++a) {
      EXPECT_EQ(values[a] >= 0, truth[s][a]) << "cell " << s << " action " << a << " Q = " << values[a];
    }
  }
}

TEST(FeasibilityEstimator, AnEnsembleAnswersItsMembersMinimumAndTravelsAsOneSnapshot) {
  FeasibilityConfig config;
  config.hidden = {8};
  config.ensemble = 3;
  FeasibilityEstimator q(2, 5, config, 7);
  ASSERT_EQ(q.members(), 3);
  EXPECT_FALSE(std::equal(q.network(0).parameters().begin(), q.network(0).parameters().end(), q.network(1).parameters().begin()))
      << "members start from different initialisations";

  const std::vector<float> x{0.3f, -0.7f};
  std::vector<float> values(5);
  q.qValues(x, values);
  nn::MlpCache cache;
  const Eigen::Map<const nn::Matrix> in(x.data(), 2, 1);
  nn::Matrix heads(5, 3);
  for (int k = 0; k < 3; ++k) heads.col(k) = q.network(k).forward(in, cache);
  for (int a = 0; a < 5; ++a) EXPECT_FLOAT_EQ(values[a], heads.row(a).minCoeff()) << a;
  EXPECT_LT(heads.minCoeff(), heads.col(0).maxCoeff()) << "the set-up: the members disagree";
  nn::Matrix batch(2, 2), out;
  batch << 0.3f, 0.1f, -0.7f, 0.2f;
  q.qValues(batch, out);
  for (int a = 0; a < 5; ++a) EXPECT_FLOAT_EQ(out(a, 0), values[a]);

  const nn::ParameterSnapshot snap = q.snapshot(4);
  EXPECT_EQ(snap.signature, "ensemble 3: " + q.network(0).signature());
  EXPECT_EQ(snap.values.size(), 3 * q.network(0).parameters().size());
  FeasibilityEstimator copy(2, 5, config, 99);
  copy.load(snap);
  std::vector<float> copied(5);
  copy.qValues(x, copied);
  for (int a = 0; a < 5; ++a) EXPECT_FLOAT_EQ(copied[a], values[a]);

  // What does not fit is refused whole: a single network, and a NaN in the last member.
  FeasibilityConfig single = config;
  single.ensemble = 1;
  FeasibilityEstimator other(2, 5, config, 11);
  const std::vector<float> before(other.network(0).parameters().begin(), other.network(0).parameters().end());
  EXPECT_THROW(other.load(FeasibilityEstimator(2, 5, single, 1).snapshot(1)), nn::SnapshotError);
  nn::ParameterSnapshot bad = snap;
  bad.values.back() = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(other.load(bad), nn::SnapshotError);
  EXPECT_TRUE(std::equal(before.begin(), before.end(), other.network(0).parameters().begin()));

  config.ensemble = 0;
  EXPECT_THROW(FeasibilityEstimator(2, 5, config, 7), std::invalid_argument);
}

TEST(FeasibilityEstimator, ALoadedEstimatorTrainsAgainstTheLoadedValuesNotItsOwnInitialTarget) {
  // A restarted feasibility trainer loads its checkpoint into a fresh estimator:
  // its next updates must bootstrap from the loaded networks. Two fresh estimators
  // of different seeds (so different initial targets) that load the same snapshot
  // and train with the same minibatches must stay equal.
  FeasibilityConfig config = slopeWorldConfig(30);
  config.ensemble = 2;
  const FeasibilityDataset data = slopeWorldData(3, [](int s, int a) { return SlopeWorld::next(s, a); });
  FeasibilityEstimator trained(SlopeWorld::kCells, 3, config, 1);
  std::mt19937_64 rng(5);
  trained.train(data, 120, rng);
  const nn::ParameterSnapshot checkpoint = trained.snapshot(9);
  FeasibilityEstimator a(SlopeWorld::kCells, 3, config, 2), b(SlopeWorld::kCells, 3, config, 3);
  a.load(checkpoint);
  b.load(checkpoint);
  std::mt19937_64 rng_a(8), rng_b(8);
  a.train(data, 20, rng_a);
  b.train(data, 20, rng_b);
  EXPECT_EQ(a.snapshot(0).values, b.snapshot(0).values);
  EXPECT_NE(a.snapshot(0).values, checkpoint.values) << "the set-up: they trained";
}

TEST(FeasibilityEstimator, ARestartFromParametersAndTrainingStateGoesOnExactlyAsWithoutIt) {
  // After 100 updates the targets were just copied (every 50), so parameters and
  // training state (update count, Adam) are everything the next updates depend on.
  FeasibilityConfig config = slopeWorldConfig(30);
  config.ensemble = 2;
  const FeasibilityDataset data = slopeWorldData(3, [](int s, int a) { return SlopeWorld::next(s, a); });
  FeasibilityEstimator original(SlopeWorld::kCells, 3, config, 1);
  std::mt19937_64 rng(5);
  original.train(data, 100, rng);
  FeasibilityEstimator restarted(SlopeWorld::kCells, 3, config, 2);
  restarted.load(original.snapshot(3));
  restarted.restoreTrainingState(original.trainingState());
  EXPECT_EQ(restarted.updates(), 100);
  EXPECT_FLOAT_EQ(restarted.gamma(), original.gamma()) << "the discount's anneal goes on";
  std::mt19937_64 rng_a(8), rng_b(8);
  original.train(data, 30, rng_a);
  restarted.train(data, 30, rng_b);
  EXPECT_EQ(restarted.snapshot(0).values, original.snapshot(0).values);

  // Another estimator's state is refused whole.
  FeasibilityConfig single = config;
  single.ensemble = 1;
  FeasibilityEstimator other(SlopeWorld::kCells, 3, single, 4);
  EXPECT_THROW(other.restoreTrainingState(original.trainingState()), nn::SnapshotError);
  auto bad = original.trainingState();
  bad.back().values.back() = -1.0f;  // a negative second moment
  EXPECT_THROW(restarted.restoreTrainingState(bad), nn::SnapshotError);
  EXPECT_EQ(restarted.updates(), 130);
}

TEST(FeasibilityEstimator, AFactoredHeadSumsOneOutputPerFactorLevel) {
  FeasibilityConfig config;
  config.hidden = {8};
  config.action_factors = {5, 3, 2};  // a = a0 + 5 (a1 + 3 a2)
  FeasibilityEstimator q(2, 30, config, 7);
  EXPECT_EQ(q.actions(), 30);
  EXPECT_EQ(q.network().outputs(), 10);
  const std::vector<float> x{0.3f, -0.7f};
  std::vector<float> values(30);
  q.qValues(x, values);
  nn::MlpCache cache;
  const nn::Matrix head = q.network().forward(Eigen::Map<const nn::Matrix>(x.data(), 2, 1), cache);
  for (int a = 0; a < 30; ++a) {
    EXPECT_NEAR(values[a], head(a % 5, 0) + head(5 + (a / 5) % 3, 0) + head(8 + a / 15, 0), 1e-5f) << a;
  }
  nn::Matrix batch(2, 2), out;
  batch << 0.3f, 0.1f, -0.7f, 0.2f;
  q.qValues(batch, out);
  ASSERT_EQ(out.rows(), 30);
  for (int a = 0; a < 30; ++a) EXPECT_FLOAT_EQ(out(a, 0), values[a]);
  config.action_factors = {5, 5};
  EXPECT_THROW(FeasibilityEstimator(2, 30, config, 7), std::invalid_argument) << "25 is not 30";
}

TEST(FeasibilityEstimator, AFactoredHeadLearnsTheSlopeWorldWithADropFactor) {
  // SlopeWorld's three moves times a second factor: keep (1) or drop (0) what is
  // carried; a drop is a violation (the unsafe cell) whatever the move.
  const auto truth = exactFeasible();
  const auto next = [](int s, int a) { return a / 3 == 0 ? SlopeWorld::kUnsafe : SlopeWorld::next(s, a % 3); };
  const FeasibilityDataset data = slopeWorldData(6, next);
  FeasibilityConfig config = slopeWorldConfig(60);
  config.action_factors = {3, 2};
  FeasibilityEstimator q(SlopeWorld::kCells, 6, config, 5);
  std::mt19937_64 rng(2);
  q.train(data, 3000, rng);
  std::vector<float> values(6);
  for (int s = 0; s < SlopeWorld::kCells; ++s) {
    q.qValues(SlopeWorld::observation(s), values);
    for (int a = 0; a < 6; ++a) {
      const bool feasible = a / 3 == 1 && truth[s][a % 3];
      EXPECT_EQ(values[a] >= 0, feasible) << "cell " << s << " action " << a << " Q = " << values[a];
    }
  }
}

TEST(FeasibilityEstimator, AHeadConditionedOnTheLastFactorLearnsOneSetOfOutputsPerItsLevel) {
  FeasibilityConfig config;
  config.hidden = {8};
  config.action_factors = {5, 3, 2};  // a = a0 + 5 (a1 + 3 a2)
  config.condition_on_last_factor = true;
  FeasibilityEstimator q(2, 30, config, 7);
  EXPECT_EQ(q.network().outputs(), 16) << "(5 + 3) outputs for each of the last factor's 2 levels";
  const std::vector<float> x{0.3f, -0.7f};
  std::vector<float> values(30);
  q.qValues(x, values);
  nn::MlpCache cache;
  const nn::Matrix head = q.network().forward(Eigen::Map<const nn::Matrix>(x.data(), 2, 1), cache);
  for (int a = 0; a < 30; ++a) {
    const int block = 8 * (a / 15);
    EXPECT_NEAR(values[a], head(block + a % 5, 0) + head(block + 5 + (a / 5) % 3, 0), 1e-5f) << a;
  }
  config.action_factors = {30};
  EXPECT_NE(feasibilityConfigError(config), "");
  EXPECT_THROW(FeasibilityEstimator(2, 30, config, 7), std::invalid_argument) << "one factor conditions nothing";
}

// SlopeWorld's three moves times keep (1) or drop (0); a drop is safe only while
// standing still (move 1: it stays in its cell, as a placement does), and a drop
// with a move is a violation. A plain sum Q_move + Q_drop fits the drops' targets
// (-1, +1, -1) with one "drop" output per state: least squares puts the safe drop
// near 1/3 (row mean + column mean - grand mean), far under the warehouse's mask
// threshold of 0.85, so its mask would forbid it. Conditioned on the drop, the
// moves' outputs are learned once per level and the safe drop is valued near 1
// (0.95-0.98 here; 0.82-0.84 in the sanitized build, whose products round
// otherwise): the test puts the line between at 0.6.
TEST(FeasibilityEstimator, AHeadConditionedOnTheDropLearnsThatADropIsSafeOnlyStandingStill) {
  const auto truth = exactFeasible();
  const auto next = [](int s, int a) {
    const int move = a % 3;
    if (a / 3 == 1) return SlopeWorld::next(s, move);
    return move == 1 ? SlopeWorld::next(s, 1) : SlopeWorld::kUnsafe;
  };
  const FeasibilityDataset data = slopeWorldData(6, next);
  constexpr float kThreshold = 0.6f;
  constexpr int kDropStill = 1;  // move 1, drop
  for (const bool conditioned : {true, false}) {
    FeasibilityConfig config = slopeWorldConfig(60);
    config.action_factors = {3, 2};
    config.condition_on_last_factor = conditioned;
    FeasibilityEstimator q(SlopeWorld::kCells, 6, config, 5);
    std::mt19937_64 rng(2);
    q.train(data, 3000, rng);
    std::vector<float> values(6);
    for (int s = 0; s < SlopeWorld::kCells; ++s) {
      q.qValues(SlopeWorld::observation(s), values);
      const bool interior = s <= 4;  // every action of cells 0-4 keeps some way out of the slope
      if (!conditioned) {
        if (interior) {
          EXPECT_LT(values[kDropStill], kThreshold) << "plain sum, cell " << s << ": Q = " << values[kDropStill];
        }
        continue;
      }
      for (int a = 0; a < 6; ++a) {
        const int move = a % 3;
        const bool feasible = a / 3 == 1 ? truth[s][move] : move == 1 && truth[s][1];
        EXPECT_EQ(values[a] >= 0, feasible) << "cell " << s << " action " << a << " Q = " << values[a];
        if (feasible && interior) {
          EXPECT_GE(values[a], kThreshold) << "cell " << s << " action " << a;
        }
      }
    }
  }
}

TEST(FeasibilityEstimator, TerminalNextStatesAreAbsorbingWithTheirOwnLabel) {
  // One state, two actions: 0 ends in a terminal success (label +1), 1 in a
  // terminal failure (label -1). Targets: (1-g)*1 + g*min(1, +-1).
  FeasibilityDataset data(1);
  data.add(std::vector<float>{0.5f}, 0, std::vector<float>{1.0f}, 1, 1, true);
  data.add(std::vector<float>{0.5f}, 1, std::vector<float>{-1.0f}, 1, -1, true);
  FeasibilityConfig config;
  config.hidden = {8};
  config.learning_rate = 1e-2f;
  const std::vector<float> v = trainedOnOneInput(data, 2, config, 1, 1500, 0.5f);
  EXPECT_NEAR(v[0], 1.0f, 0.05f);
  EXPECT_NEAR(v[1], 0.1f - 0.9f, 0.05f);
}

TEST(FeasibilityEstimator, ClampBootstrapCountsABootstrapBelowMinusOneAsMinusOne) {
  // Every true value lies in [-1, 1]. A target network that says -10 (here loaded;
  // in the warehouse a pessimistic expectile got there by itself) pulls a safe
  // self-loop (l = +1) to (1-g) + g * (-10) = 0.1 - 9 = -8.9 while the target
  // stays; with clamp_bootstrap to 0.1 - 0.9 * 1 = -0.8.
  FeasibilityDataset data(1);
  data.add(std::vector<float>{0.5f}, 0, std::vector<float>{0.5f}, 1, 1, false);
  for (const bool clamp : {false, true}) {
    FeasibilityConfig config;
    config.hidden = {8};
    config.learning_rate = 1e-2f;
    config.gamma_start = config.gamma_end = 0.9f;
    config.target_update_interval = 1000000;  // the loaded target stays for the whole test
    config.clamp_bootstrap = clamp;
    FeasibilityEstimator q(1, 1, config, 1);
    nn::ParameterSnapshot minus_ten = q.snapshot(1);
    std::fill(minus_ten.values.begin(), minus_ten.values.end(), 0.0f);
    minus_ten.values.back() = -10.0f;  // the output's bias: Q = -10 everywhere
    q.load(minus_ten);
    std::vector<float> v(1);
    q.qValues(std::vector<float>{0.5f}, v);
    ASSERT_FLOAT_EQ(v[0], -10.0f) << "the set-up: the loaded network says -10";
    std::mt19937_64 rng(3);
    q.train(data, 4000, rng);
    q.qValues(std::vector<float>{0.5f}, v);
    EXPECT_NEAR(v[0], clamp ? -0.8f : -8.9f, 0.05f) << "clamp_bootstrap " << clamp;
  }
}

TEST(FeasibilityEstimator, AnExpectileAboveOneHalfFitsBelowTheMeanOfConflictingTargets) {
  // The same (x, u) ends in a terminal success or failure, half the time each:
  // targets 1 and 0.1 - 0.9 = -0.8. Asymmetric least squares with weight k above
  // the target and 1 - k below is minimised at k * (-0.8) + (1 - k) * 1 = 1 - 1.8 k:
  // 0.1 (the mean) for k = 0.5, -0.62 for k = 0.9.
  FeasibilityDataset data(1);
  data.add(std::vector<float>{0.5f}, 0, std::vector<float>{1.0f}, 1, 1, true);
  data.add(std::vector<float>{0.5f}, 0, std::vector<float>{-1.0f}, 1, -1, true);
  for (const float k : {0.5f, 0.9f}) {
    FeasibilityConfig config;
    config.hidden = {8};
    config.learning_rate = 1e-2f;
    config.batch_size = 64;
    config.expectile = k;
    EXPECT_NEAR(trainedOnOneInput(data, 1, config, 1, 2000, 0.5f)[0], 1.0f - 1.8f * k, 0.05f) << "expectile " << k;
  }
}

TEST(FeasibilityEstimator, ARareRowThatLooksFeasibleAndIsNotIsLearnedFromTheHardSet) {
  // 4000 rows at x = 0 end in a terminal success (target 1); one row at x = 0.1
  // ends in a terminal failure (target -0.8). Uniformly it is one sample in 4001,
  // and the network, smooth between 0 and 0.1, keeps Q(0.1) near 1. Once a
  // minibatch has found it with Q > 0 > target, the hard share learns it.
  FeasibilityDataset data(1);
  for (int i = 0; i < 4000; ++i) data.add(std::vector<float>{0.0f}, 0, std::vector<float>{0.0f}, 1, 1, true);
  data.add(std::vector<float>{0.1f}, 0, std::vector<float>{0.1f}, 1, -1, true);
  const auto trained = [&](float hard_fraction, int* hard_rows) {
    FeasibilityConfig config;
    config.hidden = {16};
    config.learning_rate = 3e-3f;
    config.batch_size = 32;
    config.hard_fraction = hard_fraction;
    return trainedOnOneInput(data, 1, config, 5, 1500, 0.1f, hard_rows)[0];
  };
  int uniform_hard = -1, hard = -1;
  EXPECT_GT(trained(0.0f, &uniform_hard), 0.0f) << "uniform sampling leaves the rare row feasible-looking";
  EXPECT_EQ(uniform_hard, 0);
  EXPECT_LT(trained(0.25f, &hard), 0.0f);
  EXPECT_EQ(hard, 1) << "only the rare row is wrong on the dangerous side";
}

TEST(FeasibilityEstimator, ARareOperatingRegionIsLearnedFromItsShareOfTheMinibatch) {
  // 4000 rows at x = 0 are other nodes' (target 1); 8 rows at x = 0.1 are this
  // node's operating region, where action 0 ends in a terminal failure (-0.8).
  // Uniformly they are 1 sample in 500, and Q(0.1, 0) stays near its neighbours'
  // 1; with a quarter of each minibatch from the operating rows it is learned.
  FeasibilityDataset data(1);
  for (int i = 0; i < 4000; ++i) data.add(std::vector<float>{0.0f}, 0, std::vector<float>{0.0f}, 1, 1, true);
  for (int i = 0; i < 8; ++i) data.add(std::vector<float>{0.1f}, 0, std::vector<float>{0.1f}, 1, -1, true, true);
  ASSERT_EQ(data.operatingRows().size(), 8u);
  EXPECT_EQ(data.operatingRows().front(), 4000);
  const auto trained = [&](float operating_fraction) {
    FeasibilityConfig config;
    config.hidden = {16};
    config.learning_rate = 3e-3f;
    config.batch_size = 32;
    config.operating_fraction = operating_fraction;
    return trainedOnOneInput(data, 1, config, 5, 1500, 0.1f)[0];
  };
  EXPECT_GT(trained(0.0f), 0.0f) << "drawn uniformly, the operating rows are outweighed";
  EXPECT_LT(trained(0.25f), -0.5f);
}

TEST(FeasibilityEstimator, ARareFinishIsLearnedFromItsShareOfTheMinibatch) {
  // One row ends its episode inside C (x = 0.5: a placement, target 1) among 20,000
  // failures of the same action at x = -0.5 (target 0.1 - 0.9 = -0.8), which drawn
  // uniformly it hardly ever meets; the finishing share draws it into every minibatch.
  FeasibilityDataset data(1);
  data.add(std::vector<float>{0.5f}, 0, std::vector<float>{0.5f}, 1, 1, true);
  for (int i = 0; i < 20000; ++i) data.add(std::vector<float>{-0.5f}, 0, std::vector<float>{-0.5f}, 1, -1, true);
  ASSERT_EQ(data.finishingRows(), std::vector<int>{0});
  ASSERT_EQ(data.boundaryRows().size(), 20000u);
  for (const float share : {0.0f, 0.25f}) {
    FeasibilityConfig config;
    config.hidden = {8};
    config.learning_rate = 1e-2f;
    config.batch_size = 64;
    config.finishing_fraction = share;
    const float v = trainedOnOneInput(data, 1, config, 1, 400, 0.5f)[0];
    if (share > 0) {
      EXPECT_GT(v, 0.9f);
    } else {
      EXPECT_LT(v, 0.0f) << "the set-up: drawn uniformly the finish is outweighed";
    }
  }
}

TEST(FeasibilityEstimator, AnExpectileOutsideZeroToOneOrSharesAboveTheBatchAreRejected) {
  FeasibilityConfig config;
  for (const float k : {0.0f, 1.0f, -0.2f, std::numeric_limits<float>::quiet_NaN()}) {
    config.expectile = k;
    EXPECT_THROW(FeasibilityEstimator(1, 2, config, 1), std::invalid_argument) << k;
  }
  config.expectile = 0.5f;
  config.boundary_fraction = 0.5f;
  config.hard_fraction = 0.6f;  // more than the whole minibatch
  EXPECT_THROW(FeasibilityEstimator(1, 2, config, 1), std::invalid_argument);
  config.hard_fraction = 0.25f;
  config.operating_fraction = 0.5f;  // with the other two, more than the whole minibatch
  EXPECT_THROW(FeasibilityEstimator(1, 2, config, 1), std::invalid_argument);
  config.operating_fraction = 0.25f;
  EXPECT_NO_THROW(FeasibilityEstimator(1, 2, config, 1));
  config.finishing_fraction = 0.1f;  // with the other three, more than the whole minibatch
  EXPECT_THROW(FeasibilityEstimator(1, 2, config, 1), std::invalid_argument);
  config.operating_fraction = 0.15f;
  EXPECT_NO_THROW(FeasibilityEstimator(1, 2, config, 1));
}

TEST(FeasibilityDataset, BadRowsAreRejectedAndLeaveTheDataUnchanged) {
  FeasibilityDataset data(2);
  EXPECT_THROW(data.add(std::vector<float>{1}, 0, std::vector<float>{1, 2}, 1, 1, false), std::invalid_argument);
  EXPECT_THROW(data.add(std::vector<float>{1, 2}, 0, std::vector<float>{1, 2}, 0, 1, false), std::invalid_argument);
  EXPECT_THROW(data.add(std::vector<float>{1, std::nanf("")}, 0, std::vector<float>{1, 2}, 1, 1, false), std::invalid_argument);
  EXPECT_EQ(data.size(), 0);
}

TEST(FeasibilityMask, ThresholdFallbackAndPriorityIntersection) {
  std::vector<std::uint64_t> mask(2);
  std::vector<float> q(70, -1.0f);
  q[3] = 0.5f;
  q[65] = 0.0f;  // exactly the threshold counts as feasible
  MaskOutcome out = feasibilityMask(q, 0.0f, mask);
  EXPECT_EQ(out.allowed, 2);
  EXPECT_FALSE(out.fallback);
  EXPECT_EQ(mask[0], std::uint64_t{1} << 3);
  EXPECT_EQ(mask[1], std::uint64_t{1} << 1);

  // Nothing feasible: the least-bad action is allowed, and the fallback counted.
  std::vector<float> bad(70, -0.5f);
  bad[40] = -0.1f;
  out = feasibilityMask(bad, 0.0f, mask);
  EXPECT_TRUE(out.fallback);
  EXPECT_EQ(out.allowed, 1);
  EXPECT_EQ(mask[0], std::uint64_t{1} << 40);

  // Priority: the first constraint allows {3, 65}; a second that prefers 40 can only
  // choose among what the first allows.
  feasibilityMask(q, 0.0f, mask);
  std::vector<float> second(70, -1.0f);
  second[40] = 1.0f;
  second[65] = -0.2f;
  second[3] = -0.3f;
  out = intersectFeasibilityMask(second, 0.0f, mask);
  EXPECT_TRUE(out.fallback);
  EXPECT_EQ(mask[0], 0u);
  EXPECT_EQ(mask[1], std::uint64_t{1} << 1);
}
