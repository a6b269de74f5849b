#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <vector>

namespace teleop::grasp {

/// Shape of an object to grasp.
enum class ShapeType { kSphere, kBox, kCylinder, kMesh };

/// "sphere", "box", "cylinder" or "mesh".
const char* ShapeName(ShapeType shape);
/// The shape named `name`; throws std::invalid_argument naming the known shapes otherwise.
ShapeType ParseShape(const std::string& name);

/// A triangle mesh in the object's frame (m); triangles wound counter-clockwise seen from
/// outside, so face normals point out.
struct TriangleMesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3i> triangles;
};

/// Loads the vertices and faces of a Wavefront OBJ file (polygons fanned into triangles),
/// scaled by `scale`. Throws std::runtime_error naming the file and line on a bad file.
TriangleMesh LoadObjMesh(const std::string& path, double scale = 1.0);

/// One rigid object in the robot palm frame. Sphere: radius_m. Box: box_size_m (full side
/// lengths along the object's x, y, z). Cylinder: radius_m, length_m along the object's z.
/// Mesh: `mesh` (loaded from mesh_path).
struct Object {
  std::string name = "object";
  ShapeType shape = ShapeType::kSphere;
  Eigen::Isometry3d palm_from_object = Eigen::Isometry3d::Identity();  ///< pose, palm frame
  double radius_m = 0.02;
  double length_m = 0.06;
  Eigen::Vector3d box_size_m = Eigen::Vector3d::Constant(0.04);
  std::string mesh_path;  ///< OBJ file of a mesh object (kept for the page and saved grasps)
  double mesh_scale = 1.0;
  std::shared_ptr<const TriangleMesh> mesh;  ///< set for kMesh
  double friction = 0.5;                     ///< Coulomb coefficient mu of every contact
};

/// Throws std::invalid_argument naming the field when a size is not positive and finite, the
/// friction is negative, or a mesh object has no triangles.
void CheckObject(const Object& object);

/// Largest distance from the object's origin to its surface (m): the torque scale of the
/// grasp wrench space.
double CharacteristicLength(const Object& object);

/// The point of an object's surface nearest to a query point, palm frame.
struct SurfacePoint {
  Eigen::Vector3d point_m = Eigen::Vector3d::Zero();  ///< on the surface (m)
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  ///< unit outward normal there
  double signed_distance_m = 0.0;                     ///< query to surface; negative inside
};

/// The surface point of `object` nearest to `point_in_palm` (m), with the outward normal
/// and the signed distance. A mesh is taken as closed; inside is judged by the face normal.
SurfacePoint ClosestSurfacePoint(const Object& object, const Eigen::Vector3d& point_in_palm);

}  // namespace teleop::grasp
