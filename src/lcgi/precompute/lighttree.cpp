// Light tree construction: greedy agglomerative clustering of the VPLs (thesis §4.1.1 and the
// metric of §4.2.3), made sub-quadratic with a k-d tree over the clusters and a lazily updated
// heap of best matches (Walter et al. 2008, "Fast agglomerative clustering for rendering").
#include "lcgi/precompute/lighttree.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <queue>
#include <string>

#include "lcgi/util/error.h"
#include "lcgi/util/rng.h"

namespace lcgi {
namespace {

// ---------------------------------------------------------------------------------------------
// Cluster bounds during the build: sphere, box and a normal cone kept as (axis, half-angle).

struct Cone {
  Vec3 axis;
  float angle = 0;  // half-angle, radians in [0, pi]
};

struct Cluster {
  Vec3 centre;
  float radius = 0;
  Bounds3 box;
  Cone cone;
};

constexpr float kAngleSlack = 2e-6f;  // radians added to merged cones against rounding

float AngleBetween(Vec3 a, Vec3 b) {
  // atan2 of |a x b| and a.b: accurate for small and large angles alike.
  return std::atan2(Length(Cross(a, b)), Dot(a, b));
}

// Smallest sphere containing two spheres.
void MergeSpheres(Vec3 c1, float r1, Vec3 c2, float r2, Vec3* c, float* r) {
  const Vec3 d = c2 - c1;
  const float dist = Length(d);
  if (dist + r2 <= r1) {
    *c = c1;
    *r = r1;
  } else if (dist + r1 <= r2) {
    *c = c2;
    *r = r2;
  } else {
    const float R = 0.5f * (dist + r1 + r2);
    *c = c1 + d * ((R - r1) / dist);
    // Rounding of the new centre: grow by a relative epsilon so both spheres stay inside.
    *r = R * (1 + 4e-7f) + 1e-7f * (std::fabs(c->x) + std::fabs(c->y) + std::fabs(c->z));
  }
}

// Rotates v about unit axis k by angle t (Rodrigues).
Vec3 Rotate(Vec3 v, Vec3 k, float t) {
  const float c = std::cos(t), s = std::sin(t);
  return v * c + Cross(k, v) * s + k * (Dot(k, v) * (1 - c));
}

// Smallest cone containing two cones (Walter et al. 2005 / pbrt-v4 DirectionCone::Union).
Cone MergeCones(const Cone& a, const Cone& b) {
  if (a.axis == b.axis) return {a.axis, std::max(a.angle, b.angle)};
  if (a.angle >= kPi || b.angle >= kPi) return {a.axis, kPi};
  const float d = AngleBetween(a.axis, b.axis);
  if (std::min(d + b.angle, kPi) <= a.angle) return a;
  if (std::min(d + a.angle, kPi) <= b.angle) return b;
  const float o = 0.5f * (a.angle + d + b.angle);
  if (o >= kPi) return {a.axis, kPi};
  const Vec3 k = Cross(a.axis, b.axis);
  const float kl = Length(k);
  if (kl < 1e-12f) return {a.axis, kPi};  // opposite axes
  const Vec3 w = Normalize(Rotate(a.axis, k / kl, o - a.angle));
  return {w, std::min(kPi, o + kAngleSlack)};
}

Cluster Merge(const Cluster& a, const Cluster& b) {
  Cluster m;
  MergeSpheres(a.centre, a.radius, b.centre, b.radius, &m.centre, &m.radius);
  m.box = a.box;
  m.box.Extend(b.box);
  m.cone = MergeCones(a.cone, b.cone);
  return m;
}

// The metric of a cluster and of a candidate merge (eq. 4.25 for spheres, eq. 4.24 without the
// intensity for boxes).
struct Metric {
  TreeMetric kind;
  float scale2;  // r_scene^2 (sphere) or diag_scene^2 (box)

