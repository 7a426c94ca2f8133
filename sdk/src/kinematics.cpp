#include "rhr/sdk/kinematics.hpp"

#include <console_bridge/console.h>
#include <tinyxml.h>
#include <urdf_parser/urdf_parser.h>
#include <algorithm>
#include <map>
#include <mutex>
#include <set>
#include <utility>
#include <vector>

#include "rhr/sdk/input_limits.hpp"
#include "rhr/sdk/paths.hpp"

namespace rhr::sdk {

namespace {

// urdfdom reports parse errors through console_bridge, which prints to stderr. We route
// them into the exception instead. console_bridge's handler is process-wide, hence the lock.
class CapturingHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN) {
      if (!messages.empty()) messages += "; ";
      messages += text;
    }
  }
  std::string messages;
};

std::mutex& parse_mutex() {
  static std::mutex m;
  return m;
}

Eigen::Isometry3d to_isometry(const urdf::Pose& p) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z)
                   .normalized()
                   .toRotationMatrix();
  t.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  return t;
}

// urdfdom hangs each joint's child under its parent with shared pointers as it reads:
// joints that form a loop keep one another alive when a later joint is refused (a leak),
// and no walk from the root ends. So the joints are read first as urdfdom reads them (the
// same tinyxml, the same elements), and a link with two parents or a loop is refused.
std::string find_joint_loop(const std::string& xml) {
  TiXmlDocument doc;
  doc.Parse(xml.c_str());
  const TiXmlElement* robot = doc.Error() ? nullptr : doc.FirstChildElement("robot");
  if (!robot) return {};  // urdfdom refuses it, in its own words
  struct Parent {
    std::string link;
    std::string joint;
  };
  std::map<std::string, Parent> parent_of;  // by child link
  for (const TiXmlElement* j = robot->FirstChildElement("joint"); j;
       j = j->NextSiblingElement("joint")) {
    const TiXmlElement* parent = j->FirstChildElement("parent");
    const TiXmlElement* child = j->FirstChildElement("child");
    const char* parent_link = parent ? parent->Attribute("link") : nullptr;
    const char* child_link = child ? child->Attribute("link") : nullptr;
    if (!parent_link || !child_link) continue;
    const std::string joint = j->Attribute("name") ? j->Attribute("name") : "";
    const auto [it, first] = parent_of.emplace(child_link, Parent{parent_link, joint});
    if (!first) {
      return "link '" + it->first + "' is the child of two joints, '" + it->second.joint +
             "' and '" + joint + "'; a kinematic tree gives each link one parent";
    }
  }
  // Each link has one parent at most: climb from every link, marking the climbs done.
  std::set<std::string> done;
  for (const auto& entry : parent_of) {
    std::set<std::string> climb;
    for (std::string at = entry.first; !done.count(at);) {
      if (!climb.insert(at).second) {
        return "joint '" + parent_of.at(at).joint + "' closes a loop through link '" + at +
               "'; a kinematic tree has none";
      }
      const auto up = parent_of.find(at);
      if (up == parent_of.end()) break;
      at = up->second.link;
    }
    done.insert(climb.begin(), climb.end());
  }
  return {};
}

}  // namespace

RobotModel RobotModel::from_urdf_file(const std::filesystem::path& path) {
  std::string text;
  try {
    text = read_data_file(path, kMaxUrdfBytes);
  } catch (const DataFileError& e) {
    throw KinematicsError(std::string("robot description ") + e.what());
  }
  return from_urdf_string(text, path.string());
}

