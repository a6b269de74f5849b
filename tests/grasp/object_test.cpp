#include "grasp/object.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>

namespace teleop::grasp {
namespace {

Object Placed(ShapeType shape, const Eigen::Vector3d& at) {
  Object o;
  o.shape = shape;
  o.palm_from_object.translation() = at;
  return o;
}

TEST(Object, SphereSurfaceOutsideAndInside) {
  Object o = Placed(ShapeType::kSphere, {0.1, 0, 0});
  o.radius_m = 0.02;
  SurfacePoint s = ClosestSurfacePoint(o, {0.1, 0.05, 0});
  EXPECT_NEAR(s.signed_distance_m, 0.03, 1e-12);
  EXPECT_TRUE(s.point_m.isApprox(Eigen::Vector3d(0.1, 0.02, 0), 1e-12));
  EXPECT_TRUE(s.normal.isApprox(Eigen::Vector3d::UnitY(), 1e-12));
  s = ClosestSurfacePoint(o, {0.095, 0, 0});
  EXPECT_NEAR(s.signed_distance_m, -0.015, 1e-12);
  EXPECT_TRUE(s.point_m.isApprox(Eigen::Vector3d(0.08, 0, 0), 1e-12));
}

TEST(Object, BoxSurfaceUsesTheNearestFaceInsideAndTheClampOutside) {
  Object o = Placed(ShapeType::kBox, Eigen::Vector3d::Zero());
  o.box_size_m = {0.04, 0.06, 0.02};
  o.palm_from_object.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).matrix();
  // Object x is palm y: the palm point (0, 0.015, 0) is 5 mm inside the object's +x face.
  SurfacePoint s = ClosestSurfacePoint(o, {0, 0.015, 0});
  EXPECT_NEAR(s.signed_distance_m, -0.005, 1e-12);
  EXPECT_TRUE(s.normal.isApprox(Eigen::Vector3d::UnitY(), 1e-12));
  // Beyond a corner: distance to the corner (0.03, 0.02, 0.01) in palm axes.
  s = ClosestSurfacePoint(o, {0.04, 0.03, 0.02});
  EXPECT_NEAR(s.signed_distance_m, std::sqrt(0.01 * 0.01 * 3), 1e-12);
}

TEST(Object, CylinderSurfaceSideAndCap) {
  Object o = Placed(ShapeType::kCylinder, Eigen::Vector3d::Zero());
  o.radius_m = 0.02;
  o.length_m = 0.1;
  SurfacePoint s = ClosestSurfacePoint(o, {0.015, 0, 0.01});
  EXPECT_NEAR(s.signed_distance_m, -0.005, 1e-12);
  EXPECT_TRUE(s.normal.isApprox(Eigen::Vector3d::UnitX(), 1e-12));
  s = ClosestSurfacePoint(o, {0, 0.001, 0.047});
  EXPECT_NEAR(s.signed_distance_m, -0.003, 1e-12);
  EXPECT_TRUE(s.normal.isApprox(Eigen::Vector3d::UnitZ(), 1e-12));
  s = ClosestSurfacePoint(o, {0.05, 0, 0});
  EXPECT_NEAR(s.signed_distance_m, 0.03, 1e-12);
  EXPECT_NEAR(CharacteristicLength(o), std::hypot(0.02, 0.05), 1e-12);
}

TEST(Object, ObjMeshLoadsAndMatchesTheBox) {
  Object mesh = Placed(ShapeType::kMesh, {0, 0, 0.1});
  mesh.mesh = std::make_shared<TriangleMesh>(LoadObjMesh(TELEOP_TEST_DATA_DIR "/grasp/cube.obj"));
  EXPECT_EQ(mesh.mesh->triangles.size(), 12u);
  EXPECT_NO_THROW(CheckObject(mesh));
  Object box = Placed(ShapeType::kBox, {0, 0, 0.1});
  box.box_size_m = Eigen::Vector3d::Constant(0.04);
  for (const Eigen::Vector3d& p :
       {Eigen::Vector3d(0.01, 0.005, 0.115), Eigen::Vector3d(0.05, 0, 0.1),
        Eigen::Vector3d(-0.005, -0.019, 0.09)}) {
    const SurfacePoint a = ClosestSurfacePoint(mesh, p), b = ClosestSurfacePoint(box, p);
    EXPECT_NEAR(a.signed_distance_m, b.signed_distance_m, 1e-12);
    EXPECT_TRUE(a.normal.isApprox(b.normal, 1e-9));
  }
  EXPECT_NEAR(CharacteristicLength(mesh), 0.02 * std::sqrt(3.0), 1e-12);
}

TEST(Object, RefusesBadMeshesShapesAndSizes) {
  EXPECT_THROW(LoadObjMesh("/nonexistent/mesh.obj"), std::runtime_error);
  const std::string path = ::testing::TempDir() + "bad_mesh.obj";
  std::ofstream(path) << "v 0 0 0\nv 1 0 0\nf 1 2 7\n";
  EXPECT_THROW(LoadObjMesh(path), std::runtime_error);
  std::remove(path.c_str());
  EXPECT_THROW(ParseShape("torus"), std::invalid_argument);
  EXPECT_EQ(ParseShape("cylinder"), ShapeType::kCylinder);
  Object o;
  o.radius_m = 0.0;
  EXPECT_THROW(CheckObject(o), std::invalid_argument);
  o.radius_m = 0.01;
  o.friction = -0.1;
  EXPECT_THROW(CheckObject(o), std::invalid_argument);
  o.friction = 0.5;
  o.shape = ShapeType::kMesh;
  EXPECT_THROW(CheckObject(o), std::invalid_argument);
}

}  // namespace
}  // namespace teleop::grasp
