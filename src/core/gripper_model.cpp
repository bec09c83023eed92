#include "graspldm_ros/core/gripper_model.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iomanip>
#include <limits>
#include <mutex>
#include <set>
#include <sstream>
#include <utility>

#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

namespace graspldm_ros {
namespace core {

namespace {

[[noreturn]] void fail(const std::string& message) {
  throw GripperModelError("GripperModel: " + message);
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

bool endsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

std::string fmt(double v) {
  std::ostringstream os;
  os << std::setprecision(10) << v;
  return os.str();
}

std::string joinNames(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

/// Collects what urdfdom reports through console_bridge while it parses, so that the exception
/// can carry the parser's reason. Installed for the duration of one parse (serialised by a
/// mutex; console_bridge's handler is process-global). Messages of a successful parse are
/// re-emitted through the previous handler afterwards.
class ParserMessages : public console_bridge::OutputHandler {
 public:
  ParserMessages() { console_bridge::useOutputHandler(this); }
  ~ParserMessages() override { console_bridge::restorePreviousOutputHandler(); }
  ParserMessages(const ParserMessages&) = delete;
  ParserMessages& operator=(const ParserMessages&) = delete;

  void log(const std::string& text, console_bridge::LogLevel level, const char* filename,
           int line) override {
    entries_.push_back({text, level, filename ? filename : "", line});
  }
  std::string joined() const {
    std::string out;
    for (const auto& e : entries_) {
      std::string t = e.text;
      while (!t.empty() && std::isspace(static_cast<unsigned char>(t.back()))) t.pop_back();
      if (!t.empty()) out += (out.empty() ? "" : "; ") + t;
    }
    return out;
  }
  struct Entry {
    std::string text;
    console_bridge::LogLevel level;
    std::string file;
    int line;
  };
  const std::vector<Entry>& entries() const { return entries_; }

 private:
  std::vector<Entry> entries_;
};

std::mutex& parserMutex() {
  static std::mutex m;
  return m;
}

urdf::ModelInterfaceSharedPtr parse(const std::string& xml, const std::string& what) {
  std::lock_guard<std::mutex> lock(parserMutex());
  urdf::ModelInterfaceSharedPtr model;
  std::vector<ParserMessages::Entry> messages;
  std::string joined;
  {
    ParserMessages capture;
    try {
      model = urdf::parseURDF(xml);
    } catch (const std::exception& e) {
      capture.log(e.what(), console_bridge::CONSOLE_BRIDGE_LOG_ERROR, nullptr, 0);
      model.reset();
    }
    messages = capture.entries();
    joined = capture.joined();
  }
  if (!model) {
    fail("invalid URDF" + what + ": " + (joined.empty() ? "the parser rejected it" : joined));
  }
  for (const auto& m : messages) {
    console_bridge::log(m.file.c_str(), m.line, m.level, "%s", m.text.c_str());
  }
  return model;
}

Eigen::Isometry3d toIsometry(const urdf::Pose& p) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  Eigen::Quaterniond q(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z);
  if (q.norm() < 1e-12) q = Eigen::Quaterniond::Identity();
  t.linear() = q.normalized().toRotationMatrix();
  t.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  return t;
}

bool samePose(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double tol = 1e-9) {
  return (a.matrix() - b.matrix()).cwiseAbs().maxCoeff() <= tol;
}

}  // namespace

// ---- CollisionBox --------------------------------------------------------------------------

double CollisionBox::halfExtentAlong(const Eigen::Vector3d& dir) const {
  const Eigen::Matrix3d r = pose.linear();
  double h = 0.0;
  for (int i = 0; i < 3; ++i) h += std::abs(dir.dot(r.col(i))) * 0.5 * size(i);
  return h;
}

std::array<Eigen::Vector3d, 8> CollisionBox::corners() const {
  std::array<Eigen::Vector3d, 8> out;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d local(((i & 1) ? 0.5 : -0.5) * size.x(),
                                ((i & 2) ? 0.5 : -0.5) * size.y(),
                                ((i & 4) ? 0.5 : -0.5) * size.z());
    out[static_cast<size_t>(i)] = pose * local;
  }
  return out;
}

// ---- loading -------------------------------------------------------------------------------

std::string GripperModel::urdfFileName(const std::string& name) {
  const std::string n = lower(name);
  if (n == "panda") return "panda_hand.urdf";
  if (n == "widowx") return "widowx_gripper.urdf";
  return "";
}

std::vector<std::string> GripperModel::knownGrippers() { return {"panda", "widowx"}; }

GripperModel GripperModel::fromUrdfFile(const std::string& path, const Spec& spec) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (path.empty()) fail("no URDF file given (empty path)");
  if (!fs::exists(path, ec)) fail("URDF file '" + path + "' does not exist");
  if (!fs::is_regular_file(path, ec)) fail("URDF path '" + path + "' is not a regular file");
  std::ifstream in(path, std::ios::binary);
  if (!in) fail("cannot open URDF file '" + path + "'");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) fail("cannot read URDF file '" + path + "'");
  return build(ss.str(), path, spec);
}

