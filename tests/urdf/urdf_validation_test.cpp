#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "urdf/hand_model.h"

namespace teleop::urdf {
namespace {

using ::testing::HasSubstr;

/// A valid two-joint robot; tests splice broken pieces into it.
std::string Robot(const std::string& extra_links, const std::string& extra_joints,
                  const std::string& second_joint_tail = "") {
  return R"(<?xml version="1.0"?>
<robot name="broken">
  <link name="base"/><link name="l1"/><link name="tip"/>)" +
         extra_links + R"(
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="tip"/>
    <origin xyz="0.1 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" velocity="1" effort="1"/>)" +
         second_joint_tail + R"(</joint>)" + extra_joints + R"(
</robot>)";
}

const std::vector<FingerSpec> kTip = {{"f", "tip"}};

/// Returns the message of the runtime_error thrown by loading `xml`, or "" if none.
std::string LoadError(const std::string& xml, const std::vector<FingerSpec>& fingers = kTip) {
  try {
    HandModel::FromString(xml, fingers);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(UrdfValidation, TheBaseFixtureIsValid) { EXPECT_EQ(LoadError(Robot("", "")), ""); }

TEST(UrdfValidation, MissingFileNamesThePath) {
  try {
    HandModel::FromFile("/nonexistent/dir/hand.urdf", kTip);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("cannot open URDF file '/nonexistent/dir/hand.urdf'"));
  }
}

TEST(UrdfValidation, DirectoryIsNotAFile) {
  const std::string dir = std::filesystem::temp_directory_path().string();
  try {
    HandModel::FromFile(dir, kTip);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("'" + dir + "': it is a directory"));
  }
}

TEST(UrdfValidation, ErrorsFromAFileNameTheFileAndTheProblem) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("urdf_validation_" + std::to_string(::testing::UnitTest::GetInstance()
                                                              ->random_seed()) +
                     "_bad_tip.urdf");
  std::ofstream(path) << Robot("", "");
  try {
    HandModel::FromFile(path.string(), {{"f", "no_such_link"}});
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("URDF file '" + path.string() + "'"));
    EXPECT_THAT(e.what(), HasSubstr("no_such_link"));
  }
  std::filesystem::remove(path);
}

TEST(UrdfValidation, NotXml) {
  EXPECT_THAT(LoadError("this is not xml"), HasSubstr("not XML"));
  EXPECT_THAT(LoadError(""), HasSubstr("not XML"));
  EXPECT_THAT(LoadError("<robot name=\"x\"><link name=\"a\"></robot>"),
              HasSubstr("not well-formed XML"));
  EXPECT_THAT(LoadError("<robot name=\"x\"><link name=\"a/></robot>"),
              HasSubstr("not well-formed XML"));
}

TEST(UrdfValidation, NotAUrdf) {
  EXPECT_THAT(LoadError("<html><body/></html>"), HasSubstr("root element is <html>"));
  // Well-formed, right root, but urdfdom refuses it (a joint naming a missing child link).
  const std::string message = LoadError(Robot(
      "", R"(<joint name="j3" type="fixed"><parent link="tip"/><child link="ghost"/></joint>)"));
  EXPECT_THAT(message, HasSubstr("urdfdom could not parse"));
  EXPECT_THAT(message, HasSubstr("ghost"));
}

TEST(UrdfValidation, UnknownTipLink) {
  EXPECT_THAT(LoadError(Robot("", ""), {{"f", "nail"}}),
              HasSubstr("configuration fingers.f.tip_link: 'nail' is not a link of the URDF"));
  try {
    HandModel::FromString(Robot("", ""), {{"f", "nail"}});
  } catch (const FingerTableError& e) {
    EXPECT_THAT(std::string(e.what()), ::testing::Not(HasSubstr("invalid URDF")));
    EXPECT_EQ(e.leaf_links(), std::vector<std::string>{"tip"});
  }
}

TEST(UrdfValidation, MimicOfUnknownJoint) {
  EXPECT_THAT(LoadError(Robot("", "", R"(<mimic joint="j9" multiplier="1"/>)")),
              HasSubstr("joint 'j2' mimics unknown joint 'j9'"));
}

TEST(UrdfValidation, MimicCycle) {
  const std::string self = Robot("", "", R"(<mimic joint="j2"/>)");
  EXPECT_THAT(LoadError(self), HasSubstr("mimic cycle: 'j2' -> 'j2'"));
  const std::string two = Robot(
      R"(<link name="l3"/>)",
      R"(<joint name="j3" type="revolute"><parent link="tip"/><child link="l3"/>
           <axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="1" effort="1"/>
           <mimic joint="j2"/></joint>)",
      R"(<mimic joint="j3"/>)");
  const std::string message = LoadError(two);
  EXPECT_THAT(message, HasSubstr("mimic cycle"));
  EXPECT_THAT(message, HasSubstr("'j2'"));
  EXPECT_THAT(message, HasSubstr("'j3'"));
}

TEST(UrdfValidation, RevoluteAndPrismaticNeedLimits) {
  const std::string revolute = Robot(
      R"(<link name="l3"/>)",
      R"(<joint name="j3" type="revolute"><parent link="tip"/><child link="l3"/>
           <axis xyz="0 0 1"/></joint>)");
  EXPECT_THAT(LoadError(revolute), HasSubstr("revolute joint 'j3' has no <limit>"));
  const std::string prismatic = Robot(
      R"(<link name="l3"/>)",
      R"(<joint name="j3" type="prismatic"><parent link="tip"/><child link="l3"/></joint>)");
  EXPECT_THAT(LoadError(prismatic), HasSubstr("prismatic joint 'j3' has no <limit>"));
}

