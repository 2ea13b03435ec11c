# armkit::view: a plan (and its execution) as one self-contained HTML page. The collision layer's
# mesh reader (mesh_data.hpp, which needs FCL's headers) reads the meshes; the page's script comes
# from web/ (see web/CMakeLists.txt).
armkit_layer(view
  SOURCES view.cpp view_data.cpp mesh_pack.cpp execution_data.cpp
  PUBLIC armkit::plan
  PRIVATE armkit::task armkit::collision armkit::kinematics fcl armkit_io)
target_compile_definitions(armkit_view PRIVATE ARMKIT_VIEW_SCRIPT_BUILT="${ARMKIT_VIEW_SCRIPT}"
  ARMKIT_VIEW_MISSING="${ARMKIT_VIEW_MISSING}")
if(TARGET armkit_web)
  add_dependencies(armkit_view armkit_web)
endif()