GripperModel GripperModel::fromUrdfString(const std::string& xml, const Spec& spec) {
  return build(xml, "", spec);
}

GripperModel GripperModel::load(const std::string& name_or_path, const std::string& urdf_dir) {
  namespace fs = std::filesystem;
  const std::string file = urdfFileName(name_or_path);
  if (!file.empty()) {
    if (urdf_dir.empty()) {
      fail("gripper '" + name_or_path + "' needs the URDF directory (urdf_dir is empty)");
    }
    return fromUrdfFile((fs::path(urdf_dir) / file).string());
  }
  std::vector<std::string> tried{name_or_path};
  std::error_code ec;
  if (!name_or_path.empty() && fs::is_regular_file(name_or_path, ec)) {
    return fromUrdfFile(name_or_path);
  }
  if (!name_or_path.empty() && !urdf_dir.empty() && fs::path(name_or_path).is_relative()) {
    const std::string candidate = (fs::path(urdf_dir) / name_or_path).string();
    tried.push_back(candidate);
    if (fs::is_regular_file(candidate, ec)) return fromUrdfFile(candidate);
  }
  std::string tried_list;
  for (const auto& t : tried) tried_list += (tried_list.empty() ? "'" : ", '") + t + "'";
  fail("unknown gripper '" + name_or_path + "': expected one of " + joinNames(knownGrippers()) +
       " or the path of a URDF file (tried " + tried_list + ")");
}