TEST(UrdfValidation, DuplicateNames) {
  EXPECT_THAT(LoadError(Robot(R"(<link name="l1"/>)", "")),
              HasSubstr("duplicate link name 'l1'"));
  const std::string joint = Robot(
      R"(<link name="l3"/>)",
      R"(<joint name="j2" type="fixed"><parent link="tip"/><child link="l3"/></joint>)");
  EXPECT_THAT(LoadError(joint), HasSubstr("duplicate joint name 'j2'"));
}

TEST(UrdfValidation, TransmissionJointsAreNotDuplicates) {
  const std::string xml = Robot("", R"(
  <transmission name="t1"><type>SimpleTransmission</type>
    <joint name="j1"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="m1"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <!-- a comment with <joint name="j1"> inside -->)");
  EXPECT_EQ(LoadError(xml), "");
}

TEST(UrdfValidation, FingerTableProblems) {
  const std::string xml = Robot(
      R"(<link name="side"/>)",
      R"(<joint name="js" type="fixed"><parent link="base"/><child link="side"/></joint>)");
  EXPECT_EQ(LoadError(xml), "");
  EXPECT_THAT(LoadError(xml, {{"f", "side"}}),
              HasSubstr("fingers.f.tip_link: 'side' is not moved by any joint"));
  EXPECT_THAT(LoadError(xml, {{"f", "base"}}),
              HasSubstr("fingers.f.tip_link: 'base' is not moved by any joint"));
  EXPECT_THAT(LoadError(xml, {{"f", ""}}), HasSubstr("finger 'f' has an empty tip link"));
  EXPECT_THAT(LoadError(xml, {{"", "tip"}}), HasSubstr("entry 0 has an empty finger name"));
  EXPECT_THAT(LoadError(xml, {{"f", "tip"}, {"f", "l1"}}),
              HasSubstr("finger 'f' appears twice in the finger table"));
  EXPECT_THAT(LoadError(xml, {}), HasSubstr("the finger table is empty"));
}

TEST(UrdfValidation, PlanarAndFloatingJointsAreRefused) {
  for (const std::string type : {"planar", "floating"}) {
    const std::string xml = Robot(
        R"(<link name="l3"/>)", R"(<joint name="j3" type=")" + type +
                                    R"("><parent link="tip"/><child link="l3"/></joint>)");
    EXPECT_THAT(LoadError(xml), HasSubstr("joint 'j3' has type '" + type + "'")) << type;
  }
}

TEST(UrdfValidation, BadLimitsAndAxis) {
  const std::string inverted = Robot(
      R"(<link name="l3"/>)",
      R"(<joint name="j3" type="revolute"><parent link="tip"/><child link="l3"/>
           <axis xyz="0 0 1"/><limit lower="1" upper="-1" velocity="1" effort="1"/></joint>)");
  EXPECT_THAT(LoadError(inverted), HasSubstr("joint 'j3' has lower limit"));
  const std::string zero_axis = Robot(
      R"(<link name="l3"/>)",
      R"(<joint name="j3" type="continuous"><parent link="tip"/><child link="l3"/>
           <axis xyz="0 0 0"/></joint>)");
  EXPECT_THAT(LoadError(zero_axis), HasSubstr("j3"));
}

TEST(UrdfValidation, MimicOnAFixedJointIsRefused) {
  const std::string xml = Robot(
      R"(<link name="l3"/>)",
      R"(<joint name="j3" type="fixed"><parent link="tip"/><child link="l3"/>
           <mimic joint="j1"/></joint>)");
  EXPECT_THAT(LoadError(xml), HasSubstr("fixed joint 'j3' has a <mimic>"));
}

TEST(UrdfValidation, ScannerAcceptsOrdinaryXmlFeatures) {
  // BOM, DOCTYPE, CDATA, single quotes, '>' inside a value and
  // entities in names: all valid XML that must not trip the pre-scan.
  const std::string xml = "\xEF\xBB\xBF" R"(<?xml version="1.0" encoding="utf-8"?>
<!DOCTYPE robot>
<robot name='odd' xmlns:xacro="http://www.ros.org/wiki/xacro">
  <![CDATA[ <link name="not_a_link"/> ]]>
  <link name='base'><visual name="a>b"><geometry><box size="1 1 1"/></geometry></visual></link>
  <link name="a&amp;b"/>
  <joint name="j&lt;1&gt;" type='continuous'><parent link="base"/><child link="a&amp;b"/>
    <axis xyz="0 0 1"/></joint>
  <gazebo reference="base"><link name="base"/></gazebo>
</robot>)";
  const HandModel model = HandModel::FromString(xml, {{"f", "a&b"}});
  EXPECT_EQ(model.name(), "odd");
  EXPECT_EQ(model.links().size(), 2u);
  EXPECT_EQ(model.JointIndex("j<1>"), 0);
  EXPECT_EQ(model.links()[model.fingers()[0].tip_link].name, "a&b");
}

TEST(UrdfValidation, ReportsTheLineOfMalformedXml) {
  EXPECT_THAT(LoadError("<robot name=\"x\">\n<link name=\"a\">\n</joint>\n</robot>"),
              HasSubstr("closing tag </joint> does not match <link> (line 3)"));
  EXPECT_THAT(LoadError("<robot name=\"x\">\n<link name=\"a\"/>"),
              HasSubstr("element <robot> is never closed"));
  EXPECT_THAT(LoadError("<robot name=\"x\"/><robot name=\"y\"/>"),
              HasSubstr("more than one root element"));
  EXPECT_THAT(LoadError("<robot name=\"x\"><!-- unterminated </robot>"),
              HasSubstr("missing '-->'"));
}

}  // namespace
}  // namespace teleop::urdf
