#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <vector>

#include "grasp/object.h"
#include "urdf/hand_model.h"

namespace teleop::grasp {

/// One contact between a link of the hand and an object, robot palm frame.
struct HandContact {
  int link = -1;                                      ///< index in HandModel::links()
  int object = -1;                                    ///< index in the object list
  Eigen::Vector3d point_m = Eigen::Vector3d::Zero();  ///< on the object's surface (m)
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  ///< object's outward unit normal there
  /// How far the link goes into the object (m); negative: the gap of a link within the
  /// contact margin that does not touch.
  double depth_m = 0.0;
};

/// The hand's collision geometry: the URDF's <collision> spheres, boxes, cylinders and meshes
/// (STL or OBJ files, with the URDF's scale, as FCL OBBRSS bounding-volume trees), per link.
/// Immutable after loading; shared by the contact finders built on it.
class HandCollision {
 public:
  /// Reads the <collision> elements of URDF text for the links of `model`; mesh URIs are
  /// resolved against `urdf_dir` (ResolveMeshUri). Throws std::runtime_error when the text
  /// does not parse. A mesh that is missing, unreadable, malformed or of another format
  /// (COLLADA is not read) is left out, with a message naming the link and the file in
  /// skipped_meshes(): a URDF fetched without its meshes still drives the hand (its other
  /// collision shapes still count).
  static std::shared_ptr<const HandCollision> FromString(const std::string& xml,
                                                         const urdf::HandModel& model,
                                                         const std::string& urdf_dir = "");
  /// Like FromString on the file at `path` (meshes under its folder); throws
  /// std::runtime_error naming it if unreadable.
  static std::shared_ptr<const HandCollision> FromFile(const std::string& path,
                                                       const urdf::HandModel& model);
  ~HandCollision();

  /// Number of collision shapes loaded, meshes included.
  int shape_count() const;
  /// Number of those shapes that are meshes.
  int mesh_count() const { return mesh_count_; }
  /// Why each collision mesh that could not be loaded was left out (one line each).
  const std::vector<std::string>& skipped_meshes() const { return skipped_meshes_; }
  /// Radius of a collision sphere centred on link `link`'s origin (a rounded fingertip), or
  /// 0 if it has none (m).
  double TipRadius(int link) const;

  struct Impl;
  const Impl& impl() const { return *impl_; }

 private:
  HandCollision();
  std::unique_ptr<Impl> impl_;
  int mesh_count_ = 0;
  std::vector<std::string> skipped_meshes_;
};

/// Finds the contacts between a hand and a fixed set of objects (FCL distance and collision
/// queries, bounding spheres first). Cheap to copy; thread-safe for Find.
class ContactFinder {
 public:
  /// Throws std::invalid_argument for a null hand, a bad object (CheckObject) or a negative
  /// margin. `margin_m`: a link this close to an object without touching is in contact.
  ContactFinder(std::shared_ptr<const HandCollision> hand, std::vector<Object> objects,
                double margin_m = 0.001);
  ~ContactFinder();

  /// Contacts at the link poses `link_in_palm` (indexed like HandModel::links(), from
  /// LinkPosesInRoot): at most one per collision shape and object, the deepest.
  std::vector<HandContact> Find(const std::vector<Eigen::Isometry3d>& link_in_palm) const;
  /// Per link (indexed like `link_in_palm`): how deep its deepest collision shape goes into
  /// any object (m), or -infinity where none touches; only links with `check[link]` set are
  /// tested (the others are -infinity). Collision queries only, no distances: cheaper than Find.
  std::vector<double> LinkDepths(const std::vector<Eigen::Isometry3d>& link_in_palm,
                                 const std::vector<char>& check) const;

  const std::vector<Object>& objects() const { return objects_; }
  double margin_m() const { return margin_m_; }

 private:
  struct Geometry;
  std::shared_ptr<const HandCollision> hand_;
  std::vector<Object> objects_;
  std::vector<std::shared_ptr<const Geometry>> geometry_;
  double margin_m_ = 0.001;
};

}  // namespace teleop::grasp