GripperModel GripperModel::build(const std::string& xml, const std::string& source_path,
                                 const Spec& spec) {
  const std::string what = source_path.empty() ? "" : " in '" + source_path + "'";
  if (xml.find_first_not_of(" \t\r\n") == std::string::npos) fail("empty URDF" + what);
  const urdf::ModelInterfaceSharedPtr model = parse(xml, what);

  GripperModel m;
  m.urdf_xml_ = xml;
  m.source_path_ = source_path;
  m.robot_name_ = model->getName();
  const std::string robot = "robot '" + m.robot_name_ + "'" + what;

  // ---- links in tree order (parents first) and their joints / collision shapes ----
  const urdf::LinkConstSharedPtr root = model->getRoot();
  if (!root) fail(robot + " has no root link");
  struct Pending {
    urdf::LinkConstSharedPtr link;
    int parent;
  };
  std::vector<Pending> stack{{root, -1}};
  std::map<std::string, std::pair<int, std::shared_ptr<const urdf::JointMimic>>> mimic_of;
  while (!stack.empty()) {
    const Pending p = stack.back();
    stack.pop_back();
    LinkRec rec;
    rec.name = p.link->name;
    rec.parent = p.parent;
    if (p.parent >= 0) {
      const urdf::JointConstSharedPtr j = p.link->parent_joint;
      if (!j) fail(robot + ": link '" + rec.name + "' has no parent joint");
      rec.joint.name = j->name;
      rec.joint.origin = toIsometry(j->parent_to_joint_origin_transform);
      switch (j->type) {
        case urdf::Joint::FIXED:
          rec.joint.type = JointRec::Type::kFixed;
          break;
        case urdf::Joint::PRISMATIC:
          rec.joint.type = JointRec::Type::kPrismatic;
          break;
        case urdf::Joint::REVOLUTE:
        case urdf::Joint::CONTINUOUS:
          rec.joint.type = JointRec::Type::kRevolute;
          break;
        default:
          rec.joint.type = JointRec::Type::kOther;
          break;
      }
      if (rec.joint.type == JointRec::Type::kPrismatic ||
          rec.joint.type == JointRec::Type::kRevolute) {
        const Eigen::Vector3d axis(j->axis.x, j->axis.y, j->axis.z);
        if (axis.norm() < 1e-12) fail(robot + ": joint '" + j->name + "' has a zero axis");
        rec.joint.axis = axis.normalized();
      }
      if (j->mimic) {
        mimic_of[j->name] = {static_cast<int>(m.links_.size()), j->mimic};
      }
    }
    std::vector<urdf::CollisionSharedPtr> collisions = p.link->collision_array;
    if (collisions.empty() && p.link->collision) collisions.push_back(p.link->collision);
    for (const auto& c : collisions) {
      if (!c || !c->geometry) continue;
      Shape s;
      s.name = c->name;
      s.origin = toIsometry(c->origin);
      switch (c->geometry->type) {
        case urdf::Geometry::BOX: {
          const auto b = std::dynamic_pointer_cast<urdf::Box>(c->geometry);
          s.shape = CollisionBox::Shape::kBox;
          s.size = Eigen::Vector3d(b->dim.x, b->dim.y, b->dim.z);
          break;
        }
        case urdf::Geometry::CYLINDER: {
          const auto cy = std::dynamic_pointer_cast<urdf::Cylinder>(c->geometry);
          s.shape = CollisionBox::Shape::kCylinder;
          s.size = Eigen::Vector3d(2.0 * cy->radius, 2.0 * cy->radius, cy->length);
          break;
        }
        case urdf::Geometry::SPHERE: {
          const auto sp = std::dynamic_pointer_cast<urdf::Sphere>(c->geometry);
          s.shape = CollisionBox::Shape::kSphere;
          s.size = Eigen::Vector3d::Constant(2.0 * sp->radius);
          break;
        }
        default:
          fail(robot + ": link '" + rec.name +
               "' has mesh collision geometry, which GripperModel does not support "
               "(use boxes, cylinders or spheres)");
      }
      if (!(s.size.array() > 0.0).all() || !s.size.allFinite()) {
        fail(robot + ": link '" + rec.name + "' has a collision element with a non-positive size");
      }
      rec.shapes.push_back(s);
    }
    LinkInertial inertial;
    inertial.link = rec.name;
    if (p.link->inertial) {
      const urdf::Inertial& in = *p.link->inertial;
      inertial.present = true;
      inertial.mass = in.mass;
      inertial.origin = toIsometry(in.origin);
      inertial.inertia << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
    }
    m.inertials_.push_back(inertial);
    const int index = static_cast<int>(m.links_.size());
    m.link_names_.push_back(rec.name);
    m.links_.push_back(std::move(rec));
    // Reverse push so that children come out in URDF order.
    for (auto it = p.link->child_links.rbegin(); it != p.link->child_links.rend(); ++it) {
      stack.push_back({*it, index});
    }
  }

  // ---- mimic relations: every joint value = q_scale * q + q_offset of the driving joint ----
  std::vector<int> prismatic;
  std::vector<std::string> drivers;
  for (size_t i = 1; i < m.links_.size(); ++i) {
    const JointRec& j = m.links_[i].joint;
    if (j.type != JointRec::Type::kPrismatic) continue;
    prismatic.push_back(static_cast<int>(i));
    if (!mimic_of.count(j.name)) drivers.push_back(j.name);
  }
  if (prismatic.empty()) {
    fail(robot +
         " has no prismatic joints: a parallel-jaw gripper model needs prismatic finger "
         "joints (one driving joint, the other finger mimicking it)");
  }
  if (drivers.size() != 1) {
    fail(robot + " must have exactly one non-mimic (driving) prismatic finger joint, found " +
         std::to_string(drivers.size()) + (drivers.empty() ? "" : ": " + joinNames(drivers)));
  }
  const std::string driver = drivers.front();
  std::map<std::string, int> joint_link;  // joint name → index of its child link
  for (size_t i = 1; i < m.links_.size(); ++i)
    joint_link[m.links_[i].joint.name] = static_cast<int>(i);

  // value(joint) = scale * q + offset
  std::map<std::string, std::pair<double, double>> relation;
  std::function<std::pair<double, double>(const std::string&, std::set<std::string>&)> resolve =
      [&](const std::string& jn, std::set<std::string>& seen) -> std::pair<double, double> {
    if (jn == driver) return {1.0, 0.0};
    auto known = relation.find(jn);
    if (known != relation.end()) return known->second;
    auto mim = mimic_of.find(jn);
    if (mim == mimic_of.end()) return {0.0, 0.0};  // an independent joint, held at 0
    if (!seen.insert(jn).second) fail(robot + ": mimic joints form a cycle through '" + jn + "'");
    const std::string target = mim->second.second->joint_name;
    if (!joint_link.count(target)) {
      fail(robot + ": joint '" + jn + "' mimics unknown joint '" + target + "'");
    }
    const auto t = resolve(target, seen);
    const double mult = mim->second.second->multiplier;
    const double off = mim->second.second->offset;
    return relation[jn] = {mult * t.first, mult * t.second + off};
  };

  // ---- finger joints: driving one first, then the others in tree order ----
  std::vector<int> finger_links{joint_link.at(driver)};
  for (int i : prismatic) {
    if (m.links_[static_cast<size_t>(i)].joint.name != driver) finger_links.push_back(i);
  }
  for (int i : finger_links) {
    const urdf::JointConstSharedPtr j =
        model->getJoint(m.links_[static_cast<size_t>(i)].joint.name);
    FingerJoint f;
    f.name = j->name;
    f.child_link = j->child_link_name;
    f.parent_link = j->parent_link_name;
    if (!j->limits) fail(robot + ": prismatic joint '" + j->name + "' has no <limit>");
    f.lower = j->limits->lower;
    f.upper = j->limits->upper;
    f.effort = j->limits->effort;
    f.velocity = j->limits->velocity;
    if (!(f.lower <= f.upper)) {
      fail(robot + ": prismatic joint '" + j->name + "' has lower limit " + fmt(f.lower) +
           " above its upper limit " + fmt(f.upper));
    }
    f.driving = (f.name == driver);
    if (!f.driving) f.mimic_joint = j->mimic->joint_name;
    std::set<std::string> seen;
    const auto rel = resolve(f.name, seen);
    f.multiplier = rel.first;
    f.offset = rel.second;
    if (!f.driving && std::abs(f.multiplier) < 1e-12) {
      fail(robot + ": prismatic joint '" + f.name + "' is not driven by the finger joint '" +
           driver + "' (it mimics a joint that is not a finger joint)");
    }
    m.links_[static_cast<size_t>(i)].joint.finger_index = static_cast<int>(m.finger_joints_.size());
    m.finger_joints_.push_back(f);
  }
  // Scale / offset of every movable joint (for FK and jointPositions()).
  for (size_t i = 1; i < m.links_.size(); ++i) {
    const JointRec& j = m.links_[i].joint;
    if (j.type != JointRec::Type::kPrismatic && j.type != JointRec::Type::kRevolute) continue;
    std::set<std::string> seen;
    relation[j.name] = resolve(j.name, seen);
  }
  m.joint_relation_ = relation;

  // ---- range of the driving joint allowed by all finger limits ----
  m.q_min_ = m.finger_joints_.front().lower;
  m.q_max_ = m.finger_joints_.front().upper;
  for (const FingerJoint& f : m.finger_joints_) {
    if (f.driving) continue;
    double a = (f.lower - f.offset) / f.multiplier;
    double b = (f.upper - f.offset) / f.multiplier;
    if (a > b) std::swap(a, b);
    m.q_min_ = std::max(m.q_min_, a);
    m.q_max_ = std::min(m.q_max_, b);
  }
  if (!(m.q_max_ - m.q_min_ > 1e-12)) {
    fail(robot + ": the finger joint limits leave no travel for the driving joint '" + driver +
         "' (allowed range [" + fmt(m.q_min_) + ", " + fmt(m.q_max_) + "])");
  }

  // ---- base, grasp frame and TCP links ----
  auto findLink = [&](const std::string& n) { return m.linkIndex(n); };
  m.base_link_ = spec.base_link.empty() ? m.links_.front().name : spec.base_link;
  m.base_index_ = findLink(m.base_link_);
  if (m.base_index_ < 0) fail(robot + " has no base link '" + m.base_link_ + "'");

  auto detect = [&](const std::string& given, const std::string& role,
                    const std::function<bool(const std::string&)>& match,
                    const std::string& expected) -> int {
    if (!given.empty()) {
      const int idx = findLink(given);
      if (idx < 0) fail(robot + " has no " + role + " link '" + given + "'");
      return idx;
    }
    std::vector<std::string> found;
    for (const auto& l : m.links_) {
      if (match(l.name)) found.push_back(l.name);
    }
    if (found.empty()) {
      fail(robot + " has no " + role + " link (expected " + expected + ", or name it in the Spec)");
    }
    if (found.size() > 1) {
      fail(robot + " has several " + role + " links (" + joinNames(found) +
           "): name the one to use in the Spec");
    }
    return findLink(found.front());
  };
  const int grasp_index = detect(
      spec.grasp_frame_link, "grasp frame",
      [](const std::string& n) { return endsWith(n, "_grasp_frame") || n == "grasp_frame"; },
      "a link named '<gripper>_grasp_frame' in the project convention: +z approach, +x closing");
  m.grasp_frame_link_ = m.links_[static_cast<size_t>(grasp_index)].name;
  int tcp_index = -1;
  {
    std::vector<std::string> tcps;
    if (spec.tcp_link.empty()) {
      for (const auto& l : m.links_) {
        if (endsWith(l.name, "_tcp") || l.name == "tcp") tcps.push_back(l.name);
      }
    }
    if (spec.tcp_link.empty() && tcps.empty() && findLink("ee_gripper_link") >= 0) {
      tcp_index = findLink("ee_gripper_link");
    } else {
      tcp_index = detect(
          spec.tcp_link, "TCP",
          [](const std::string& n) { return endsWith(n, "_tcp") || n == "tcp"; },
          "a link named '*_tcp' or 'ee_gripper_link' at the point between the finger pads");
    }
  }
  m.tcp_link_ = m.links_[static_cast<size_t>(tcp_index)].name;

  // Rigid attachment: these frames must not move with the fingers.
  const Eigen::Isometry3d base_lo = m.rootPose(m.base_index_, m.q_min_);
  if (!samePose(base_lo, m.rootPose(m.base_index_, m.q_max_))) {
    fail(robot + ": the base link '" + m.base_link_ + "' moves with the finger joints");
  }
  m.root_to_base_inv_ = base_lo.inverse();
  const Eigen::Isometry3d grasp_lo = m.rootPose(grasp_index, m.q_min_);
  if (!samePose(grasp_lo, m.rootPose(grasp_index, m.q_max_))) {
    fail(robot + ": the grasp frame '" + m.grasp_frame_link_ + "' moves with the finger joints");
  }
  m.grasp_in_root_inv_ = grasp_lo.inverse();
  m.grasp_in_base_ = m.root_to_base_inv_ * grasp_lo;
  m.tcp_in_grasp_ = m.graspPose(tcp_index, m.q_min_);
  if (!samePose(m.tcp_in_grasp_, m.graspPose(tcp_index, m.q_max_))) {
    fail(robot + ": the TCP link '" + m.tcp_link_ + "' moves with the finger joints");
  }

  // ---- name ----
  if (!spec.name.empty()) {
    m.name_ = spec.name;
  } else {
    const std::string r = lower(m.robot_name_);
    if (r.find("panda") != std::string::npos) {
      m.name_ = "panda";
    } else if (r.find("widowx") != std::string::npos || r.rfind("wx", 0) == 0) {
      m.name_ = "widowx";
    } else if (endsWith(m.grasp_frame_link_, "_grasp_frame") &&
               m.grasp_frame_link_.size() > std::string("_grasp_frame").size()) {
      m.name_ = m.grasp_frame_link_.substr(0, m.grasp_frame_link_.size() - 12);
    } else {
      m.name_ = m.robot_name_;
    }
  }

  // ---- finger axes in the grasp frame ----
  for (int i : finger_links) {
    const LinkRec& l = m.links_[static_cast<size_t>(i)];
    const Eigen::Isometry3d parent = m.graspPose(l.parent, m.q_min_);
    FingerJoint& f = m.finger_joints_[static_cast<size_t>(l.joint.finger_index)];
    f.axis = (parent.linear() * l.joint.origin.linear() * l.joint.axis).normalized();
    for (int k = 0; k < 3; ++k) {
      if (std::abs(f.axis(k)) < 1e-12) f.axis(k) = 0.0;  // rpy round-off (cos(pi/2) ~ 6e-17)
    }
  }

  // ---- pads: the owning finger of every link = nearest ancestor-or-self on a finger joint ----
  if (m.finger_joints_.size() != 2) {
    std::vector<std::string> names;
    for (const auto& f : m.finger_joints_) names.push_back(f.name);
    fail(robot + " has " + std::to_string(m.finger_joints_.size()) + " prismatic finger joints (" +
         joinNames(names) +
         "); GripperModel supports exactly two fingers, one driving and one mimic joint");
  }
  const double q_mid = 0.5 * (m.q_min_ + m.q_max_);
  std::array<int, 2> pad_link{{-1, -1}};
  std::array<int, 2> pad_shape{{-1, -1}};
  std::array<double, 2> pad_centre_x{{0.0, 0.0}};
  for (size_t fi = 0; fi < 2; ++fi) {
    struct Candidate {
      int link, shape;
      bool named;
      double inner, centre;
    };
    std::vector<Candidate> candidates;
    for (size_t li = 0; li < m.links_.size(); ++li) {
      int owner = -1;
      for (int k = static_cast<int>(li); k > 0; k = m.links_[static_cast<size_t>(k)].parent) {
        if (m.links_[static_cast<size_t>(k)].joint.finger_index >= 0) {
          owner = m.links_[static_cast<size_t>(k)].joint.finger_index;
          break;
        }
      }
      if (owner != static_cast<int>(fi)) continue;
      const auto& shapes = m.links_[li].shapes;
      for (size_t si = 0; si < shapes.size(); ++si) {
        const CollisionBox box = m.boxFor(static_cast<int>(li), shapes[si], q_mid);
        const double c = box.pose.translation().x();
        const double h = box.halfExtentAlong(Eigen::Vector3d::UnitX());
        const double inner = c >= 0.0 ? c - h : -(c + h);
        candidates.push_back({static_cast<int>(li), static_cast<int>(si),
                              lower(shapes[si].name).find("pad") != std::string::npos, inner, c});
      }
    }
    const FingerJoint& f = m.finger_joints_[fi];
    if (candidates.empty()) {
      fail(robot + ": finger joint '" + f.name + "' moves no collision geometry (link '" +
           f.child_link + "' and its fixed children): the finger pads cannot be found");
    }
    const bool any_named = std::any_of(candidates.begin(), candidates.end(),
                                       [](const Candidate& c) { return c.named; });
    const Candidate* best = nullptr;
    for (const auto& c : candidates) {
      if (any_named && !c.named) continue;
      if (!best || c.inner < best->inner) best = &c;
    }
    pad_link[fi] = best->link;
    pad_shape[fi] = best->shape;
    pad_centre_x[fi] = best->centre;
  }
  if (pad_centre_x[0] * pad_centre_x[1] >= 0.0) {
    fail(
        robot + ": the finger pads of '" + m.finger_joints_[0].name + "' and '" +
        m.finger_joints_[1].name +
        "' are not on opposite sides of the grasp frame's closing axis (x); check the grasp frame");
  }
  const size_t plus = pad_centre_x[0] > 0.0 ? 0 : 1;
  const size_t minus = 1 - plus;
  m.finger_joints_[plus].side = +1;
  m.finger_joints_[minus].side = -1;
  m.pad_link_index_ = {{pad_link[plus], pad_link[minus]}};
  m.pad_shape_index_ = {{pad_shape[plus], pad_shape[minus]}};
  m.pad_links_ = {{m.links_[static_cast<size_t>(pad_link[plus])].name,
                   m.links_[static_cast<size_t>(pad_link[minus])].name}};

  // ---- opening(q) = slope * q + offset ----
  auto opening = [&](double q) { return m.padInnerFace(0, q) - m.padInnerFace(1, q); };
  const double o_lo = opening(m.q_min_);
  const double o_hi = opening(m.q_max_);
  m.opening_slope_ = (o_hi - o_lo) / (m.q_max_ - m.q_min_);
  m.opening_offset_ = o_lo - m.opening_slope_ * m.q_min_;
  if (std::abs(m.opening_offset_) < 1e-12) m.opening_offset_ = 0.0;
  if (std::abs(m.opening_slope_) < 1e-9) {
    fail(robot + ": the finger pads do not move apart with the driving joint '" + driver + "'");
  }
  if (std::abs(opening(q_mid) - (m.opening_slope_ * q_mid + m.opening_offset_)) > 1e-9) {
    fail(robot + ": the opening is not affine in the driving joint '" + driver +
         "' (pads not moved by translation only?)");
  }
  auto snap = [](double v) { return std::abs(v) < 1e-12 ? 0.0 : v; };
  m.min_opening_ = snap(std::min(o_lo, o_hi));
  m.max_opening_ = snap(std::max(o_lo, o_hi));
  if (m.min_opening_ < -1e-9) {
    fail(robot + ": the finger pads overlap by " + fmt(-m.min_opening_) +
         " m at the closed joint limit");
  }
  m.min_opening_ = std::max(m.min_opening_, 0.0);
  return m;
}