  [[nodiscard]] float OfSizes(float size, float angle) const {
    const float oneMinusCos = 1 - std::cos(std::min(angle, kPi));
    return size * size + scale2 * oneMinusCos * oneMinusCos;
  }
  [[nodiscard]] Vec3 Key(const Cluster& c) const {
    return kind == TreeMetric::kSphere ? c.centre : c.box.Centre();
  }
  // The merged cluster's metric without building its cone axis (the same size and angle Merge
  // gives, up to the slack).
  [[nodiscard]] float OfMerge(const Cluster& a, const Cluster& b) const {
    float size;
    if (kind == TreeMetric::kSphere) {
      const float dist = Length(b.centre - a.centre);
      size = std::max(std::max(a.radius, b.radius), 0.5f * (dist + a.radius + b.radius));
    } else {
      Bounds3 u = a.box;
      u.Extend(b.box);
      size = u.Diagonal();
    }
    float angle = std::max(a.cone.angle, b.cone.angle);
    if (!(a.cone.axis == b.cone.axis)) {
      const float d = AngleBetween(a.cone.axis, b.cone.axis);
      angle = std::max(angle, 0.5f * (d + a.cone.angle + b.cone.angle));
    }
    return OfSizes(size, angle);
  }
};

float DistanceSquared(Vec3 p, const Bounds3& b) {
  const Vec3 d = Max(Max(b.lower - p, p - b.upper), Vec3{0});
  return Dot(d, d);
}

// ---------------------------------------------------------------------------------------------
// A k-d tree over the live clusters for best-match queries (Walter et al. 2008, §3). Leaves hold
// small buckets; a merged cluster takes the slot of one of its halves and the bounds on the way
// to the root only grow, so they stay conservative; the tree is rebuilt whenever the number of
// live clusters has halved.

class ClusterKdTree {
 public:
  ClusterKdTree(const std::vector<Cluster>& clusters, const Metric& metric)
      : clusters_(clusters), metric_(metric) {}

  void Build(std::vector<uint32_t> ids) {
    items_ = std::move(ids);
    nodes_.clear();
    nodes_.reserve(2 * items_.size() / kBucket + 2);
    if (slot_.size() < clusters_.capacity()) {
      slot_.resize(clusters_.capacity());
      leafOf_.resize(clusters_.capacity());
    }
    if (!items_.empty()) BuildNode(0, static_cast<uint32_t>(items_.size()), kNone);
  }

  void Remove(uint32_t id) {
    Node& leaf = nodes_[leafOf_[id]];
    const uint32_t last = leaf.begin + --leaf.count;
    const uint32_t s = slot_[id];
    items_[s] = items_[last];
    slot_[items_[s]] = s;
  }

  // Puts `id` in the bucket `at` was in (call after Remove(at): it takes the freed slot) and grows
  // the bounds up to the root.
  void InsertNear(uint32_t id, uint32_t at) {
    uint32_t n = leafOf_[at];
    Node& leaf = nodes_[n];
    const uint32_t s = leaf.begin + leaf.count++;
    items_[s] = id;
    slot_[id] = s;
    leafOf_[id] = n;
    const Cluster& c = clusters_[id];
    const Vec3 key = metric_.Key(c);
    for (; n != kNone; n = nodes_[n].parent) {
      Node& node = nodes_[n];
      node.pos.Extend(key);
      node.axes.Extend(c.cone.axis);
      node.minRadius = std::min(node.minRadius, c.radius);
      node.minAngle = std::min(node.minAngle, c.cone.angle);
    }
  }

  // The live cluster other than a with the smallest merge metric (ties: smallest id).
  [[nodiscard]] uint32_t BestMatch(uint32_t a, float* cost) const {
    const Cluster& ca = clusters_[a];
    const Vec3 key = metric_.Key(ca);
    float best = kInfinity;
    uint32_t bestId = kNone;
    struct Entry {
      uint32_t node;
      float lb;
    };
    Entry stack[128];
    int top = 0;
    stack[top++] = {0, 0};
    while (top > 0) {
      const Entry e = stack[--top];
      if (e.lb > best) continue;
      const Node& node = nodes_[e.node];
      if (node.IsLeaf()) {
        for (uint32_t i = node.begin; i < node.begin + node.count; ++i) {
          const uint32_t b = items_[i];
          if (b == a) continue;
          const float c = metric_.OfMerge(ca, clusters_[b]);
          if (c < best || (c == best && b < bestId)) {
            best = c;
            bestId = b;
          }
        }
        continue;
      }
      const float l0 = LowerBound(ca, key, nodes_[node.left]);
      const float l1 = LowerBound(ca, key, nodes_[node.right]);
      // Push the farther child first so that the nearer one is searched first.
      if (l0 <= l1) {
        if (l1 <= best) stack[top++] = {node.right, l1};
        if (l0 <= best) stack[top++] = {node.left, l0};
      } else {
        if (l0 <= best) stack[top++] = {node.left, l0};
        if (l1 <= best) stack[top++] = {node.right, l1};
      }
    }
    *cost = best;
    return bestId;
  }

