#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <mutex>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>

#include "urdf/hand_model.h"

namespace teleop::urdf {
namespace {

[[noreturn]] void Fail(const std::string& message) { throw std::runtime_error(message); }

/// A top-level <link> or <joint> element as written in the document.
struct ScannedElement {
  bool is_joint = false;
  std::string name;
  std::string type;        ///< joint type attribute
  bool has_limit = false;  ///< joint has a <limit> child
};

/// A tiny XML scanner: checks well-formedness enough to report clearly, finds the root
/// element and lists the top-level <link>/<joint> elements in document order (urdfdom keeps
/// them in name-sorted maps and drops duplicates with a console message only).
class XmlScanner {
 public:
  explicit XmlScanner(const std::string& xml) : xml_(xml) {}

  std::vector<ScannedElement> Scan() {
    std::vector<std::string> stack;
    std::vector<ScannedElement> elements;
    bool seen_root = false;
    while (true) {
      const std::size_t lt = xml_.find('<', pos_);
      if (lt == std::string::npos) break;
      pos_ = lt;
      if (StartsWith("<?")) {
        SkipPast("?>");
      } else if (StartsWith("<!--")) {
        SkipPast("-->");
      } else if (StartsWith("<![CDATA[")) {
        SkipPast("]]>");
      } else if (StartsWith("<!")) {
        SkipDeclaration();
      } else if (StartsWith("</")) {
        pos_ += 2;
        const std::string name = ReadName();
        SkipSpace();
        Expect('>');
        if (stack.empty() || stack.back() != name) {
          Error("closing tag </" + name + "> does not match " +
                (stack.empty() ? std::string("any open element") : "<" + stack.back() + ">"));
        }
        stack.pop_back();
      } else {
        ++pos_;
        const std::string name = ReadName();
        bool self_closing = false;
        const auto attributes = ReadAttributes(self_closing);
        if (stack.empty()) {
          if (seen_root) Error("more than one root element");
          if (name != "robot") Fail("not a URDF: the root element is <" + name + ">, not <robot>");
          seen_root = true;
        } else if (stack.size() == 1 && (name == "link" || name == "joint")) {
          ScannedElement element;
          element.is_joint = name == "joint";
          element.name = Attribute(attributes, "name");
          element.type = Attribute(attributes, "type");
          elements.push_back(element);
        } else if (stack.size() == 2 && stack.back() == "joint" && name == "limit" &&
                   !elements.empty()) {
          elements.back().has_limit = true;
        }
        if (!self_closing) stack.push_back(name);
      }
    }
    if (!stack.empty()) Error("element <" + stack.back() + "> is never closed");
    if (!seen_root) Fail("not XML: no root element found");
    return elements;
  }

 private:
  using Attributes = std::vector<std::pair<std::string, std::string>>;

