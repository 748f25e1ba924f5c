// SPDX-License-Identifier: Apache-2.0
// Count of heap allocations made through operator new in a test binary that links the counter.
#pragma once

namespace edgetrack::test {

/// Number of operator new calls since the program started (all threads).
long allocationCount();

}  // namespace edgetrack::test
