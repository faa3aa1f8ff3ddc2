// Lightcuts: thesis Algorithm 1 with the visibility bound of §4.2.1 and the cluster bounds of
// bounds.h, receivers in Morton order, in parallel with oneTBB.
#include "lcgi/runtime/lightcuts.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cstring>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "lcgi/runtime/vplsoa.h"
#include "lcgi/util/error.h"
#include "lcgi/util/rng.h"

namespace lcgi {
namespace {

// A fixed-capacity binary max-heap of (bound, node); the slot after the last entry always holds
// -infinity so that the sift-down picks the larger child without a bounds branch.
class CutHeap {
 public:
  explicit CutHeap(uint32_t capacity) : key_(capacity + 2, -kInfinity), node_(capacity + 2, 0) {}

  [[nodiscard]] uint32_t size() const { return size_; }
  [[nodiscard]] float TopKey() const { return key_[0]; }
  [[nodiscard]] uint32_t TopNode() const { return node_[0]; }
  void Clear() {
    std::fill(key_.begin(), key_.begin() + size_ + 1, -kInfinity);
    size_ = 0;
  }
  void Push(float key, uint32_t node) {
    const uint32_t i = size_++;
    key_[size_] = -kInfinity;
    SiftUp(i, key, node);
  }
  // Floyd's pop: move the larger child up all the way to the bottom (a branch-free choice per
  // level), then sift the last entry up from that hole (usually a step or two).
  void Pop() {
    const uint32_t n = --size_;
    const float key = key_[n];
    const uint32_t node = node_[n];
    key_[n] = -kInfinity;
    uint32_t i = 0;
    for (uint32_t c = 1; c < n; c = 2 * i + 1) {
      c += key_[c + 1] > key_[c];  // the sentinel makes key_[n] safe to read
      key_[i] = key_[c];
      node_[i] = node_[c];
      i = c;
    }
    if (n > 0) SiftUp(i, key, node);
  }

 private:
  // Puts (key, node) into the hole at i, moving the smaller parents down.
  void SiftUp(uint32_t i, float key, uint32_t node) {
    while (i > 0) {
      const uint32_t p = (i - 1) >> 1;
      if (key_[p] >= key) break;
      key_[i] = key_[p];
      node_[i] = node_[p];
      i = p;
    }
    key_[i] = key;
    node_[i] = node;
  }

  std::vector<float> key_;
  std::vector<uint32_t> node_;
  uint32_t size_ = 0;
};

// An approximate max-queue of slots keyed by floats above a threshold t: buckets of half an
// octave of key / t (LIFO within a bucket), the largest non-empty one found from a bit mask.
// The group cut's keys are frozen when a node is added, so the order decides only how soon the
// running estimates are good, not which nodes are refined; keys <= t are kept aside, never
// popped (the push does not branch on the key).
class BucketQueue {
 public:
  static constexpr uint32_t kBuckets = 128;
  void Clear() {
    for (uint32_t w = 0; w < 3; ++w)
      for (uint64_t m = mask_[w]; m; m &= m - 1)
        bucket_[w * 64 + static_cast<uint32_t>(std::countr_zero(m))].clear();
    mask_[0] = mask_[1] = mask_[2] = 0;
    size_ = 0;
  }
  [[nodiscard]] uint32_t size() const { return size_; }
  /// Queues slot when ratio = key / t > 1 (infinity allowed), else keeps it aside (never
  /// popped, listed by AppendTo); without a branch on ratio.
  void Push(float ratio, uint32_t slot) {
    // Half octaves: the exponent and the first mantissa bit of ratio (> 1, so >= 0).
    const uint32_t q = std::min(kBuckets - 1, (std::bit_cast<uint32_t>(ratio) >> 22) - (127u << 1));
    const bool queued = ratio > 1.0f;
    const uint32_t b = queued ? q : kBuckets;
    bucket_[b].push_back(slot);
    mask_[b >> 6] |= uint64_t{1} << (b & 63);
    size_ += queued;
  }
  /// Removes and returns a slot of the largest non-empty bucket (size() > 0).
  uint32_t Pop() {
    const uint32_t w = mask_[1] ? 1 : 0;
    const uint32_t b = w * 64 + 63 - static_cast<uint32_t>(std::countl_zero(mask_[w]));
    const uint32_t slot = bucket_[b].back();
    bucket_[b].pop_back();
    if (bucket_[b].empty()) mask_[w] &= ~(uint64_t{1} << (b & 63));
    --size_;
    return slot;
  }
  /// Appends every queued and kept slot to out.
  void AppendTo(std::vector<uint32_t>& out) const {
    for (uint32_t w = 0; w < 3; ++w)
      for (uint64_t m = mask_[w]; m; m &= m - 1) {
        const auto& v = bucket_[w * 64 + static_cast<uint32_t>(std::countr_zero(m))];
        out.insert(out.end(), v.begin(), v.end());
      }
  }

 private:
  std::vector<uint32_t> bucket_[kBuckets + 1];
  uint64_t mask_[3] = {0, 0, 0};
  uint32_t size_ = 0;
};

struct Receiver {
  Vec3 x, n;
  BitRow row;
};

// The cluster's estimate: its representative light, exact for a single light.
inline Rgb Estimate(const CutNode& node, const Receiver& r, float clamp) {
  if (!r.row.Test(node.representative)) return {};
  float mg = bounds::LightMG<float>(node.repPosition, node.repNormal, r.x.x, r.x.y, r.x.z, r.n.x,
                                    r.n.y, r.n.z);
  if (clamp > 0) mg = std::min(mg, clamp);
  return node.intensity * mg;
}

// The cluster's error bound (luminance, W/m^2): I_C times the bound of M * G.
inline float ErrorBound(const CutNode& node, const ClusterGeometry& g, const Receiver& r,
                        const CutOptions& o) {
  float mg = o.bound == Bound::kSphere ? SphereBound(g, r.x, r.n) : BoxBound(g, r.x, r.n);
  if (o.clamp > 0) mg = std::min(mg, o.clamp);
  return node.luminance * mg;
}

struct Accum {
  double r = 0, g = 0, b = 0;
  void Add(Rgb c) { r += c.r, g += c.g, b += c.b; }
  void Sub(Rgb c) { r -= c.r, g -= c.g, b -= c.b; }
  [[nodiscard]] double Luminance() const { return 0.2126 * r + 0.7152 * g + 0.0722 * b; }
  [[nodiscard]] Rgb ToRgb() const {
    return Rgb(static_cast<float>(std::max(0.0, r)), static_cast<float>(std::max(0.0, g)),
               static_cast<float>(std::max(0.0, b)));
  }
};

class CutBuilder {
 public:
  CutBuilder(const TreeLighting& lighting, const CutOptions& options)
      : nodes_(lighting.nodes),
        geometry_(lighting.geometry),
        o_(options),
        heap_(options.maxCut + 2) {}

