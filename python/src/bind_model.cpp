// Robots (loading, joints, limits), chains, forward kinematics and Jacobians, single and batched.

#include "armkit/core/paths.hpp"
#include "armkit/model/load.hpp"
#include "common.hpp"
#include "robot.hpp"

namespace armkit::python {
namespace {

LoadOptions load_options(bool require_meshes, const std::vector<std::filesystem::path>& packages) {
  LoadOptions o;
  o.require_meshes = require_meshes;
  o.package_path = packages;
  return o;
}

Array matrix_to_array(const MatX& M) {
  Array out({M.rows(), M.cols()});
  double* d = out.mutable_data();
  for (Eigen::Index i = 0; i < M.rows(); ++i)
    for (Eigen::Index j = 0; j < M.cols(); ++j) d[i * M.cols() + j] = M(i, j);
  return out;
}

JacobianFrame frame_from(const std::string& f) {
  if (f == "world") return JacobianFrame::kWorld;
  if (f == "tool") return JacobianFrame::kTool;
  throw InvalidArgument("jacobian: frame must be 'world' or 'tool', not '" + f + "'");
}

/// The rows of an (N, dof) array, checked.
const double* rows(const Array& q, int dof, py::ssize_t& n, const char* what) {
  if (q.ndim() != 2 || q.shape(1) != dof)
    throw InvalidArgument(std::string(what) + ": expected an (N, " + std::to_string(dof) +
                          ") array of configurations");
  n = q.shape(0);
  for (py::ssize_t i = 0; i < q.size(); ++i)
    if (!std::isfinite(q.data()[i])) throw InvalidArgument(std::string(what) + ": NaN or inf");
  return q.data();
}

void check_q(const Chain& c, const Eigen::Ref<const VecX>& q, const char* what) {
  if (q.size() != c.chain->dof())
    throw InvalidArgument(std::string(what) + ": q has " + std::to_string(q.size()) +
                          " values, the chain " + c.chain->base_link() + " -> " +
                          c.chain->tip_link() + " has " + std::to_string(c.chain->dof()));
}

}  // namespace

void bind_model(py::module_& m) {
  py::class_<Robot>(m, "Robot", "A validated, immutable robot model (links, joints, limits).")
      .def_property_readonly("name", [](const Robot& r) { return r.model->name(); })
      .def_property_readonly(
          "num_positions", [](const Robot& r) { return r.model->num_positions(); },
          "Entries of a configuration vector (independent movable joints).")
      .def_property_readonly("link_names",
                             [](const Robot& r) {
                               std::vector<std::string> out;
                               for (const auto& l : r.model->links()) out.push_back(l.name);
                               return out;
                             })
      .def_property_readonly("joint_names",
                             [](const Robot& r) {
                               std::vector<std::string> out;
                               for (const auto& j : r.model->joints()) out.push_back(j.name);
                               return out;
                             })
      .def_property_readonly(
          "position_names",
          [](const Robot& r) {
            std::vector<std::string> out;
            for (int j : r.model->position_joints()) out.push_back(r.model->joint(j).name);
            return out;
          },
          "Joint name of each configuration entry.")
      .def_property_readonly(
          "root_link", [](const Robot& r) { return r.model->link(r.model->root_link()).name; })
      .def_property_readonly("default_tip",
                             [](const Robot& r) { return default_tip_link(*r.model); })
      .def_property_readonly(
          "lower", [](const Robot& r) { return r.model->lower_limits(); },
          "Lower position limits (rad or m).")
      .def_property_readonly(
          "upper", [](const Robot& r) { return r.model->upper_limits(); },
          "Upper position limits (rad or m).")
      .def(
          "neutral", [](const Robot& r) { return r.model->neutral_configuration(); },
          "The configuration in the middle of the limits.")
      .def_property_readonly("total_mass", [](const Robot& r) { return r.model->total_mass(); })
      .def_property_readonly("source_file",
                             [](const Robot& r) { return r.model->provenance().source_file; })
      .def_property_readonly("warnings",
                             [](const Robot& r) { return r.model->provenance().warnings; })
      .def(
          "to_urdf", [](const Robot& r) { return to_urdf(*r.model); }, "The model as URDF text.")
      .def("to_joint_limits_yaml", [](const Robot& r) { return to_joint_limits_yaml(*r.model); })
      .def(
          "chain",
          [](const Robot& r, const std::string& base, const std::string& tip,
             const std::optional<Array>& tcp) {
            const std::string b = base.empty() ? r.model->link(r.model->root_link()).name : base;
            const std::string t = tip.empty() ? default_tip_link(*r.model) : tip;
            return Chain(KinematicChain::extract(r.model, b, t,
                                                 tcp ? pose_from_array(*tcp) : Pose::Identity()));
          },
          py::arg("base") = "", py::arg("tip") = "", py::arg("tcp") = py::none(),
          "The kinematic chain base -> tip (default: root link -> tool link), the tool frame "
          "`tcp` (a (4, 4) or (7,) pose) on the tip.")
      .def(py::pickle(
          // By its file when it was loaded from one (so that limits files and meshes are found
          // again), else as URDF text.
          [](const Robot& r) {
            return py::make_tuple(r.model->provenance().source_file, to_urdf(*r.model));
          },
          [](const py::tuple& t) {
            const auto file = t[0].cast<std::string>();
            const auto urdf = t[1].cast<std::string>();
            py::gil_scoped_release release;
            if (!file.empty() && std::filesystem::exists(file))
              return Robot{load_robot(file, load_options(false, {}))};
            return Robot{load_urdf_string(urdf, "<pickled robot>", {}, load_options(false, {}))};
          }))
      .def("__repr__", [](const Robot& r) {
        return "<armkit.Robot '" + r.model->name() + "' " +
               std::to_string(r.model->num_positions()) + " positions>";
      });

  m.def(
      "load_robot",
      [](const std::filesystem::path& file, bool require_meshes,
         const std::vector<std::filesystem::path>& package_path) {
        return Robot{load_robot(file, load_options(require_meshes, package_path))};
      },
      py::arg("file"), py::arg("require_meshes") = true,
      py::arg("package_path") = std::vector<std::filesystem::path>{},
      py::call_guard<py::gil_scoped_release>(),
      "Loads a URDF (.urdf, .xml), a DH table (.yaml) or a robot shipped with armkit by name "
      "('mega6').");
  m.def(
      "load_urdf_string",
      [](const std::string& xml, const std::string& source_name,
         const std::filesystem::path& base_dir, bool require_meshes) {
        return Robot{
            load_urdf_string(xml, source_name, base_dir, load_options(require_meshes, {}))};
      },
      py::arg("xml"), py::arg("source_name") = "<string>", py::arg("base_dir") = "",
      py::arg("require_meshes") = true, py::call_guard<py::gil_scoped_release>(),
      "Loads URDF text.");
  m.def(
      "load_dh_string",
      [](const std::string& yaml, const std::string& source_name) {
        return Robot{load_dh_yaml_string(yaml, source_name)};
      },
      py::arg("yaml"), py::arg("source_name") = "<string>",
      py::call_guard<py::gil_scoped_release>(), "Loads a DH table from YAML text.");
  m.def("data_dir", &data_dir, "The folder of armkit's shipped robots, meshes and scenarios.");
  m.def("shared_dir", &shared_dir, "The shared data folder ($ARMKIT_SHARED_DIR, else ../shared).");
  m.def(
      "pose",
      [](const Vec3& xyz, const Vec3& rpy) { return pose_to_array(pose_from_xyz_rpy(xyz, rpy)); },
      py::arg("xyz"), py::arg("rpy") = Vec3::Zero(),
      "A (4, 4) pose from a translation (m) and roll-pitch-yaw (rad, URDF convention).");
  m.def(
      "pose_to_xyz_quat",
      [](const Array& a) {
        const Pose X = pose_from_array(a);
        const Quat q(X.linear());
        Array out(7);
        double* d = out.mutable_data();
        d[0] = X.translation().x(), d[1] = X.translation().y(), d[2] = X.translation().z();
        d[3] = q.x(), d[4] = q.y(), d[5] = q.z(), d[6] = q.w();
        return out;
      },
      py::arg("pose"), "The (7,) [x, y, z, qx, qy, qz, qw] form of a (4, 4) pose.");

  py::class_<Chain>(m, "Chain",
                    "A serial chain base -> tip with its tool frame: forward kinematics and "
                    "Jacobians. Single calls use the chain's own workspace (under the GIL); "
                    "batched calls release the GIL.")
      .def(py::init([](const Robot& r, const std::string& base, const std::string& tip) {
             return Chain(KinematicChain::extract(r.model, base, tip));
           }),
           py::arg("robot"), py::arg("base"), py::arg("tip"))
      .def_property_readonly("dof", [](const Chain& c) { return c.chain->dof(); })
      .def_property_readonly("base", [](const Chain& c) { return c.chain->base_link(); })
      .def_property_readonly("tip", [](const Chain& c) { return c.chain->tip_link(); })
      .def_property_readonly("robot", [](const Chain& c) { return Robot{c.chain->model_ptr()}; })
      .def_property_readonly("joint_names",
                             [](const Chain& c) { return c.chain->variable_names(); })
      .def_property_readonly("lower", [](const Chain& c) { return c.chain->lower(); })
      .def_property_readonly("upper", [](const Chain& c) { return c.chain->upper(); })
      .def_property_readonly("max_velocity", [](const Chain& c) { return c.chain->max_velocity(); })
      .def_property_readonly("max_acceleration",
                             [](const Chain& c) { return c.chain->max_acceleration(); })
      .def_property_readonly("tcp",
                             [](const Chain& c) { return pose_to_array(c.chain->X_tip_tcp()); })
      .def("neutral", [](const Chain& c) { return c.chain->neutral(); })
      .def(
          "within_limits",
          [](const Chain& c, const Eigen::Ref<const VecX>& q, double tol) {
            return c.chain->within_limits(q, tol);
          },
          py::arg("q"), py::arg("tolerance") = 0.0)
      .def(
          "to_model",
          [](const Chain& c, const Eigen::Ref<const VecX>& q, std::optional<VecX> q_model) {
            return c.chain->to_model(q,
                                     q_model ? *q_model : c.chain->model().neutral_configuration());
          },
          py::arg("q"), py::arg("q_model") = py::none(),
          "A model configuration with the chain's variables set from q (the others from "
          "q_model, default the neutral configuration).")
      .def(
          "from_model",
          [](const Chain& c, const Eigen::Ref<const VecX>& q_model) {
            return c.chain->from_model(q_model);
          },
          py::arg("q_model"))
      .def(
          "fk",
          [](const Chain& c, const Eigen::Ref<const VecX>& q) {
            check_q(c, q, "fk");
            forward_kinematics(*c.chain, *c.ws, q);
            return pose_to_array(c.ws->X_WT);
          },
          py::arg("q"), "The tool pose X_WT, a (4, 4) array, for configuration q (dof,).")
      .def(
          "fk_batch",
          [](const Chain& c, const Array& q) {
            py::ssize_t n = 0;
            const double* d = rows(q, c.chain->dof(), n, "fk_batch");
            Array out({n, py::ssize_t{4}, py::ssize_t{4}});
            double* o = out.mutable_data();
            {
              py::gil_scoped_release release;
              ChainWorkspace ws(*c.chain);
              const int dof = c.chain->dof();
              for (py::ssize_t i = 0; i < n; ++i) {
                forward_kinematics(*c.chain, ws, Eigen::Map<const VecX>(d + i * dof, dof));
                write_pose(ws.X_WT, o + 16 * i);
              }
            }
            return out;
          },
          py::arg("q"), "Tool poses (N, 4, 4) of configurations (N, dof); releases the GIL.")
      .def(
          "jacobian",
          [](const Chain& c, const Eigen::Ref<const VecX>& q, const std::string& frame) {
            check_q(c, q, "jacobian");
            jacobian(*c.chain, *c.ws, q, frame_from(frame));
            return matrix_to_array(c.ws->J);
          },
          py::arg("q"), py::arg("frame") = "world",
          "The (6, dof) geometric Jacobian (linear rows 0-2, angular rows 3-5) in the 'world' "
          "(chain base) or 'tool' frame.")
      .def(
          "jacobian_batch",
          [](const Chain& c, const Array& q, const std::string& frame) {
            const JacobianFrame f = frame_from(frame);
            const int dof = c.chain->dof();
            py::ssize_t n = 0;
            const double* d = rows(q, dof, n, "jacobian_batch");
            Array out({n, py::ssize_t{6}, py::ssize_t{dof}});
            double* o = out.mutable_data();
            {
              py::gil_scoped_release release;
              ChainWorkspace ws(*c.chain);
              for (py::ssize_t i = 0; i < n; ++i) {
                jacobian(*c.chain, ws, Eigen::Map<const VecX>(d + i * dof, dof), f);
                double* oi = o + i * 6 * dof;
                for (int r = 0; r < 6; ++r)
                  for (int k = 0; k < dof; ++k) oi[r * dof + k] = ws.J(r, k);
              }
            }
            return out;
          },
          py::arg("q"), py::arg("frame") = "world",
          "Jacobians (N, 6, dof) of configurations (N, dof); releases the GIL.")
      .def(py::pickle(
          [](const Chain& c) {
            return py::make_tuple(Robot{c.chain->model_ptr()}, c.chain->base_link(),
                                  c.chain->tip_link(), pose_to_array(c.chain->X_tip_tcp()));
          },
          [](const py::tuple& t) {
            return Chain(KinematicChain::extract(t[0].cast<Robot>().model, t[1].cast<std::string>(),
                                                 t[2].cast<std::string>(),
                                                 pose_from_array(t[3].cast<Array>())));
          }))
      .def("__repr__", [](const Chain& c) {
        return "<armkit.Chain " + c.chain->base_link() + " -> " + c.chain->tip_link() + ", " +
               std::to_string(c.chain->dof()) + " dof>";
      });
}

}  // namespace armkit::python
