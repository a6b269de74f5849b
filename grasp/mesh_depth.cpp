#include "grasp/mesh_depth.h"

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace teleop::grasp {
namespace {

using Mesh = fcl::BVHModel<fcl::OBBRSSd>;

// Overlap along the outward normal of triangle `index` of `mesh` (at `mesh_pose`) with
// `other` (at `other_pose`): how far `other` reaches below the face's plane, or +infinity
// for a degenerate triangle.
double FaceOverlap(const Mesh& mesh, const Eigen::Isometry3d& mesh_pose, intptr_t index,
                   const fcl::CollisionGeometryd& other, const Eigen::Isometry3d& other_pose) {
  if (index < 0 || index >= mesh.num_tris) return std::numeric_limits<double>::infinity();
  const fcl::Triangle& t = mesh.tri_indices[index];
  const Eigen::Vector3d a = mesh_pose * mesh.vertices[t[0]], b = mesh_pose * mesh.vertices[t[1]],
                        c = mesh_pose * mesh.vertices[t[2]];
  const Eigen::Vector3d normal = (b - a).cross(c - a);
  if (normal.norm() < 1e-18) return std::numeric_limits<double>::infinity();
  const Eigen::Vector3d n = normal.normalized();
  return n.dot(a) + Support(other, other_pose, -n);
}

}  // namespace

double Support(const fcl::CollisionGeometryd& g, const Eigen::Isometry3d& pose,
               const Eigen::Vector3d& direction) {
  const Eigen::Vector3d local = pose.linear().transpose() * direction;
  const double centre = direction.dot(pose.translation());
  if (const auto* s = dynamic_cast<const fcl::Sphered*>(&g)) return centre + s->radius;
  if (const auto* b = dynamic_cast<const fcl::Boxd*>(&g))
    return centre + 0.5 * local.cwiseAbs().dot(b->side);
  if (const auto* c = dynamic_cast<const fcl::Cylinderd*>(&g)) {
    const double along = std::abs(local.z());
    return centre + 0.5 * c->lz * along + c->radius * std::sqrt(std::max(0.0, 1.0 - along * along));
  }
  if (const auto* m = dynamic_cast<const Mesh*>(&g)) {
    double best = -std::numeric_limits<double>::infinity();
    for (int v = 0; v < m->num_vertices; ++v) best = std::max(best, local.dot(m->vertices[v]));
    return centre + best;
  }
  return std::numeric_limits<double>::infinity();
}

double MeshCollisionDepth(const fcl::CollisionResultd& result, const Eigen::Isometry3d& pose_1,
                          const Eigen::Isometry3d& pose_2) {
  double depth = std::numeric_limits<double>::infinity();
  for (size_t k = 0; k < result.numContacts(); ++k) {
    const fcl::Contactd& c = result.getContact(k);
    if (const auto* m = dynamic_cast<const Mesh*>(c.o1))
      depth = std::min(depth, FaceOverlap(*m, pose_1, c.b1, *c.o2, pose_2));
    if (const auto* m = dynamic_cast<const Mesh*>(c.o2))
      depth = std::min(depth, FaceOverlap(*m, pose_2, c.b2, *c.o1, pose_1));
  }
  return std::isfinite(depth) ? depth : 0.0;
}

}  // namespace teleop::grasp
