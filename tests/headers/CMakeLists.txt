# Every public header compiles on its own (docs/STYLE.md, rule 3): one generated translation unit
# per header under include/armkit, holding nothing but that header's #include (twice: #pragma once
# must hold), built as an object library with the project's warnings. A header that leans on an
# include it does not write fails the build, and the ctest entry below fails with it.
#
# The list of headers is globbed, unlike any source list of the library: this test exists to
# catch the header that nobody remembered, and a written-out list would miss exactly that one.
# CONFIGURE_DEPENDS re-runs the glob when a header is added or removed.
file(GLOB_RECURSE armkit_public_headers CONFIGURE_DEPENDS
     RELATIVE "${PROJECT_SOURCE_DIR}/include" "${PROJECT_SOURCE_DIR}/include/armkit/*.hpp")
set(armkit_header_units "")
foreach(header IN LISTS armkit_public_headers)
  string(MAKE_C_IDENTIFIER "${header}" unit)
  set(unit "${CMAKE_CURRENT_BINARY_DIR}/${unit}.cpp")
  file(CONFIGURE OUTPUT "${unit}" @ONLY
       CONTENT "#include \"${header}\"\n#include \"${header}\"  // and twice: #pragma once\n")
  list(APPEND armkit_header_units "${unit}")
endforeach()
add_library(armkit_header_tests OBJECT ${armkit_header_units})
# armkit::core gives the include directory, C++20 and Eigen, and nothing else: a public header
# that needs a third-party include beyond Eigen fails here too.
target_link_libraries(armkit_header_tests PRIVATE armkit::core)
armkit_warnings(armkit_header_tests)
add_test(NAME headers.compile_alone
         COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target armkit_header_tests)
set_tests_properties(headers.compile_alone PROPERTIES LABELS unit)
