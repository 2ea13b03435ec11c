#pragma once
// Shared helpers for armkit's tests: small robots built in code, paths to shared data.

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>
#include <utility>

#include "armkit/kinematics/chain.hpp"
#include "armkit/model/load.hpp"

namespace armkit::test {

/// The shared data folder ($ARMKIT_SHARED_DIR, else the configured default).
inline std::filesystem::path shared_dir() {
  if (const char* v = std::getenv("ARMKIT_SHARED_DIR"); v && *v) return v;
  return ARMKIT_TEST_SHARED_DIR;
}

inline std::filesystem::path source_dir() {
  return ARMKIT_TEST_SOURCE_DIR;
}

/// A configuration uniform within the chain's limits (continuous joints in [-π, π]).
inline VecX random_configuration(const KinematicChain& chain, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  VecX q(chain.dof());
  for (int i = 0; i < chain.dof(); ++i) {
    const double lo = chain.is_continuous(i) ? -3.141592653589793 : chain.lower()[i];
    const double hi = chain.is_continuous(i) ? 3.141592653589793 : chain.upper()[i];
    q[i] = lo + u(rng) * (hi - lo);
  }
  return q;
}

/// A branching robot with every joint kind: a 3R arm with an oblique axis, a prismatic joint, a
/// continuous joint, a fixed tool, and a two-finger gripper whose second finger mimics the first.
inline const char* kBranchyUrdf = R"(<?xml version="1.0"?>
<robot name="branchy">
  <link name="base"/>
  <link name="l1"><inertial><origin xyz="0 0 0.1"/><mass value="1.0"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.005"/></inertial></link>
  <link name="l2"><inertial><origin xyz="0.15 0 0" rpy="0.3 0.2 0.1"/><mass value="0.8"/>
    <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="l3"><inertial><origin xyz="0.1 0.01 0"/><mass value="0.5"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.004"/></inertial></link>
  <link name="l4"><inertial><origin xyz="0 0 0.05"/><mass value="0.3"/>
    <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.0005" iyz="0" izz="0.0002"/></inertial></link>
  <link name="l5"><inertial><origin xyz="0 0 0.02"/><mass value="0.2"/>
    <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0001"/></inertial></link>
  <link name="tool"/>
  <link name="finger_a"><inertial><origin xyz="0 0.01 0.03"/><mass value="0.05"/>
    <inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial></link>
  <link name="finger_b"><inertial><origin xyz="0 -0.01 0.03"/><mass value="0.05"/>
    <inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.2"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="10" velocity="2"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0 0.05 0.1" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="10" velocity="2"/></joint>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/>
    <origin xyz="0.3 0 0" rpy="0.1 -0.2 0.3"/><axis xyz="0.3 -0.5 0.8"/>
    <limit lower="-2.5" upper="2.5" effort="10" velocity="2"/></joint>
  <joint name="slide" type="prismatic"><parent link="l3"/><child link="l4"/>
    <origin xyz="0.25 0 0"/><axis xyz="1 0 0"/><limit lower="0" upper="0.1" effort="50" velocity="0.2"/></joint>
  <joint name="spin" type="continuous"><parent link="l4"/><child link="l5"/>
    <origin xyz="0 0 0.08" rpy="0 1.5707963267948966 0"/><axis xyz="0 0 -1"/>
    <limit effort="5" velocity="4"/></joint>
  <joint name="tool_joint" type="fixed"><parent link="l5"/><child link="tool"/>
    <origin xyz="0.01 0.02 0.12" rpy="0.5 0.4 0.3"/></joint>
  <joint name="finger_a_joint" type="prismatic"><parent link="l5"/><child link="finger_a"/>
    <origin xyz="0 0 0.05"/><axis xyz="0 1 0"/><limit lower="0" upper="0.04" effort="5" velocity="0.1"/></joint>
  <joint name="finger_b_joint" type="prismatic"><parent link="l5"/><child link="finger_b"/>
    <origin xyz="0 0 0.05"/><axis xyz="0 -1 0"/><limit lower="0" upper="0.04" effort="5" velocity="0.1"/>
    <mimic joint="finger_a_joint" multiplier="1.0" offset="0.0"/></joint>
</robot>
)";

inline RobotModelPtr branchy() {
  return load_urdf_string(kBranchyUrdf, "branchy.urdf");
}

/// Line (1-based) of the unique occurrence of `needle` in `text`; a test failure when it is
/// absent or not unique.
inline int line_of(const std::string& text, const std::string& needle) {
  const auto pos = text.find(needle);
  if (pos == std::string::npos) {
    ADD_FAILURE() << "'" << needle << "' is not in the test input";
    return -1;
  }
  if (text.find(needle, pos + 1) != std::string::npos)
    ADD_FAILURE() << "'" << needle << "' is not unique in the test input";
  int line = 1;
  for (size_t i = 0; i < pos; ++i) line += text[i] == '\n' ? 1 : 0;
  return line;
}

/// The message of the exception of type E that `f` throws ("" and a failure if it throws nothing
/// or another type).
template <typename E, typename F>
std::string message_of(F&& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected another exception type, got: " << e.what();
    return {};
  }
  ADD_FAILURE() << "nothing was thrown";
  return {};
}

/// The message of the ParseError that `load` throws.
template <typename F>
std::string parse_error_of(F&& load) {
  return message_of<ParseError>(std::forward<F>(load));
}

/// A spherical-wrist 6R arm (OPW-like, with offsets a1, a2, a3, d4, d6) as a DH table.
inline const char* kOpwDh = R"(name: opw
angle_unit: deg
joints:
  - {a: 0.05, alpha: 90, d: 0.30, lower: -170, upper: 170, velocity: 90}
  - {a: 0.35, alpha: 0, d: 0, theta_offset: 90, lower: -110, upper: 110, velocity: 90}
  - {a: 0.04, alpha: 90, d: 0, lower: -120, upper: 150, velocity: 90}
  - {a: 0, alpha: -90, d: 0.38, lower: -180, upper: 180, velocity: 90}
  - {a: 0, alpha: 90, d: 0, lower: -120, upper: 120, velocity: 90}
  - {a: 0, alpha: 0, d: 0.08, lower: -360, upper: 360, velocity: 90}
tool: {xyz: [0.01, 0.0, 0.1]}
)";

}  // namespace armkit::test
