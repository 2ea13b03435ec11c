# The Python module `armkit` (pybind11): the extension armkit._armkit and the pure-Python package
# around it (the Dask scale-out of the benchmarks), laid out in the build tree as
# <build>/python/armkit/ so that PYTHONPATH=<build>/python imports it, and installed by
# `cmake --install` into ARMKIT_PYTHON_INSTALL_DIR.
#
# The interpreter is the system's (Debian's /usr/bin/python3, which has numpy, pytest and
# dask.distributed) unless Python_EXECUTABLE names another.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python 3.9 QUIET COMPONENTS Interpreter Development.Module)
if(Python_FOUND)
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 2.6 CONFIG QUIET)
endif()
set(ARMKIT_PYTHON_MISSING "")
if(NOT Python_FOUND)
  set(ARMKIT_PYTHON_MISSING "no Python interpreter with headers (python3-dev)")
elseif(NOT pybind11_FOUND)
  set(ARMKIT_PYTHON_MISSING "pybind11 not found (pybind11-dev)")
endif()
if(ARMKIT_PYTHON_MISSING)
  message(STATUS "armkit: ${ARMKIT_PYTHON_MISSING}: no Python module")
  if(ARMKIT_BUILD_TESTS)
    add_subdirectory(${PROJECT_SOURCE_DIR}/tests/python ${PROJECT_BINARY_DIR}/tests/python)
  endif()
  return()
endif()
execute_process(COMMAND ${Python_EXECUTABLE} -c "import numpy" RESULT_VARIABLE numpy_missing
                OUTPUT_QUIET ERROR_QUIET)
if(numpy_missing)
  message(STATUS "armkit: ${Python_EXECUTABLE} has no numpy (python3-numpy): the Python module "
                 "builds, but imports only where numpy is installed")
endif()
message(STATUS "armkit: Python module for ${Python_EXECUTABLE} (${Python_VERSION}), pybind11 "
               "${pybind11_VERSION}")

set(pkg_dir ${CMAKE_CURRENT_BINARY_DIR}/armkit)
pybind11_add_module(armkit_python MODULE NO_EXTRAS
  src/module.cpp src/bind_model.cpp src/bind_ik.cpp src/bind_planning.cpp src/bind_task.cpp
  src/bind_bench.cpp)
target_link_libraries(armkit_python PRIVATE armkit::armkit armkit_bench)
target_include_directories(armkit_python PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_definitions(armkit_python PRIVATE ARMKIT_VERSION_STRING="${PROJECT_VERSION}")
if(TARGET armkit_hil)
  target_compile_definitions(armkit_python PRIVATE ARMKIT_PYTHON_HIL=1)
endif()
set_target_properties(armkit_python PROPERTIES OUTPUT_NAME _armkit LIBRARY_OUTPUT_DIRECTORY ${pkg_dir}
                      CXX_VISIBILITY_PRESET hidden)
armkit_warnings(armkit_python)
# GCC 12 reports a false -Wmaybe-uninitialized inside pybind11's Eigen caster for fixed-size
# vectors (Vec3, Vec6) at -O3.
target_compile_options(armkit_python PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)

# The pure-Python files, copied beside the extension whenever they change.
set(py_files __init__.py bench.py _dask.py __init__.pyi _armkit.pyi bench.pyi py.typed)
set(py_outputs)
foreach(f IN LISTS py_files)
  add_custom_command(OUTPUT ${pkg_dir}/${f}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/armkit/${f} ${pkg_dir}/${f}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/armkit/${f})
  list(APPEND py_outputs ${pkg_dir}/${f})
endforeach()
add_custom_target(armkit_python_files ALL DEPENDS ${py_outputs})
add_dependencies(armkit_python armkit_python_files)

# Installed as <prefix>/lib/pythonX.Y/dist-packages/armkit (Debian's layout for /usr/local); the
# extension finds armkit's libraries through its RPATH.
set(ARMKIT_PYTHON_INSTALL_DIR "lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages"
    CACHE STRING "Where `cmake --install` puts the armkit Python package (relative to the prefix)")
file(RELATIVE_PATH rpath_rel "/p/${ARMKIT_PYTHON_INSTALL_DIR}/armkit" "/p/${CMAKE_INSTALL_LIBDIR}")
set_target_properties(armkit_python PROPERTIES INSTALL_RPATH "$ORIGIN/${rpath_rel}")
install(TARGETS armkit_python LIBRARY DESTINATION ${ARMKIT_PYTHON_INSTALL_DIR}/armkit)
foreach(f IN LISTS py_files)
  install(FILES armkit/${f} DESTINATION ${ARMKIT_PYTHON_INSTALL_DIR}/armkit)
endforeach()

if(ARMKIT_BUILD_TESTS)
  add_subdirectory(${PROJECT_SOURCE_DIR}/tests/python ${PROJECT_BINARY_DIR}/tests/python)
endif()
# The Python quick example, run by ctest beside the C++ ones (label `example`).
add_test(NAME example.06_python COMMAND ${Python_EXECUTABLE} ${PROJECT_SOURCE_DIR}/examples/06_python.py
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(example.06_python PROPERTIES LABELS "example;python"
  ENVIRONMENT "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR}" SKIP_REGULAR_EXPRESSION "skipped:")
