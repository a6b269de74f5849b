#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include "grasp/hand_collision.h"
#include "grasp/mesh_file.h"
#include "urdf/hand_model.h"

namespace teleop::grasp {
namespace {

namespace fs = std::filesystem;

// tests/data/grasp/mesh_finger.urdf: pad_link's mesh is a 20 mm cube at x 40..60 mm (pad.stl,
// scale 2), side_link's a 40 mm cube centred at y = 100 mm (cube.obj, relative path).
class CollisionMeshTest : public ::testing::Test {
 protected:
  void SetUp() override {
    model_ = std::make_unique<urdf::HandModel>(urdf::HandModel::FromFile(kUrdf, {{"f", "tip"}}));
    poses_ = model_->LinkPosesInRoot(model_->FullPositions(model_->HomePositions()));
    dir_ = fs::temp_directory_path() /
           ("collision_mesh_test_" +
            std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Contacts of a 5 mm ball at `centre` (palm frame) with the hand at home.
  std::vector<HandContact> BallContacts(const Eigen::Vector3d& centre) const {
    Object ball;
    ball.radius_m = 0.005;
    ball.palm_from_object.translation() = centre;
    return ContactFinder(HandCollision::FromFile(kUrdf, *model_), {ball}, 0.001).Find(poses_);
  }
  // Why loading URDF text whose pad_link mesh is `filename` (under dir_) left the mesh out:
  // the one message of skipped_meshes() ("" if it loaded or was not left out alone).
  std::string LoadError(const std::string& filename) const {
    const std::string xml =
        R"(<robot name="m"><link name="palm"/><link name="pad_link"><collision>)"
        R"(<geometry><mesh filename=")" +
        filename +
        R"("/></geometry></collision></link><joint name="joint_1" )"
        R"(type="revolute"><parent link="palm"/><child link="pad_link"/>)"
        R"(<axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="1" )"
        R"(effort="1"/></joint><link name="tip"/><joint name="t" type="fixed">)"
        R"(<parent link="pad_link"/><child link="tip"/></joint></robot>)";
    const urdf::HandModel model = urdf::HandModel::FromString(xml, {{"f", "tip"}});
    const auto collision = HandCollision::FromString(xml, model, dir_.string());
    if (collision->shape_count() != 0 || collision->skipped_meshes().size() != 1) return "";
    return collision->skipped_meshes().front();
  }
  void Write(const std::string& name, const std::string& bytes) const {
    std::ofstream(dir_ / name, std::ios::binary) << bytes;
  }