  uint64_t evaluated = 0, cutNodes = 0;

  // Thesis Algorithm 1 for one receiver.
  Rgb Cut(const Receiver& r) {
    heap_.Clear();
    Accum total;
    uint32_t cutSize = 0;
    uint32_t start = 0;
    if (o_.visibilityBound) {
      if (!Visible(start, r)) return {};
      start = SkipSingle(start, r);
    }
    Add(start, r, total, cutSize);
    Refine(r, total, cutSize);
    cutNodes += cutSize;
    return total.ToRgb();
  }

  // The refinement loop on the current heap: replace the node of largest bound by its children
  // while that bound exceeds tau times the estimate.
  void Refine(const Receiver& r, Accum& total, uint32_t& cutSize) {
    while (heap_.size() > 0 && cutSize < o_.maxCut) {
      if (heap_.TopKey() <= o_.tau * total.Luminance()) break;
      const uint32_t k = heap_.TopNode();
      heap_.Pop();
      total.Sub(Estimate(nodes_[k], r, o_.clamp));
      --cutSize;
      for (uint32_t c : {nodes_[k].left, nodes_[k].right}) {
        if (o_.visibilityBound) {
          if (!Visible(c, r)) continue;
          c = SkipSingle(c, r);
        }
        Add(c, r, total, cutSize);
      }
    }
  }

  CutHeap& heap() { return heap_; }

 private:
  [[nodiscard]] bool Visible(uint32_t k, const Receiver& r) const {
    return r.row.AnyInRange(nodes_[k].first, nodes_[k].first + nodes_[k].count);
  }
  // §4.2.1 single-child skip: while only one child has a visible light, descend to it.
  [[nodiscard]] uint32_t SkipSingle(uint32_t k, const Receiver& r) const {
    while (nodes_[k].left != kNoChild) {
      const bool l = Visible(nodes_[k].left, r), rr = Visible(nodes_[k].right, r);
      if (l && rr) break;
      k = l ? nodes_[k].left : nodes_[k].right;
    }
    return k;
  }
  void Add(uint32_t k, const Receiver& r, Accum& total, uint32_t& cutSize) {
    const CutNode& node = nodes_[k];
    ++evaluated;
    ++cutSize;
    total.Add(Estimate(node, r, o_.clamp));
    if (node.left == kNoChild) return;  // a single light is exact
    const float b = ErrorBound(node, geometry_[k], r, o_);
    if (b > 0) heap_.Push(b, k);  // a zero bound is exact too (no light reaches the receiver)
  }

  const std::vector<CutNode>& nodes_;
  const std::vector<ClusterGeometry>& geometry_;
  const CutOptions& o_;
  CutHeap heap_;
};

#if defined(LCGI_LANES16)
// CutOptions::exactLeaves, with 0 resolved for a tree of this many leaves.
uint32_t ExactLeaves(const CutOptions& o, uint32_t leaves) {
  if (o.exactLeaves) return o.exactLeaves;
  return std::clamp((1u << 21) / std::max(1u, leaves), 64u, 512u);
}

using lanes::F16;
using lanes::M16;

// How many receivers of a group must want a node refined for the shared cut to refine it
// (2 was measured: more receivers refine alone, 3x slower at 6.5k VPLs).
constexpr int kQuorum = 1;

// The largest and second largest of 16 lanes.
inline void TopTwo(F16 v, float* first, float* second) {
  alignas(64) float t[16];
  v.Store(t);
  float a = -kInfinity, b = -kInfinity;
  for (int k = 0; k < 16; ++k) {
    b = std::max(b, std::min(a, t[k]));
    a = std::max(a, t[k]);
  }
  *first = a;
  *second = b;
}

// Cut reuse over a group of 16 spatial neighbours (DESIGN.md "What makes the cuts small and
// cheap"): one cut is refined for the whole group, every node evaluated for the 16 receivers at
// once; a node is refined while its bound exceeds tau times the estimate for any receiver. Then
// each receiver checks the shared cut against its own final estimate and refines on its own
// (scalar Algorithm 1) where a bound is still too large, so every result meets the criterion.
class GroupCutter {
 public:
  GroupCutter(const TreeLighting& lighting, const CutOptions& options, ExactTermCache* terms,
              CutHistory* history)
      : history_(history),
        nodes_(lighting.nodes),
        geometry_(lighting.geometry),
        lights_(lighting.lights),
        exactLeaves_(ExactLeaves(options, lighting.lights.count)),
        o_(options),
        terms_(terms),
        scalar_(lighting, options) {}

  uint64_t evaluated = 0, cutNodes = 0, groupEvaluations = 0, refined = 0, exactLights = 0,
           exactStored = 0, startNodes = 0, boundEvaluations = 0;

