#include <gtest/gtest.h>

#include <stdexcept>

#include "tests/mapping/mapping_fixture.h"

namespace teleop::mapping {
namespace {

/// The BH4 with a fifth finger on the ring's tip link: four markers are observed.
class FiveFingers : public MapperFixture {
 protected:
  void SetUp() override {
    MapperFixture::SetUp();
    std::vector<urdf::FingerSpec> specs = urdf::HandModel::DefaultFingers();
    specs.push_back({"little", "ring_tip"});
    model_ = urdf::HandModel::FromFile(std::string(TELEOP_SOURCE_DIR) + "/urdf/bh4.urdf", specs);
  }

  MapperOptions FiveOptions(int follow, bool marker) const {
    MapperOptions o = Options();
    for (int i = 0; i < 4; ++i)
      o.fingers.push_back({DefaultHumanLength(model_.fingers()[i].name), std::nullopt, -1, true});
    o.fingers.push_back({0.075, std::nullopt, follow, marker});  // the ring's human length
    return o;
  }
};

TEST_F(FiveFingers, LittleFollowsTheRingMarkerAndDoesNotBlockInitialization) {
  TeleopMapper mapper(model_, FiveOptions(3, false));
  const MapperOutput init = Initialize(mapper);  // four observed tips only
  EXPECT_TRUE(init.hand.initialized) << init.hand.init_refusal;
  MapperOutput out;
  for (int i = 1; i <= 10; ++i) out = mapper.Update(Observe(Moved(3, {0.0, 0.0, -0.001 * i})));
  EXPECT_TRUE(out.fingers[4].detected);
  EXPECT_LT((out.fingers[4].target_in_palm - out.fingers[3].target_in_palm).norm(), 1e-12);
  EXPECT_GT((out.fingers[3].target_in_palm - init.fingers[3].tip_in_palm).norm(), 0.005);
}

TEST_F(FiveFingers, MarkerlessFingerHoldsAndDoesNotBlockInitialization) {
  TeleopMapper mapper(model_, FiveOptions(-1, false));
  const MapperOutput init = Initialize(mapper);
  EXPECT_TRUE(init.hand.initialized) << init.hand.init_refusal;
  EXPECT_FALSE(init.fingers[4].detected);
  // A finger with a marker that is not seen still refuses.
  TeleopMapper strict(model_, FiveOptions(-1, true));
  EXPECT_FALSE(Initialize(strict).hand.initialized);
  EXPECT_NE(strict.last().hand.init_refusal.find("finger missing: little"), std::string::npos);
}

TEST_F(FiveFingers, FollowingItselfOrAMarkerlessFingerIsRefused) {
  EXPECT_THROW(TeleopMapper(model_, FiveOptions(4, false)), std::invalid_argument);
  EXPECT_THROW(TeleopMapper(model_, FiveOptions(7, false)), std::invalid_argument);
  MapperOptions o = FiveOptions(3, false);
  o.fingers[3].marker = false;
  EXPECT_THROW(TeleopMapper(model_, o), std::invalid_argument);
}

}  // namespace
}  // namespace teleop::mapping
