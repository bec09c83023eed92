// Parallel-jaw gripper model read from a plain URDF (urdfdom), ROS-free.
//
// Every pose and axis this class returns is expressed in the project's grasp convention frame
// (docs/conventions.md): origin at the gripper base, +z the approach direction, +x the finger
// closing axis. The URDFs keep their upstream frames (panda_hand closes along y; the WidowX
// gripper_link approaches along x) and carry a fixed `<name>_grasp_frame` link in the project
// convention; graspFrameInBase() is the one transform between the two.
//
// What the model takes from the URDF:
//   - base link      = the URDF root (or Spec::base_link),
//   - grasp frame    = the link named `*_grasp_frame` (or Spec::grasp_frame_link),
//   - TCP            = a link named `*_tcp` or `ee_gripper_link` (or Spec::tcp_link),
//   - finger joints  = the prismatic joints; exactly one of them is not a mimic joint and drives
//                      the others (multiplier / offset, chains of mimics resolved),
//   - finger pads    = on each finger (the subtree of a finger joint's child link), the collision
//                      element whose name contains "pad", else the one whose face is innermost
//                      along the closing axis,
//   - opening        = distance along the closing axis between the inner faces of the two pads;
//                      it is affine in the driving joint (Panda 2 q, WidowX 2 q − 0.018).
// Collision geometry: boxes are exact; a cylinder becomes its bounding box (2r × 2r × length,
// posed like the cylinder, so the box axis z is the cylinder axis); a sphere becomes its
// bounding cube. Mesh collision geometry is rejected at load time (GripperModelError).
//
// Out-of-range openings: the checked functions (jointPositionForOpening, linkPose,
// collisionBoxes, fingerPadBoxes, jointPositions, ...) throw GripperModelError for an opening
// outside [minOpening(), maxOpening()] by more than kOpeningTolerance (values inside the
// tolerance are clamped) or a non-finite one. clampOpening() saturates instead.
//
// A GripperModel is an immutable value (copyable, no urdfdom types in its state), safe to share
// between threads for reading.
#pragma once

#include <array>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

namespace graspldm_ros {
namespace core {

/// Thrown for a URDF that cannot be read or does not describe a supported parallel-jaw gripper,
/// and for openings / joint values / link names the model does not have.
class GripperModelError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One prismatic finger joint.
struct FingerJoint {
  std::string name;
  std::string parent_link;
  std::string child_link;
  /// Unit direction in which the joint's own positive value moves the child, in the grasp frame
  /// (evaluated at the minimum opening). Panda: joint1 +x, joint2 −x; WidowX: both +x (the right
  /// finger's value is −q through its multiplier −1).
  Eigen::Vector3d axis = Eigen::Vector3d::UnitX();
  double lower = 0.0;       ///< URDF limit, m
  double upper = 0.0;       ///< URDF limit, m
  double effort = 0.0;      ///< URDF limit, N
  double velocity = 0.0;    ///< URDF limit, m/s
  bool driving = false;     ///< the one non-mimic finger joint
  std::string mimic_joint;  ///< as written in the URDF ("" for the driving joint)
  /// Resolved against the driving joint: value = multiplier * q_driving + offset
  /// (1 and 0 for the driving joint itself).
  double multiplier = 1.0;
  double offset = 0.0;
  /// +1 when the finger sits on the +x side of the grasp frame, −1 on the −x side.
  int side = +1;

  /// This joint's value for a value of the driving joint.
  double positionFor(double driving_position) const {
    return multiplier * driving_position + offset;
  }
};

/// An oriented box: a collision element (exact for URDF boxes; bounding box for cylinders and
/// spheres), posed in the grasp frame.
struct CollisionBox {
  enum class Shape { kBox, kCylinder, kSphere };
  std::string link;
  std::string name;  ///< the collision element's name attribute ("" when unnamed)
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  ///< box centre and axes
  Eigen::Vector3d size = Eigen::Vector3d::Zero();          ///< full edge lengths, box axes
  Shape shape = Shape::kBox;                               ///< what the URDF element was

  /// Half-extent of the box along a unit direction `dir` (grasp frame).
  double halfExtentAlong(const Eigen::Vector3d& dir) const;
  /// The 8 corners in the grasp frame.
  std::array<Eigen::Vector3d, 8> corners() const;
};

/// A link's URDF inertial. `present` is false for links without one (then mass is 0).
struct LinkInertial {
  std::string link;
  bool present = false;
  double mass = 0.0;
  /// Centre of mass frame in the link frame (the URDF <inertial><origin>).
  Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();
  /// Inertia tensor about the centre of mass, in the axes of `origin` (URDF ixx..izz).
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();
};

class GripperModel {
 public:
  /// Openings within this distance outside [minOpening, maxOpening] are clamped, not rejected.
  static constexpr double kOpeningTolerance = 1e-9;