  // Group g of a run of groups [.., end) that this thread cuts in order.
  void Run(const ReceiverGroups& groups, uint32_t g, uint32_t end,
           std::span<const SurfacePoint> receivers, const BitMatrix& visibility,
           std::span<Rgb> out) {
    const std::span<const uint32_t> js = groups.Members(g);
    const auto count = static_cast<uint32_t>(js.size());
    alignas(64) float px[16], py[16], pz[16], nx[16], ny[16], nz[16];
    for (uint32_t k = 0; k < 16; ++k) {
      const uint32_t j = js[std::min(k, count - 1)];  // a partial group repeats its last lane
      px[k] = receivers[j].position.x, py[k] = receivers[j].position.y;
      pz[k] = receivers[j].position.z;
      nx[k] = receivers[j].normal.x, ny[k] = receivers[j].normal.y, nz[k] = receivers[j].normal.z;
      points_[k] = &receivers[j];
    }
    group_ = g;
    lines_ = groups.Lines(g);
    nonZero_ = groups.NonZero(g);
    // The next group's rows stream into L2 while this group's cut runs (the cut reads its words
    // in no predictable order: without this, every first touch waits for memory). The
    // prefetches of the rows are spread over the refinement steps (issued back to back, each
    // waits for a free fill buffer) and the rest is issued when the next group starts.
    FinishPrefetch();
    if (g + 1 < groups.groups()) {
      const char* any = reinterpret_cast<const char*>(groups.NonZero(g + 1));
      for (size_t b = 0; b < size_t{groups.stride()} * 2; b += 64)
        _mm_prefetch(any + b, _MM_HINT_T1);
      // A group that starts from its last cut reads few of its rows' words (StartFrom
      // prefetches those): its rows are not streamed in. (Only a group of this thread's run is
      // looked at: another thread may be storing the next run's first group's cut.)
      if (!history_ || g + 1 >= end || history_->Start(g + 1).empty()) {
        prefetch_ = reinterpret_cast<const char*>(groups.Lines(g + 1));
        prefetchEnd_ = prefetch_ + size_t{groups.stride()} * sizeof(ReceiverGroups::WordLine);
      }
    }
    X = F16::Load(px), Y = F16::Load(py), Z = F16::Load(pz);
    NX = F16::Load(nx), NY = F16::Load(ny), NZ = F16::Load(nz);
    active_ = (1u << count) - 1;

    // 1. The shared cut.
    queue_.Clear();
    slots_ = 0;
    exact_.clear();
    kept_.clear();
    tl_ = F16(0.0f);
    fr_ = fg_ = fb_ = F16(0.0f);
    uint32_t vis = active_;  // of the root, node 0
    if (o_.visibilityBound) {
      vis = VisibleLanes(nodes_[0].first, nodes_[0].first + nodes_[0].count);
      if (vis == 0) {
        for (uint32_t k = 0; k < count; ++k) out[js[k]] = Rgb();
        return;
      }
    }
    uint32_t cutSize = 0;
    entries_.clear();
    entryBounds_.clear();
    const std::span<const uint32_t> start =
        history_ ? history_->Start(g) : std::span<const uint32_t>();
    if (start.empty() || start.size() > o_.maxCut) {
      Add(0, vis, cutSize);
    } else {
      StartFrom(start, cutSize);
    }
    while (queue_.size() > 0 && cutSize < o_.maxCut) {
      const uint32_t slot = queue_.Pop();
      Prefetch();
      const Slot& sl = slotInfo_[slot];
      const CutNode& node = nodes_[sl.node];
      tl_ = tl_ - F16::Load(SlotData(slot) + 16) * node.luminance;
      --cutSize;
      // §4.2.1 for the group: a child that no receiver of the group sees is skipped. Tested
      // when the node is refined, not when it is added (half the nodes added are never refined).
      const uint32_t split = node.first + node.leftCount;
      uint32_t lv = sl.vis, rv = sl.vis;
      if (o_.visibilityBound) {
        lv = VisibleLanes(node.first, split);
        rv = lv ? VisibleLanes(split, node.first + node.count) : sl.vis;  // all on the right
      }
      if (lv) Add(node.left, lv, cutSize);
      if (rv) Add(node.right, rv, cutSize);
    }
    queue_.AppendTo(kept_);  // when the cut reached maxCut
    if (history_) {
      for (const uint32_t slot : kept_) {
        const Slot& sl = slotInfo_[slot];
        Remember(sl.node, sl.small, KeepBound(F16::Load(SlotData(slot) + 32)), sl.vis, sl.repLanes);
      }
      history_->Store(g, entries_, entryBounds_);
    }
    // 2. Exact totals over the final shared cut (no cancellation from the refinement).
    F16 sr = fr_, sg = fg_, sb = fb_;
    SumExact(sr, sg, sb);
    for (const uint32_t slot : kept_) {
      const F16 mg = F16::Load(SlotData(slot) + 16);
      const Rgb& i = nodes_[slotInfo_[slot].node].intensity;
      sr = sr + mg * i.r, sg = sg + mg * i.g, sb = sb + mg * i.b;
    }
    alignas(64) float tr[16], tg[16], tb[16];
    sr.Store(tr), sg.Store(tg), sb.Store(tb);
    // 3. Per receiver: refine where the shared cut violates its own criterion.
    const F16 thr = (sr * 0.2126f + sg * 0.7152f + sb * 0.0722f) * o_.tau;
    uint32_t violating = 0;
    for (const uint32_t slot : kept_) violating |= (F16::Load(SlotData(slot)) > thr).Bits();
    violating &= active_;
    for (uint32_t k = 0; k < count; ++k) {
      if (!(violating >> k & 1u)) {
        out[js[k]] = Rgb(std::max(0.0f, tr[k]), std::max(0.0f, tg[k]), std::max(0.0f, tb[k]));
        cutNodes += cutSize;
        continue;
      }
      out[js[k]] = RefineLane(k, js[k], receivers, visibility, tr[k], tg[k], tb[k], cutSize);
    }
  }

 private:
  struct ExactRange {
    uint32_t begin, end;  // its lights
    uint32_t node;        // its cluster (no longer one once SumFromLights merged ranges)
  };
  struct Slot {
    uint32_t node;
    uint16_t vis;       // lanes that see a light of the node
    uint16_t repLanes;  // lanes that see its representative
    bool small;         // its bound is at most kSmall tau times the estimate for every receiver
  };
  // CutHistory: a node of the final cut whose bound (or term) is at most this fraction of tau
  // times the estimate may merge with its sibling for the next frame.
  static constexpr float kSmall = 0.25f;
  // 16 lanes each: the bound (times the intensity), M G of the representative, the bound of M G.
  static constexpr uint32_t kSlotFloats = 48;

  float* SlotData(uint32_t slot) { return &slotData_[size_t{slot} * kSlotFloats]; }

  // Cache lines of the next group's rows prefetched per refinement step (colourful, 16 receivers
  // per group: 8 lines = 1/4 of the rows' 2 lines per word after 1026 / 4 steps at 65k VPLs).
  static constexpr uint32_t kPrefetchLines = 8;
  void Prefetch() {
    for (uint32_t i = 0; i < kPrefetchLines && prefetch_ < prefetchEnd_; ++i, prefetch_ += 64)
      _mm_prefetch(prefetch_, _MM_HINT_T1);
  }
  void FinishPrefetch() {
    for (; prefetch_ < prefetchEnd_; prefetch_ += 64) _mm_prefetch(prefetch_, _MM_HINT_T1);
  }

