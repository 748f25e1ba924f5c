// SPDX-License-Identifier: Apache-2.0
// Counts heap allocations made by one thread: how the allocation-free frame path is checked.
#pragma once

namespace edgetrack {

/// Linking alloc_counter.cpp into a program replaces malloc, calloc, realloc, the aligned
/// allocators and operator new for the whole program; they forward to glibc's and, while the
/// calling thread has counting on, count the call. Off, the cost is one thread-local test.
/// Not for the daemon: for the benchmark tool and the tests that check the claim.
class AllocationCounter {
 public:
  /// Starts counting this thread's allocations from zero.
  static void start();
  /// Stops counting and returns the allocations counted since start(); -1 in a sanitizer build,
  /// where nothing is counted.
  static long stop();
};

}  // namespace edgetrack