  /// Which links play which role. Empty fields are detected (see the file comment).
  struct Spec {
    std::string name;              ///< "" → from the robot name: "panda" / "widowx" / robot name
    std::string base_link;         ///< "" → URDF root link
    std::string grasp_frame_link;  ///< "" → the link named *_grasp_frame
    std::string tcp_link;          ///< "" → the link named *_tcp, else ee_gripper_link
  };

  /// Reads and parses a URDF file. Throws GripperModelError when the file cannot be read, the
  /// XML / URDF is invalid (the parser's messages are included), or the robot is not a
  /// supported parallel-jaw gripper (no prismatic finger joints, no grasp frame or TCP link,
  /// mesh collision geometry, pads not found on both sides, ...).
  static GripperModel fromUrdfFile(const std::string& path, const Spec& spec = Spec());
  /// Same from URDF XML text.
  static GripperModel fromUrdfString(const std::string& xml, const Spec& spec = Spec());
  /// "panda" / "widowx" (case-insensitive) → `urdf_dir`/urdfFileName(name); anything else is
  /// taken as a path to a URDF file (relative paths are tried as given, then under urdf_dir).
  static GripperModel load(const std::string& name_or_path, const std::string& urdf_dir);
  /// "panda" → "panda_hand.urdf", "widowx" → "widowx_gripper.urdf"; "" for other names.
  static std::string urdfFileName(const std::string& name);
  /// The gripper names load() resolves.
  static std::vector<std::string> knownGrippers();

  // ---- identity ------------------------------------------------------------------------------
  const std::string& name() const { return name_; }             ///< "panda", "widowx", ...
  const std::string& robotName() const { return robot_name_; }  ///< <robot name="...">
  const std::string& baseLink() const { return base_link_; }
  const std::string& graspFrameLink() const { return grasp_frame_link_; }
  const std::string& tcpLink() const { return tcp_link_; }
  const std::string& urdfXml() const { return urdf_xml_; }
  /// The file it was read from ("" when built from a string).
  const std::string& sourcePath() const { return source_path_; }

  // ---- frames ---------------------------------------------------------------------------------
  /// Pose of the grasp convention frame in the URDF base link (T_base_grasp). The URDF base
  /// pose for a grasp pose G is G * graspFrameInBase().inverse().
  const Eigen::Isometry3d& graspFrameInBase() const { return grasp_in_base_; }
  /// Pose of the TCP link in the grasp frame (translation (0, 0, tcpDepth()) for both grippers;
  /// the rotation is whatever the URDF gives the TCP link).
  const Eigen::Isometry3d& tcpOffset() const { return tcp_in_grasp_; }
  /// tcpOffset().translation().z(): Panda 0.1034 m, WidowX 0.093575 m.
  double tcpDepth() const { return tcp_in_grasp_.translation().z(); }
  static Eigen::Vector3d approachAxis() { return Eigen::Vector3d::UnitZ(); }
  static Eigen::Vector3d closingAxis() { return Eigen::Vector3d::UnitX(); }

  // ---- fingers and opening --------------------------------------------------------------------
  /// The prismatic joints, the driving one first, then in URDF tree order.
  const std::vector<FingerJoint>& fingerJoints() const { return finger_joints_; }
  const FingerJoint& drivingJoint() const { return finger_joints_.front(); }
  const FingerJoint& fingerJoint(const std::string& joint_name) const;  ///< throws if unknown
  double minOpening() const { return min_opening_; }                    ///< Panda 0, WidowX 0.012 m
  double maxOpening() const { return max_opening_; }  ///< Panda 0.08, WidowX 0.056 m
  /// Range of the driving joint allowed by every finger joint's limits.
  double minDrivingPosition() const { return q_min_; }
  double maxDrivingPosition() const { return q_max_; }
  /// Finite and within [minOpening, maxOpening] ± kOpeningTolerance.
  bool isValidOpening(double opening) const;
  /// Saturates into [minOpening, maxOpening]; throws GripperModelError for NaN.
  double clampOpening(double opening) const;
  /// Value of the driving joint for an opening (checked; Panda w / 2, WidowX w / 2 + 0.009 m).
  double jointPositionForOpening(double opening) const;
  /// Opening for a value of the driving joint (checked against its allowed range).
  double openingForJointPosition(double driving_position) const;
  /// Values of all movable joints for an opening (finger joints through their mimic relation,
  /// any other movable joint 0): what a sensor_msgs/JointState for this opening carries.
  std::map<std::string, double> jointPositions(double opening) const;

