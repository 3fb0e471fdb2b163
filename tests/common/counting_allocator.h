// A counting replacement of malloc and operator new, and an interposed
// pthread_mutex_lock / trylock, for zero-allocation and no-lock tests.
// Counted: every allocation and every lock taken while g_counting is true
// (any thread) or while t_counting is true in the calling thread (one
// thread only, e.g. the real-time one beside a main thread that may
// allocate). It defines the replacement functions, so include it in exactly
// one file of a test binary (link ${CMAKE_DL_LIBS} for dlsym on older
// glibc). Off under ASan / TSan, whose own allocators must stay.
#pragma once

#include <dlfcn.h>
#include <pthread.h>

#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define I2A_COUNTING_ALLOCATOR 0
#else
#define I2A_COUNTING_ALLOCATOR 1
#endif

namespace {
std::atomic<bool> g_counting{false};
thread_local bool t_counting = false;
std::atomic<long> g_allocations{0};
std::atomic<long> g_locks{0};
inline bool counting() { return t_counting || g_counting.load(std::memory_order_relaxed); }
inline void note_allocation() {
  if (counting()) g_allocations.fetch_add(1, std::memory_order_relaxed);
}
inline void note_lock() {
  if (counting()) g_locks.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

#if I2A_COUNTING_ALLOCATOR
extern "C" {
void* __libc_malloc(size_t);
void* __libc_calloc(size_t, size_t);
void* __libc_realloc(void*, size_t);
void* __libc_memalign(size_t, size_t);
void __libc_free(void*);

void* malloc(size_t n) {
  note_allocation();
  return __libc_malloc(n);
}
void* calloc(size_t a, size_t b) {
  note_allocation();
  return __libc_calloc(a, b);
}
void* realloc(void* p, size_t n) {
  note_allocation();
  return __libc_realloc(p, n);
}
void* aligned_alloc(size_t alignment, size_t n) {
  note_allocation();
  return __libc_memalign(alignment, n);
}
int posix_memalign(void** out, size_t alignment, size_t n) {
  note_allocation();
  *out = __libc_memalign(alignment, n);
  return *out != nullptr ? 0 : 12;  // ENOMEM
}
void free(void* p) { __libc_free(p); }

using MutexFn = int (*)(pthread_mutex_t*);
MutexFn real_mutex_lock() {
  static MutexFn fn = reinterpret_cast<MutexFn>(dlsym(RTLD_NEXT, "pthread_mutex_lock"));
  return fn;
}
MutexFn real_mutex_trylock() {
  static MutexFn fn = reinterpret_cast<MutexFn>(dlsym(RTLD_NEXT, "pthread_mutex_trylock"));
  return fn;
}
int pthread_mutex_lock(pthread_mutex_t* m) {
  note_lock();
  return real_mutex_lock()(m);
}
int pthread_mutex_trylock(pthread_mutex_t* m) {
  note_lock();
  return real_mutex_trylock()(m);
}
}

void* operator new(size_t n) {
  note_allocation();
  void* p = __libc_malloc(n == 0 ? 1 : n);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
void* operator new[](size_t n) { return operator new(n); }
void* operator new(size_t n, std::align_val_t a) {
  note_allocation();
  void* p = __libc_memalign(static_cast<size_t>(a), n == 0 ? 1 : n);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
void* operator new[](size_t n, std::align_val_t a) { return operator new(n, a); }
void* operator new(size_t n, const std::nothrow_t&) noexcept {
  note_allocation();
  return __libc_malloc(n == 0 ? 1 : n);
}
void* operator new[](size_t n, const std::nothrow_t&) noexcept { return operator new(n, std::nothrow); }
void operator delete(void* p) noexcept { __libc_free(p); }
void operator delete[](void* p) noexcept { __libc_free(p); }
void operator delete(void* p, size_t) noexcept { __libc_free(p); }
void operator delete[](void* p, size_t) noexcept { __libc_free(p); }
void operator delete(void* p, std::align_val_t) noexcept { __libc_free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { __libc_free(p); }
void operator delete(void* p, size_t, std::align_val_t) noexcept { __libc_free(p); }
void operator delete[](void* p, size_t, std::align_val_t) noexcept { __libc_free(p); }
#endif
