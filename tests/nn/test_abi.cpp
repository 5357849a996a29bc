// Built without cbtrl::options, as a program outside the project would be: the
// flags that change the headers' ABI (-march and the sanitizers, which set how
// Eigen allocates) must come with the library itself, or a network made in the
// library is freed here with the wrong allocator.
#include <gtest/gtest.h>

#include <Eigen/Core>

#include "cbtrl/nn/abi.h"
#include "cbtrl/nn/mlp.h"

namespace nn = cbtrl::nn;

TEST(Abi, AProgramLinkingOnlyTheLibrarySeesItsEigenAlignment) { EXPECT_EQ(EIGEN_MAX_ALIGN_BYTES, nn::libraryEigenAlignBytes()); }

TEST(Abi, ANetworkMadeByTheLibraryIsUsedAndDestroyedHere) {
  for (int k = 0; k < 3; ++k) {
    nn::Mlp net(nn::mlpSpec(5, {16, 16}, 3, nn::Activation::Tanh, 1.0f), 7);
    nn::MlpCache cache;
    const nn::Matrix x = nn::Matrix::Constant(5, 4, 0.5f);
    const nn::Matrix y = net.forward(x, cache);
    ASSERT_EQ(y.rows(), 3);
    ASSERT_EQ(y.cols(), 4);
    EXPECT_TRUE(y.allFinite());
    EXPECT_FLOAT_EQ(y(0, 0), y(0, 3)) << "equal inputs, equal outputs";
  }
}
