#pragma once

#include <string>

#include "grasp/object.h"

namespace teleop::grasp {

/// The file a URDF mesh URI names, as the page's /api/v1/robot/files/ resolves it:
/// "package://PKG/REL" and a relative "REL" are REL under `urdf_dir` (the URDF's folder;
/// empty: the current folder), "file:///ABS" and an absolute path are taken as they are.
/// Throws std::runtime_error for another scheme (http://, ...) or a malformed package URI.
std::string ResolveMeshUri(const std::string& uri, const std::string& urdf_dir);

/// Loads a triangle mesh from an STL (binary or ASCII) or Wavefront OBJ file, by extension
/// (case-insensitive), in the file's units. Throws std::runtime_error naming the file and
/// the problem: unreadable, malformed, no triangles, or another format (COLLADA .dae is not
/// read: convert it to STL or OBJ).
TriangleMesh LoadMeshFile(const std::string& path);

}  // namespace teleop::grasp