  // The lanes with a bit of mask set in word w.
  [[nodiscard]] uint32_t TestWords(uint32_t w, uint64_t mask) const {
    const ReceiverGroups::WordLine& line = lines_[w];
#if defined(__AVX512F__)
    const __m512i m = _mm512_set1_epi64(static_cast<int64_t>(mask));
    return _mm512_test_epi64_mask(_mm512_load_si512(line.lane), m) |
           uint32_t{_mm512_test_epi64_mask(_mm512_load_si512(line.lane + 8), m)} << 8;
#else
    const __m256i m = _mm256_set1_epi64x(static_cast<int64_t>(mask)), zero = _mm256_setzero_si256();
    uint32_t none = 0;  // bit k: lane k has no bit of mask
    for (uint32_t q = 0; q < 4; ++q) {
      const __m256i v = _mm256_load_si256(reinterpret_cast<const __m256i*>(line.lane + 4 * q));
      const __m256i z = _mm256_cmpeq_epi64(_mm256_and_si256(v, m), zero);
      none |= static_cast<uint32_t>(_mm256_movemask_pd(_mm256_castsi256_pd(z))) << (4 * q);
    }
    return ~none & 0xffffu;
#endif
  }
  // Bit k: receiver k sees a light of node `node` (eq. 4.11 as word masks).
  [[nodiscard]] uint32_t VisibleLanes(uint32_t begin, uint32_t end) const {
    const uint32_t w0 = begin >> 6, w1 = (end - 1) >> 6;
    const uint64_t m0 = ~uint64_t{0} << (begin & 63);
    const uint64_t m1 = ~uint64_t{0} >> (63 - ((end - 1) & 63));
    if (w0 == w1) return TestWords(w0, m0 & m1) & active_;
    uint32_t found = TestWords(w0, m0) | TestWords(w1, m1);
    for (uint32_t w = w0 + 1; w < w1 && (found & active_) != active_; ++w) found |= nonZero_[w];
    return found & active_;
  }
  [[nodiscard]] uint32_t RepLanes(uint32_t node) {
    const uint32_t rep = nodes_[node].representative;
    return TestWords(rep >> 6, uint64_t{1} << (rep & 63)) & active_;
  }
  // M G of node k's representative for the 16 receivers (0 where it is hidden: not in
  // repLanes, RepLanes(k)).
  [[nodiscard]] F16 RepresentativeMG(uint32_t k, uint32_t repLanes) {
    const CutNode& n = nodes_[k];
    evaluated += std::popcount(active_);
    ++groupEvaluations;
    const M16 rep = M16::FromBits(repLanes);
    F16 mg = bounds::LightMG<F16>(n.repPosition, n.repNormal, X, Y, Z, NX, NY, NZ);
    if (o_.clamp > 0) mg = lanes::Min(mg, F16(o_.clamp));
    return lanes::Select(rep, mg, F16(0.0f));
  }
  void Add(uint32_t k, uint32_t vis, uint32_t& cutSize) {
    const uint32_t repLanes = RepLanes(k);
    const F16 mg = RepresentativeMG(k, repLanes);
    tl_ = tl_ + mg * nodes_[k].luminance;
    Place(k, vis, mg, repLanes, cutSize);
  }
  // Starts the shared cut from the history's cut of this group: every node's estimate first,
  // so that the refinement keys are relative to the whole cut's estimate.
  void StartFrom(std::span<const uint32_t> start, uint32_t& cutSize) {
    startMg_.resize(start.size());
    startVis_.resize(start.size());
    startRep_.resize(start.size());
    for (size_t i = 0; i < start.size(); ++i) {
      // The nodes (one cache line each, and their bounding volumes where the history has no
      // bounds for them) and then their representatives' visibility words (two lines) stream
      // in some nodes ahead.
      constexpr size_t kNodeAhead = 16, kWordAhead = 8;
      if (i + kNodeAhead < start.size()) {
        const uint32_t k = start[i + kNodeAhead];
        _mm_prefetch(reinterpret_cast<const char*>(&nodes_[k]), _MM_HINT_T0);
        if (!history_->Bounds(group_, i + kNodeAhead))
          _mm_prefetch(reinterpret_cast<const char*>(&geometry_[k]), _MM_HINT_T0);
      }
      if (i + kWordAhead < start.size()) {  // (not needed where the history knows them)
        const uint32_t rep = nodes_[start[i + kWordAhead]].representative;
        if (history_->RepLanes(group_, i + kWordAhead, rep) < 0) {
          const char* line = reinterpret_cast<const char*>(&lines_[rep >> 6]);
          _mm_prefetch(line, _MM_HINT_T0);
          _mm_prefetch(line + 64, _MM_HINT_T0);
        }
      }
      const CutNode& n = nodes_[start[i]];
      const uint32_t known = history_->Lanes(group_, i);  // visibility does not change
      startVis_[i] = !o_.visibilityBound ? active_
                     : known             ? known & active_
                                         : VisibleLanes(n.first, n.first + n.count);
      if (!startVis_[i]) continue;  // (the same visibility made the cut: not met)
      const int32_t repLanes = history_->RepLanes(group_, i, n.representative);
      startRep_[i] = repLanes >= 0 ? static_cast<uint32_t>(repLanes) & active_ : RepLanes(start[i]);
      startMg_[i] = RepresentativeMG(start[i], startRep_[i]);
      tl_ = tl_ + startMg_[i] * n.luminance;
    }
    for (size_t i = 0; i < start.size(); ++i)
      if (startVis_[i])
        Place(start[i], startVis_[i], startMg_[i], startRep_[i], cutSize,
              history_->Bounds(group_, i));
    startNodes += start.size();
  }
  // Puts node k, whose estimate mg (over the receivers repLanes that see its representative)
  // is in tl_, into the shared cut: final (a light, a cluster with a zero bound), exact, or
  // queued by its bound relative to the estimates. known: its bound of M G for the 16 receivers
  // as the history kept it, or nullptr.
  void Place(uint32_t k, uint32_t vis, F16 mg, uint32_t repLanes, uint32_t& cutSize,
             const float* known = nullptr) {
    const CutNode& n = nodes_[k];
    ++cutSize;
    if (n.left == kNoChild) {  // a single light is exact
      AddFinal(mg, n.intensity);
      if (history_) {
        const F16 term = mg * n.luminance;
        const float share =
            lanes::Max16(lanes::Select(term > F16(0.0f), term * lanes::Rcp(tl_), F16(0.0f)));
        Remember(k, !(share > kSmall * o_.tau), CutHistory::kNoBound, vis, repLanes);
      }
      return;
    }
    F16 mgBound;
    if (known) {
      mgBound = F16::Load(known);
    } else {
      mgBound = GroupBound(geometry_[k]);
      if (o_.clamp > 0) mgBound = lanes::Min(mgBound, F16(o_.clamp));
      ++boundEvaluations;
    }
    const F16 bound = lanes::Select(M16::FromBits(vis), mgBound * n.luminance, F16(0.0f));
    // Key: the bound relative to each receiver's current estimate, its kQuorum-th largest over
    // the receivers, so that a node one receiver alone needs refined is left to that receiver.
    const F16 rel = lanes::Select(bound > F16(0.0f), bound * lanes::Rcp(tl_), F16(0.0f));
    float top, key;
    if (kQuorum == 1) {
      top = key = lanes::Max16(rel);
    } else {
      TopTwo(rel, &top, &key);
    }
    if (!(top > 0)) {  // no light reaches any receiver: exact
      AddFinal(mg, n.intensity);
      if (history_) Remember(k, true, KeepBound(mgBound), vis, repLanes);
      return;
    }
    if (key > o_.tau && n.count <= exactLeaves_) {  // to refine, but small: its exact sum is
      AddExact(k, n);                               // cheaper than refining it
      if (history_) Remember(k, false, KeepBound(mgBound), vis, repLanes);
      return;
    }
    const uint32_t slot = slots_++;
    if (slotInfo_.size() <= slot) {
      slotInfo_.resize(2 * slot + 64);
      slotData_.resize(slotInfo_.size() * kSlotFloats);
    }
    slotInfo_[slot] = {k, static_cast<uint16_t>(vis), static_cast<uint16_t>(repLanes),
                       top <= kSmall * o_.tau};
    float* d = SlotData(slot);
    bound.Store(d), mg.Store(d + 16);
    if (history_) mgBound.Store(d + 32);
    queue_.Push(key / o_.tau, slot);  // refined when > 1, else in the final cut
    if (key > o_.tau) {
      // It will be refined: its children's nodes and bounding volumes (a cache line each,
      // scattered over arrays larger than the caches) stream in while other nodes are evaluated.
      for (const uint32_t c : {n.left, n.right}) {
        _mm_prefetch(reinterpret_cast<const char*>(&nodes_[c]), _MM_HINT_T0);
        _mm_prefetch(reinterpret_cast<const char*>(&geometry_[c]), _MM_HINT_T0);
      }
    }
  }

