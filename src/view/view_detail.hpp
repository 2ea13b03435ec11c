#pragma once
// Private to armkit::view: packing meshes and numbers for the page, and the execution's data.

#include <array>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "armkit/core/types.hpp"
#include "armkit/view/view.hpp"

namespace armkit::view_detail {

/// Base64 (RFC 4648, with padding) of `size` bytes.
std::string base64(const void* data, std::size_t size);

/// Little-endian float32 values, base64-encoded.
std::string pack_f32(const std::vector<float>& values);

/// An indexed triangle mesh in float precision.
struct Mesh {
  std::vector<Vec3> vertices;
  std::vector<std::array<int, 3>> triangles;
};

/// Vertex clustering on a grid: vertices in one cell merge into their mean, triangles that lose a
/// corner go. The cell shrinks from the mesh's extent until at most `max_triangles` remain, with
/// the finest grid that still fits. A mesh within the budget comes back as it is.
Mesh decimate(const Mesh& mesh, int max_triangles);

/// The mesh for the page: positions quantised to 16 bits over its bounds (`min`, `step` per axis,
/// base64 of int16 x, y, z), indices base64 of uint16 (or uint32 beyond 65535 vertices).
nlohmann::json pack_mesh(const Mesh& mesh);

/// The execution for the page: report summary, place errors, and the log's reference, measured
/// and error curves (thinned to at most `max_rows` rows).
/// @throws ParseError naming the file and line (or field) for a report or log of another form.
nlohmann::json execution_json(const ViewExecution& execution,
                              const std::vector<std::string>& joints, std::size_t max_rows = 4000);

}  // namespace armkit::view_detail