  [[noreturn]] void Error(const std::string& what) const {
    const auto line =
        1 + std::count(xml_.begin(),
                       xml_.begin() + static_cast<std::ptrdiff_t>(std::min(pos_, xml_.size())),
                       '\n');
    Fail("not well-formed XML: " + what + " (line " + std::to_string(line) + ")");
  }
  bool StartsWith(const char* s) const { return xml_.compare(pos_, std::strlen(s), s) == 0; }
  void SkipPast(const char* end) {
    const std::size_t at = xml_.find(end, pos_);
    if (at == std::string::npos) Error(std::string("missing '") + end + "'");
    pos_ = at + std::strlen(end);
  }
  void SkipDeclaration() {
    int brackets = 0;
    for (; pos_ < xml_.size(); ++pos_) {
      const char c = xml_[pos_];
      if (c == '[') ++brackets;
      if (c == ']') --brackets;
      if (c == '>' && brackets <= 0) {
        ++pos_;
        return;
      }
    }
    Error("unterminated <! declaration");
  }
  void SkipSpace() {
    while (pos_ < xml_.size() && std::isspace(static_cast<unsigned char>(xml_[pos_]))) ++pos_;
  }
  void Expect(char c) {
    if (pos_ >= xml_.size() || xml_[pos_] != c) Error(std::string("expected '") + c + "'");
    ++pos_;
  }
  std::string ReadName() {
    const std::size_t start = pos_;
    while (pos_ < xml_.size()) {
      const char c = xml_[pos_];
      if (std::isspace(static_cast<unsigned char>(c)) || c == '/' || c == '>' || c == '=' ||
          c == '<' || c == '"' || c == '\'') {
        break;
      }
      ++pos_;
    }
    if (pos_ == start) Error("expected a name");
    return xml_.substr(start, pos_ - start);
  }
  Attributes ReadAttributes(bool& self_closing) {
    Attributes attributes;
    while (true) {
      SkipSpace();
      if (StartsWith("/>")) {
        pos_ += 2;
        self_closing = true;
        return attributes;
      }
      if (StartsWith(">")) {
        ++pos_;
        return attributes;
      }
      std::string key = ReadName();
      SkipSpace();
      Expect('=');
      SkipSpace();
      if (pos_ >= xml_.size() || (xml_[pos_] != '"' && xml_[pos_] != '\'')) {
        Error("attribute '" + key + "' has no quoted value");
      }
      const char quote = xml_[pos_++];
      const std::size_t end = xml_.find(quote, pos_);
      if (end == std::string::npos) Error("unterminated value of attribute '" + key + "'");
      attributes.emplace_back(std::move(key), Unescape(xml_.substr(pos_, end - pos_)));
      pos_ = end + 1;
    }
  }
  static std::string Attribute(const Attributes& attributes, const std::string& key) {
    for (const auto& [k, v] : attributes) {
      if (k == key) return v;
    }
    return "";
  }
  static std::string Unescape(const std::string& s) {
    static const std::pair<const char*, char> kEntities[] = {
        {"&lt;", '<'}, {"&gt;", '>'}, {"&quot;", '"'}, {"&apos;", '\''}, {"&amp;", '&'}};
    std::string out;
    for (std::size_t i = 0; i < s.size();) {
      bool replaced = false;
      for (const auto& [entity, c] : kEntities) {
        if (s.compare(i, std::strlen(entity), entity) == 0) {
          out += c;
          i += std::strlen(entity);
          replaced = true;
          break;
        }
      }
      if (!replaced) out += s[i++];
    }
    return out;
  }

  const std::string& xml_;
  std::size_t pos_ = 0;
};

/// Checks what urdfdom would reject with an unclear console message, or accept silently.
void CheckScanned(const std::vector<ScannedElement>& elements) {
  std::set<std::string> links;
  std::set<std::string> joints;
  for (const ScannedElement& e : elements) {
    const char* kind = e.is_joint ? "joint" : "link";
    if (e.name.empty()) Fail(std::string("a <") + kind + "> has no name attribute");
    if (!(e.is_joint ? joints : links).insert(e.name).second) {
      Fail(std::string("duplicate ") + kind + " name '" + e.name + "'");
    }
    if (!e.is_joint) continue;
    if (e.type == "planar" || e.type == "floating") {
      Fail("joint '" + e.name + "' has type '" + e.type +
           "', which is not supported (use revolute, continuous, prismatic or fixed)");
    }
    if ((e.type == "revolute" || e.type == "prismatic") && !e.has_limit) {
      Fail(e.type + " joint '" + e.name + "' has no <limit> (lower/upper/velocity/effort)");
    }
  }
}

/// Collects urdfdom's console_bridge warnings and errors while it parses.
class MessageCapture : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level < console_bridge::CONSOLE_BRIDGE_LOG_WARN) return;
    if (!messages.empty()) messages += "; ";
    messages += text;
  }
  std::string messages;
};

::urdf::ModelInterfaceSharedPtr ParseWithUrdfdom(const std::string& xml) {
  static std::mutex mutex;
  const std::lock_guard<std::mutex> lock(mutex);
  MessageCapture capture;
  console_bridge::useOutputHandler(&capture);
  ::urdf::ModelInterfaceSharedPtr model;
  try {
    model = ::urdf::parseURDF(xml);
  } catch (const std::exception& e) {
    capture.messages += std::string(capture.messages.empty() ? "" : "; ") + e.what();
  }
  console_bridge::restorePreviousOutputHandler();
  if (!model) {
    Fail("urdfdom could not parse the URDF: " +
         (capture.messages.empty() ? std::string("no details") : capture.messages));
  }
  return model;
}

JointType ConvertType(const ::urdf::Joint& joint) {
  switch (joint.type) {
    case ::urdf::Joint::REVOLUTE:
      return JointType::kRevolute;
    case ::urdf::Joint::CONTINUOUS:
      return JointType::kContinuous;
    case ::urdf::Joint::PRISMATIC:
      return JointType::kPrismatic;
    case ::urdf::Joint::FIXED:
      return JointType::kFixed;
    default:
      Fail("joint '" + joint.name + "' has an unsupported type (planar, floating or unknown)");
  }
}

