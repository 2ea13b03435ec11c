armkit_layer(core
  SOURCES error.cpp paths.cpp text.cpp types.cpp version.cpp
  PUBLIC Eigen3::Eigen)
target_compile_definitions(armkit_core PRIVATE
  ARMKIT_VERSION_STRING="${PROJECT_VERSION}"
  ARMKIT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  ARMKIT_INSTALL_DATADIR="${CMAKE_INSTALL_FULL_DATADIR}/armkit")
