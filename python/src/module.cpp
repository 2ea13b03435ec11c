// The extension module armkit._armkit: exceptions, version, and every binding unit.

#include <cmath>

#include "armkit/core/version.hpp"
#include "common.hpp"

namespace armkit::python {

Pose pose_from_row(const double* r, bool seven) {
  Pose X = Pose::Identity();
  if (seven) {
    const Quat q(r[6], r[3], r[4], r[5]);  // x y z, then qx qy qz qw
    const double n = q.norm();
    if (!(n > 1e-12) || !std::isfinite(n))
      throw InvalidArgument("pose: the quaternion [qx, qy, qz, qw] is zero or not finite");
    X.linear() = q.normalized().toRotationMatrix();
    X.translation() = Vec3(r[0], r[1], r[2]);
  } else {
    Eigen::Matrix4d M;
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) M(i, j) = r[4 * i + j];
    X.matrix() = M;
  }
  if (!X.matrix().allFinite()) throw InvalidArgument("pose: not finite (NaN or inf)");
  return X;
}

Pose pose_from_array(const Array& a) {
  if (a.ndim() == 2 && a.shape(0) == 4 && a.shape(1) == 4) return pose_from_row(a.data(), false);
  if (a.ndim() == 1 && a.shape(0) == 7) return pose_from_row(a.data(), true);
  throw InvalidArgument(
      "pose: expected a (4, 4) matrix or a (7,) [x, y, z, qx, qy, qz, qw] vector");
}

std::vector<Pose> poses_from_array(const Array& a) {
  std::vector<Pose> out;
  if ((a.ndim() == 2 && a.shape(0) == 4 && a.shape(1) == 4) || a.ndim() == 1) {
    out.push_back(pose_from_array(a));
    return out;
  }
  const bool seven = a.ndim() == 2 && a.shape(1) == 7;
  if (!seven && !(a.ndim() == 3 && a.shape(1) == 4 && a.shape(2) == 4))
    throw InvalidArgument("poses: expected an (N, 4, 4) or an (N, 7) array");
  const auto n = static_cast<size_t>(a.shape(0));
  out.reserve(n);
  const size_t stride = seven ? 7 : 16;
  for (size_t i = 0; i < n; ++i) out.push_back(pose_from_row(a.data() + i * stride, seven));
  return out;
}

void write_pose(const Pose& X, double* out) {
  const auto& M = X.matrix();
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) out[4 * i + j] = M(i, j);
}

Array pose_to_array(const Pose& X) {
  Array out({4, 4});
  write_pose(X, out.mutable_data());
  return out;
}

std::vector<VecX> configurations(const Array& a, const char* what) {
  if (a.ndim() == 1) return {Eigen::Map<const VecX>(a.data(), a.shape(0))};
  if (a.ndim() != 2)
    throw InvalidArgument(std::string(what) + ": expected an (N, n) array of configurations");
  std::vector<VecX> out;
  const auto n = a.shape(1);
  for (py::ssize_t i = 0; i < a.shape(0); ++i)
    out.emplace_back(Eigen::Map<const VecX>(a.data() + i * n, n));
  return out;
}

Array configurations_to_array(const std::vector<VecX>& qs, int n) {
  Array out({static_cast<py::ssize_t>(qs.size()), static_cast<py::ssize_t>(n)});
  double* d = out.mutable_data();
  for (size_t i = 0; i < qs.size(); ++i) {
    if (qs[i].size() != n) throw InvalidArgument("configurations of different sizes");
    for (int j = 0; j < n; ++j) d[i * static_cast<size_t>(n) + static_cast<size_t>(j)] = qs[i][j];
  }
  return out;
}

}  // namespace armkit::python

PYBIND11_MODULE(_armkit, m) {
  namespace py = pybind11;
  using namespace armkit::python;
  m.doc() =
      "armkit: kinematics, inverse kinematics, collision checking, motion planning, "
      "trajectories, pick-and-place tasks, simulated execution and the benchmarks.";
  m.attr("__version__") = std::string(armkit::version());
  static py::exception<armkit::Error> error(m, "Error", PyExc_RuntimeError);
  static py::exception<armkit::InvalidArgument> invalid(m, "InvalidArgument", PyExc_ValueError);
  static py::exception<armkit::FileError> file_error(m, "FileError", PyExc_OSError);
  static py::exception<armkit::ParseError> parse_error(m, "ParseError", PyExc_ValueError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const armkit::ParseError& e) {
      parse_error(e.what());
    } catch (const armkit::InvalidArgument& e) {
      invalid(e.what());
    } catch (const armkit::FileError& e) {
      file_error(e.what());
    } catch (const armkit::Error& e) {
      error(e.what());
    }
  });
  bind_model(m);
  bind_ik(m);
  bind_planning(m);
  bind_trajectory(m);
  bind_task(m);
  auto bench =
      m.def_submodule("_bench", "The benchmarks as functions returning their JSON as dicts.");
  bind_bench(bench);
}
