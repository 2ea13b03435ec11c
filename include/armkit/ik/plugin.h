#ifndef ARMKIT_IK_PLUGIN_H
#define ARMKIT_IK_PLUGIN_H
/// @file
/// The C ABI of an IK solver plugin: a shared library that `armkit ik-bench --plugin LIB.so`
/// loads to measure a solver of the user's (TRAC-IK, an IKFast file, their own) beside armkit's,
/// on the same queries and with the same independent FK check. Plain C (C99 and C++), no armkit
/// or third-party types, so that a plugin builds without armkit and keeps working across armkit
/// versions with the same `ARMKIT_IK_PLUGIN_ABI_VERSION`.
///
/// A plugin exports one function, `armkit_ik_plugin_v1` (`extern "C"`), returning a pointer to a
/// static `armkit_ik_plugin` table.
///
/// Units and frames: lengths in m, angles in rad (prismatic joints in m). A target is the pose of
/// the tip link's frame in the base link's frame (not a tool point beyond the tip): position xyz,
/// then the rotation matrix R (tip axes in base coordinates) in row-major order,
/// R[3*i + j] = R_ij. Joint arrays hold the chain's joints from base to tip, in URDF order.
///
/// Ownership: the table and its `name` belong to the plugin and stay valid until the library is
/// unloaded. A handle from `create` is owned by the caller and released with `destroy`; all
/// arrays are owned by the caller and only read or written during the call.
///
/// Threads: `create` and `destroy` may be called from any thread; calls on one handle must not
/// overlap (the caller makes one handle per thread); distinct handles may be used concurrently.

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/// The version of this ABI; a loader refuses a table with another `abi_version`.
#define ARMKIT_IK_PLUGIN_ABI_VERSION 1

/// Status codes of `solve`.
#define ARMKIT_IK_SOLVED 0       ///< `q_out` holds an answer
#define ARMKIT_IK_NO_SOLUTION 1  ///< none found within the budget
#define ARMKIT_IK_UNREACHABLE 2  ///< shown to have no solution
#define ARMKIT_IK_ERROR (-1)     ///< bad input or an internal failure

/// A solver instance, opaque to the caller.
typedef struct armkit_ik_handle armkit_ik_handle;

/// The table a plugin exports.
typedef struct armkit_ik_plugin {
  int abi_version;   ///< ARMKIT_IK_PLUGIN_ABI_VERSION the plugin was built with
  const char* name;  ///< the solver's name (the benchmark's default row name)

  /// Makes a solver for the chain from `base_link` to `tip_link` of the URDF file `urdf_path`,
  /// configured by `options` (the plugin's own syntax; "" for its defaults). On failure returns
  /// NULL and writes a NUL-terminated message of at most `error_size` bytes into `error`.
  armkit_ik_handle* (*create)(const char* urdf_path, const char* base_link, const char* tip_link,
                              const char* options, char* error, size_t error_size);

  /// The number of joints of the handle's chain (the length of seeds and answers).
  int (*num_joints)(const armkit_ik_handle* handle);

  /// Solves for the tip pose (`position[3]` in m, `rotation[9]` row-major) from `seed`
  /// (num_joints values) within `budget_s` seconds of wall-clock time. On ARMKIT_IK_SOLVED
  /// writes num_joints values into `q_out`; returns one of the ARMKIT_IK_* codes.
  int (*solve)(armkit_ik_handle* handle, const double* position, const double* rotation,
               const double* seed, double budget_s, double* q_out);

  /// Releases a handle from `create` (NULL is allowed).
  void (*destroy)(armkit_ik_handle* handle);
} armkit_ik_plugin;

/// Exports a plugin's entry from its shared library.
#if defined(_WIN32)
#define ARMKIT_IK_PLUGIN_EXPORT __declspec(dllexport)
#else
#define ARMKIT_IK_PLUGIN_EXPORT __attribute__((visibility("default")))
#endif

/// The entry a plugin defines: its table, the same pointer on every call.
ARMKIT_IK_PLUGIN_EXPORT const armkit_ik_plugin* armkit_ik_plugin_v1(void);

/// The type of the entry, for a loader.
typedef const armkit_ik_plugin* (*armkit_ik_plugin_entry)(void);

/// The symbol a loader looks up.
#define ARMKIT_IK_PLUGIN_ENTRY "armkit_ik_plugin_v1"

#ifdef __cplusplus
}  // extern "C"
#endif

#endif  // ARMKIT_IK_PLUGIN_H
