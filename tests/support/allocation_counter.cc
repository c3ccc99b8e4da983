#include "allocation_counter.h"

#include <cstddef>

#if defined(__SANITIZE_ADDRESS__)
#define RISKMPC_TEST_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define RISKMPC_TEST_ASAN 1
#endif
#endif

namespace riskmpc {
namespace testing_support {
namespace {
// The live counter of this thread: a plain pointer in static TLS, so that
// reading it inside malloc allocates nothing.
thread_local long* t_count = nullptr;
}  // namespace

#if defined(RISKMPC_TEST_ASAN)
bool AllocationCountingAvailable() { return false; }
#else
bool AllocationCountingAvailable() { return true; }
#endif

AllocationCounter::AllocationCounter() { t_count = &count_; }
AllocationCounter::~AllocationCounter() { t_count = nullptr; }

}  // namespace testing_support
}  // namespace riskmpc

#if !defined(RISKMPC_TEST_ASAN)
// glibc's own entry points, which its malloc, calloc and realloc call.
extern "C" void* __libc_malloc(std::size_t size);
extern "C" void* __libc_calloc(std::size_t count, std::size_t size);
extern "C" void* __libc_realloc(void* p, std::size_t size);

namespace {
inline void Count() {
  using riskmpc::testing_support::t_count;
  if (t_count != nullptr) ++*t_count;
}
}  // namespace

extern "C" void* malloc(std::size_t size) {
  Count();
  return __libc_malloc(size);
}
extern "C" void* calloc(std::size_t count, std::size_t size) {
  Count();
  return __libc_calloc(count, size);
}
extern "C" void* realloc(void* p, std::size_t size) {
  Count();
  return __libc_realloc(p, size);
}
#endif
