# A C project that adds lawer with ffi/CMakeLists.txt (.ci/run builds and runs it on the host).
cmake_minimum_required(VERSION 3.16)
project(lawer_cmake_example C)
add_subdirectory(../../ffi lawer)
add_executable(lawer_cmake_example main.c)
target_link_libraries(lawer_cmake_example PRIVATE lawer::lawer)