 private:
  static constexpr uint32_t kNone = 0xffffffffu;
  static constexpr uint32_t kBucket = 8;

  struct Node {
    Bounds3 pos;   // of the clusters' keys
    Bounds3 axes;  // of the clusters' cone axes (unit vectors)
    float minRadius = kInfinity;
    float minAngle = kInfinity;
    uint32_t left = kNone, right = kNone;  // children, or kNone for a leaf
    uint32_t begin = 0, count = 0;         // a leaf's bucket in items_
    uint32_t parent = kNone;
    [[nodiscard]] bool IsLeaf() const { return left == kNone; }
  };

  uint32_t BuildNode(uint32_t begin, uint32_t end, uint32_t parent) {
    const auto index = static_cast<uint32_t>(nodes_.size());
    nodes_.emplace_back();
    Node node;
    node.parent = parent;
    for (uint32_t i = begin; i < end; ++i) {
      const Cluster& c = clusters_[items_[i]];
      node.pos.Extend(metric_.Key(c));
      node.axes.Extend(c.cone.axis);
      node.minRadius = std::min(node.minRadius, c.radius);
      node.minAngle = std::min(node.minAngle, c.cone.angle);
    }
    if (end - begin <= kBucket) {
      node.begin = begin;
      node.count = end - begin;
      for (uint32_t i = begin; i < end; ++i) {
        slot_[items_[i]] = i;
        leafOf_[items_[i]] = index;
      }
      nodes_[index] = node;
      return index;
    }
    const Vec3 ext = node.pos.Extent();
    const int axis = ext.x >= ext.y && ext.x >= ext.z ? 0 : (ext.y >= ext.z ? 1 : 2);
    const uint32_t mid = begin + (end - begin) / 2;
    std::nth_element(items_.begin() + begin, items_.begin() + mid, items_.begin() + end,
                     [&](uint32_t a, uint32_t b) {
                       const float ka = metric_.Key(clusters_[a])[axis];
                       const float kb = metric_.Key(clusters_[b])[axis];
                       return ka < kb || (ka == kb && a < b);
                     });
    node.left = BuildNode(begin, mid, index);
    node.right = BuildNode(mid, end, index);
    nodes_[index] = node;
    return index;
  }

  // A lower bound of the merge metric of ca with any cluster under node.
  [[nodiscard]] float LowerBound(const Cluster& ca, Vec3 key, const Node& node) const {
    float size;
    if (metric_.kind == TreeMetric::kSphere) {
      const float d = std::sqrt(DistanceSquared(key, node.pos));
      size = std::max(std::max(ca.radius, node.minRadius), 0.5f * (d + ca.radius + node.minRadius));
    } else {
      // union(box_a, box_b) contains box_a and the centre of box_b: per axis, the extent of box_a
      // plus its gap to the keys' interval.
      const Vec3 gap =
          Max(Max(node.pos.lower - ca.box.upper, ca.box.lower - node.pos.upper), Vec3{0});
      size = Length(ca.box.Extent() + gap);
    }
    const float chord = std::sqrt(DistanceSquared(ca.cone.axis, node.axes));
    const float d = 2 * std::asin(std::min(1.0f, 0.5f * chord));
    const float angle = std::max(std::max(ca.cone.angle, node.minAngle),
                                 0.5f * (d + ca.cone.angle + node.minAngle));
    return metric_.OfSizes(size, angle);
  }

