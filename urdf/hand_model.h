#pragma once

#include <Eigen/Geometry>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace teleop::urdf {

/// Kind of a URDF joint; planar and floating joints are refused by the loader.
enum class JointType { kRevolute, kContinuous, kPrismatic, kFixed };

/// A mimic rule: position = multiplier * position(source) + offset.
struct Mimic {
  int source = -1;  ///< index of the source joint in HandModel::joints()
  double multiplier = 1.0;
  double offset = 0.0;
};

/// One joint of the hand; angles in radians, prismatic travel in metres.
struct Joint {
  std::string name;
  JointType type = JointType::kFixed;
  int parent_link = -1;  ///< index in HandModel::links()
  int child_link = -1;   ///< index in HandModel::links()
  Eigen::Isometry3d parent_from_joint = Eigen::Isometry3d::Identity();  ///< URDF <origin>
  Eigen::Vector3d axis = Eigen::Vector3d::UnitX();  ///< unit axis in the joint frame
  double lower = 0.0;                               ///< position limit (continuous: -inf)
  double upper = 0.0;                               ///< position limit (continuous: +inf)
  double velocity_limit = 0;                        ///< rad/s or m/s; 0 when the URDF gives none
  double effort_limit = 0;
  std::optional<Mimic> mimic;  ///< set when this joint follows another
  int independent_index = -1;  ///< index in the independent vector, -1 if fixed or mimic
};

/// One link: its name and the joint that carries it (-1 for the root).
struct Link {
  std::string name;
  int parent_joint = -1;
};

/// Configuration of one finger: which link is its fingertip.
struct FingerSpec {
  std::string name;      ///< e.g. "index"
  std::string tip_link;  ///< e.g. "index_tip"
  /// The fingertip point in the tip link's frame, m: zero (the link's origin) for a URDF with
  /// fingertip links; the distal link's end for one whose last links are the distal phalanges.
  Eigen::Vector3d tip_offset = Eigen::Vector3d::Zero();
};

/// A finger resolved against the model.
struct Finger {
  std::string name;
  int tip_link = -1;
  Eigen::Vector3d tip_offset = Eigen::Vector3d::Zero();  ///< the tip point in the tip link's frame
  std::vector<int>
      chain;  ///< joint indices from the root to the tip link, in order (fixed included)
  std::vector<int> variables;  ///< independent-vector indices that move this tip, ascending
};

/// Bounds of one independent joint that keep it and every mimic follower (through the
/// follower's multiplier and offset) inside their URDF limits.
struct IndependentBounds {
  double lower = 0.0;           ///< rad or m (-inf when unbounded)
  double upper = 0.0;           ///< rad or m (+inf when unbounded)
  double velocity_limit = 0.0;  ///< smallest own or follower limit / |multiplier|; 0: none given
  std::string lower_by;         ///< joint whose limit sets `lower` (this joint or a follower)
  std::string upper_by;         ///< joint whose limit sets `upper`
  std::string velocity_by;      ///< joint whose limit sets `velocity_limit`, empty if none
};

/// The finger table (configuration), not the URDF, is wrong: a tip link that is no link
/// of the URDF, or that no joint moves. Not wrapped as "invalid URDF" by the loaders.
class FingerTableError : public std::runtime_error {
 public:
  /// `leaf_links`: the URDF's links that carry no joint, the likely fingertips.
  FingerTableError(const std::string& message, std::vector<std::string> leaf_links)
      : std::runtime_error(message), leaf_links_(std::move(leaf_links)) {}
  const std::vector<std::string>& leaf_links() const { return leaf_links_; }

 private:
  std::vector<std::string> leaf_links_;
};

/// A kinematic hand model loaded from URDF. Immutable after loading; cheap to copy.
/// Positions come in two forms: the independent vector (one entry per non-fixed,
/// non-mimic joint, in the order of independent_joints()) and the full vector (one
/// entry per joint in joints(), fixed joints 0, mimic joints following their rule).
/// links() and joints() are in URDF document order. A position vector of the wrong size
/// throws std::invalid_argument, a finger index out of range std::out_of_range.
class HandModel {
 public:
  /// Loads a URDF file. Throws std::runtime_error naming the file and the problem.
  static HandModel FromFile(const std::string& path, const std::vector<FingerSpec>& fingers);
  /// Loads URDF text. Throws std::runtime_error naming the problem.
  static HandModel FromString(const std::string& xml, const std::vector<FingerSpec>& fingers);
  /// The BH4 finger table: thumb, index, middle, ring -> <finger>_tip.
  static std::vector<FingerSpec> DefaultFingers();