  // The cluster bound of M G for the 16 receivers.
  [[nodiscard]] F16 GroupBound(const ClusterGeometry& g) const {
#if defined(__AVX512F__)
    return o_.bound == Bound::kSphere ? bounds::Sphere<F16>(g, X, Y, Z, NX, NY, NZ)
                                      : bounds::Box<F16>(g, X, Y, Z, NX, NY, NZ);
#else
    // AVX2: each half of 8 lanes on its own (sixteen lanes take two registers per value and
    // the bound's temporaries spill to the stack).
    using lanes::F8;
    const auto half = [&](F8 x, F8 y, F8 z, F8 nx, F8 ny, F8 nz) {
      return o_.bound == Bound::kSphere ? bounds::Sphere<F8>(g, x, y, z, nx, ny, nz).v
                                        : bounds::Box<F8>(g, x, y, z, nx, ny, nz).v;
    };
    return {half(X.lo, Y.lo, Z.lo, NX.lo, NY.lo, NZ.lo),
            half(X.hi, Y.hi, Z.hi, NX.hi, NY.hi, NZ.hi)};
#endif
  }

  // An exact node of the cut (a light, or a cluster with a zero bound) with M G = mg.
  void AddFinal(F16 mg, const Rgb& i) {
    fr_ = fr_ + mg * i.r, fg_ = fg_ + mg * i.g, fb_ = fb_ + mg * i.b;
  }

  // A small cluster of the shared cut summed exactly over its lights (thesis Algorithm 1 would
  // refine it down to its leaves: about 2 count evaluations instead of count light terms). The
  // sums wait for SumExact; until then the cluster's estimate stands in for them in the running
  // total that orders the refinement.
  void AddExact(uint32_t k, const CutNode& n) {
    exact_.push_back({n.first, n.first + n.count, k});
    evaluated += uint64_t{n.count} * std::popcount(active_);
    groupEvaluations += n.count;
    exactLights += n.count;
  }

  // Adds the exact sums of the exact clusters to the 16 receivers' totals: from their stored
  // terms where the cache holds them or takes them now, else from the lights.
  void SumExact(F16& sr, F16& sg, F16& sb) {
    if (exact_.empty()) return;
    alignas(64) float er[16] = {}, eg[16] = {}, eb[16] = {};
#if defined(LCGI_STORED_TERMS)
    if (terms_) SumStored(er, eg, eb);
#endif
    SumFromLights(er, eg, eb);
    sr = sr + F16::Load(er), sg = sg + F16::Load(eg), sb = sb + F16::Load(eb);
  }

  // The lights i of the sixteen-light chunk at c inside [begin, end), as bits i - c.
  static uint32_t ChunkRange(uint32_t c, uint32_t begin, uint32_t end) {
    const uint32_t lo = c < begin ? begin - c : 0, hi = std::min(16u, end - c);
    return ((1u << hi) - 1) & ~((1u << lo) - 1);
  }
  // Receiver p + k's visible lights of the chunk at c among those of range.
  [[nodiscard]] uint16_t ChunkMask(uint32_t c, uint32_t p, uint32_t k, uint32_t range) const {
    const auto bits = static_cast<uint32_t>(lines_[c >> 6].lane[p + k] >> (c & 63));
    return static_cast<uint16_t>(bits & range & (0u - (active_ >> (p + k) & 1u)));
  }
  void SetReceivers(FourReceivers& q, uint32_t p) const {
    for (uint32_t k = 0; k < 4; ++k) q.Set(k, points_[p + k]->position, points_[p + k]->normal);
  }

