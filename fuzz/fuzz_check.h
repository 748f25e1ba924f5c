// SPDX-License-Identifier: Apache-2.0
// What every fuzz target shares: a property check that stops the fuzzer with a message.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <string>

namespace edgetrack::fuzz {

/// A broken property is a finding like a crash: print why and abort (libFuzzer saves the input).
inline void check(bool ok, const char* what, const std::string& detail = {}) {
  if (ok) return;
  std::fprintf(stderr, "fuzz check failed: %s\n%s\n", what, detail.c_str());
  std::abort();
}

}  // namespace edgetrack::fuzz
