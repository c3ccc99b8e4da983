// Counts the heap allocations of the current thread, for tests that hold a
// loop to allocating nothing. The test binary that links
// allocation_counter.cc interposes glibc's malloc, calloc and realloc (and
// with them operator new and Eigen's allocations, which call malloc); under
// AddressSanitizer, which interposes them itself, counting is unavailable.
//
//   RISKMPC_SKIP_UNLESS_ALLOCATIONS_COUNTED();
//   testing_support::AllocationCounter counter;
//   problem.Evaluate(...);
//   EXPECT_EQ(counter.count(), 0);
#ifndef RISKMPC_TESTS_SUPPORT_ALLOCATION_COUNTER_H_
#define RISKMPC_TESTS_SUPPORT_ALLOCATION_COUNTER_H_

namespace riskmpc {
namespace testing_support {

bool AllocationCountingAvailable();

// Counts this thread's allocations from construction to destruction; one
// counter at a time per thread.
class AllocationCounter {
 public:
  AllocationCounter();
  ~AllocationCounter();
  AllocationCounter(const AllocationCounter&) = delete;
  AllocationCounter& operator=(const AllocationCounter&) = delete;
  long count() const { return count_; }

 private:
  long count_ = 0;
};

}  // namespace testing_support
}  // namespace riskmpc

// Skips the calling GoogleTest test where allocations cannot be counted.
#define RISKMPC_SKIP_UNLESS_ALLOCATIONS_COUNTED()                 \
  if (!::riskmpc::testing_support::AllocationCountingAvailable()) \
  GTEST_SKIP() << "allocations cannot be counted under AddressSanitizer"

#endif  // RISKMPC_TESTS_SUPPORT_ALLOCATION_COUNTER_H_
