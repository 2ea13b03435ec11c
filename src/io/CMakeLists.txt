# armkit_io: the one wrapper of yaml-cpp and nlohmann-json, and armkit's file reading and safe
# writing. Header-only and internal: not installed, not exported. A layer links it PRIVATE and
# includes "yaml.hpp", "json.hpp" or "file.hpp"; the third-party types stay out of public headers.
# The functions are inline, so each layer's library carries its own copy and none exports them.
add_library(armkit_io INTERFACE)
target_include_directories(armkit_io INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(armkit_io INTERFACE armkit::core yaml-cpp nlohmann_json::nlohmann_json)