RobotModel RobotModel::from_urdf_string(const std::string& xml, const std::string& source) {
  if (xml.size() > kMaxUrdfBytes) {
    throw KinematicsError(source + ": robot description is " + std::to_string(xml.size()) +
                          " bytes; the limit is " + std::to_string(kMaxUrdfBytes) + " (" +
                          byte_size_text(kMaxUrdfBytes) + ")");
  }
  // tinyxml recurses once per element, with no limit of its own.
  if (const auto problem = check_xml_nesting(xml)) throw KinematicsError(problem->str(source));
  if (const std::string loop = find_joint_loop(xml); !loop.empty()) {
    throw KinematicsError(source + ": " + loop);
  }
  urdf::ModelInterfaceSharedPtr urdf_model;
  std::string parser_messages;
  {
    std::lock_guard<std::mutex> lock(parse_mutex());
    CapturingHandler handler;
    console_bridge::OutputHandler* previous = console_bridge::getOutputHandler();
    console_bridge::useOutputHandler(&handler);
    try {
      urdf_model = urdf::parseURDF(xml);
    } catch (const std::exception& e) {
      handler.messages += std::string(handler.messages.empty() ? "" : "; ") + e.what();
      urdf_model.reset();
    }
    console_bridge::useOutputHandler(previous);
    parser_messages = handler.messages;
  }
  if (!urdf_model) {
    throw KinematicsError(source + ": not a valid URDF" +
                          (parser_messages.empty() ? "" : ": " + parser_messages));
  }
  auto root = urdf_model->getRoot();
  if (!root) throw KinematicsError(source + ": URDF has no root link");

  RobotModel model;
  model.name_ = urdf_model->getName();

  // Depth-first from the root, children ordered by joint name, so numbering depends on
  // nothing but the description. The stack is explicit: a chain of links is as long as
  // the file makes it.
  std::vector<std::pair<urdf::LinkConstSharedPtr, int>> pending;
  pending.emplace_back(root, -1);
  while (!pending.empty()) {
    const urdf::LinkConstSharedPtr link = pending.back().first;
    const int parent = pending.back().second;
    pending.pop_back();
    if (!link || model.links_.size() >= urdf_model->links_.size()) {
      throw KinematicsError(source + ": the links do not form a tree");  // read as urdfdom did
    }
    Link l;
    l.name = link->name;
    l.parent = parent;
    if (link->inertial) {
      l.mass = link->inertial->mass;
      l.com = to_isometry(link->inertial->origin).translation();
    }
    if (auto j = link->parent_joint) {
      l.origin = to_isometry(j->parent_to_joint_origin_transform);
      Eigen::Vector3d axis(j->axis.x, j->axis.y, j->axis.z);
      switch (j->type) {
        case urdf::Joint::FIXED:
          break;
        case urdf::Joint::REVOLUTE:
        case urdf::Joint::CONTINUOUS:
        case urdf::Joint::PRISMATIC: {
          if (axis.norm() < 1e-12) {
            throw KinematicsError(source + ": joint '" + j->name + "' has a zero axis");
          }
          l.axis = axis.normalized();
          l.prismatic = j->type == urdf::Joint::PRISMATIC;
          l.joint = static_cast<int>(model.joint_names_.size());
          model.joint_names_.push_back(j->name);
          JointLimits lim;
          if (j->type == urdf::Joint::CONTINUOUS) {
            lim.lower = -std::numeric_limits<double>::infinity();
            lim.upper = std::numeric_limits<double>::infinity();
          }
          if (j->limits) {
            if (j->type != urdf::Joint::CONTINUOUS) {
              lim.lower = j->limits->lower;
              lim.upper = j->limits->upper;
            }
            lim.velocity = j->limits->velocity;
            lim.effort = j->limits->effort;
          }
          if (j->type != urdf::Joint::CONTINUOUS && !(lim.lower <= lim.upper)) {
            throw KinematicsError(source + ": joint '" + j->name +
                                  "' has lower limit above its upper limit");
          }
          model.limits_.push_back(lim);
          model.joint_link_.push_back(static_cast<int>(model.links_.size()));
          break;
        }
        default:
          throw KinematicsError(source + ": joint '" + j->name +
                                "' is floating or planar; rhr models a fixed base");
      }
    }
    int index = static_cast<int>(model.links_.size());
    model.links_.push_back(l);
    std::vector<urdf::JointSharedPtr> children = link->child_joints;
    // Pushed last name first, so the first name is taken next.
    std::sort(children.begin(), children.end(),
              [](const auto& a, const auto& b) { return a->name > b->name; });
    for (const auto& cj : children) {
      pending.emplace_back(urdf_model->getLink(cj->child_link_name), index);
    }
  }
  return model;
}

std::vector<std::string> RobotModel::link_names() const {
  std::vector<std::string> out;
  out.reserve(links_.size());
  for (const auto& l : links_) out.push_back(l.name);
  return out;
}

std::optional<std::size_t> RobotModel::joint_index(const std::string& joint) const {
  auto it = std::find(joint_names_.begin(), joint_names_.end(), joint);
  if (it == joint_names_.end()) return std::nullopt;
  return static_cast<std::size_t>(it - joint_names_.begin());
}

std::optional<std::size_t> RobotModel::link_index(const std::string& link) const {
  for (std::size_t i = 0; i < links_.size(); ++i) {
    if (links_[i].name == link) return i;
  }
  return std::nullopt;
}

std::size_t RobotModel::require_link(const std::string& link) const {
  auto i = link_index(link);
  if (!i) throw std::out_of_range("robot '" + name_ + "' has no link '" + link + "'");
  return *i;
}

void RobotModel::check_size(const Eigen::VectorXd& q) const {
  if (static_cast<std::size_t>(q.size()) != dof()) {
    throw std::invalid_argument("joint vector has " + std::to_string(q.size()) +
                                " entries; robot '" + name_ + "' has " + std::to_string(dof()) +
                                " joints");
  }
}

