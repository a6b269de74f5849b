#include "grasp/grasp_quality.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>

namespace teleop::grasp {
namespace {

constexpr double kRadius = 0.04;

// A contact on a sphere of radius kRadius about the origin, at the unit direction `d`.
Contact OnSphere(const Eigen::Vector3d& d, double mu) {
  Contact contact;
  contact.normal = d.normalized();
  contact.point_m = kRadius * contact.normal;
  contact.friction = mu;
  return contact;
}

// Three contacts on the sphere's equator, 120 degrees apart.
std::vector<Contact> ThreeAt120(double mu) {
  std::vector<Contact> contacts;
  for (int k = 0; k < 3; ++k) {
    const double angle = 2.0 * M_PI * k / 3.0;
    contacts.push_back(OnSphere({std::cos(angle), std::sin(angle), 0.0}, mu));
  }
  return contacts;
}

GraspQualityMeasure SphereMeasure() {
  QualityOptions options;
  options.torque_scale_m = kRadius;
  return GraspQualityMeasure(options);
}

// The 2^6 vertices of the cube [-1, 1]^6, shifted by `shift`.
std::vector<Wrench> Hypercube(const Wrench& shift) {
  std::vector<Wrench> vertices;
  for (int bits = 0; bits < 64; ++bits) {
    Wrench w;
    for (int i = 0; i < 6; ++i) w[i] = (bits >> i & 1) ? 1.0 : -1.0;
    vertices.push_back(w + shift);
  }
  return vertices;
}

TEST(GraspQuality, FrictionlessAntipodalContactsOnASphereAreNotForceClosure) {
  const GraspQuality q =
      SphereMeasure().Evaluate({OnSphere({1, 0, 0}, 0.0), OnSphere({-1, 0, 0}, 0.0)});
  EXPECT_FALSE(q.force_closure);
  EXPECT_EQ(q.epsilon, 0.0);
  EXPECT_EQ(q.wrenches, 2);
}

TEST(GraspQuality, FrictionlessContactsOnASphereNeverResistTorque) {
  // Six normals through the centre: every torque is zero, so the hull is flat in 6D.
  std::vector<Contact> contacts;
  for (int axis = 0; axis < 3; ++axis) {
    contacts.push_back(OnSphere(Eigen::Vector3d::Unit(axis), 0.0));
    contacts.push_back(OnSphere(-Eigen::Vector3d::Unit(axis), 0.0));
  }
  contacts.push_back(OnSphere({1, 1, 1}, 0.0));
  const GraspQuality q = SphereMeasure().Evaluate(contacts);
  EXPECT_FALSE(q.force_closure);
  EXPECT_EQ(q.epsilon, 0.0);
  EXPECT_EQ(q.volume, 0.0);
}

TEST(GraspQuality, ThreeContactsAt120DegreesWithFrictionAreForceClosure) {
  const GraspQuality q = SphereMeasure().Evaluate(ThreeAt120(0.5));
  EXPECT_TRUE(q.force_closure);
  EXPECT_GT(q.epsilon, 0.0);
  EXPECT_GT(q.volume, 0.0);
  EXPECT_EQ(q.wrenches, 24);
  // The friction cone's normal component is 1 and every force passes near the centre, so no
  // ball of radius 1 fits: epsilon is below the largest single pushing force.
  EXPECT_LT(q.epsilon, 1.0);
}

TEST(GraspQuality, EpsilonGrowsWithTheFrictionCoefficient) {
  const GraspQualityMeasure measure = SphereMeasure();
  double previous = 0.0;
  for (double mu : {0.2, 0.4, 0.6, 0.9}) {
    const GraspQuality q = measure.Evaluate(ThreeAt120(mu));
    ASSERT_TRUE(q.force_closure) << "mu " << mu;
    EXPECT_GT(q.epsilon, previous) << "mu " << mu;
    previous = q.epsilon;
  }
}

TEST(GraspQuality, TwoContactsOnOneSideAreNotForceClosure) {
  // Both fingers push towards -x: nothing resists a pull along -x.
  const GraspQuality q = SphereMeasure().Evaluate(
      {OnSphere({1, 0.3, 0}, 0.8), OnSphere({1, -0.3, 0.2}, 0.8), OnSphere({1, 0, -0.3}, 0.8)});
  EXPECT_FALSE(q.force_closure);
  EXPECT_EQ(q.epsilon, 0.0);
}

TEST(GraspQuality, ContactWrenchesFollowTheFrictionCone) {
  Contact contact = OnSphere({0, 0, 1}, 0.5);
  const std::vector<Wrench> wrenches = SphereMeasure().ContactWrenches({contact});
  ASSERT_EQ(wrenches.size(), 8u);
  for (const Wrench& w : wrenches) {
    // Unit push into the sphere (-z), tangential part of length mu, torque = (p / r) x f.
    EXPECT_NEAR(w[2], -1.0, 1e-12);
    EXPECT_NEAR(std::hypot(w[0], w[1]), 0.5, 1e-12);
    EXPECT_NEAR(w[3], -w[1], 1e-12);  // (0, 0, 1) x (fx, fy, fz) = (-fy, fx, 0)
    EXPECT_NEAR(w[4], w[0], 1e-12);
    EXPECT_NEAR(w[5], 0.0, 1e-12);
  }
  contact.friction = 0.0;
  EXPECT_EQ(SphereMeasure().ContactWrenches({contact}).size(), 1u);
}

TEST(WrenchHull, CrossPolytopeHasTheHandWorkedEpsilonAndVolume) {
  std::vector<Wrench> wrenches;
  for (int i = 0; i < 6; ++i) {
    wrenches.push_back(Wrench::Unit(i));
    wrenches.push_back(-Wrench::Unit(i));
  }
  const GraspQuality q = WrenchHullQuality(wrenches);
  EXPECT_TRUE(q.force_closure);
  EXPECT_NEAR(q.epsilon, 1.0 / std::sqrt(6.0), 1e-12);  // facet x1+...+x6 = 1
  EXPECT_NEAR(q.volume, 64.0 / 720.0, 1e-12);           // 2^n / n!
}

TEST(WrenchHull, HypercubeHasEpsilonOneAndVolume64) {
  const GraspQuality q = WrenchHullQuality(Hypercube(Wrench::Zero()));
  EXPECT_TRUE(q.force_closure);
  EXPECT_NEAR(q.epsilon, 1.0, 1e-12);
  EXPECT_NEAR(q.volume, 64.0, 1e-9);
}

TEST(WrenchHull, OriginOutsideOrOnTheHullIsNoForceClosure) {
  Wrench shift = Wrench::Zero();
  shift[0] = 2.0;
  GraspQuality q = WrenchHullQuality(Hypercube(shift));
  EXPECT_FALSE(q.force_closure);
  EXPECT_EQ(q.epsilon, 0.0);
  EXPECT_NEAR(q.volume, 64.0, 1e-9);
  shift[0] = 1.0;  // the origin on a facet
  q = WrenchHullQuality(Hypercube(shift));
  EXPECT_FALSE(q.force_closure);
  EXPECT_EQ(q.epsilon, 0.0);
}

TEST(WrenchHull, DegenerateSetsAreNoForceClosureNotErrors) {
  EXPECT_FALSE(WrenchHullQuality({}).force_closure);
  EXPECT_FALSE(WrenchHullQuality({Wrench::Ones()}).force_closure);
  // Twelve points spanning only five dimensions: a flat hull.
  std::vector<Wrench> flat;
  for (int i = 0; i < 5; ++i) {
    flat.push_back(Wrench::Unit(i));
    flat.push_back(-Wrench::Unit(i));
  }
  flat.push_back(0.5 * Wrench::Unit(0));
  flat.push_back(0.5 * Wrench::Unit(1));
  const GraspQuality q = WrenchHullQuality(flat);
  EXPECT_FALSE(q.force_closure);
  EXPECT_EQ(q.epsilon, 0.0);
  EXPECT_EQ(q.volume, 0.0);
  // Bad contacts are skipped, not errors.
  Contact bad;
  bad.normal = Eigen::Vector3d::Zero();
  Contact nan = OnSphere({1, 0, 0}, 0.5);
  nan.point_m.x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(SphereMeasure().Evaluate({bad, nan}).wrenches, 0);
}

TEST(GraspQuality, RefusesBadOptions) {
  QualityOptions options;
  options.torque_scale_m = 0.0;
  EXPECT_THROW(GraspQualityMeasure{options}, std::invalid_argument);
  options.torque_scale_m = 0.05;
  options.cone_edges = 2;
  EXPECT_THROW(GraspQualityMeasure{options}, std::invalid_argument);
}

TEST(GraspQuality, MatchesAnIndependentBruteForceHull) {
  // tests/data/grasp/make_epsilon_reference.py: every 6-subset's hyperplane, no Qhull.
  std::ifstream file(TELEOP_TEST_DATA_DIR "/grasp/epsilon_reference.json");
  ASSERT_TRUE(file.good());
  const nlohmann::json reference = nlohmann::json::parse(file);
  QualityOptions options;
  const auto center = reference["center_m"].get<std::vector<double>>();
  options.center_m = Eigen::Vector3d(center[0], center[1], center[2]);
  options.torque_scale_m = reference["torque_scale_m"];
  options.cone_edges = reference["cone_edges"];
  std::vector<Contact> contacts;
  for (const auto& c : reference["contacts"]) {
    const auto p = c["point_m"].get<std::vector<double>>();
    const auto n = c["normal"].get<std::vector<double>>();
    contacts.push_back({{p[0], p[1], p[2]}, {n[0], n[1], n[2]}, c["friction"]});
  }
  const GraspQuality q = GraspQualityMeasure(options).Evaluate(contacts);
  EXPECT_TRUE(q.force_closure);
  EXPECT_NEAR(q.epsilon, reference["epsilon"].get<double>(), 1e-9);
}

}  // namespace
}  // namespace teleop::grasp