Joint ConvertJoint(const ::urdf::Joint& in, const HandModel& model_links,
                   std::string& mimic_source) {
  Joint out;
  out.name = in.name;
  out.type = ConvertType(in);
  out.parent_link = model_links.LinkIndex(in.parent_link_name);
  out.child_link = model_links.LinkIndex(in.child_link_name);
  const ::urdf::Pose& pose = in.parent_to_joint_origin_transform;
  out.parent_from_joint.translation() =
      Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
  out.parent_from_joint.linear() =
      Eigen::Quaterniond(pose.rotation.w, pose.rotation.x, pose.rotation.y, pose.rotation.z)
          .normalized()
          .toRotationMatrix();
  const Eigen::Vector3d axis(in.axis.x, in.axis.y, in.axis.z);
  if (out.type != JointType::kFixed) {
    if (!(axis.norm() > 1e-9)) Fail("joint '" + in.name + "' has a zero <axis>");
    out.axis = axis.normalized();
  }
  if (in.limits) {
    out.lower = in.limits->lower;
    out.upper = in.limits->upper;
    out.velocity_limit = in.limits->velocity;
    out.effort_limit = in.limits->effort;
  }
  if (out.type == JointType::kContinuous) {
    out.lower = -std::numeric_limits<double>::infinity();
    out.upper = std::numeric_limits<double>::infinity();
  } else if (out.type == JointType::kFixed) {
    out.lower = out.upper = 0.0;
  } else if (!(out.lower <= out.upper)) {
    Fail("joint '" + in.name + "' has lower limit " + std::to_string(out.lower) +
         " above upper limit " + std::to_string(out.upper));
  }
  if (in.mimic) {
    mimic_source = in.mimic->joint_name;
    if (mimic_source.empty()) Fail("joint '" + in.name + "' has a <mimic> without a joint");
    out.mimic = Mimic{-1, in.mimic->multiplier, in.mimic->offset};
  }
  return out;
}

}  // namespace

HandModel HandModel::FromString(const std::string& xml, const std::vector<FingerSpec>& fingers) {
  try {
    const std::vector<ScannedElement> elements = XmlScanner(xml).Scan();
    CheckScanned(elements);
    const ::urdf::ModelInterfaceSharedPtr parsed = ParseWithUrdfdom(xml);
    HandModel model;
    model.name_ = parsed->getName();
    for (const ScannedElement& e : elements) {
      if (e.is_joint) continue;
      if (!parsed->getLink(e.name)) Fail("urdfdom lost link '" + e.name + "'");
      model.links_.push_back(Link{e.name, -1});
    }
    std::vector<std::string> mimic_sources;
    for (const ScannedElement& e : elements) {
      if (!e.is_joint) continue;
      const ::urdf::JointConstSharedPtr joint = parsed->getJoint(e.name);
      if (!joint) Fail("urdfdom lost joint '" + e.name + "'");
      mimic_sources.emplace_back();
      model.joints_.push_back(ConvertJoint(*joint, model, mimic_sources.back()));
      const Joint& added = model.joints_.back();
      if (added.parent_link < 0 || added.child_link < 0) {
        Fail("joint '" + e.name + "' connects a link that is not defined");
      }
      model.links_[added.child_link].parent_joint = static_cast<int>(model.joints_.size() - 1);
    }
    model.root_link_ = model.LinkIndex(parsed->getRoot()->name);
    model.Finalize(mimic_sources, fingers);
    return model;
  } catch (const FingerTableError&) {
    throw;  // the configuration is wrong, not the URDF
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(std::string("invalid URDF: ") + e.what());
  }
}

HandModel HandModel::FromFile(const std::string& path, const std::vector<FingerSpec>& fingers) {
  std::error_code error;
  if (std::filesystem::is_directory(path, error)) {
    throw std::runtime_error("cannot read URDF file '" + path + "': it is a directory");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open URDF file '" + path + "'");
  std::ostringstream text;
  text << in.rdbuf();
  try {
    return FromString(text.str(), fingers);
  } catch (const FingerTableError& e) {
    throw FingerTableError(std::string(e.what()) + " (URDF file '" + path + "')", e.leaf_links());
  } catch (const std::runtime_error& e) {
    throw std::runtime_error("URDF file '" + path + "': " + e.what());
  }
}

}  // namespace teleop::urdf
