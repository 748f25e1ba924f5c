// SPDX-License-Identifier: Apache-2.0
// Counts heap allocations made by one thread: how the allocation-free frame path is checked.
#include "common/alloc_counter.h"

#include <cerrno>
#include <cstddef>
#include <new>

// A sanitizer brings its own malloc, which a second replacement would bypass: under one
// (EDGETRACK_SANITIZE, EDGETRACK_TSAN, EDGETRACK_FUZZ) nothing is replaced and stop() says -1, so
// a test that counts fails instead of passing on a count of zero. tools/sanitize.sh leaves those
// tests out.
#ifdef EDGETRACK_NO_ALLOC_COUNTER

namespace edgetrack {
void AllocationCounter::start() {}
long AllocationCounter::stop() { return -1; }
}  // namespace edgetrack

#else

extern "C" {
void* __libc_malloc(size_t);
void* __libc_calloc(size_t, size_t);
void* __libc_realloc(void*, size_t);
void __libc_free(void*);
void* __libc_memalign(size_t, size_t);
}

namespace {
thread_local bool tCounting = false;
thread_local long tCount = 0;
inline void count() {
  if (tCounting) ++tCount;
}
}  // namespace

namespace edgetrack {
void AllocationCounter::start() {
  tCount = 0;
  tCounting = true;
}
long AllocationCounter::stop() {
  tCounting = false;
  return tCount;
}
}  // namespace edgetrack

extern "C" {
void* malloc(size_t n) {
  count();
  return __libc_malloc(n);
}
void* calloc(size_t n, size_t m) {
  count();
  return __libc_calloc(n, m);
}
void* realloc(void* p, size_t n) {
  count();
  return __libc_realloc(p, n);
}
void free(void* p) { __libc_free(p); }
void* memalign(size_t a, size_t n) {
  count();
  return __libc_memalign(a, n);
}
void* aligned_alloc(size_t a, size_t n) {
  count();
  return __libc_memalign(a, n);
}
int posix_memalign(void** out, size_t a, size_t n) {
  count();
  *out = __libc_memalign(a, n);
  return *out != nullptr ? 0 : ENOMEM;
}
}

void* operator new(size_t n) {
  void* p = malloc(n);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
void* operator new[](size_t n) { return operator new(n); }
void* operator new(size_t n, std::align_val_t a) {
  void* p = memalign(static_cast<size_t>(a), n);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
void* operator new[](size_t n, std::align_val_t a) { return operator new(n, a); }
void operator delete(void* p) noexcept { free(p); }
void operator delete[](void* p) noexcept { free(p); }
void operator delete(void* p, size_t) noexcept { free(p); }
void operator delete[](void* p, size_t) noexcept { free(p); }
void operator delete(void* p, std::align_val_t) noexcept { free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { free(p); }

#endif  // EDGETRACK_NO_ALLOC_COUNTER