  // The exact clusters left in exact_ (ranges merged in leaf order) summed from the lights:
  // the brute-force kernel, four receivers by sixteen lights per step.
  void SumFromLights(float* er, float* eg, float* eb) {
    if (exact_.empty()) return;
    std::sort(exact_.begin(), exact_.end(),
              [](const ExactRange& a, const ExactRange& b) { return a.begin < b.begin; });
    uint32_t merged = 0;
    for (size_t i = 1; i < exact_.size(); ++i) {
      if (exact_[i].begin == exact_[merged].end) {
        exact_[merged].end = exact_[i].end;
      } else {
        exact_[++merged] = exact_[i];
      }
    }
    exact_.resize(merged + 1);
    for (uint32_t p = 0; p < 16; p += 4) {
      if (!(active_ >> p & 0xfu)) continue;
      FourReceivers q;
      SetReceivers(q, p);
      for (const ExactRange& e : exact_) {
        for (uint32_t i = e.begin & ~15u; i < e.end; i += 16) {
          const uint32_t range = ChunkRange(i, e.begin, e.end);
          uint16_t m[4];
          uint32_t any = 0;
          for (uint32_t k = 0; k < 4; ++k) any |= m[k] = ChunkMask(i, p, k, range);
          if (any) AccumulateLights16(lights_, i, m, q, o_.clamp);
        }
      }
      for (uint32_t k = 0; k < 4; ++k) {
        const Rgb e = q.Sum(k);
        er[p + k] += e.r, eg[p + k] += e.g, eb[p + k] += e.b;
      }
    }
  }

#if defined(LCGI_STORED_TERMS)
  // The exact clusters whose terms the cache holds summed from their terms; those it takes now
  // summed from the lights with their terms stored; the others left in exact_. A cluster's
  // terms, over its sixteen-light chunks from begin & ~15 on: per receiver (all 16 lanes) a
  // 64-bit mask of its chunks holding a light it sees (a third of a group's lane-chunks hold
  // none), then per receiver in turn the 16 half floats of each of those chunks (0 outside the
  // cluster, where the light is not visible, and for the lanes of a partial group). A cluster
  // of more than 64 chunks (CutOptions::exactLeaves above 1008) is not stored.
  static constexpr uint32_t kMaskHalves = 16 * 4;  // the 16 masks, in half-float slots
  void SumStored(float* er, float* eg, float* eb) {
    size_t left = 0;
    found_.clear();
    for (const ExactRange& e : exact_) {
      const uint32_t first = e.begin & ~15u, chunks = (e.end - first + 15) / 16;
      if (const std::span<const uint16_t> t = terms_->Find(group_, e.node); !t.empty()) {
        exactStored += e.end - e.begin;
        found_.push_back({t, first});
        continue;
      }
      if (chunks <= 64 && !terms_->full()) {
        alignas(64) uint64_t seen[16] = {};
        uint32_t stored = 0;
        for (uint32_t c = 0; c < chunks; ++c) {
          const uint32_t i = first + 16 * c, range = ChunkRange(i, e.begin, e.end);
          for (uint32_t k = 0; k < 16; ++k)
            seen[k] |= uint64_t{ChunkMask(i, 0, k, range) != 0} << c;
        }
        for (uint64_t m : seen) stored += static_cast<uint32_t>(std::popcount(m));
        if (uint16_t* fill = terms_->Insert(group_, e.node, kMaskHalves + size_t{stored} * 16)) {
          std::memcpy(fill, seen, sizeof(seen));
          SumAndStore(e, first, chunks, seen, fill + kMaskHalves, er, eg, eb);
          continue;
        }
      }
      exact_[left++] = e;
    }
    exact_.resize(left);
    SumFound(er, eg, eb);
  }
  // The clusters found in the cache summed from their terms. Each cluster's terms are a block
  // of up to a few KiB somewhere in the arena, and each block's first reads would wait for
  // memory: the blocks are prefetched kTermsAhead bytes ahead of the summing.
  static constexpr size_t kTermsAhead = 4096;
  void SumFound(float* er, float* eg, float* eb) {
    size_t next = 0;                          // the next block to prefetch,
    const char *line = nullptr, *end = line;  // and its lines not prefetched yet
    size_t issued = 0, summed = 0;            // bytes prefetched, bytes of the blocks summed
    TermSums sums;
    for (uint32_t k = 0; k < 16; ++k) sums.r[k] = sums.g[k] = sums.b[k] = kernel::Broadcast(0.0f);
    for (const Found& f : found_) {
      summed += (f.terms.size_bytes() + 63) & ~size_t{63};  // whole lines, as prefetched
      while (issued < summed + kTermsAhead) {
        if (line >= end) {
          if (next == found_.size()) break;
          line = reinterpret_cast<const char*>(found_[next].terms.data());
          end = line + found_[next++].terms.size_bytes();
        }
        _mm_prefetch(line, _MM_HINT_T0);
        line += 64, issued += 64;
      }
      SumTerms(f.terms.data(), f.first, sums);
    }
    for (uint32_t k = 0; k < 16; ++k) {
      er[k] += kernel::Total(sums.r[k]) * kTermScale;
      eg[k] += kernel::Total(sums.g[k]) * kTermScale;
      eb[k] += kernel::Total(sums.b[k]) * kTermScale;
    }
  }
  // Per receiver, its sums of stored terms times intensities, lane by lane over all the
  // clusters: the lanes are added up once, after the last cluster, not once per cluster (about
  // 40 clusters of a group at 65k VPLs, three horizontal sums per receiver each).
  struct TermSums {
    kernel::Reg r[16], g[16], b[16];
  };
  void SumTerms(const uint16_t* t, uint32_t first, TermSums& sums) const {
    alignas(64) uint64_t seen[16];
    std::memcpy(seen, t, sizeof(seen));
    const uint16_t* chunk = t + kMaskHalves;
    for (uint32_t k = 0; k < 16; ++k) {
      if (!seen[k]) continue;
      kernel::Reg r = sums.r[k], g = sums.g[k], b = sums.b[k];
      for (uint64_t m = seen[k]; m; m &= m - 1, chunk += 16)
        AccumulateTerms16(lights_, first + 16 * static_cast<uint32_t>(std::countr_zero(m)), chunk,
                          r, g, b);
      sums.r[k] = r, sums.g[k] = g, sums.b[k] = b;
    }
  }
  void SumAndStore(const ExactRange& e, uint32_t first, uint32_t chunks, const uint64_t* seen,
                   uint16_t* t, float* er, float* eg, float* eb) {
    alignas(32) uint16_t sink[16];  // the terms of a lane-chunk without a visible light
    uint16_t* next[16];             // where each receiver's next stored chunk goes
    for (uint32_t k = 0; k < 16; ++k) {
      next[k] = t;
      t += size_t{16} * static_cast<uint32_t>(std::popcount(seen[k]));
    }
    for (uint32_t p = 0; p < 16; p += 4) {
      FourReceivers q;
      SetReceivers(q, p);
      for (uint32_t c = 0; c < chunks; ++c) {
        const uint32_t i = first + 16 * c, range = ChunkRange(i, e.begin, e.end);
        uint16_t m[4];
        uint16_t* out[4];
        uint32_t any = 0;
        for (uint32_t k = 0; k < 4; ++k) {
          any |= m[k] = ChunkMask(i, p, k, range);
          const bool kept = m[k] != 0;  // as SumStored marked it in seen
          out[k] = kept ? next[p + k] : sink;
          next[p + k] += kept ? 16 : 0;
        }
        // None of the four sees a light of the chunk: nothing to add and nothing stored.
        if (any) AccumulateLights16<true>(lights_, i, m, q, o_.clamp, out);
      }
      for (uint32_t k = 0; k < 4; ++k) {
        const Rgb sum = q.Sum(k);
        er[p + k] += sum.r, eg[p + k] += sum.g, eb[p + k] += sum.b;
      }
    }
  }
#endif

