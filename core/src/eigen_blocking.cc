#include "riskmpc/core/eigen_blocking.h"

#include <Eigen/Core>
#include <mutex>

namespace riskmpc {

bool PinEigenBlocking() {
  static std::once_flag once;
  std::call_once(once, [] {
    Eigen::setCpuCacheSizes(kPinnedEigenL1CacheSize, kPinnedEigenL2CacheSize,
                            kPinnedEigenL3CacheSize);
  });
  return true;
}

}  // namespace riskmpc
