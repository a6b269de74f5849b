#include "grasp/object.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace teleop::grasp {
namespace {

bool PositiveFinite(double v) { return v > 0.0 && std::isfinite(v); }

// Closest point to p on triangle abc (Ericson, Real-Time Collision Detection, 5.1.5).
Eigen::Vector3d ClosestOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                  const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + d1 / (d1 - d3) * ab;
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + d2 / (d2 - d6) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
  }
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

// Closest surface point in the object's own frame.
SurfacePoint LocalClosest(const Object& o, const Eigen::Vector3d& p) {
  SurfacePoint s;
  switch (o.shape) {
    case ShapeType::kSphere: {
      const double r = p.norm();
      s.normal = r > 1e-12 ? Eigen::Vector3d(p / r) : Eigen::Vector3d::UnitZ();
      s.point_m = o.radius_m * s.normal;
      s.signed_distance_m = r - o.radius_m;
      return s;
    }
    case ShapeType::kBox: {
      const Eigen::Vector3d half = 0.5 * o.box_size_m;
      const Eigen::Vector3d q = p.cwiseAbs() - half;
      if (q.maxCoeff() > 0.0) {  // outside: clamp onto the box
        s.point_m = p.cwiseMax(-half).cwiseMin(half);
        s.signed_distance_m = (p - s.point_m).norm();
        s.normal = (p - s.point_m).normalized();
        return s;
      }
      int axis = 0;  // inside: out through the nearest face
      q.maxCoeff(&axis);
      const double sign = p[axis] >= 0.0 ? 1.0 : -1.0;
      s.point_m = p;
      s.point_m[axis] = sign * half[axis];
      s.normal = sign * Eigen::Vector3d::Unit(axis);
      s.signed_distance_m = q[axis];
      return s;
    }
    case ShapeType::kCylinder: {
      const double half = 0.5 * o.length_m;
      const Eigen::Vector2d radial(p.x(), p.y());
      const double rho = radial.norm();
      const Eigen::Vector2d dir =
          rho > 1e-12 ? Eigen::Vector2d(radial / rho) : Eigen::Vector2d(1, 0);
      const double dr = rho - o.radius_m, dz = std::abs(p.z()) - half;
      const double sign_z = p.z() >= 0.0 ? 1.0 : -1.0;
      if (dr <= 0.0 && dz <= 0.0) {  // inside: the nearer of the side and the cap
        if (dr > dz) {
          s.point_m << o.radius_m * dir, p.z();
          s.normal << dir, 0.0;
          s.signed_distance_m = dr;
        } else {
          s.point_m << p.x(), p.y(), sign_z * half;
          s.normal = sign_z * Eigen::Vector3d::UnitZ();
          s.signed_distance_m = dz;
        }
        return s;
      }
      s.point_m << std::min(rho, o.radius_m) * dir, std::clamp(p.z(), -half, half);
      s.signed_distance_m = (p - s.point_m).norm();
      s.normal = (p - s.point_m).normalized();
      return s;
    }
    case ShapeType::kMesh: {
      double best = std::numeric_limits<double>::infinity();
      for (const Eigen::Vector3i& t : o.mesh->triangles) {
        const Eigen::Vector3d& a = o.mesh->vertices[t[0]];
        const Eigen::Vector3d& b = o.mesh->vertices[t[1]];
        const Eigen::Vector3d& c = o.mesh->vertices[t[2]];
        const Eigen::Vector3d q = ClosestOnTriangle(p, a, b, c);
        const double d = (p - q).squaredNorm();
        if (d < best) {
          best = d;
          s.point_m = q;
          s.normal = (b - a).cross(c - a).normalized();
        }
      }
      const double distance = std::sqrt(best);
      s.signed_distance_m = s.normal.dot(p - s.point_m) < 0.0 ? -distance : distance;
      return s;
    }
  }
  return s;
}

}  // namespace

const char* ShapeName(ShapeType shape) {
  switch (shape) {
    case ShapeType::kSphere:
      return "sphere";
    case ShapeType::kBox:
      return "box";
    case ShapeType::kCylinder:
      return "cylinder";
    case ShapeType::kMesh:
      return "mesh";
  }
  return "sphere";
}

