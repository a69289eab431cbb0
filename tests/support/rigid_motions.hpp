#pragma once
// Rigid motions for tests: a rotation about z (yaw) followed by a translation, the motion of a driving sensor.

#include <Eigen/Geometry>

#include "sceneflow/registration/rigid_motion.hpp"

namespace sceneflow::test {

inline registration::RigidMotion yaw_motion(float yaw, const Eigen::Vector3f& translation) {
  registration::RigidMotion m;
  m.rotation = Eigen::AngleAxisf(yaw, Eigen::Vector3f::UnitZ()).toRotationMatrix();
  m.translation = translation;
  return m;
}

}  // namespace sceneflow::test
