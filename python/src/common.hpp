#pragma once
// Shared pieces of the Python bindings: numpy ↔ armkit conversions and the functions each
// translation unit adds to the module.

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <memory>
#include <string>
#include <vector>

#include "armkit/core/error.hpp"
#include "armkit/core/types.hpp"
#include "armkit/kinematics/chain.hpp"
#include "armkit/kinematics/forward_kinematics.hpp"

namespace armkit::python {

namespace py = pybind11;

/// A float64 array, C-ordered: numpy gives a view when it already is one, else a converted copy.
using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

/// A pose from a (4, 4) homogeneous matrix or a (7,) [x, y, z, qx, qy, qz, qw] vector.
/// @throws InvalidArgument for any other shape, a non-finite entry or a zero quaternion.
Pose pose_from_array(const Array& a);
/// A pose from row `i` of an (N, 4, 4) or (N, 7) array (the caller checked the shape).
Pose pose_from_row(const double* row, bool seven);
/// A (4, 4) array of a pose.
Array pose_to_array(const Pose& X);
/// Writes a pose's 16 entries, row-major, at `out`.
void write_pose(const Pose& X, double* out);
/// The poses of an (N, 4, 4) or (N, 7) array (a single pose counts as N = 1).
std::vector<Pose> poses_from_array(const Array& a);

/// A list of configurations from an (N, n) array, or a list of vectors.
std::vector<VecX> configurations(const Array& a, const char* what);
/// An (N, n) array of configurations (N may be 0: shape (0, n)).
Array configurations_to_array(const std::vector<VecX>& qs, int n);

/// A robot chain with the workspace of calls made under the GIL (one Python thread at a time).
struct Chain {
  KinematicChainPtr chain;
  std::shared_ptr<ChainWorkspace> ws;
  explicit Chain(KinematicChainPtr c)
      : chain(std::move(c)), ws(std::make_shared<ChainWorkspace>(*chain)) {}
};

void bind_model(py::module_& m);
void bind_ik(py::module_& m);
void bind_planning(py::module_& m);
void bind_trajectory(py::module_& m);
void bind_task(py::module_& m);
void bind_bench(py::module_& m);

}  // namespace armkit::python