// ---- queries -------------------------------------------------------------------------------

int GripperModel::linkIndex(const std::string& link) const {
  for (size_t i = 0; i < links_.size(); ++i) {
    if (links_[i].name == link) return static_cast<int>(i);
  }
  return -1;
}

bool GripperModel::hasLink(const std::string& link) const { return linkIndex(link) >= 0; }

const FingerJoint& GripperModel::fingerJoint(const std::string& joint_name) const {
  for (const auto& f : finger_joints_) {
    if (f.name == joint_name) return f;
  }
  fail("gripper '" + name_ + "' has no finger joint '" + joint_name + "'");
}

bool GripperModel::isValidOpening(double opening) const {
  return std::isfinite(opening) && opening >= min_opening_ - kOpeningTolerance &&
         opening <= max_opening_ + kOpeningTolerance;
}

double GripperModel::clampOpening(double opening) const {
  if (std::isnan(opening)) fail("gripper '" + name_ + "': opening is NaN");
  return std::min(std::max(opening, min_opening_), max_opening_);
}

double GripperModel::checkedDrivingPosition(double opening) const {
  if (!isValidOpening(opening)) {
    fail("gripper '" + name_ + "': opening " + fmt(opening) + " m is outside [" +
         fmt(min_opening_) + ", " + fmt(max_opening_) + "] m");
  }
  const double w = std::min(std::max(opening, min_opening_), max_opening_);
  const double q = (w - opening_offset_) / opening_slope_;
  return std::min(std::max(q, q_min_), q_max_);
}

