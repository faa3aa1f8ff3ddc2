// Lightcuts: thesis Algorithm 1 with the visibility bound of §4.2.1 and the cluster bounds of
// bounds.h, receivers in Morton order, in parallel with oneTBB.
#include "lcgi/runtime/lightcuts.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <string>
#include <vector>

#include "lcgi/util/error.h"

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
    uint32_t i = size_++;
    key_[size_] = -kInfinity;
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
  void Pop() {
    const uint32_t n = --size_;
    const float key = key_[n];
    const uint32_t node = node_[n];
    key_[n] = -kInfinity;
    uint32_t i = 0;
    for (uint32_t c = 1; c < n; c = 2 * i + 1) {
      c += key_[c + 1] > key_[c];  // the sentinel makes key_[n] safe to read
      if (key_[c] <= key) break;
      key_[i] = key_[c];
      node_[i] = node_[c];
      i = c;
    }
    if (n > 0) {
      key_[i] = key;
      node_[i] = node;
    }
  }
  [[nodiscard]] uint32_t NodeAt(uint32_t i) const { return node_[i]; }

 private:
  std::vector<float> key_;
  std::vector<uint32_t> node_;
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
inline float ErrorBound(const CutNode& node, const Receiver& r, const CutOptions& o) {
  float mg = o.bound == Bound::kSphere ? SphereBound(node.geometry, r.x, r.n)
                                       : BoxBound(node.geometry, r.x, r.n);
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
      : nodes_(lighting.nodes), o_(options), heap_(options.maxCut + 2) {}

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
    cutNodes += cutSize;
    return total.ToRgb();
  }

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
    const float b = ErrorBound(node, r, o_);
    if (b > 0) heap_.Push(b, k);  // a zero bound is exact too (no light reaches the receiver)
  }

  const std::vector<CutNode>& nodes_;
  const CutOptions& o_;
  CutHeap heap_;
};

uint32_t Spread10(uint32_t v) {
  v &= 0x3ff;
  v = (v | (v << 16)) & 0x030000ff;
  v = (v | (v << 8)) & 0x0300f00f;
  v = (v | (v << 4)) & 0x030c30c3;
  v = (v | (v << 2)) & 0x09249249;
  return v;
}

}  // namespace

std::vector<uint32_t> MortonOrder(std::span<const SurfacePoint> receivers) {
  Bounds3 box;
  for (const SurfacePoint& p : receivers) box.Extend(p.position);
  const Vec3 ext = Max(box.Extent(), Vec3{1e-20f});
  std::vector<uint64_t> keys(receivers.size());
  for (size_t j = 0; j < receivers.size(); ++j) {
    const Vec3 u = (receivers[j].position - box.lower) *
                   Vec3{1023.0f / ext.x, 1023.0f / ext.y, 1023.0f / ext.z};
    const auto q = [](float f) { return static_cast<uint32_t>(std::clamp(f, 0.0f, 1023.0f)); };
    const uint32_t code = Spread10(q(u.x)) | (Spread10(q(u.y)) << 1) | (Spread10(q(u.z)) << 2);
    keys[j] = (uint64_t{code} << 32) | j;
  }
  std::sort(keys.begin(), keys.end());
  std::vector<uint32_t> order(receivers.size());
  for (size_t j = 0; j < order.size(); ++j) order[j] = static_cast<uint32_t>(keys[j]);
  return order;
}

void ComputeIrradiance(const LightTree& tree, const TreeLighting& lighting,
                       std::span<const SurfacePoint> receivers, const BitMatrix& visibility,
                       const CutOptions& options, std::span<Rgb> out, CutStats* stats) {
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
  const auto m = static_cast<uint32_t>(receivers.size());
  if (stats) *stats = CutStats{};
  if (m == 0) return;
  if (tree.nodes.empty()) {
    std::fill(out.begin(), out.end(), Rgb());
    return;
  }
  const std::vector<uint32_t> order = MortonOrder(receivers);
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

}  // namespace lcgi
