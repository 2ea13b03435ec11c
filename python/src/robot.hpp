#pragma once
// The Python-side robot: a shared, immutable model.

#include "armkit/model/robot_model.hpp"

namespace armkit::python {

struct Robot {
  RobotModelPtr model;
};

}  // namespace armkit::python