double GripperModel::jointPositionForOpening(double opening) const {
  return checkedDrivingPosition(opening);
}

double GripperModel::openingForJointPosition(double q) const {
  const double tol = 1e-9;
  if (!std::isfinite(q) || q < q_min_ - tol || q > q_max_ + tol) {
    fail("gripper '" + name_ + "': driving joint '" + drivingJoint().name + "' value " + fmt(q) +
         " is outside [" + fmt(q_min_) + ", " + fmt(q_max_) + "]");
  }
  q = std::min(std::max(q, q_min_), q_max_);
  return std::min(std::max(opening_slope_ * q + opening_offset_, min_opening_), max_opening_);
}

std::map<std::string, double> GripperModel::jointPositions(double opening) const {
  const double q = checkedDrivingPosition(opening);
  std::map<std::string, double> out;
  for (const auto& kv : joint_relation_) out[kv.first] = kv.second.first * q + kv.second.second;
  return out;
}

Eigen::Isometry3d GripperModel::rootPose(int link, double q) const {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  for (int i = link; i > 0; i = links_[static_cast<size_t>(i)].parent) {
    const JointRec& j = links_[static_cast<size_t>(i)].joint;
    Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
    if (j.type == JointRec::Type::kPrismatic || j.type == JointRec::Type::kRevolute) {
      const auto rel = joint_relation_.find(j.name);
      const double v =
          rel == joint_relation_.end() ? 0.0 : rel->second.first * q + rel->second.second;
      if (j.type == JointRec::Type::kPrismatic) {
        motion.translation() = j.axis * v;
      } else {
        motion.linear() = Eigen::AngleAxisd(v, j.axis).toRotationMatrix();
      }
    }
    t = j.origin * motion * t;
  }
  return t;
}

