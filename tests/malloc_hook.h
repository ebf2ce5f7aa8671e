// tests/malloc_hook.h — replaces malloc and friends for a test program that counts allocations:
// each one calls the program's own periscope::test::countAllocation() (which decides whose
// allocation counts), then glibc's. Include it in exactly one file of a program, never in a
// sanitizer build (the sanitizers bring their own allocator).
#pragma once

#include <cerrno>
#include <cstddef>

extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);
}

namespace periscope::test {
// Defined by the program: called on every allocation, on the allocating thread.
void countAllocation();
}  // namespace periscope::test

extern "C" {
void* malloc(std::size_t n) {
  periscope::test::countAllocation();
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t size) {
  periscope::test::countAllocation();
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t n) {
  periscope::test::countAllocation();
  return __libc_realloc(p, n);
}
void* memalign(std::size_t align, std::size_t n) {
  periscope::test::countAllocation();
  return __libc_memalign(align, n);
}
void* aligned_alloc(std::size_t align, std::size_t n) {
  periscope::test::countAllocation();
  return __libc_memalign(align, n);
}
int posix_memalign(void** out, std::size_t align, std::size_t n) {
  periscope::test::countAllocation();
  void* p = __libc_memalign(align, n);
  if (!p) return ENOMEM;
  *out = p;
  return 0;
}
void free(void* p) {
  __libc_free(p);
}
}