ShapeType ParseShape(const std::string& name) {
  for (ShapeType s :
       {ShapeType::kSphere, ShapeType::kBox, ShapeType::kCylinder, ShapeType::kMesh}) {
    if (name == ShapeName(s)) return s;
  }
  throw std::invalid_argument("unknown object shape \"" + name +
                              "\" (known: sphere, box, cylinder, mesh)");
}

TriangleMesh LoadObjMesh(const std::string& path, double scale) {
  std::ifstream file(path);
  if (!file) throw std::runtime_error("cannot read mesh " + path);
  TriangleMesh mesh;
  std::string line;
  for (int number = 1; std::getline(file, line); ++number) {
    std::istringstream in(line);
    std::string tag;
    in >> tag;
    const std::string where = path + ":" + std::to_string(number);
    if (tag == "v") {
      Eigen::Vector3d v;
      if (!(in >> v.x() >> v.y() >> v.z()) || !v.allFinite()) {
        throw std::runtime_error(where + ": a vertex needs three numbers");
      }
      mesh.vertices.push_back(scale * v);
    } else if (tag == "f") {
      std::vector<int> face;
      for (std::string item; in >> item;) {
        const int index = std::atoi(item.c_str());  // "i", "i/t" or "i/t/n"
        const int resolved = index < 0 ? static_cast<int>(mesh.vertices.size()) + index : index - 1;
        if (index == 0 || resolved < 0 || resolved >= static_cast<int>(mesh.vertices.size())) {
          throw std::runtime_error(where + ": face vertex " + item + " does not exist");
        }
        face.push_back(resolved);
      }
      if (face.size() < 3) throw std::runtime_error(where + ": a face needs three vertices");
      for (size_t k = 1; k + 1 < face.size(); ++k)
        mesh.triangles.emplace_back(face[0], face[k], face[k + 1]);
    }
  }
  if (mesh.triangles.empty()) throw std::runtime_error("mesh " + path + " has no faces");
  return mesh;
}

void CheckObject(const Object& o) {
  const std::string who = "object \"" + o.name + "\": ";
  if (!(o.friction >= 0.0) || !std::isfinite(o.friction)) {
    throw std::invalid_argument(who + "friction must be a non-negative number");
  }
  if (!o.palm_from_object.matrix().allFinite()) throw std::invalid_argument(who + "bad pose");
  switch (o.shape) {
    case ShapeType::kSphere:
      if (!PositiveFinite(o.radius_m))
        throw std::invalid_argument(who + "radius_m must be positive");
      break;
    case ShapeType::kBox:
      if (!PositiveFinite(o.box_size_m.minCoeff()) || !o.box_size_m.allFinite()) {
        throw std::invalid_argument(who + "size_m must be three positive numbers");
      }
      break;
    case ShapeType::kCylinder:
      if (!PositiveFinite(o.radius_m) || !PositiveFinite(o.length_m)) {
        throw std::invalid_argument(who + "radius_m and length_m must be positive");
      }
      break;
    case ShapeType::kMesh:
      if (!o.mesh || o.mesh->triangles.empty())
        throw std::invalid_argument(who + "mesh has no faces");
      break;
  }
}

double CharacteristicLength(const Object& o) {
  switch (o.shape) {
    case ShapeType::kSphere:
      return o.radius_m;
    case ShapeType::kBox:
      return 0.5 * o.box_size_m.norm();
    case ShapeType::kCylinder:
      return std::hypot(o.radius_m, 0.5 * o.length_m);
    case ShapeType::kMesh: {
      double r = 0.0;
      for (const Eigen::Vector3d& v : o.mesh->vertices) r = std::max(r, v.norm());
      return r;
    }
  }
  return o.radius_m;
}

SurfacePoint ClosestSurfacePoint(const Object& object, const Eigen::Vector3d& point_in_palm) {
  const Eigen::Isometry3d& pose = object.palm_from_object;
  SurfacePoint s = LocalClosest(object, pose.inverse() * point_in_palm);
  s.point_m = pose * s.point_m;
  s.normal = pose.linear() * s.normal;
  return s;
}

}  // namespace teleop::grasp
