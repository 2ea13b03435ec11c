#pragma once
// The Python-side IK solver: an armkit solver by name, its lock, and a solver that calls a Python
// function (for armkit.bench.ik(solver=callable)).

#include <pybind11/pybind11.h>

#include <memory>
#include <mutex>
#include <string>

#include "armkit/ik/ik.hpp"

namespace armkit::python {

/// An armkit solver by name; calls on it hold `mutex` (its scratch space is not shared).
struct PyIkSolver {
  PyIkSolver(KinematicChainPtr c, std::string n)
      : chain(std::move(c)), name(std::move(n)), solver(make_ik_solver(name, chain)) {}
  KinematicChainPtr chain;
  std::string name;
  std::unique_ptr<IkSolver> solver;
  std::mutex mutex;
};

/// A Python object whose last reference may be dropped without the GIL (it takes it).
std::shared_ptr<pybind11::object> share_python_object(pybind11::object o);

/// An IkSolver calling `fn(target (4, 4) array, seed (dof,) array)`, which returns the answer
/// (dof,) or None; the GIL is taken for each call. The answer is checked by IkSolver::solve.
std::unique_ptr<IkSolver> make_python_ik_solver(KinematicChainPtr chain, std::string name,
                                                std::shared_ptr<pybind11::object> fn);

}  // namespace armkit::python
