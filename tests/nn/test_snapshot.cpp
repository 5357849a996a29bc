#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "cbtrl/nn/adam.h"
#include "cbtrl/nn/mlp.h"

using namespace cbtrl::nn;

namespace {
MlpSpec smallSpec() { return MlpSpec{.inputs = 4, .hidden = {8, 8}, .outputs = 25}; }
}  // namespace

TEST(ParameterSnapshot, EncodeDecodeRoundTripIsBitExact) {
  Mlp a(smallSpec(), 1);
  const ParameterSnapshot s = a.snapshot(17);
  const auto bytes = encodeSnapshot(s);
  const ParameterSnapshot back = decodeSnapshot(bytes);
  EXPECT_EQ(back.version, 17u);
  EXPECT_EQ(back.signature, a.signature());
  ASSERT_EQ(back.values.size(), s.values.size());
  EXPECT_EQ(std::memcmp(back.values.data(), s.values.data(), 4 * s.values.size()), 0);

  Mlp b(smallSpec(), 2);
  b.load(back);
  EXPECT_EQ(std::memcmp(b.parameters().data(), a.parameters().data(), 4 * s.values.size()), 0);
  MlpCache ca, cb;
  const Matrix x = Matrix::Random(4, 3);
  EXPECT_EQ(a.forward(x, ca), b.forward(x, cb));
}

TEST(ParameterSnapshot, ASnapshotWithoutValuesRoundTrips) {
  // A feasibility training state's first snapshot carries only its version (the
  // update count); decoding it once passed a null pointer to memcpy (UBSan).
  const ParameterSnapshot empty{22140, "feasibility training state 1", {}};
  const ParameterSnapshot back = decodeSnapshot(encodeSnapshot(empty));
  EXPECT_EQ(back.version, 22140u);
  EXPECT_EQ(back.signature, empty.signature);
  EXPECT_TRUE(back.values.empty());
}

TEST(ParameterSnapshot, WrongShapeIsAnErrorAndLeavesTheNetworkUnchanged) {
  Mlp a(smallSpec(), 1);
  Mlp other(MlpSpec{.inputs = 4, .hidden = {8}, .outputs = 25}, 1);
  const std::vector<float> before(a.parameters().begin(), a.parameters().end());
  try {
    a.load(other.snapshot(1));
    FAIL();
  } catch (const SnapshotError& e) {
    EXPECT_NE(std::string(e.what()).find("mlp 4-8t-25i"), std::string::npos) << e.what();
  }
  ParameterSnapshot s = a.snapshot(1);
  s.values.pop_back();
  EXPECT_THROW(a.load(s), SnapshotError);
  s = a.snapshot(1);
  s.values[3] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(a.load(s), SnapshotError);
  EXPECT_TRUE(std::equal(before.begin(), before.end(), a.parameters().begin()));
}

TEST(ParameterSnapshot, CorruptOrForeignBytesAreNamedErrors) {
  Mlp a(smallSpec(), 1);
  auto bytes = encodeSnapshot(a.snapshot(5));
  const auto message = [](std::vector<std::uint8_t> b) {
    try {
      decodeSnapshot(b);
    } catch (const SnapshotError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  auto flipped = bytes;
  flipped[60] ^= 0x40;
  EXPECT_NE(message(flipped).find("checksum"), std::string::npos);
  auto truncated = bytes;
  truncated.resize(bytes.size() / 2);
  EXPECT_NE(message(truncated).find("truncated"), std::string::npos);
  auto foreign = bytes;
  foreign[0] = 'X';
  EXPECT_NE(message(foreign).find("bad magic"), std::string::npos);
  auto future = bytes;
  future[8] = 2;  // format version
  EXPECT_NE(message(future).find("format version 2 is not supported"), std::string::npos);
  EXPECT_NE(message({}).find("truncated"), std::string::npos);
}

TEST(Adam, MinimisesAQuadraticAndClipsTheGradient) {
  std::vector<float> p = {3.0f, -2.0f};
  Adam adam(2, AdamConfig{.learning_rate = 0.1f});
  for (int i = 0; i < 500; ++i) {
    const std::vector<float> g = {2 * (p[0] - 1), 2 * (p[1] + 1)};  // minimum at (1, -1)
    adam.step(p, g);
  }
  EXPECT_NEAR(p[0], 1.0f, 1e-2f);
  EXPECT_NEAR(p[1], -1.0f, 1e-2f);

  // With clipping, the first step's size is lr whatever the gradient's scale.
  std::vector<float> q = {0.0f};
  Adam clipped(1, AdamConfig{.learning_rate = 0.5f, .max_grad_norm = 1.0f});
  EXPECT_FLOAT_EQ(clipped.step(q, std::vector<float>{1000.0f}), 1000.0f);
  EXPECT_NEAR(q[0], -0.5f, 1e-4f);
  EXPECT_THROW(clipped.step(q, std::vector<float>{std::nanf("")}), std::runtime_error);
}
