// Counts the process's heap allocations, by the name of the thread that makes them: what
// the tests of "no allocation per frame in steady state" measure with.
//
// Linking allocation_counter.cpp into a test binary replaces the process's allocator with
// counting versions that forward to glibc's own: malloc and the rest of the set glibc
// documents for replacement (calloc, realloc, memalign, posix_memalign, aligned_alloc,
// valloc, pvalloc, free). That sees everything: C++'s operator new calls malloc, and so
// does cv::Mat (cv::fastMalloc). AddressSanitizer owns malloc itself; under it only
// operator new and delete are replaced, and C allocations go uncounted (kCountsMalloc).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#if defined(__SANITIZE_ADDRESS__)
#define DIVCAM_COUNTS_MALLOC 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define DIVCAM_COUNTS_MALLOC 0
#endif
#endif
#ifndef DIVCAM_COUNTS_MALLOC
#define DIVCAM_COUNTS_MALLOC 1
#endif

namespace divcam::test_support {

// True when the malloc family is counted; false when only operator new is.
inline constexpr bool kCountsMalloc = DIVCAM_COUNTS_MALLOC;

// Zeroes every count (and the kept call stacks), then counts until stop_counting().
void start_counting();
void stop_counting();

// Allocations counted, in every thread / in the threads named `thread`.
std::uint64_t allocations();
std::uint64_t allocations_in(std::string_view thread);
// "  NAME: N" per thread that allocated, one a line ("  none" when none did).
std::string allocations_by_thread();

// The call stacks of the first few allocations counted in threads whose name starts with
// `prefix` are kept (none unless asked for); print_stacks() writes them to stderr
// (symbolize with addr2line -e BINARY when names are missing).
void keep_stacks_of_threads(std::string_view prefix);
void print_stacks();

}  // namespace divcam::test_support
