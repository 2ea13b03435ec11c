# Sanitizer and fuzzing builds (docs/reliability.md), each in its own build folder:
#   -DARMKIT_SANITIZER=asan-ubsan   every target with -fsanitize=address,undefined (the whole suite)
#   -DARMKIT_SANITIZER=tsan         every target with -fsanitize=thread (the threads test)
#   -DARMKIT_FUZZ=ON                the libFuzzer targets in fuzz/ (clang only), with coverage
#                                   instrumentation on the readers they drive (fuzz/CMakeLists.txt);
#                                   combines with asan-ubsan
# Third-party libraries (FCL, OMPL, assimp, yaml-cpp, MuJoCo, simavr) are not instrumented: their
# reports are suppressed by the files in cmake/sanitizers/, each entry saying why.
set(ARMKIT_SANITIZER "" CACHE STRING "Sanitizer build: empty, asan-ubsan or tsan")
set_property(CACHE ARMKIT_SANITIZER PROPERTY STRINGS "" asan-ubsan tsan)
option(ARMKIT_FUZZ "Build the libFuzzer targets in fuzz/ (needs clang)" OFF)

if(ARMKIT_SANITIZER STREQUAL "asan-ubsan")
  # Stop at the first report (a test fails) and keep frame pointers for readable stacks.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
elseif(ARMKIT_SANITIZER STREQUAL "tsan")
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
elseif(NOT ARMKIT_SANITIZER STREQUAL "")
  message(FATAL_ERROR "ARMKIT_SANITIZER: '${ARMKIT_SANITIZER}' is not asan-ubsan or tsan")
endif()

if(ARMKIT_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "ARMKIT_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
endif()

# The suppression files, for the test environment (ctest) and for scripts/dev.sh.
set(ARMKIT_SANITIZER_DIR "${PROJECT_SOURCE_DIR}/cmake/sanitizers")
