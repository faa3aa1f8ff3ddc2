// libFuzzer target: the bytes of a cache file through lcgi::LoadCache. Random bytes would
// almost never get past the two checksums, so both are recomputed over the fuzzed bytes first
// (XXH64 of the payload at offset 40, of the header's first 48 bytes at offset 48) unless the
// input ends in "RAW": the structure checks behind them are what is fuzzed. Bad input must end
// in lcgi::Error; anything else is a bug. The loaded result is used the way the runtime uses it.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

#include "fuzz_util.h"
#include "lcgi/precompute/cache.h"
#include "lcgi/util/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::string bytes(reinterpret_cast<const char*>(data), size);
  if (bytes.size() >= 3 && bytes.compare(bytes.size() - 3, 3, "RAW") == 0) {
    bytes.resize(bytes.size() - 3);
  } else if (bytes.size() >= 64) {
    const auto* p = reinterpret_cast<const uint8_t*>(bytes.data());
    const uint64_t payload = lcgi::Hash64({p + 64, bytes.size() - 64});
    std::memcpy(bytes.data() + 40, &payload, 8);
    const uint64_t header = lcgi::Hash64({p, 48});
    std::memcpy(bytes.data() + 48, &header, 8);
  }
  const std::filesystem::path path = lcgi::fuzz::ScratchFolder("cache") / "fuzz.lcgi";
  lcgi::fuzz::WriteExactly(path, bytes);
  try {
    lcgi::CacheInfo info;
    const lcgi::Precomputed pre = lcgi::LoadCache(path.string(), {}, &info);
    // Follow every link the loader promised to have checked.
    uint64_t sum = 0;
    for (const lcgi::LightTree* tree : {&pre.sphereTree, &pre.boxTree}) {
      for (const lcgi::TreeNode& n : tree->nodes)
        if (!n.IsLeaf()) sum += tree->nodes[n.left].count + tree->nodes[n.right].count;
      for (uint32_t i = 0; i < tree->order.size(); ++i)
        sum += pre.vpls[tree->order[i]].position.x > 0;
      for (uint32_t leaf : tree->leafNode) sum += tree->nodes[leaf].count;
    }
    for (uint32_t r = 0; r < pre.visibility.rows(); ++r)
      sum += pre.visibility.Row(r).CountInRange(0, pre.visibility.cols());
    if (pre.visibility.rows() != pre.points.size() || pre.visibility.cols() != pre.vpls.size())
      __builtin_trap();
    (void)sum;
  } catch (const lcgi::Error&) {
  }
  return 0;
}
