#include "grasp/mesh_file.h"

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <stdexcept>

namespace teleop::grasp {
namespace {

namespace fs = std::filesystem;

std::string Lower(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return text;
}

// A binary STL: 80-byte header, uint32 triangle count, 50 bytes a triangle (normal, three
// vertices as little-endian float32, a 16-bit attribute).
TriangleMesh ParseBinaryStl(const std::string& bytes) {
  TriangleMesh mesh;
  uint32_t count = 0;
  std::memcpy(&count, bytes.data() + 80, sizeof count);
  for (uint32_t t = 0; t < count; ++t) {
    const char* record = bytes.data() + 84 + 50 * static_cast<size_t>(t);
    const int first = static_cast<int>(mesh.vertices.size());
    for (int v = 0; v < 3; ++v) {
      float xyz[3];
      std::memcpy(xyz, record + 12 + 12 * v, sizeof xyz);
      mesh.vertices.emplace_back(xyz[0], xyz[1], xyz[2]);
    }
    mesh.triangles.emplace_back(first, first + 1, first + 2);
  }
  return mesh;
}

// An ASCII STL: "facet ... outer loop vertex x y z (x3) endloop endfacet".
TriangleMesh ParseAsciiStl(const std::string& text, const std::string& path) {
  TriangleMesh mesh;
  std::istringstream in(text);
  std::string line;
  int in_facet = 0;
  for (int number = 1; std::getline(in, line); ++number) {
    std::istringstream words(line);
    std::string tag;
    words >> tag;
    if (tag == "vertex") {
      Eigen::Vector3d v;
      if (!(words >> v.x() >> v.y() >> v.z()) || !v.allFinite())
        throw std::runtime_error(path + ":" + std::to_string(number) +
                                 ": a vertex needs three numbers");
      mesh.vertices.push_back(v);
      ++in_facet;
    } else if (tag == "endloop") {
      if (in_facet != 3)
        throw std::runtime_error(path + ":" + std::to_string(number) +
                                 ": a facet needs three vertices");
      const int first = static_cast<int>(mesh.vertices.size()) - 3;
      mesh.triangles.emplace_back(first, first + 1, first + 2);
      in_facet = 0;
    }
  }
  if (in_facet != 0) throw std::runtime_error(path + ": ends inside a facet");
  return mesh;
}

TriangleMesh LoadStl(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  if (!file) throw std::runtime_error("cannot read mesh " + path);
  const std::string bytes((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  TriangleMesh mesh;
  uint32_t count = 0;
  if (bytes.size() >= 84) std::memcpy(&count, bytes.data() + 80, sizeof count);
  if (bytes.size() >= 84 && bytes.size() == 84 + 50 * static_cast<size_t>(count)) {
    mesh = ParseBinaryStl(bytes);
  } else if (bytes.compare(0, 5, "solid") == 0) {
    mesh = ParseAsciiStl(bytes, path);
  } else {
    throw std::runtime_error("mesh " + path +
                             " is neither a binary STL (size does not match its triangle "
                             "count) nor an ASCII one (no \"solid\")");
  }
  for (const Eigen::Vector3d& v : mesh.vertices)
    if (!v.allFinite())
      throw std::runtime_error("mesh " + path + " has a vertex that is not finite");
  if (mesh.triangles.empty()) throw std::runtime_error("mesh " + path + " has no triangles");
  return mesh;
}

}  // namespace

std::string ResolveMeshUri(const std::string& uri, const std::string& urdf_dir) {
  const fs::path dir = urdf_dir.empty() ? fs::path(".") : fs::path(urdf_dir);
  if (uri.starts_with("package://")) {
    const size_t slash = uri.find('/', 10);
    if (slash == std::string::npos || slash + 1 >= uri.size())
      throw std::runtime_error("mesh URI " + uri + " names no file in its package");
    return (dir / uri.substr(slash + 1)).string();
  }
  if (uri.starts_with("file://")) return uri.substr(7);
  if (uri.find("://") != std::string::npos)
    throw std::runtime_error("mesh URI " + uri + ": only package://, file:// and paths are read");
  if (fs::path(uri).is_absolute()) return uri;
  return (dir / uri).string();
}

TriangleMesh LoadMeshFile(const std::string& path) {
  const std::string extension = Lower(fs::path(path).extension().string());
  if (extension == ".stl") return LoadStl(path);
  if (extension == ".obj") return LoadObjMesh(path);
  throw std::runtime_error("mesh " + path + ": " +
                           (extension.empty() ? std::string("no extension") : extension) +
                           " is not read (STL and OBJ are; convert COLLADA .dae to one of them)");
}

}  // namespace teleop::grasp
