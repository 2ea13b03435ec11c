#pragma once
/// @file
/// Loads an IK solver plugin (the C ABI of `armkit/ik/plugin.h`) as an `IkSolverEntry` for
/// `IkBenchSettings::extra_solvers`: the benchmark measures it under the same protocol as armkit's
/// solvers, its answers checked by the same independent FK.

#include <string>

#include "armkit/bench/ik_bench.hpp"

namespace armkit::bench {

/// Opens the shared library `library` and checks its entry and ABI version now; the solver is
/// made per chain by the entry's factory, from the chain model's source file, base and tip links.
/// `name` overrides the table name (empty: the plugin's own name); `options` goes to `create`.
/// The library stays loaded while the entry or a solver made from it lives.
/// @throws FileError (with the library path) for a file that does not exist or does not load;
/// InvalidArgument (with the library path) for a missing `armkit_ik_plugin_v1` symbol, a wrong
/// ABI version or an incomplete table. The factory throws InvalidArgument when `create` fails or
/// the plugin's joint count differs from the chain's.
IkSolverEntry load_ik_plugin(const std::string& library, const std::string& name = {},
                             const std::string& options = {});

/// `LIB.so[:NAME]` as on the command line: the library and, after the last ':', a table name.
IkSolverEntry load_ik_plugin_spec(const std::string& spec);

}  // namespace armkit::bench
