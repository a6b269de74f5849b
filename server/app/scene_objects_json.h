#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "grasp/object.h"
#include "mapping/scene.h"

namespace teleop::server::app {

/// Reads the configuration's "scene.objects": an array of
/// {"name","shape":"sphere"|"box"|"cylinder"|"mesh","radius_m","length_m","size_m":[x,y,z],
/// "mesh":OBJ path,"mesh_scale","friction" (default 0.5),"rpy":[r,p,y] (rad),
/// "center_m":[x,y,z]|null (robot palm frame; null: placed between the home fingertips of
/// "between", default thumb, index, middle, shifted by "offset_m")}, every key optional but
/// "shape". Throws std::invalid_argument naming the key (e.g. "scene.objects[0].radius_m").
std::vector<mapping::ObjectOptions> ParseSceneObjects(const nlohmann::json& j,
                                                      const std::string& where);
/// The configuration form of `objects` (ParseSceneObjects reads it back).
nlohmann::json SceneObjectsJson(const std::vector<mapping::ObjectOptions>& objects);
/// A placed object as the page and saved grasps see it: {"name","shape","radius_m",
/// "length_m","size_m","mesh","mesh_scale","friction","pose":{"position_m","quaternion_xyzw"}},
/// robot palm frame.
nlohmann::json PlacedObjectJson(const grasp::Object& object);

}  // namespace teleop::server::app
