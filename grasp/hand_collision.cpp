#include "grasp/hand_collision.h"

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>
#include <urdf_parser/urdf_parser.h>

#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "grasp/mesh_depth.h"
#include "grasp/mesh_file.h"

namespace teleop::grasp {
namespace {

Eigen::Isometry3d FromUrdfPose(const ::urdf::Pose& pose) {
  double x = 0, y = 0, z = 0, w = 1;
  pose.rotation.getQuaternion(x, y, z, w);
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = Eigen::Quaterniond(w, x, y, z).normalized().toRotationMatrix();
  out.translation() = Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
  return out;
}

// Contacts a collision query keeps between a mesh and an object (their faces give the depth).
constexpr size_t kDepthContacts = 32;

// How deep two geometries overlap (m), nullopt if they do not touch; `*probe` (if given)
// gets a point of the overlap, palm frame. Meshes: MeshCollisionDepth.
std::optional<double> Penetration(const fcl::CollisionGeometryd& a, const Eigen::Isometry3d& pose_a,
                                  const fcl::CollisionGeometryd& b, const Eigen::Isometry3d& pose_b,
                                  Eigen::Vector3d* probe) {
  fcl::CollisionRequestd request(kDepthContacts, true);
  fcl::CollisionResultd result;
  fcl::collide(&a, pose_a, &b, pose_b, request, result);
  if (result.numContacts() == 0) return std::nullopt;
  if (probe) *probe = result.getContact(0).pos;
  const bool mesh = a.getObjectType() == fcl::OT_BVH || b.getObjectType() == fcl::OT_BVH;
  if (mesh) return MeshCollisionDepth(result, pose_a, pose_b);
  double depth = result.getContact(0).penetration_depth;
  for (size_t k = 1; k < result.numContacts(); ++k)
    depth = std::max(depth, result.getContact(k).penetration_depth);
  return depth;
}

// Radius of a ball about the shape's origin that holds it (m).
double BoundingRadius(const fcl::CollisionGeometryd& g) {
  if (const auto* s = dynamic_cast<const fcl::Sphered*>(&g)) return s->radius;
  if (const auto* b = dynamic_cast<const fcl::Boxd*>(&g)) return 0.5 * b->side.norm();
  if (const auto* c = dynamic_cast<const fcl::Cylinderd*>(&g)) {
    return std::hypot(c->radius, 0.5 * c->lz);
  }
  return 1e9;
}

// The FCL model of a URDF collision mesh, scaled per axis; `*bounding_radius_m` gets the
// radius of a ball about the shape's origin that holds it. Errors name the link and file.
std::shared_ptr<fcl::CollisionGeometryd> LoadMeshShape(const std::string& uri,
                                                       const Eigen::Vector3d& scale,
                                                       const std::string& urdf_dir,
                                                       const std::string& link,
                                                       double* bounding_radius_m) {
  const std::string who = "hand collision: link " + link + ": ";
  if (!scale.allFinite() || !(scale.array() > 0.0).all())
    throw std::runtime_error(who + "mesh " + uri + ": the scale must be positive");
  TriangleMesh mesh;
  std::string path;
  try {
    path = ResolveMeshUri(uri, urdf_dir);
    mesh = LoadMeshFile(path);
  } catch (const std::runtime_error& e) {
    // The loader's errors name the file it read; the URDF's URI is added when it differs.
    const std::string uri_note = path.empty() || path == uri ? "" : " (the URDF's " + uri + ")";
    throw std::runtime_error(who + e.what() + uri_note);
  }
  std::vector<fcl::Vector3d> vertices;
  vertices.reserve(mesh.vertices.size());
  *bounding_radius_m = 0.0;
  for (const Eigen::Vector3d& v : mesh.vertices) {
    vertices.push_back(v.cwiseProduct(scale));
    *bounding_radius_m = std::max(*bounding_radius_m, vertices.back().norm());
  }
  std::vector<fcl::Triangle> triangles;
  triangles.reserve(mesh.triangles.size());
  for (const Eigen::Vector3i& t : mesh.triangles) triangles.emplace_back(t[0], t[1], t[2]);
  auto bvh = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
  bvh->beginModel(static_cast<int>(triangles.size()), static_cast<int>(vertices.size()));
  bvh->addSubModel(vertices, triangles);
  bvh->endModel();
  return bvh;
}

}  // namespace

struct HandCollision::Impl {
  struct Shape {
    int link = -1;
    Eigen::Isometry3d link_from_shape = Eigen::Isometry3d::Identity();
    std::shared_ptr<fcl::CollisionGeometryd> geometry;
    double bounding_radius_m = 0.0;
  };
  std::vector<Shape> shapes;
  std::vector<double> tip_radius_m;  ///< per link
};

struct ContactFinder::Geometry {
  std::shared_ptr<fcl::CollisionGeometryd> shape;
  double bounding_radius_m = 0.0;
};

HandCollision::HandCollision() : impl_(std::make_unique<Impl>()) {}
HandCollision::~HandCollision() = default;

std::shared_ptr<const HandCollision> HandCollision::FromString(const std::string& xml,
                                                               const urdf::HandModel& model,
                                                               const std::string& urdf_dir) {
  const ::urdf::ModelInterfaceSharedPtr parsed = ::urdf::parseURDF(xml);
  if (!parsed) throw std::runtime_error("hand collision: the URDF does not parse");
  std::shared_ptr<HandCollision> out(new HandCollision());
  Impl& impl = *out->impl_;
  impl.tip_radius_m.assign(model.links().size(), 0.0);
  for (size_t l = 0; l < model.links().size(); ++l) {
    const ::urdf::LinkConstSharedPtr link = parsed->getLink(model.links()[l].name);
    if (!link) continue;
    for (const ::urdf::CollisionSharedPtr& c : link->collision_array) {
      if (!c || !c->geometry) continue;
      Impl::Shape shape;
      shape.link = static_cast<int>(l);
      shape.link_from_shape = FromUrdfPose(c->origin);
      switch (c->geometry->type) {
        case ::urdf::Geometry::SPHERE: {
          const double r = static_cast<const ::urdf::Sphere&>(*c->geometry).radius;
          shape.geometry = std::make_shared<fcl::Sphered>(r);
          if (shape.link_from_shape.translation().norm() < 1e-9) {
            impl.tip_radius_m[l] = std::max(impl.tip_radius_m[l], r);
          }
          break;
        }
        case ::urdf::Geometry::BOX: {
          const auto& d = static_cast<const ::urdf::Box&>(*c->geometry).dim;
          shape.geometry = std::make_shared<fcl::Boxd>(d.x, d.y, d.z);
          break;
        }
        case ::urdf::Geometry::CYLINDER: {
          const auto& cyl = static_cast<const ::urdf::Cylinder&>(*c->geometry);
          shape.geometry = std::make_shared<fcl::Cylinderd>(cyl.radius, cyl.length);
          break;
        }
        case ::urdf::Geometry::MESH: {
          const auto& mesh = static_cast<const ::urdf::Mesh&>(*c->geometry);
          const Eigen::Vector3d scale(mesh.scale.x, mesh.scale.y, mesh.scale.z);
          try {
            shape.geometry =
                LoadMeshShape(mesh.filename, scale, urdf_dir, link->name, &shape.bounding_radius_m);
          } catch (const std::runtime_error& e) {
            out->skipped_meshes_.push_back(e.what());
            continue;
          }
          ++out->mesh_count_;
          break;
        }
        default:
          continue;
      }
      shape.geometry->computeLocalAABB();
      if (c->geometry->type != ::urdf::Geometry::MESH)
        shape.bounding_radius_m = BoundingRadius(*shape.geometry);
      impl.shapes.push_back(std::move(shape));
    }
  }
  return out;
}

std::shared_ptr<const HandCollision> HandCollision::FromFile(const std::string& path,
                                                             const urdf::HandModel& model) {
  std::ifstream file(path);
  if (!file) throw std::runtime_error("hand collision: cannot read " + path);
  std::stringstream text;
  text << file.rdbuf();
  return FromString(text.str(), model, std::filesystem::path(path).parent_path().string());
}

int HandCollision::shape_count() const { return static_cast<int>(impl_->shapes.size()); }

double HandCollision::TipRadius(int link) const {
  if (link < 0 || link >= static_cast<int>(impl_->tip_radius_m.size())) return 0.0;
  return impl_->tip_radius_m[link];
}

ContactFinder::ContactFinder(std::shared_ptr<const HandCollision> hand, std::vector<Object> objects,
                             double margin_m)
    : hand_(std::move(hand)), objects_(std::move(objects)), margin_m_(margin_m) {
  if (!hand_) throw std::invalid_argument("contact finder: no hand collision geometry");
  if (!(margin_m >= 0.0) || !std::isfinite(margin_m)) {
    throw std::invalid_argument("contact finder: margin_m must be a non-negative number");
  }
  for (const Object& o : objects_) {
    CheckObject(o);
    auto g = std::make_shared<Geometry>();
    switch (o.shape) {
      case ShapeType::kSphere:
        g->shape = std::make_shared<fcl::Sphered>(o.radius_m);
        break;
      case ShapeType::kBox:
        g->shape =
            std::make_shared<fcl::Boxd>(o.box_size_m.x(), o.box_size_m.y(), o.box_size_m.z());
        break;
      case ShapeType::kCylinder:
        g->shape = std::make_shared<fcl::Cylinderd>(o.radius_m, o.length_m);
        break;
      case ShapeType::kMesh: {
        auto bvh = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
        std::vector<fcl::Triangle> triangles;
        for (const Eigen::Vector3i& t : o.mesh->triangles) triangles.emplace_back(t[0], t[1], t[2]);
        bvh->beginModel();
        bvh->addSubModel(o.mesh->vertices, triangles);
        bvh->endModel();
        g->shape = bvh;
        break;
      }
    }
    g->shape->computeLocalAABB();
    g->bounding_radius_m = CharacteristicLength(o);
    geometry_.push_back(std::move(g));
  }
}

ContactFinder::~ContactFinder() = default;

std::vector<HandContact> ContactFinder::Find(
    const std::vector<Eigen::Isometry3d>& link_in_palm) const {
  std::vector<HandContact> contacts;
  const auto& shapes = hand_->impl().shapes;
  for (size_t o = 0; o < objects_.size(); ++o) {
    const Object& object = objects_[o];
    const Geometry& g = *geometry_[o];
    const Eigen::Isometry3d& palm_from_object = object.palm_from_object;
    for (const auto& shape : shapes) {
      if (shape.link >= static_cast<int>(link_in_palm.size())) continue;
      const Eigen::Isometry3d palm_from_shape = link_in_palm[shape.link] * shape.link_from_shape;
      const double centres =
          (palm_from_shape.translation() - palm_from_object.translation()).norm();
      if (centres > shape.bounding_radius_m + g.bounding_radius_m + margin_m_) continue;

      HandContact contact;
      contact.link = shape.link;
      contact.object = static_cast<int>(o);
      Eigen::Vector3d probe;
      if (const std::optional<double> depth =
              Penetration(*shape.geometry, palm_from_shape, *g.shape, palm_from_object, &probe)) {
        contact.depth_m = *depth;
      } else {
        fcl::DistanceRequestd distance_request(true);
        fcl::DistanceResultd distance;
        fcl::distance(shape.geometry.get(), palm_from_shape, g.shape.get(), palm_from_object,
                      distance_request, distance);
        if (distance.min_distance > margin_m_) continue;
        contact.depth_m = -std::max(0.0, distance.min_distance);
        probe = distance.nearest_points[0];
      }
      const SurfacePoint surface = ClosestSurfacePoint(object, probe);
      contact.point_m = surface.point_m;
      contact.normal = surface.normal;
      contacts.push_back(contact);
    }
  }
  return contacts;
}

std::vector<double> ContactFinder::LinkDepths(const std::vector<Eigen::Isometry3d>& link_in_palm,
                                              const std::vector<char>& check) const {
  std::vector<double> depth(link_in_palm.size(), -std::numeric_limits<double>::infinity());
  for (size_t o = 0; o < objects_.size(); ++o) {
    const Geometry& g = *geometry_[o];
    const Eigen::Isometry3d& palm_from_object = objects_[o].palm_from_object;
    for (const auto& shape : hand_->impl().shapes) {
      const auto link = static_cast<size_t>(shape.link);
      if (link >= link_in_palm.size() || link >= check.size() || !check[link]) continue;
      const Eigen::Isometry3d palm_from_shape = link_in_palm[link] * shape.link_from_shape;
      const double centres =
          (palm_from_shape.translation() - palm_from_object.translation()).norm();
      if (centres > shape.bounding_radius_m + g.bounding_radius_m) continue;
      if (const std::optional<double> d =
              Penetration(*shape.geometry, palm_from_shape, *g.shape, palm_from_object, nullptr))
        depth[link] = std::max(depth[link], *d);
    }
  }
  return depth;
}

}  // namespace teleop::grasp