Eigen::Isometry3d GripperModel::graspPose(int link, double q) const {
  return grasp_in_root_inv_ * rootPose(link, q);
}

Eigen::Isometry3d GripperModel::linkPose(const std::string& link, double opening) const {
  const int i = linkIndex(link);
  if (i < 0) fail("gripper '" + name_ + "' has no link '" + link + "'");
  return graspPose(i, checkedDrivingPosition(opening));
}

Eigen::Isometry3d GripperModel::linkPoseInBase(const std::string& link, double opening) const {
  const int i = linkIndex(link);
  if (i < 0) fail("gripper '" + name_ + "' has no link '" + link + "'");
  return root_to_base_inv_ * rootPose(i, checkedDrivingPosition(opening));
}

CollisionBox GripperModel::boxFor(int link, const Shape& shape, double q) const {
  CollisionBox b;
  b.link = links_[static_cast<size_t>(link)].name;
  b.name = shape.name;
  b.pose = graspPose(link, q) * shape.origin;
  b.size = shape.size;
  b.shape = shape.shape;
  return b;
}

double GripperModel::padInnerFace(int side, double q) const {
  const int li = pad_link_index_[static_cast<size_t>(side)];
  const Shape& s = links_[static_cast<size_t>(li)]
                       .shapes[static_cast<size_t>(pad_shape_index_[static_cast<size_t>(side)])];
  const CollisionBox b = boxFor(li, s, q);
  const double h = b.halfExtentAlong(Eigen::Vector3d::UnitX());
  return side == 0 ? b.pose.translation().x() - h : b.pose.translation().x() + h;
}