std::vector<Eigen::Isometry3d> RobotModel::forward_kinematics(const Eigen::VectorXd& q) const {
  check_size(q);
  std::vector<Eigen::Isometry3d> poses(links_.size(), Eigen::Isometry3d::Identity());
  for (std::size_t i = 0; i < links_.size(); ++i) {
    const Link& l = links_[i];
    if (l.parent < 0) continue;
    Eigen::Isometry3d t = poses[static_cast<std::size_t>(l.parent)] * l.origin;
    if (l.joint >= 0) {
      double v = q[l.joint];
      if (l.prismatic) {
        t.translate(l.axis * v);
      } else {
        t.rotate(Eigen::AngleAxisd(v, l.axis));
      }
    }
    poses[i] = t;
  }
  return poses;
}

Eigen::Isometry3d RobotModel::link_pose(const Eigen::VectorXd& q, const std::string& link) const {
  std::size_t target = require_link(link);
  check_size(q);
  // Only the chain to the link is needed.
  std::vector<std::size_t> path;
  for (int i = static_cast<int>(target); i >= 0; i = links_[static_cast<std::size_t>(i)].parent) {
    path.push_back(static_cast<std::size_t>(i));
  }
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  for (auto it = path.rbegin(); it != path.rend(); ++it) {
    const Link& l = links_[*it];
    if (l.parent < 0) continue;
    t = t * l.origin;
    if (l.joint >= 0) {
      if (l.prismatic) {
        t.translate(l.axis * q[l.joint]);
      } else {
        t.rotate(Eigen::AngleAxisd(q[l.joint], l.axis));
      }
    }
  }
  return t;
}

std::vector<std::size_t> RobotModel::chain(const std::string& link) const {
  std::vector<std::size_t> joints;
  for (int i = static_cast<int>(require_link(link)); i >= 0;
       i = links_[static_cast<std::size_t>(i)].parent) {
    if (links_[static_cast<std::size_t>(i)].joint >= 0) {
      joints.push_back(static_cast<std::size_t>(links_[static_cast<std::size_t>(i)].joint));
    }
  }
  std::reverse(joints.begin(), joints.end());
  return joints;
}

Jacobian RobotModel::jacobian(const Eigen::VectorXd& q, const std::string& link,
                              const Eigen::Vector3d& point) const {
  std::size_t target = require_link(link);
  auto poses = forward_kinematics(q);
  Jacobian jac = Jacobian::Zero(6, static_cast<Eigen::Index>(dof()));
  const Eigen::Vector3d p = poses[target] * point;
  for (int i = static_cast<int>(target); i >= 0; i = links_[static_cast<std::size_t>(i)].parent) {
    const Link& l = links_[static_cast<std::size_t>(i)];
    if (l.joint < 0) continue;
    // The link's frame is the joint frame moved by q; its axis and origin are unchanged
    // by the joint's own motion for revolute joints, and the axis for prismatic ones.
    const Eigen::Isometry3d& frame = poses[static_cast<std::size_t>(i)];
    const Eigen::Vector3d axis = frame.linear() * l.axis;
    if (l.prismatic) {
      jac.block<3, 1>(0, l.joint) = axis;
    } else {
      jac.block<3, 1>(0, l.joint) = axis.cross(p - frame.translation());
      jac.block<3, 1>(3, l.joint) = axis;
    }
  }
  return jac;
}

Eigen::VectorXd RobotModel::clamp(const Eigen::VectorXd& q) const {
  check_size(q);
  Eigen::VectorXd out = q;
  for (std::size_t i = 0; i < dof(); ++i) {
    out[static_cast<Eigen::Index>(i)] =
        std::clamp(out[static_cast<Eigen::Index>(i)], limits_[i].lower, limits_[i].upper);
  }
  return out;
}

bool RobotModel::within_limits(const Eigen::VectorXd& q, double tolerance) const {
  check_size(q);
  for (std::size_t i = 0; i < dof(); ++i) {
    double v = q[static_cast<Eigen::Index>(i)];
    if (!(v >= limits_[i].lower - tolerance && v <= limits_[i].upper + tolerance)) return false;
  }
  return true;
}

double RobotModel::total_mass() const {
  double m = 0;
  for (const auto& l : links_) m += l.mass;
  return m;
}

Eigen::Vector3d RobotModel::center_of_mass(const Eigen::VectorXd& q) const {
  auto poses = forward_kinematics(q);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  double m = 0;
  for (std::size_t i = 0; i < links_.size(); ++i) {
    sum += links_[i].mass * (poses[i] * links_[i].com);
    m += links_[i].mass;
  }
  return m > 0 ? Eigen::Vector3d(sum / m) : Eigen::Vector3d::Zero();
}

}  // namespace rhr::sdk
