# A consumer project: find_package(armkit), the kinematics layer alone (consumer), and every layer
# through armkit::armkit (pick_place_sim: example 04 of the source tree, built unchanged).
cmake_minimum_required(VERSION 3.25)
project(armkit_consumer LANGUAGES CXX)
find_package(armkit 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE armkit::kinematics)
add_executable(pick_place_sim ${CMAKE_CURRENT_SOURCE_DIR}/../../examples/04_pick_place_sim.cpp)
target_link_libraries(pick_place_sim PRIVATE armkit::armkit)
