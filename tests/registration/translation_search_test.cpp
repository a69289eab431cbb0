#include "sceneflow/registration/translation_search.hpp"

#include <gtest/gtest.h>

#include "street_fixture.hpp"

namespace sceneflow::registration {
namespace {

RigidMotion moved_by(float x, float y, float z) {
  RigidMotion m;
  m.translation = Eigen::Vector3f(x, y, z);
  return m;
}

TEST(TranslationSearch, FindsAHighwaySpeedMotionAlongAWallLinedStreet) {
  // The sensor drives 2.6 m forward and 0.3 m left: the static world moves by the opposite in its frame.
  const core::Points source = test::street_sweep(RigidMotion(), 1);
  const core::Points target = test::street_sweep(moved_by(-2.6f, -0.3f, 0.f), 2);
  const TranslationSearch found = search_translation(source, target);
  // The finest level has quarter-metre voxels: the answer is within one of them of the truth.
  EXPECT_NEAR(found.translation.x(), -2.6f, 0.25f);
  EXPECT_NEAR(found.translation.y(), -0.3f, 0.25f);
  EXPECT_NEAR(found.translation.z(), 0.f, 0.25f);
  EXPECT_GT(found.overlap, found.overlap_at_zero);
}

TEST(TranslationSearch, KeepsZeroForAStillSensor) {
  const core::Points source = test::street_sweep(RigidMotion(), 1);
  const core::Points target = test::street_sweep(RigidMotion(), 2);
  const TranslationSearch found = search_translation(source, target);
  EXPECT_LT(found.translation.norm(), 0.26f);
}

TEST(TranslationSearch, LooksNoFartherThanItsRadius) {
  const core::Points source = test::street_sweep(RigidMotion(), 1);
  const core::Points target = test::street_sweep(moved_by(-2.6f, 0.f, 0.f), 2);
  TranslationSearchOptions o;
  o.radius = 1.0;
  EXPECT_LE(std::abs(search_translation(source, target, o).translation.x()), 1.0f + 2 * 0.5f + 2 * 0.25f);
}

TEST(TranslationSearch, ReturnsZeroForEmptyCloudsOrNoRadius) {
  const core::Points cloud = test::street_sweep(RigidMotion(), 1);
  EXPECT_EQ(search_translation(core::Points(0, 3), cloud).translation, Eigen::Vector3f::Zero());
  EXPECT_EQ(search_translation(cloud, core::Points(0, 3)).translation, Eigen::Vector3f::Zero());
  TranslationSearchOptions off;
  off.radius = 0;
  EXPECT_EQ(search_translation(cloud, test::street_sweep(moved_by(-2.f, 0, 0), 2), off).translation,
            Eigen::Vector3f::Zero());
}

}  // namespace
}  // namespace sceneflow::registration