  // ---- kinematics and geometry ----------------------------------------------------------------
  const std::vector<std::string>& linkNames() const { return link_names_; }  ///< tree order
  bool hasLink(const std::string& link) const;
  /// Pose of `link` in the grasp frame at an opening (forward kinematics over the URDF tree).
  Eigen::Isometry3d linkPose(const std::string& link, double opening) const;
  /// Pose of `link` in the URDF base link at an opening.
  Eigen::Isometry3d linkPoseInBase(const std::string& link, double opening) const;
  /// Every collision element of every link as an oriented box in the grasp frame.
  std::vector<CollisionBox> collisionBoxes(double opening) const;
  /// The two finger pads: [0] the finger on the +x side, [1] the one on the −x side. Their inner
  /// faces are `opening` apart along x.
  std::array<CollisionBox, 2> fingerPadBoxes(double opening) const;
  /// How far the TCP can go below a flat top before the hand, not the fingers, touches it: the
  /// TCP depth minus the deepest point (along the approach) of the boxes that do not move with
  /// the opening. Panda 0.0374 m (its hand body), WidowX 0.0276 m (the bar
  /// between its fingers); infinity when every box moves.
  double palmClearance() const;
  /// Names of the two finger links carrying the pads, same order as fingerPadBoxes().
  const std::array<std::string, 2>& padLinks() const { return pad_links_; }

  // ---- mass properties ------------------------------------------------------------------------
  const std::vector<LinkInertial>& inertials() const { return inertials_; }  ///< tree order
  const LinkInertial& inertial(const std::string& link) const;               ///< throws if unknown
  double totalMass() const;

  /// Multi-line human-readable summary (name, links, opening range, TCP depth, joints, mass).
  std::string summary() const;

 private:
  struct JointRec {
    std::string name;
    enum class Type { kFixed, kPrismatic, kRevolute, kOther } type = Type::kFixed;
    Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();  ///< parent link → joint frame
    Eigen::Vector3d axis = Eigen::Vector3d::UnitX();           ///< in the joint frame
    int finger_index = -1;  ///< into finger_joints_, −1 for other joints
  };
  struct Shape {
    std::string name;
    CollisionBox::Shape shape = CollisionBox::Shape::kBox;
    Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();  ///< in the link frame
    Eigen::Vector3d size = Eigen::Vector3d::Zero();            ///< bounding box edge lengths
  };
  struct LinkRec {
    std::string name;
    int parent = -1;  ///< index into links_, −1 for the root
    JointRec joint;   ///< the joint from the parent (unused for the root)
    std::vector<Shape> shapes;
  };

  GripperModel() = default;
  static GripperModel build(const std::string& xml, const std::string& source_path,
                            const Spec& spec);

  int linkIndex(const std::string& link) const;  ///< −1 if unknown
  double checkedDrivingPosition(double opening) const;
  /// Pose of link i in the root link for a driving joint value (unchecked).
  Eigen::Isometry3d rootPose(int link, double q) const;
  /// Pose of link i in the grasp frame for a driving joint value (unchecked).
  Eigen::Isometry3d graspPose(int link, double q) const;
  CollisionBox boxFor(int link, const Shape& shape, double q) const;
  /// Inner-face coordinate along x of the pad on side s (0: +x, 1: −x) at driving value q.
  double padInnerFace(int side, double q) const;

  std::string name_, robot_name_, base_link_, grasp_frame_link_, tcp_link_;
  std::string urdf_xml_, source_path_;
  std::vector<LinkRec> links_;  ///< parents before children; links_[0] is the root
  std::vector<std::string> link_names_;
  int base_index_ = 0;
  Eigen::Isometry3d root_to_base_inv_ = Eigen::Isometry3d::Identity();  ///< T_base_root
  Eigen::Isometry3d grasp_in_base_ = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d grasp_in_root_inv_ = Eigen::Isometry3d::Identity();  ///< T_grasp_root
  Eigen::Isometry3d tcp_in_grasp_ = Eigen::Isometry3d::Identity();
  std::vector<FingerJoint> finger_joints_;
  std::array<int, 2> pad_link_index_{{-1, -1}};
  std::array<int, 2> pad_shape_index_{{-1, -1}};
  std::array<std::string, 2> pad_links_;
  double q_min_ = 0.0, q_max_ = 0.0;
  double opening_slope_ = 2.0, opening_offset_ = 0.0;  ///< opening = slope * q + offset
  double min_opening_ = 0.0, max_opening_ = 0.0;
  std::vector<LinkInertial> inertials_;
  /// Every prismatic / revolute joint: value = first * q_driving + second.
  std::map<std::string, std::pair<double, double>> joint_relation_;
};

}  // namespace core
}  // namespace graspldm_ros
