// A cheap monotonic tick count for per-stage timers read in hot loops: the time-stamp counter
// on x86 (invariant on every CPU this runs on), nanoseconds of steady_clock elsewhere. Ticks
// have no fixed unit: a caller converts them to seconds by timing the same span with
// steady_clock.
#pragma once

#include <chrono>
#include <cstdint>

#if defined(__x86_64__) || defined(__i386__)
#include <x86intrin.h>
#endif

namespace lcgi {

inline uint64_t Ticks() {
#if defined(__x86_64__) || defined(__i386__)
  return __rdtsc();
#else
  return static_cast<uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count());
#endif
}

}  // namespace lcgi