std::vector<CollisionBox> GripperModel::collisionBoxes(double opening) const {
  const double q = checkedDrivingPosition(opening);
  std::vector<CollisionBox> out;
  for (size_t i = 0; i < links_.size(); ++i) {
    const Eigen::Isometry3d pose = graspPose(static_cast<int>(i), q);
    for (const Shape& s : links_[i].shapes) {
      CollisionBox b;
      b.link = links_[i].name;
      b.name = s.name;
      b.pose = pose * s.origin;
      b.size = s.size;
      b.shape = s.shape;
      out.push_back(b);
    }
  }
  return out;
}

double GripperModel::palmClearance() const {
  const std::vector<CollisionBox> closed = collisionBoxes(min_opening_);
  const std::vector<CollisionBox> open = collisionBoxes(max_opening_);
  double deepest = -std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < closed.size(); ++i) {
    // A finger's box moves with the opening; the hand's stay where they are.
    if (!closed[i].pose.isApprox(open[i].pose, 1e-9)) continue;
    for (const Eigen::Vector3d& c : closed[i].corners()) deepest = std::max(deepest, c.z());
  }
  return std::isfinite(deepest) ? tcpDepth() - deepest : std::numeric_limits<double>::infinity();
}

std::array<CollisionBox, 2> GripperModel::fingerPadBoxes(double opening) const {
  const double q = checkedDrivingPosition(opening);
  std::array<CollisionBox, 2> out;
  for (size_t side = 0; side < 2; ++side) {
    const int li = pad_link_index_[side];
    out[side] = boxFor(
        li, links_[static_cast<size_t>(li)].shapes[static_cast<size_t>(pad_shape_index_[side])], q);
  }
  return out;
}

