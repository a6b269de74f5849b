#include <gtest/gtest.h>

#include <random>

#include "mapping/initializer.h"

namespace teleop::mapping {
namespace {

std::vector<TipSample> Still(double jitter_m, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-jitter_m, jitter_m);
  std::vector<TipSample> tips;
  for (int i = 0; i < 4; ++i) tips.push_back({true, Eigen::Vector3d(0.1 + 0.01 * i + u(rng), u(rng), u(rng))});
  return tips;
}

TEST(InitInitializer, AveragesAStillHand) {
  std::mt19937 rng(1);
  Initializer init({"thumb", "index", "middle", "ring"}, {10, 0.003});
  EXPECT_EQ(init.phase(), InitPhase::kIdle);
  init.Start();
  for (int f = 0; f < 9; ++f) init.Feed(Still(0.0005, rng));
  EXPECT_EQ(init.phase(), InitPhase::kCollecting);
  EXPECT_NEAR(init.progress(), 0.9, 1e-12);
  init.Feed(Still(0.0005, rng));
  ASSERT_EQ(init.phase(), InitPhase::kDone);
  ASSERT_EQ(init.mean().size(), 4u);
  EXPECT_NEAR(init.mean()[2].x(), 0.12, 0.0005);
  EXPECT_TRUE(init.refusal().empty());
}

TEST(InitInitializer, RefusesAMissingFingerNamingIt) {
  std::mt19937 rng(2);
  Initializer init({"thumb", "index", "middle", "ring"});
  init.Start();
  auto tips = Still(0.0, rng);
  tips[3].detected = false;
  init.Feed(tips);
  EXPECT_EQ(init.phase(), InitPhase::kRefused);
  EXPECT_EQ(init.refusal(), "finger missing: ring");
}

TEST(InitInitializer, RefusesAMovingHandSayingHowMuch) {
  std::mt19937 rng(3);
  Initializer init({"thumb", "index", "middle", "ring"}, {10, 0.003});
  init.Start();
  for (int f = 0; f < 10; ++f) {
    auto tips = Still(0.0, rng);
    tips[1].position_m.z() += 0.001 * f;  // index drifts 9 mm
    init.Feed(tips);
  }
  EXPECT_EQ(init.phase(), InitPhase::kRefused);
  EXPECT_NE(init.refusal().find("hand moving: index moved 4.5 mm"), std::string::npos) << init.refusal();
}

TEST(InitInitializer, RestartsAfterARefusal) {
  std::mt19937 rng(4);
  Initializer init({"thumb", "index"}, {3, 0.003});
  init.Start();
  init.Feed({{true, Eigen::Vector3d::Zero()}, {false, Eigen::Vector3d::Zero()}});
  ASSERT_EQ(init.phase(), InitPhase::kRefused);
  init.Start();
  EXPECT_TRUE(init.refusal().empty());
  for (int f = 0; f < 3; ++f) init.Feed({{true, Eigen::Vector3d(0, 0, 0)}, {true, Eigen::Vector3d(0.1, 0, 0)}});
  EXPECT_EQ(init.phase(), InitPhase::kDone);
  init.Feed({{false, Eigen::Vector3d::Zero()}, {false, Eigen::Vector3d::Zero()}});  // ignored once done
  EXPECT_EQ(init.phase(), InitPhase::kDone);
}

TEST(InitInitializer, RejectsImpossibleOptions) {
  EXPECT_THROW(Initializer({"index"}, {0, 0.003}), std::invalid_argument);
  EXPECT_THROW(Initializer({"index"}, {5, 0.0}), std::invalid_argument);
}

}  // namespace
}  // namespace teleop::mapping
