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

// The sizes of the CPU on which riskmpc's published results were computed
// (L1 48 KiB, L2 1 MiB; Eigen read 256 MiB of L3 there). Only L1 changes
// values: it sets the depth of the product blocks. The others change only how
// rows and columns are grouped.
constexpr std::ptrdiff_t kPinnedEigenL1CacheSize = 48 * 1024;
constexpr std::ptrdiff_t kPinnedEigenL2CacheSize = 1024 * 1024;
constexpr std::ptrdiff_t kPinnedEigenL3CacheSize = 256 * 1024 * 1024;

// Sets Eigen's cache sizes to the values above, once per process (later
// calls do nothing). Returns true, so that a namespace-scope constant can
// call it during static initialisation.
bool PinEigenBlocking();

}  // namespace riskmpc

#endif  // RISKMPC_CORE_EIGEN_BLOCKING_H_
