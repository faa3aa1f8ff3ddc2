// The number of worker threads the parallel stages run on, for per-thread figures.
#pragma once

#include <algorithm>
#include <cstddef>

#include <tbb/global_control.h>
#include <tbb/task_arena.h>

namespace lcgi {

/// The arena's threads, unless a tbb::global_control (lcgi --threads) allows fewer.
/// (tbb::info::default_concurrency and this_task_arena::max_concurrency ignore that limit.)
inline int WorkerThreads() {
  return static_cast<int>(std::min<size_t>(
      static_cast<size_t>(tbb::this_task_arena::max_concurrency()),
      tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism)));
}

}  // namespace lcgi