  const std::string& name() const { return name_; }
  const std::vector<Link>& links() const { return links_; }
  const std::vector<Joint>& joints() const { return joints_; }
  const std::vector<Finger>& fingers() const { return fingers_; }
  /// Indices into joints() of the independent (commanded) joints, in URDF document order.
  const std::vector<int>& independent_joints() const { return independent_; }
  /// Per independent joint: limits including its mimic followers', same order.
  const std::vector<IndependentBounds>& independent_bounds() const { return bounds_; }
  /// The root link (robot palm frame R).
  int root_link() const { return root_link_; }

  int LinkIndex(const std::string& name) const;  ///< -1 if absent
  /// Links that are no joint's parent (fingertip candidates), in URDF document order.
  std::vector<std::string> LeafLinks() const;
  int JointIndex(const std::string& name) const;   ///< -1 if absent
  int FingerIndex(const std::string& name) const;  ///< -1 if absent

  /// Independent positions of the home pose: 0 clamped into independent_bounds().
  Eigen::VectorXd HomePositions() const;
  /// Clamps independent positions into independent_bounds() (followers' limits included).
  Eigen::VectorXd Clamp(const Eigen::VectorXd& independent) const;
  /// Expands independent positions to the full vector (mimic rules applied).
  Eigen::VectorXd FullPositions(const Eigen::VectorXd& independent) const;
  /// Like FullPositions, writing into `*full` (resized only when its size differs: no
  /// allocation when reused, for IK inner loops).
  void FullPositionsInto(const Eigen::VectorXd& independent, Eigen::VectorXd* full) const;

  /// Pose of every link in the root frame, indexed like links(); full positions.
  std::vector<Eigen::Isometry3d> LinkPosesInRoot(const Eigen::VectorXd& full) const;
  /// Fingertip position of finger `finger` in the root (palm) frame, metres; full positions.
  Eigen::Vector3d TipInPalm(int finger, const Eigen::VectorXd& full) const;
  /// Fingertip position in the palm frame (metres) and, in `*jacobian`, its derivative with
  /// respect to the finger's variables: column c belongs to fingers()[finger].variables[c]
  /// (m/rad or m/m; a mimic joint adds its chained multiplier times its own motion to its
  /// source's column). `*jacobian` is resized to 3 x variables.size() only when needed.
  /// Full positions, which must follow the mimic rules (as FullPositions makes them).
  Eigen::Vector3d TipJacobian(int finger, const Eigen::VectorXd& full,
                              Eigen::Matrix3Xd* jacobian) const;
  /// Chain length of a finger at home: sum of joint-to-joint distances from the first
  /// moving joint the finger owns alone (not moved for another finger too, e.g. a wrist)
  /// to the tip, metres (the robot finger length used for k_i).
  double FingerLength(int finger) const;
  /// Independent-vector indices that move this finger and no other finger, ascending.
  std::vector<int> OwnedVariables(int finger) const;

  /// Empty when independent positions `independent` keep every joint, mimic followers
  /// included, inside its position limits; otherwise a sentence naming the first joint
  /// that leaves them (for a follower: its rule and the leader's value).
  std::string LimitProblem(const Eigen::VectorXd& independent) const;
  /// Number of joints (followers included) outside their position limits, plus those
  /// faster than their URDF velocity limit, for independent positions and velocities
  /// (rad/s or m/s; empty velocities: positions only). Tolerance 1e-9 rad, 1e-6 relative.
  int CountLimitViolations(const Eigen::VectorXd& independent,
                           const Eigen::VectorXd& independent_velocity) const;

 private:
  /// Resolves mimic rules, the independent vector, joint order and the finger table;
  /// validates them. Called by the loader once links_ and joints_ are filled.
  /// `mimic_sources[j]` names the source joint of joints_[j], empty when it mimics nothing.
  void Finalize(const std::vector<std::string>& mimic_sources,
                const std::vector<FingerSpec>& fingers);
  void ResolveMimics(const std::vector<std::string>& mimic_sources);
  void ResolveJointOrder();
  void ResolveFingers(const std::vector<FingerSpec>& fingers);
  void ResolveBounds();

  std::string name_;
  std::vector<Link> links_;
  std::vector<Joint> joints_;
  std::vector<Finger> fingers_;
  std::vector<int> independent_;
  std::vector<IndependentBounds> bounds_;
  int root_link_ = -1;
  std::vector<int> joint_order_;  ///< joints, parents before children
  std::vector<int> mimic_order_;  ///< mimic joints, sources before followers
  /// Per chain joint of each finger: which Jacobian column it drives (-1: none) and the
  /// chained mimic multiplier d(position)/d(variable).
  struct ChainColumn {
    int column = -1;
    double multiplier = 1.0;
  };
  std::vector<std::vector<ChainColumn>> chain_columns_;
};

}  // namespace teleop::urdf