  Rgb RefineLane(uint32_t k, uint32_t j, std::span<const SurfacePoint> receivers,
                 const BitMatrix& visibility, float r, float g, float b, uint32_t cutSize) {
    ++refined;
    const Receiver rec{receivers[j].position, receivers[j].normal, visibility.Row(j)};
    Accum total;
    total.r = r, total.g = g, total.b = b;
    CutHeap& heap = scalar_.heap();
    heap.Clear();
    inserted_.assign(slots_, 0);
    for (;;) {
      // Move the shared cut's nodes whose bound exceeds tau times this receiver's estimate
      // into its heap; stop when none is left.
      const float thr = o_.tau * static_cast<float>(total.Luminance());
      bool any = false;
      for (const uint32_t slot : kept_) {
        const float bound = SlotData(slot)[k];
        if (!inserted_[slot] && bound > thr) {
          inserted_[slot] = 1;
          heap.Push(bound, slotInfo_[slot].node);
          any = true;
        }
      }
      if (!any) break;
      const uint64_t before = scalar_.evaluated;
      scalar_.Refine(rec, total, cutSize);
      evaluated += scalar_.evaluated - before;
      if (cutSize >= o_.maxCut) break;
    }
    cutNodes += cutSize;
    return total.ToRgb();
  }

  // Adds node k to the final cut kept for the history (CutHistory::Entry).
  void Remember(uint32_t k, bool small, uint32_t bound, uint32_t vis, uint32_t repLanes) {
    entries_.push_back({k, small, bound, static_cast<uint16_t>(vis),
                        static_cast<uint16_t>(repLanes), nodes_[k].representative});
  }
  // Appends 16 bounds to entryBounds_; returns where they are.
  uint32_t KeepBound(F16 b) {
    const auto at = static_cast<uint32_t>(entryBounds_.size());
    entryBounds_.resize(at + 16);
    b.Store(&entryBounds_[at]);
    return at;
  }

