#include "support/allocation_counter.hpp"

#include <execinfo.h>
#include <sys/prctl.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <new>

namespace divcam::test_support {
namespace {

constexpr int kThreads = 64;
constexpr int kStacks = 8;
constexpr int kDepth = 24;
constexpr std::size_t kName = 16;  // a thread name's size with its NUL (PR_GET_NAME)

struct ThreadCount {
  std::atomic<bool> used{false};
  char name[kName]{};
  std::atomic<std::uint64_t> count{0};
};

struct Stack {
  char thread[kName]{};
  void* frames[kDepth]{};
  int depth = 0;
};

std::atomic<bool> g_counting{false};
std::atomic<std::uint64_t> g_total{0};
ThreadCount g_threads[kThreads];
std::atomic_flag g_table_lock = ATOMIC_FLAG_INIT;
char g_stack_prefix[kName]{};
Stack g_stacks[kStacks];
std::atomic<int> g_stack_count{0};
thread_local bool t_inside = false;  // backtrace() and prctl() must not count themselves

void count_allocation() {
  if (!g_counting.load(std::memory_order_relaxed) || t_inside) return;
  t_inside = true;
  g_total.fetch_add(1, std::memory_order_relaxed);
  char name[kName]{};
  prctl(PR_GET_NAME, name);
  ThreadCount* entry = nullptr;
  while (g_table_lock.test_and_set(std::memory_order_acquire)) {
  }
  for (auto& t : g_threads) {
    if (!t.used.load(std::memory_order_relaxed)) {
      std::memcpy(t.name, name, sizeof name);
      t.used.store(true, std::memory_order_relaxed);
      entry = &t;
      break;
    }
    if (std::strcmp(t.name, name) == 0) {
      entry = &t;
      break;
    }
  }
  g_table_lock.clear(std::memory_order_release);
  if (entry) entry->count.fetch_add(1, std::memory_order_relaxed);
  if (g_stack_prefix[0] != '\0' && std::strncmp(name, g_stack_prefix, std::strlen(g_stack_prefix)) == 0) {
    const int i = g_stack_count.fetch_add(1);
    if (i < kStacks) {
      std::memcpy(g_stacks[i].thread, name, sizeof name);
      g_stacks[i].depth = backtrace(g_stacks[i].frames, kDepth);
    }
  }
  t_inside = false;
}

}  // namespace

void start_counting() {
  g_counting = false;
  g_total = 0;
  for (auto& t : g_threads) t.count = 0;
  g_stack_count = 0;
  g_counting = true;
}

void stop_counting() { g_counting = false; }

std::uint64_t allocations() { return g_total.load(); }

std::uint64_t allocations_in(std::string_view thread) {
  for (const auto& t : g_threads)
    if (t.used.load() && thread == t.name) return t.count.load();
  return 0;
}

std::string allocations_by_thread() {
  std::string out;
  for (const auto& t : g_threads)
    if (t.used.load() && t.count.load() > 0)
      out += std::string("  ") + t.name + ": " + std::to_string(t.count.load()) + "\n";
  return out.empty() ? "  none\n" : out;
}

void keep_stacks_of_threads(std::string_view prefix) {
  void* prime[1];
  backtrace(prime, 1);  // loads libgcc's unwinder now, not inside the allocator
  const std::size_t n = std::min(prefix.size(), kName - 1);
  std::memcpy(g_stack_prefix, prefix.data(), n);
  g_stack_prefix[n] = '\0';
}

void print_stacks() {
  const int n = std::min(g_stack_count.load(), kStacks);
  for (int i = 0; i < n; ++i) {
    std::fprintf(stderr, "allocation %d in %s:\n", i + 1, g_stacks[i].thread);
    backtrace_symbols_fd(g_stacks[i].frames, g_stacks[i].depth, STDERR_FILENO);
  }
}

}  // namespace divcam::test_support

using divcam::test_support::count_allocation;

#if DIVCAM_COUNTS_MALLOC
// glibc's allocator under its internal names; these definitions interpose on the public
// ones for the whole process and only count.
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void* __libc_valloc(std::size_t);
void* __libc_pvalloc(std::size_t);
void __libc_free(void*);

void* malloc(std::size_t size) {
  count_allocation();
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) {
  count_allocation();
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) {
  count_allocation();
  return __libc_realloc(p, size);
}
void* memalign(std::size_t alignment, std::size_t size) {
  count_allocation();
  return __libc_memalign(alignment, size);
}
void* aligned_alloc(std::size_t alignment, std::size_t size) {
  count_allocation();
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t size) {
  if (alignment % sizeof(void*) != 0 || (alignment & (alignment - 1)) != 0) return EINVAL;
  count_allocation();
  void* p = __libc_memalign(alignment, size);
  if (!p) return ENOMEM;
  *out = p;
  return 0;
}
void* valloc(std::size_t size) {
  count_allocation();
  return __libc_valloc(size);
}
void* pvalloc(std::size_t size) {
  count_allocation();
  return __libc_pvalloc(size);
}
void free(void* p) { __libc_free(p); }
}
#else
// operator new over the sanitizer's malloc, and delete to match (the sanitizer's own
// operator delete would report a malloc'd block as an allocation-deallocation mismatch).
namespace {
void* counted_new(std::size_t size) {
  count_allocation();
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* counted_aligned_new(std::size_t size, std::align_val_t alignment) {
  count_allocation();
  const std::size_t a = static_cast<std::size_t>(alignment);
  if (void* p = std::aligned_alloc(a, (size + a - 1) / a * a)) return p;
  throw std::bad_alloc();
}
void* counted_new_or_null(std::size_t size) noexcept {
  try {
    return counted_new(size);
  } catch (const std::bad_alloc&) {
    return nullptr;
  }
}
}  // namespace

void* operator new(std::size_t size) { return counted_new(size); }
void* operator new[](std::size_t size) { return counted_new(size); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept { return counted_new_or_null(size); }
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept { return counted_new_or_null(size); }
void* operator new(std::size_t size, std::align_val_t alignment) { return counted_aligned_new(size, alignment); }
void* operator new[](std::size_t size, std::align_val_t alignment) { return counted_aligned_new(size, alignment); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
#endif
