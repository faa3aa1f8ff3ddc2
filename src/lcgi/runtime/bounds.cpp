// Cluster error bounds: scalar entry points of the templates in bounds.h.
#include "lcgi/runtime/bounds.h"

#include <algorithm>
#include <cmath>

namespace lcgi {

ClusterGeometry MakeClusterGeometry(const TreeNode& node) {
  ClusterGeometry g;
  g.centre = node.centre;
  g.radius = node.radius;
  g.lower = node.box.lower;
  g.upper = node.box.upper;
  g.axis = node.axis;
  g.cosHalfAngle = std::clamp(node.cosHalfAngle, -1.0f, 1.0f);
  g.sinHalfAngle = std::sqrt(std::max(0.0f, 1 - g.cosHalfAngle * g.cosHalfAngle));
  g.sharedNormal = node.cosHalfAngle >= 1.0f;
  return g;
}

float SphereBound(const ClusterGeometry& g, Vec3 x, Vec3 n) {
  return bounds::Sphere<float>(g, x.x, x.y, x.z, n.x, n.y, n.z);
}

float BoxBound(const ClusterGeometry& g, Vec3 x, Vec3 n) {
  return bounds::Box<float>(g, x.x, x.y, x.z, n.x, n.y, n.z);
}

}  // namespace lcgi