const LinkInertial& GripperModel::inertial(const std::string& link) const {
  for (const auto& in : inertials_) {
    if (in.link == link) return in;
  }
  fail("gripper '" + name_ + "' has no link '" + link + "'");
}

double GripperModel::totalMass() const {
  double m = 0.0;
  for (const auto& in : inertials_) m += in.mass;
  return m;
}

std::string GripperModel::summary() const {
  std::ostringstream os;
  os << "gripper '" << name_ << "' (robot '" << robot_name_ << "'"
     << (source_path_.empty() ? "" : ", " + source_path_) << ")\n"
     << "  base link " << base_link_ << ", grasp frame " << grasp_frame_link_ << ", TCP "
     << tcp_link_ << " at " << fmt(tcpDepth()) << " m along the approach axis\n"
     << "  opening " << fmt(min_opening_) << " .. " << fmt(max_opening_) << " m (driving joint "
     << drivingJoint().name << " " << fmt(q_min_) << " .. " << fmt(q_max_)
     << ", opening = " << fmt(opening_slope_) << " q + " << fmt(opening_offset_) << ")\n";
  for (const auto& f : finger_joints_) {
    os << "  finger joint " << f.name << " -> " << f.child_link << ": axis (" << fmt(f.axis.x())
       << ", " << fmt(f.axis.y()) << ", " << fmt(f.axis.z()) << ") in the grasp frame, limits "
       << fmt(f.lower) << " .. " << fmt(f.upper) << " m, effort " << fmt(f.effort)
       << " N, velocity " << fmt(f.velocity) << " m/s"
       << (f.driving ? ", driving"
                     : ", mimics " + f.mimic_joint + " (" + fmt(f.multiplier) + " q + " +
                           fmt(f.offset) + ")")
       << ", side " << (f.side > 0 ? "+x" : "-x") << "\n";
  }
  os << "  " << links_.size() << " links, total mass " << fmt(totalMass()) << " kg, pads on "
     << pad_links_[0] << " / " << pad_links_[1];
  return os.str();
}

}  // namespace core
}  // namespace graspldm_ros