  const std::vector<Cluster>& clusters_;
  const Metric& metric_;
  std::vector<Node> nodes_;
  std::vector<uint32_t> items_;
  std::vector<uint32_t> slot_;    // cluster id -> index in items_
  std::vector<uint32_t> leafOf_;  // cluster id -> k-d leaf node
};

// ---------------------------------------------------------------------------------------------
// A binary tree in creation order: ids [0, n) are the leaves (input VPLs), larger ids internal.

struct RawTree {
  std::vector<uint32_t> left, right;  // of internal id (index id - n)
  uint32_t root = 0;
};

void Validate(std::span<const Vpl> vpls) {
  for (size_t i = 0; i < vpls.size(); ++i) {
    if (!IsFinite(vpls[i].position))
      throw Error("BuildLightTree: vpls[" + std::to_string(i) + "].position is not finite");
    const float l = Length(vpls[i].normal);
    if (!std::isfinite(l) || std::fabs(l - 1) > 1e-3f)
      throw Error("BuildLightTree: vpls[" + std::to_string(i) + "].normal is not a unit vector");
  }
  if (vpls.size() >= (size_t{1} << 31)) throw Error("BuildLightTree: too many VPLs");
}

Metric SceneMetric(std::span<const Vpl> vpls, TreeMetric kind) {
  Bounds3 scene;
  for (const Vpl& v : vpls) scene.Extend(v.position);
  const float diag = scene.Diagonal();
  // r_scene: the radius of the scene's bounding sphere, taken as half the box diagonal.
  const float scale = kind == TreeMetric::kSphere ? 0.5f * diag : diag;
  return {kind, scale * scale};
}

Cluster LeafCluster(const Vpl& v) {
  Cluster c;
  c.centre = v.position;
  c.box.Extend(v.position);
  c.cone = {v.normal, 0};
  return c;
}

RawTree Agglomerate(std::span<const Vpl> vpls, const Metric& metric) {
  const auto n = static_cast<uint32_t>(vpls.size());
  RawTree raw;
  std::vector<Cluster> clusters;
  clusters.reserve(2 * size_t{n});
  for (const Vpl& v : vpls) clusters.push_back(LeafCluster(v));
  std::vector<uint8_t> alive(2 * size_t{n}, 0);
  std::fill(alive.begin(), alive.begin() + n, 1);
  raw.left.reserve(n);
  raw.right.reserve(n);

  ClusterKdTree kd(clusters, metric);
  std::vector<uint32_t> ids(n);
  std::iota(ids.begin(), ids.end(), 0u);
  kd.Build(ids);

  struct Pair {
    float cost;
    uint32_t a, b;
    bool operator>(const Pair& o) const {
      return cost > o.cost || (cost == o.cost && (a > o.a || (a == o.a && b > o.b)));
    }
  };
  std::vector<Pair> initial(n);
  for (uint32_t a = 0; a < n; ++a) {
    float cost;
    const uint32_t b = kd.BestMatch(a, &cost);
    initial[a] = {cost, a, b};
  }
  std::priority_queue<Pair, std::vector<Pair>, std::greater<>> heap(std::greater<>{},
                                                                    std::move(initial));
  uint32_t live = n, builtAt = n;
  while (live > 1) {
    const Pair p = heap.top();
    heap.pop();
    if (!alive[p.a]) continue;
    if (!alive[p.b]) {
      float cost;
      const uint32_t b = kd.BestMatch(p.a, &cost);
      heap.push({cost, p.a, b});
      continue;
    }
    const uint32_t lo = std::min(p.a, p.b), hi = std::max(p.a, p.b);
    const auto c = static_cast<uint32_t>(clusters.size());
    clusters.push_back(Merge(clusters[lo], clusters[hi]));
    raw.left.push_back(lo);
    raw.right.push_back(hi);
    alive[lo] = alive[hi] = 0;
    alive[c] = 1;
    --live;
    kd.Remove(lo);
    kd.Remove(hi);
    kd.InsertNear(c, lo);  // into the slot lo left free
    if (live > 64 && live * 2 < builtAt) {
      ids.clear();
      for (uint32_t i = 0; i < clusters.size(); ++i)
        if (alive[i]) ids.push_back(i);
      kd.Build(ids);
      builtAt = live;
    }
    if (live > 1) {
      float cost;
      const uint32_t b = kd.BestMatch(c, &cost);
      heap.push({cost, c, b});
    }
  }
  raw.root = static_cast<uint32_t>(clusters.size() - 1);
  return raw;
}

// Top-down baseline: median split on the widest axis of (position, normal * scale).
uint32_t SplitTopDown(std::span<const Vpl> vpls, std::span<uint32_t> ids, float scale,
                      RawTree& raw) {
  const auto n = static_cast<uint32_t>(vpls.size());
  if (ids.size() == 1) return ids[0];
  float lo[6], hi[6];
  std::fill(lo, lo + 6, kInfinity);
  std::fill(hi, hi + 6, -kInfinity);
  auto key = [&](uint32_t i, int k) {
    return k < 3 ? vpls[i].position[k] : vpls[i].normal[k - 3] * scale;
  };
  for (uint32_t i : ids)
    for (int k = 0; k < 6; ++k) {
      lo[k] = std::min(lo[k], key(i, k));
      hi[k] = std::max(hi[k], key(i, k));
    }
  int axis = 0;
  for (int k = 1; k < 6; ++k)
    if (hi[k] - lo[k] > hi[axis] - lo[axis]) axis = k;
  const size_t mid = ids.size() / 2;
  std::nth_element(ids.begin(), ids.begin() + mid, ids.end(), [&](uint32_t a, uint32_t b) {
    const float ka = key(a, axis), kb = key(b, axis);
    if (ka != kb) return ka < kb;
    for (int k = 0; k < 3; ++k)  // ties broken on position, else clusters interleave
      if (vpls[a].position[k] != vpls[b].position[k])
        return vpls[a].position[k] < vpls[b].position[k];
    return a < b;
  });
  const uint32_t l = SplitTopDown(vpls, ids.subspan(0, mid), scale, raw);
  const uint32_t r = SplitTopDown(vpls, ids.subspan(mid), scale, raw);
  raw.left.push_back(l);
  raw.right.push_back(r);
  return n + static_cast<uint32_t>(raw.left.size()) - 1;
}

// Renumbers a creation-order tree into depth-first pre-order and computes the final bounds:
// boxes exact, spheres and cones tightened to the leaves (centre/axis from the merge of the
// children, radius/angle the largest over the leaves).
LightTree Finalize(std::span<const Vpl> vpls, const RawTree& raw, TreeMetric metric,
                   uint64_t seed) {
  const auto n = static_cast<uint32_t>(vpls.size());
  LightTree tree;
  tree.metric = metric;
  if (n == 0) return tree;
  tree.nodes.resize(2 * size_t{n} - 1);
  tree.order.resize(n);
  tree.leafNode.resize(n);
  std::vector<uint32_t> rawOf(tree.nodes.size());
  // Pre-order: pop a node, give it the next index, push right then left.
  std::vector<std::pair<uint32_t, uint32_t>> stack;  // (raw id, parent's new index or none)
  std::vector<uint32_t> parentOf(tree.nodes.size(), kNoChild);
  stack.push_back({raw.root, kNoChild});
  uint32_t next = 0, leaf = 0;
  while (!stack.empty()) {
    const auto [id, parent] = stack.back();
    stack.pop_back();
    const uint32_t index = next++;
    rawOf[index] = id;
    parentOf[index] = parent;
    TreeNode& node = tree.nodes[index];
    if (parent != kNoChild) {
      TreeNode& p = tree.nodes[parent];
      (p.left == kNoChild ? p.left : p.right) = index;
    }
    if (id < n) {
      node.first = leaf;
      node.count = 1;
      tree.order[leaf] = id;
      tree.leafNode[leaf] = index;
      ++leaf;
    } else {
      stack.push_back({raw.right[id - n], index});
      stack.push_back({raw.left[id - n], index});
    }
  }
  // Leaf positions and normals in leaf order, for the tightening.
  std::vector<Vec3> pos(n), nrm(n);
  for (uint32_t i = 0; i < n; ++i) {
    pos[i] = vpls[tree.order[i]].position;
    nrm[i] = vpls[tree.order[i]].normal;
  }
  std::vector<Cone> cones(tree.nodes.size());
  for (size_t k = tree.nodes.size(); k-- > 0;) {
    TreeNode& node = tree.nodes[k];
    if (node.IsLeaf()) {
      node.centre = pos[node.first];
      node.radius = 0;
      node.box = Bounds3{};
      node.box.Extend(node.centre);
      cones[k] = {nrm[node.first], 0};
      continue;
    }
    const TreeNode& l = tree.nodes[node.left];
    const TreeNode& r = tree.nodes[node.right];
    node.first = l.first;
    node.count = l.count + r.count;
    node.box = l.box;
    node.box.Extend(r.box);
    MergeSpheres(l.centre, l.radius, r.centre, r.radius, &node.centre, &node.radius);
    cones[k] = MergeCones(cones[node.left], cones[node.right]);
    // Tighten against the leaves (O(count); skipped for the few huge nodes near the root).
    if (node.count <= 16384) {
      float best = node.radius;
      Vec3 bestCentre = node.centre;
      for (const Vec3 c : {node.centre, node.box.Centre()}) {
        float d2 = 0;
        for (uint32_t i = node.first; i < node.first + node.count; ++i)
          d2 = std::max(d2, LengthSquared(pos[i] - c));
        const float rad = std::sqrt(d2) * (1 + 1e-6f) +
                          1e-7f * (std::fabs(c.x) + std::fabs(c.y) + std::fabs(c.z));
        if (rad < best) {
          best = rad;
          bestCentre = c;
        }
      }
      node.centre = bestCentre;
      node.radius = best;
      bool same = true;
      float minCos = 1;
      for (uint32_t i = node.first; i < node.first + node.count; ++i) {
        same = same && nrm[i] == cones[k].axis;
        minCos = std::min(minCos, Dot(nrm[i], cones[k].axis));
      }
      if (same) {
        cones[k].angle = 0;
      } else {
        const float tight = std::acos(std::clamp(minCos, -1.0f, 1.0f)) + kAngleSlack;
        cones[k].angle = std::min(cones[k].angle, std::min(tight, kPi));
      }
    }
  }
  for (size_t k = 0; k < tree.nodes.size(); ++k) {
    TreeNode& node = tree.nodes[k];
    node.axis = cones[k].axis;
    node.cosHalfAngle = cones[k].angle <= 0     ? 1.0f
                        : cones[k].angle >= kPi ? -1.0f
                                                : std::cos(cones[k].angle);
    node.u = static_cast<float>(Mix64(seed * 0x9e3779b97f4a7c15ull + k) >> 40) * 0x1p-24f;
  }
  return tree;
}

}  // namespace

LightTree BuildLightTree(std::span<const Vpl> vpls, TreeMetric metric, uint64_t seed) {
  Validate(vpls);
  if (vpls.empty()) return Finalize(vpls, {}, metric, seed);
  const RawTree raw = Agglomerate(vpls, SceneMetric(vpls, metric));
  return Finalize(vpls, raw, metric, seed);
}

LightTree BuildLightTreeTopDown(std::span<const Vpl> vpls, TreeMetric metric, uint64_t seed) {
  Validate(vpls);
  if (vpls.empty()) return Finalize(vpls, {}, metric, seed);
  const Metric m = SceneMetric(vpls, metric);
  RawTree raw;
  std::vector<uint32_t> ids(vpls.size());
  std::iota(ids.begin(), ids.end(), 0u);
  raw.root = SplitTopDown(vpls, ids, std::sqrt(m.scale2), raw);
  return Finalize(vpls, raw, metric, seed);
}

double TreeCost(const LightTree& tree) {
  if (tree.nodes.empty()) return 0;
  const float diag = tree.nodes[0].box.Diagonal();
  const double scale = tree.metric == TreeMetric::kSphere ? 0.5 * diag : diag;
  double sum = 0;
  for (const TreeNode& node : tree.nodes) {
    if (node.IsLeaf()) continue;
    const double size = tree.metric == TreeMetric::kSphere ? node.radius : node.box.Diagonal();
    const double oneMinusCos = 1.0 - node.cosHalfAngle;
    sum += size * size + scale * scale * oneMinusCos * oneMinusCos;
  }
  return sum;
}

}  // namespace lcgi
