// Fixed cache sizes for Eigen's blocked matrix products, so that riskmpc's
// results do not depend on the CPU's caches.
//
// Eigen splits the inner dimension of a matrix product, and of the blocked
// QR, Cholesky and triangular solves built on products, into blocks sized
// from the L1 cache that it reads off the CPU. Another split sums in another
// order: two CPUs with different L1 caches round differently, and the closed
// loop amplifies the difference. Built for AVX2, Eigen splits products deeper
// than 248 with a 32 KiB L1 cache and deeper than 376 with 48 KiB; the
// closed loop's solves have products whose split differs between the two.
// riskmpc therefore sets Eigen's cache sizes once, during static
// initialisation of its core, learning and solvers libraries (before main,
// before any thread), to the values below. The setting is one object in the
// program (a unique symbol): riskmpc's code, Ceres (Debian's CMake package
// links its static library, built for SSE2: it splits products deeper than
// 504 with a 32 KiB L1 and 760 with 48 KiB) and the program's own Eigen
// products all follow it. A Ceres shared library keeps a private copy, which
// riskmpc cannot reach.
//
//   riskmpc::PinEigenBlocking();  // idempotent; riskmpc's libraries call it
//   assert(Eigen::l1CacheSize() == riskmpc::kPinnedEigenL1CacheSize);
#ifndef RISKMPC_CORE_EIGEN_BLOCKING_H_
#define RISKMPC_CORE_EIGEN_BLOCKING_H_

#include <cstddef>

namespace riskmpc {

// L1 48 KiB and L2 1 MiB: the caches of the CPU that computed riskmpc's
// published results. Only L1 changes values (it sets the depth of the
// product blocks; L2 and L3 only group rows and columns). With these three
// (L3: what Eigen reads on an AMD Zen 3), a Zen 3, whose L1 and L2 are
// smaller, reproduced the published 20-seed ablation to the bit
// (docs/reliability.md, "Across CPUs").
constexpr std::ptrdiff_t kPinnedEigenL1CacheSize = 48 * 1024;
constexpr std::ptrdiff_t kPinnedEigenL2CacheSize = 1024 * 1024;
constexpr std::ptrdiff_t kPinnedEigenL3CacheSize = 256 * 1024 * 1024;

// Sets Eigen's cache sizes to the values above, once per process (later
// calls do nothing). Returns true, so that a namespace-scope constant can
// call it during static initialisation.
bool PinEigenBlocking();

}  // namespace riskmpc

#endif  // RISKMPC_CORE_EIGEN_BLOCKING_H_