  static constexpr const char* kUrdf = TELEOP_TEST_DATA_DIR "/grasp/mesh_finger.urdf";
  std::unique_ptr<urdf::HandModel> model_;
  std::vector<Eigen::Isometry3d> poses_;
  fs::path dir_;
};

TEST_F(CollisionMeshTest, LoadsTheUrdfMeshesWithTheirScale) {
  const auto hand = HandCollision::FromFile(kUrdf, *model_);
  EXPECT_EQ(hand->shape_count(), 2);
  EXPECT_EQ(hand->mesh_count(), 2);
  const int pad = model_->LinkIndex("pad_link"), side = model_->LinkIndex("side_link");
  // 2 mm above the scaled cube's top face (z = 10 mm), 3 mm into it.
  std::vector<HandContact> contacts = BallContacts({0.05, 0.0, 0.012});
  ASSERT_EQ(contacts.size(), 1u);
  EXPECT_EQ(contacts[0].link, pad);
  EXPECT_NEAR(contacts[0].depth_m, 0.003, 2e-4);
  EXPECT_LT((contacts[0].point_m - Eigen::Vector3d(0.05, 0.0, 0.007)).norm(), 1e-4);
  // Where the unscaled cube would be, and at the link's origin (where a primitive centred
  // on the link would be): nothing.
  EXPECT_TRUE(BallContacts({0.025, 0.0, 0.0}).empty());
  EXPECT_TRUE(BallContacts({0.0, 0.0, 0.0}).empty());
  // The OBJ cube's top face is at z = 20 mm around y = 100 mm: a ball 0.5 mm above touches.
  contacts = BallContacts({0.0, 0.1, 0.0255});
  ASSERT_EQ(contacts.size(), 1u);
  EXPECT_EQ(contacts[0].link, side);
  EXPECT_NEAR(contacts[0].depth_m, -0.0005, 1e-5);
  // The link stop's depth query sees the mesh too.
  Object ball;
  ball.radius_m = 0.005;
  ball.palm_from_object.translation() = Eigen::Vector3d(0.05, 0.0, 0.012);
  const std::vector<char> all(model_->links().size(), 1);
  const std::vector<double> depth = ContactFinder(hand, {ball}).LinkDepths(poses_, all);
  EXPECT_NEAR(depth[pad], 0.003, 2e-4);
  // A 10 mm box and a 10 mm cylinder standing 3 mm into the top face: 3 mm deep too (FCL's
  // per-triangle depths say up to 6.4 and 5.8 mm: they are not used).
  Object box;
  box.shape = ShapeType::kBox;
  box.box_size_m = Eigen::Vector3d::Constant(0.01);
  box.palm_from_object.translation() = Eigen::Vector3d(0.053, 0.002, 0.012);
  Object cylinder = box;
  cylinder.shape = ShapeType::kCylinder;
  cylinder.radius_m = 0.005;
  cylinder.length_m = 0.01;
  for (const Object& o : {box, cylinder})
    EXPECT_NEAR(ContactFinder(hand, {o}).LinkDepths(poses_, all)[pad], 0.003, 1e-9)
        << ShapeName(o.shape);
}

TEST_F(CollisionMeshTest, ReadsBinaryAndAsciiStl) {
  std::string binary(84 + 50, '\0');
  const uint32_t count = 1;
  std::memcpy(&binary[80], &count, sizeof count);
  const float xyz[9] = {0, 0, 0, 1, 0, 0, 0, 2, 0};
  std::memcpy(&binary[84 + 12], xyz, sizeof xyz);
  Write("one.STL", binary);
  const TriangleMesh mesh = LoadMeshFile((dir_ / "one.STL").string());
  ASSERT_EQ(mesh.triangles.size(), 1u);
  EXPECT_EQ(mesh.vertices[2], Eigen::Vector3d(0, 2, 0));
  const TriangleMesh pad = LoadMeshFile(TELEOP_TEST_DATA_DIR "/grasp/pad.stl");
  EXPECT_EQ(pad.triangles.size(), 12u);
}

TEST_F(CollisionMeshTest, AMissingOrBrokenMeshIsLeftOutWithAMessageNamingTheLinkAndFile) {
  const auto names = [](const std::string& message, const std::string& file) {
    return message.find("link pad_link") != std::string::npos &&
           message.find(file) != std::string::npos;
  };
  std::string error = LoadError("package://p/missing.stl");
  EXPECT_TRUE(names(error, "missing.stl")) << error;
  // The file read first, then the URDF's URI it came from, each once.
  const std::string read = (dir_ / "missing.stl").string();
  EXPECT_NE(error.find("cannot read mesh " + read + " (the URDF's package://p/missing.stl)"),
            std::string::npos)
      << error;
  EXPECT_EQ(error.find("missing.stl", error.find("missing.stl") + 1), error.rfind("missing.stl"))
      << error;
  Write("broken.stl", "solid b\n facet normal 0 0 1\n  outer loop\n   vertex 0 0\n");
  error = LoadError("broken.stl");
  EXPECT_TRUE(names(error, "broken.stl")) << error;
  Write("cut.stl", std::string(84, '\x01'));  // a binary header that promises triangles
  error = LoadError("cut.stl");
  EXPECT_TRUE(names(error, "cut.stl")) << error;
  Write("hand.dae", "<COLLADA/>");
  error = LoadError("hand.dae");
  EXPECT_TRUE(names(error, "hand.dae") && error.find(".dae is not read") != std::string::npos)
      << error;
  error = LoadError("http://example.com/a.stl");
  EXPECT_TRUE(names(error, "http://example.com/a.stl")) << error;
}

TEST_F(CollisionMeshTest, ResolvesMeshUrisLikeThePage) {
  EXPECT_EQ(ResolveMeshUri("package://hand/meshes/a.stl", "/h"), "/h/meshes/a.stl");
  EXPECT_EQ(ResolveMeshUri("meshes/a.stl", "/h"), "/h/meshes/a.stl");
  EXPECT_EQ(ResolveMeshUri("file:///m/a.stl", "/h"), "/m/a.stl");
  EXPECT_EQ(ResolveMeshUri("/m/a.stl", "/h"), "/m/a.stl");
  EXPECT_THROW(ResolveMeshUri("package://hand", "/h"), std::runtime_error);
  EXPECT_THROW(ResolveMeshUri("https://x/a.stl", "/h"), std::runtime_error);
}

// A URDF fetched without its mesh files still drives the hand: the BH4 with a collision mesh
// that is not there added to its palm keeps every one of its own shapes.
TEST(CollisionMeshSkip, AHandWhoseMeshFileIsMissingKeepsItsOtherShapes) {
  const std::string path = std::string(TELEOP_SOURCE_DIR) + "/urdf/bh4.urdf";
  std::ifstream file(path);
  std::stringstream text;
  text << file.rdbuf();
  const std::string xml = text.str();
  const urdf::HandModel model = urdf::HandModel::FromString(xml, urdf::HandModel::DefaultFingers());
  const auto plain = HandCollision::FromString(xml, model);
  ASSERT_GT(plain->shape_count(), 0);
  std::string edited = xml;
  const std::string palm = "<link name=\"palm\">";
  ASSERT_NE(edited.find(palm), std::string::npos);
  edited.insert(edited.find(palm) + palm.size(),
                "<collision><geometry><mesh filename=\"meshes/palm.stl\"/></geometry></collision>");
  const auto skipped = HandCollision::FromString(edited, model, "/nonexistent");
  EXPECT_EQ(skipped->shape_count(), plain->shape_count());
  ASSERT_EQ(skipped->skipped_meshes().size(), 1u);
  EXPECT_NE(skipped->skipped_meshes()[0].find("link palm"), std::string::npos);
  EXPECT_NE(skipped->skipped_meshes()[0].find("meshes/palm.stl"), std::string::npos);
  EXPECT_TRUE(plain->skipped_meshes().empty());
}

}  // namespace
}  // namespace teleop::grasp
