#pragma once

#include <fcl/narrowphase/collision.h>

#include <Eigen/Geometry>

namespace teleop::grasp {

/// Largest extent of a collision geometry (sphere, box, cylinder or OBBRSS mesh) at `pose`
/// along the unit direction `direction`: max over its points x of direction . x (m).
double Support(const fcl::CollisionGeometryd& geometry, const Eigen::Isometry3d& pose,
               const Eigen::Vector3d& direction);

/// Penetration depth (m) of a collision in which at least one side is a triangle mesh:
/// the smallest overlap, over the face normals of the mesh triangles in contact, of the two
/// geometries along that normal (the separating-axis depth on those faces; meshes wound
/// counter-clockwise seen from outside). FCL's own per-triangle depths are not used: its
/// sphere-triangle depth has the wrong sign and its GJK ones measure against one flat
/// triangle. Returns 0 when no contact names a mesh triangle.
double MeshCollisionDepth(const fcl::CollisionResultd& result, const Eigen::Isometry3d& pose_1,
                          const Eigen::Isometry3d& pose_2);

}  // namespace teleop::grasp
