#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "grasp/grasp_quality.h"
#include "grasp/hand_collision.h"
#include "grasp/object.h"
#include "mapping/scene.h"
#include "server/app/grasp_monitor.h"
#include "urdf/hand_model.h"

namespace teleop::server::app {

/// The saved-grasp file format's name and version ("format", "version" of every record).
inline constexpr const char* kGraspFormat = "bh4-teleop.grasp";
inline constexpr int kGraspFormatVersion = 1;

/// The grasps folder `serve` uses without --grasps: $XDG_DATA_HOME/bh4-teleop/grasps, else
/// $HOME/.local/share/bh4-teleop/grasps, else ./bh4-teleop-grasps (no home).
std::filesystem::path DefaultGraspsDir();

/// Hex FNV-1a 64 of `text` (16 digits): the saved grasp's hash of the hand's URDF text.
std::string UrdfHash(const std::string& text);

/// What a grasp is saved from: the hand at `positions` in the scene `geometry`.
struct GraspSnapshot {
  std::string name;                        ///< the operator's name for it
  const urdf::HandModel* model = nullptr;  ///< the hand (its fingers loaded from the config)
  std::string urdf_text;                   ///< the URDF the hand was loaded from (hashed)
  Eigen::VectorXd positions;               ///< independent joints, rad or m
  std::shared_ptr<const mapping::SceneGeometry> geometry;  ///< scene with >= 1 object
  GraspState state;      ///< GraspMonitor::Evaluate at `positions`
  nlohmann::json k;      ///< {FINGER: k_i} of the mapping in force
  int64_t stamp_ns = 0;  ///< Unix epoch ns
};

/// The record (file contents) of a grasp: {"format","version","name","stamp" (UTC ISO 8601),
/// "stamp_ns","hand":{"name","urdf_fnv1a64"},"joint_state":{"name","position"} (independent
/// joints),"mimic_joint_state":{"name","position"},"fingertips_m":{FINGER:[x,y,z]} (palm),
/// "k":{FINGER:k},"object":PlacedObjectJson+{"index"},"contact_margin_m",
/// "contacts":[{"link","point_m","normal","depth_m"}] (on the object),
/// "quality":{"force_closure","epsilon","volume","contacts"}}. The object is the one with
/// the most contacts (the first on a tie). Throws std::invalid_argument when the scene has
/// no object or the snapshot lacks its model.
nlohmann::json MakeGraspRecord(const GraspSnapshot& snapshot);

/// The object of a record's "object" (PlacedObjectJson's form; a mesh is loaded from its
/// path). Throws std::invalid_argument naming the key on a bad one.
grasp::Object ObjectFromJson(const nlohmann::json& j);

/// A saved grasp evaluated again on a hand.
struct GraspEvaluation {
  grasp::GraspQuality quality;
  int contacts = 0;           ///< contacts on the object
  Eigen::VectorXd positions;  ///< the record's positions on this hand's independent joints
};

/// Re-evaluates a record on `model` (its collision geometry `collision`): the record's joint
/// positions, FK, contacts with `object` (the record's own if null) within the record's
/// contact margin, and the quality as the live monitor computes it (ObjectQuality). Throws
/// std::invalid_argument when the record is malformed or lacks a joint of the hand.
GraspEvaluation EvaluateGraspRecord(const nlohmann::json& record, const urdf::HandModel& model,
                                    const std::shared_ptr<const grasp::HandCollision>& collision,
                                    const grasp::Object* object = nullptr);

/// The record's independent joint positions in `model`'s order. Throws std::invalid_argument
/// naming a joint of the hand the record lacks.
Eigen::VectorXd RecordPositions(const nlohmann::json& record, const urdf::HandModel& model);

/// Throws std::invalid_argument unless `name` is 1..80 bytes with no control characters and
/// not only spaces (JSON strings are UTF-8 already).
void CheckGraspName(const std::string& name);
/// Whether `id` is a grasp id: 1..80 of [a-z0-9-], starting with a letter or digit.
bool IsGraspId(const std::string& id);

/// The saved grasps: one JSON file per grasp, DIR/ID.json, written atomically. The folder
/// is created on the first save. Not thread-safe (the server calls it from one thread).
class GraspLibrary {
 public:
  explicit GraspLibrary(std::filesystem::path dir) : dir_(std::move(dir)) {}

  /// Saves `record` under a new id made from its name (lower-case letters and digits, '-'
  /// between words, "-2", "-3"... if taken); returns the record with its "id". Throws
  /// std::runtime_error naming the file when it cannot be written.
  nlohmann::json Save(nlohmann::json record);
  /// A summary of every readable grasp, newest first: {"id","name","stamp","stamp_ns",
  /// "hand","object":{"name","shape"},"quality"}. Unreadable files are skipped.
  std::vector<nlohmann::json> List() const;
  /// The record `id`, or nullopt if there is none. Throws std::invalid_argument for a bad id
  /// and std::runtime_error when the file is not a grasp record.
  std::optional<nlohmann::json> Get(const std::string& id) const;
  /// Deletes `id`; false if there was none. Throws std::invalid_argument for a bad id.
  bool Remove(const std::string& id);

  const std::filesystem::path& dir() const { return dir_; }

 private:
  std::filesystem::path PathOf(const std::string& id) const;
  std::filesystem::path dir_;
};

/// Reads a grasp record file; throws std::runtime_error naming it when it is unreadable,
/// not JSON, or not a grasp record of a known version.
nlohmann::json LoadGraspRecord(const std::filesystem::path& path);

}  // namespace teleop::server::app
