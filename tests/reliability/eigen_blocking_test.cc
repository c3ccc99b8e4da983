// Eigen's product blocking is fixed before main, whatever the CPU's caches
// (riskmpc/core/eigen_blocking.h): this binary links riskmpc's solvers, whose
// static initialisation sets it.
#include "riskmpc/core/eigen_blocking.h"

#include <gtest/gtest.h>

#include <Eigen/Core>

namespace riskmpc {
namespace {

TEST(EigenBlocking, IsPinnedBeforeMainWhateverTheCpusCaches) {
  EXPECT_EQ(Eigen::l1CacheSize(), kPinnedEigenL1CacheSize);
  EXPECT_EQ(Eigen::l2CacheSize(), kPinnedEigenL2CacheSize);
  EXPECT_EQ(Eigen::l3CacheSize(), kPinnedEigenL3CacheSize);
}

TEST(EigenBlocking, SplitsTheProductsOfTheControlStepTheSameWayEverywhere) {
  // The depth of a product's blocks follows from L1 alone. With the pinned
  // 48 KiB a depth of 300 stays one block; with a 32 KiB L1, code built
  // for AVX2 would split it in two.
  Eigen::Index kc = 300, mc = 60, nc = 60;
  Eigen::internal::computeProductBlockingSizes<double, double>(kc, mc, nc,
                                                               Eigen::Index{1});
  EXPECT_EQ(kc, 300);
  PinEigenBlocking();  // a second call changes nothing
  EXPECT_EQ(Eigen::l1CacheSize(), kPinnedEigenL1CacheSize);
}

}  // namespace
}  // namespace riskmpc