  CutHistory* history_;                     // or nullptr
  std::vector<CutHistory::Entry> entries_;  // the final shared cut, for history_
  std::vector<float> entryBounds_;          // their bounds of M G, 16 per entry
  std::vector<F16> startMg_;                // StartFrom's estimates and visible lanes
  std::vector<uint32_t> startVis_, startRep_;
  const std::vector<CutNode>& nodes_;
  const std::vector<ClusterGeometry>& geometry_;
  const SoaLights& lights_;
  uint32_t exactLeaves_;
  const CutOptions& o_;
  ExactTermCache* terms_;  // or nullptr
  CutBuilder scalar_;
  BucketQueue queue_;            // slots to refine, keyed by bounds relative to the estimates
  std::vector<uint32_t> kept_;   // slots of the final cut's clusters that are not exact
  std::vector<Slot> slotInfo_;   // slot -> node and its children's visible lanes
  std::vector<float> slotData_;  // slot -> its 16 lanes' bound and estimate
  std::vector<uint8_t> inserted_;
  std::vector<ExactRange> exact_;  // the exact clusters
#if defined(LCGI_STORED_TERMS)
  struct Found {
    std::span<const uint16_t> terms;  // a cluster's stored terms
    uint32_t first;                   // its first chunk's first light
  };
  std::vector<Found> found_;  // SumStored's clusters with stored terms
#endif
  uint32_t group_ = 0;
  const SurfacePoint* points_[16] = {};  // the group's receivers
  uint32_t slots_ = 0;
  uint32_t active_ = 0;
  const ReceiverGroups::WordLine* lines_ = nullptr;  // the group's rows, interleaved
  const uint16_t* nonZero_ = nullptr;                // per word, the lanes whose word is not 0
  const char* prefetch_ = nullptr;                   // the next group's lines not prefetched yet
  const char* prefetchEnd_ = nullptr;
  F16 X, Y, Z, NX, NY, NZ;  // the 16 receivers
  F16 tl_;                  // running estimate's luminance (refinement keys)
  F16 fr_, fg_, fb_;        // sum of the exact nodes of the cut (leaves, zero bounds)
};
#endif

#if defined(LCGI_LANES16)
/// ExactTermCache::Bind's key: what the stored terms depend on besides the intensities, sampled.
/// The clamp, the tree's size and some 64 of its nodes (their lights and bounding spheres: the
/// sphere and the box tree of one VPL set have the same size but other nodes), and some 64
/// receivers in group order with a visibility word each. CutHistory::Bind's key with the bound
/// variant folded in.
uint64_t TermsKey(const LightTree& tree, std::span<const SurfacePoint> receivers,
                  const ReceiverGroups& groups, float clamp) {
  uint64_t h = 0;
  const auto fold = [&h](uint64_t v) { h = Mix64(h ^ v); };
  const auto pair = [](float a, float b) {
    return uint64_t{std::bit_cast<uint32_t>(a)} << 32 | std::bit_cast<uint32_t>(b);
  };
  fold(tree.nodes.size());
  fold(std::bit_cast<uint32_t>(clamp));
  const size_t nodeStep = std::max<size_t>(1, tree.nodes.size() / 64);
  for (size_t i = 0; i < tree.nodes.size(); i += nodeStep) {
    const TreeNode& n = tree.nodes[i];
    fold(uint64_t{n.first} << 32 | n.count);
    fold(pair(n.centre.x, n.centre.y));
    fold(pair(n.centre.z, n.radius));
  }
  const std::span<const uint32_t> order = groups.order();
  const size_t step = std::max<size_t>(1, order.size() / 64);
  for (size_t k = 0; k < order.size(); k += step) {
    const SurfacePoint& p = receivers[order[k]];
    fold(uint64_t{order[k]});
    fold(pair(p.position.x, p.position.y));
    fold(pair(p.position.z, p.normal.x));
    fold(pair(p.normal.y, p.normal.z));
    if (groups.interleaved() && groups.stride() > 0) {
      const auto g = static_cast<uint32_t>(k / ReceiverGroups::kLanes);
      fold(groups.Lines(g)[k % groups.stride()].lane[k % ReceiverGroups::kLanes]);
    }
  }
  return h;
}
#endif

void Compute(const LightTree& tree, const TreeLighting& lighting,
             std::span<const SurfacePoint> receivers, const BitMatrix& visibility,
             const ReceiverGroups* groups, [[maybe_unused]] ExactTermCache* terms,
             [[maybe_unused]] CutHistory* history, const CutOptions& options, std::span<Rgb> out,
             CutStats* stats) {
  if (lighting.nodes.size() != tree.nodes.size())
    throw Error("ComputeIrradiance: the lighting has " + std::to_string(lighting.nodes.size()) +
                " nodes, the tree " + std::to_string(tree.nodes.size()) + " (RefreshTree first)");
  if (visibility.rows() != receivers.size() || visibility.cols() != tree.LeafCount())
    throw Error("ComputeIrradiance: visibility is " + std::to_string(visibility.rows()) + " x " +
                std::to_string(visibility.cols()) + ", expected " +
                std::to_string(receivers.size()) + " receivers x " +
                std::to_string(tree.LeafCount()) + " VPLs");
  if (out.size() != receivers.size())
    throw Error("ComputeIrradiance: output has " + std::to_string(out.size()) + " entries for " +
                std::to_string(receivers.size()) + " receivers");
  if (!(options.tau >= 0) || options.maxCut == 0)
    throw Error("ComputeIrradiance: tau must be >= 0 and maxCut > 0");
  if (groups && ReadsInterleavedRows(options) && !groups->interleaved())
    throw Error(
        "ComputeIrradiance: the receiver groups were made without their rows (cut reuse "
        "reads them)");
  if (groups && (groups->receivers() != receivers.size() ||
                 groups->stride() != visibility.stride() || groups->cols() != visibility.cols()))
    throw Error("ComputeIrradiance: the receiver groups were made for " +
                std::to_string(groups->receivers()) + " receivers x " +
                std::to_string(groups->cols()) + " VPLs, not for this visibility");
  const auto m = static_cast<uint32_t>(receivers.size());
  if (stats) *stats = CutStats{};
  if (m == 0) return;
  if (tree.nodes.empty()) {
    std::fill(out.begin(), out.end(), Rgb());
    return;
  }
#if defined(LCGI_LANES16)
  if (options.reuseCuts) {
    std::optional<ReceiverGroups> made;
    if (!groups) groups = &made.emplace(receivers, visibility);
    const uint64_t key = terms || history ? TermsKey(tree, receivers, *groups, options.clamp) : 0;
#if defined(LCGI_STORED_TERMS)
    if (terms) terms->Bind(groups->groups(), key);
#else
    terms = nullptr;
#endif
    if (history)
      history->Bind(groups->groups(),
                    Mix64(key ^ (uint64_t{static_cast<uint8_t>(options.bound)} + 1)), tree);
    // Held by pointer: the cutter's 64-byte-aligned lanes need an aligned allocation.
    tbb::enumerable_thread_specific<std::unique_ptr<GroupCutter>> cutters(
        [&] { return std::make_unique<GroupCutter>(lighting, options, terms, history); });
    auto runGroups = [&](uint32_t g0, uint32_t g1) {
      GroupCutter& c = *cutters.local();
      for (uint32_t g = g0; g < g1; ++g) c.Run(*groups, g, g1, receivers, visibility, out);
    };
    if (options.parallel) {
      tbb::parallel_for(
          tbb::blocked_range<uint32_t>(0, groups->groups(), 4),
          [&](const tbb::blocked_range<uint32_t>& r) { runGroups(r.begin(), r.end()); });
    } else {
      runGroups(0, groups->groups());
    }
    CutStats s{.receivers = m};
    for (const auto& c : cutters) {
      s.cutNodes += c->cutNodes;
      s.nodesEvaluated += c->evaluated;
      s.groupEvaluations += c->groupEvaluations;
      s.receiversRefined += c->refined;
      s.exactLights += c->exactLights;
      s.exactLightsStored += c->exactStored;
      s.startNodes += c->startNodes;
      s.boundEvaluations += c->boundEvaluations;
    }
    if (terms) s.termCacheRestarted = terms->EndFrame(s.exactLights, s.exactLightsStored);
    if (stats) *stats = s;
    return;
  }
#endif
  std::vector<uint32_t> made;
  const std::span<const uint32_t> order =
      groups ? groups->order() : std::span<const uint32_t>(made = MortonOrder(receivers));
  tbb::enumerable_thread_specific<CutBuilder> builders(
      [&] { return CutBuilder(lighting, options); });
  auto run = [&](uint32_t begin, uint32_t end) {
    CutBuilder& b = builders.local();
    for (uint32_t k = begin; k < end; ++k) {
      const uint32_t j = order[k];
      const Receiver r{receivers[j].position, receivers[j].normal, visibility.Row(j)};
      out[j] = b.Cut(r);
    }
  };
  if (options.parallel) {
    tbb::parallel_for(tbb::blocked_range<uint32_t>(0, m, 64),
                      [&](const tbb::blocked_range<uint32_t>& r) { run(r.begin(), r.end()); });
  } else {
    run(0, m);
  }
  if (stats) {
    stats->receivers = m;
    for (const CutBuilder& b : builders) {
      stats->cutNodes += b.cutNodes;
      stats->nodesEvaluated += b.evaluated;
    }
  }
}

}  // namespace

bool CutReuseBuilt() {
#if defined(LCGI_LANES16)
  return true;
#else
  return false;
#endif
}

bool StoredTermsBuilt() {
#if defined(LCGI_STORED_TERMS)
  return true;
#else
  return false;
#endif
}

bool ReadsInterleavedRows(const CutOptions& options) {
  return options.reuseCuts && CutReuseBuilt();
}

void ComputeIrradiance(const LightTree& tree, const TreeLighting& lighting,
                       std::span<const SurfacePoint> receivers, const BitMatrix& visibility,
                       const CutOptions& options, std::span<Rgb> out, CutStats* stats) {
  Compute(tree, lighting, receivers, visibility, nullptr, nullptr, nullptr, options, out, stats);
}

void ComputeIrradiance(const LightTree& tree, const TreeLighting& lighting,
                       std::span<const SurfacePoint> receivers, const BitMatrix& visibility,
                       const ReceiverGroups& groups, const CutOptions& options, std::span<Rgb> out,
                       CutStats* stats, ExactTermCache* terms, CutHistory* history) {
  Compute(tree, lighting, receivers, visibility, &groups, terms, history, options, out, stats);
}

}  // namespace lcgi
