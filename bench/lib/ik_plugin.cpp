// IK solver plugins (armkit/ik/plugin.h) loaded with dlopen and wrapped as IkSolver.

#include "armkit/bench/ik_plugin.hpp"

#include <dlfcn.h>

#include <array>
#include <cstring>
#include <filesystem>
#include <memory>
#include <utility>

#include "armkit/core/error.hpp"
#include "armkit/ik/plugin.h"

namespace armkit::bench {
namespace {

// The open library; dlclose when the last entry or solver using it is gone.
struct Library {
  std::string path;
  void* handle = nullptr;
  const armkit_ik_plugin* table = nullptr;
  ~Library() {
    if (handle) dlclose(handle);
  }
};

class PluginSolver : public IkSolver {
 public:
  PluginSolver(KinematicChainPtr chain, std::shared_ptr<const Library> lib, std::string name,
               armkit_ik_handle* handle)
      : IkSolver(std::move(chain)), lib_(std::move(lib)), name_(std::move(name)), h_(handle) {}
  ~PluginSolver() override { lib_->table->destroy(h_); }
  PluginSolver(const PluginSolver&) = delete;
  PluginSolver& operator=(const PluginSolver&) = delete;
  [[nodiscard]] std::string name() const override { return name_; }

 protected:
  IkResult do_solve(const Pose& X_WT, const VecX& seed, const IkSettings& settings) override {
    // The plugin answers for the tip link; the chain's target is its TCP.
    const Pose X_tip = X_WT * chain_->X_tip_tcp().inverse();
    std::array<double, 3> p{};
    std::array<double, 9> R{};
    for (int i = 0; i < 3; ++i) {
      p[static_cast<size_t>(i)] = X_tip.translation()[i];
      for (int j = 0; j < 3; ++j) R[static_cast<size_t>(3 * i + j)] = X_tip.linear()(i, j);
    }
    IkResult r;
    r.attempts = 1;
    VecX q(seed.size());
    const int status =
        lib_->table->solve(h_, p.data(), R.data(), seed.data(), settings.budget_s, q.data());
    if (status == ARMKIT_IK_ERROR)
      throw InvalidArgument(lib_->path + ": the plugin's solve reported an error");
    if (status == ARMKIT_IK_SOLVED) {
      r.status = IkStatus::kSolved;
      r.q = q;
    } else if (status == ARMKIT_IK_UNREACHABLE) {
      r.status = IkStatus::kUnreachable;
    }
    return r;
  }

 private:
  std::shared_ptr<const Library> lib_;
  std::string name_;
  armkit_ik_handle* h_;
};

std::shared_ptr<const Library> open_library(const std::string& path) {
  if (!std::filesystem::is_regular_file(path))
    throw FileError(path + ": no such IK plugin library");
  auto lib = std::make_shared<Library>();
  lib->path = path;
  // A path without a '/' would make dlopen search the library path instead.
  const std::string where = path.find('/') == std::string::npos ? "./" + path : path;
  lib->handle = dlopen(where.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!lib->handle) throw FileError(path + ": cannot load IK plugin: " + dlerror());
  void* sym = dlsym(lib->handle, ARMKIT_IK_PLUGIN_ENTRY);
  if (!sym)
    throw InvalidArgument(path + ": not an IK plugin (no symbol " ARMKIT_IK_PLUGIN_ENTRY ")");
  armkit_ik_plugin_entry entry = nullptr;
  static_assert(sizeof(entry) == sizeof(sym));
  std::memcpy(&entry, &sym, sizeof(sym));
  lib->table = entry();
  if (!lib->table) throw InvalidArgument(path + ": " ARMKIT_IK_PLUGIN_ENTRY " returned no table");
  if (lib->table->abi_version != ARMKIT_IK_PLUGIN_ABI_VERSION)
    throw InvalidArgument(path + ": IK plugin ABI version " +
                          std::to_string(lib->table->abi_version) + ", this armkit reads " +
                          std::to_string(ARMKIT_IK_PLUGIN_ABI_VERSION));
  const armkit_ik_plugin& t = *lib->table;
  if (!t.name || !t.create || !t.num_joints || !t.solve || !t.destroy)
    throw InvalidArgument(path + ": IK plugin table has a null entry");
  return lib;
}

}  // namespace

IkSolverEntry load_ik_plugin(const std::string& library, const std::string& name,
                             const std::string& options) {
  std::shared_ptr<const Library> lib = open_library(library);
  IkSolverEntry e;
  e.name = name.empty() ? std::string(lib->table->name) : name;
  e.make = [lib, options, row = e.name](KinematicChainPtr chain) -> std::unique_ptr<IkSolver> {
    const std::string& urdf = chain->model().provenance().source_file;
    if (urdf.empty())
      throw InvalidArgument(lib->path + ": an IK plugin needs a chain loaded from a file");
    std::array<char, 512> err{};
    armkit_ik_handle* h =
        lib->table->create(urdf.c_str(), chain->base_link().c_str(), chain->tip_link().c_str(),
                           options.c_str(), err.data(), err.size());
    err.back() = '\0';
    if (!h)
      throw InvalidArgument(lib->path + ": the IK plugin's create failed for " + urdf + ": " +
                            err.data());
    auto solver = std::make_unique<PluginSolver>(chain, lib, row, h);
    const int n = lib->table->num_joints(h);
    if (n != chain->dof())
      throw InvalidArgument(lib->path + ": the IK plugin has " + std::to_string(n) +
                            " joints, the chain " + chain->base_link() + " -> " +
                            chain->tip_link() + " has " + std::to_string(chain->dof()));
    return solver;
  };
  return e;
}

IkSolverEntry load_ik_plugin_spec(const std::string& spec) {
  const size_t colon = spec.rfind(':');
  if (colon == std::string::npos || spec.find('/', colon) != std::string::npos)
    return load_ik_plugin(spec);
  return load_ik_plugin(spec.substr(0, colon), spec.substr(colon + 1));
}

}  // namespace armkit::bench
