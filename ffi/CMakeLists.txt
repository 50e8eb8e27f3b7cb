# lawer-ffi for a CMake project: builds the staticlib with cargo and gives the target
# `lawer::lawer` (the library and include/lawer.h).
#
#   set(LAWER_CARGO_TARGET thumbv7em-none-eabihf)   # default: the host
#   set(LAWER_FEATURES "s2a1,f32")                  # default: every feature
#   add_subdirectory(path/to/lawer/ffi lawer)
#   target_link_libraries(my_firmware PRIVATE lawer::lawer)
#
# Options (cache variables): LAWER_CARGO_TARGET (a Rust target triple, empty for the host),
# LAWER_FEATURES (comma-separated cargo features; empty: the default, every shape, f32, fixed
# point and the verifier), LAWER_CARGO_PROFILE (release or dev), LAWER_CARGO (the cargo
# command), LAWER_CARGO_TARGET_DIR (default: the workspace's target/). The library is rebuilt when any Rust source of the workspace changes (cargo
# decides what to rebuild).
cmake_minimum_required(VERSION 3.16)
project(lawer_ffi C)

set(LAWER_CARGO_TARGET "" CACHE STRING "Rust target triple of the staticlib (empty: the host)")
set(LAWER_FEATURES "" CACHE STRING "cargo features of lawer-ffi (empty: the default, all)")
set(LAWER_CARGO_PROFILE "release" CACHE STRING "cargo profile: release or dev")
set(LAWER_CARGO "cargo" CACHE STRING "the cargo command")
get_filename_component(LAWER_ROOT "${CMAKE_CURRENT_SOURCE_DIR}/.." ABSOLUTE)
set(LAWER_CARGO_TARGET_DIR "${LAWER_ROOT}/target" CACHE PATH "cargo's target directory (default: the workspace's)")

set(lawer_target_dir "${LAWER_CARGO_TARGET_DIR}")
set(lawer_args build -p lawer-ffi --target-dir "${lawer_target_dir}" --profile "${LAWER_CARGO_PROFILE}")
if(LAWER_CARGO_PROFILE STREQUAL "dev")
  set(lawer_profile_dir debug)
else()
  set(lawer_profile_dir "${LAWER_CARGO_PROFILE}")
endif()
if(LAWER_CARGO_TARGET)
  list(APPEND lawer_args --target "${LAWER_CARGO_TARGET}")
  set(lawer_lib "${lawer_target_dir}/${LAWER_CARGO_TARGET}/${lawer_profile_dir}/liblawer_ffi.a")
else()
  set(lawer_lib "${lawer_target_dir}/${lawer_profile_dir}/liblawer_ffi.a")
endif()
if(LAWER_FEATURES)
  list(APPEND lawer_args --no-default-features --features "${LAWER_FEATURES}")
endif()

file(GLOB_RECURSE lawer_sources CONFIGURE_DEPENDS
  "${LAWER_ROOT}/ffi/src/*.rs" "${LAWER_ROOT}/runtime/src/*.rs" "${LAWER_ROOT}/shared/src/*.rs")
add_custom_command(
  OUTPUT "${lawer_lib}"
  COMMAND ${LAWER_CARGO} ${lawer_args}
  WORKING_DIRECTORY "${LAWER_ROOT}"
  DEPENDS ${lawer_sources} "${LAWER_ROOT}/ffi/Cargo.toml"
  COMMENT "cargo: lawer-ffi staticlib"
  VERBATIM)
add_custom_target(lawer_ffi_cargo DEPENDS "${lawer_lib}")

add_library(lawer_ffi STATIC IMPORTED GLOBAL)
set_target_properties(lawer_ffi PROPERTIES IMPORTED_LOCATION "${lawer_lib}")
add_dependencies(lawer_ffi lawer_ffi_cargo)
target_include_directories(lawer_ffi INTERFACE "${LAWER_ROOT}/ffi/include")
if(NOT LAWER_CARGO_TARGET)
  # A host staticlib of Rust code needs the system's threads, dl and math libraries.
  find_package(Threads REQUIRED)
  target_link_libraries(lawer_ffi INTERFACE Threads::Threads ${CMAKE_DL_LIBS} m)
endif()
add_library(lawer::lawer ALIAS lawer_ffi)
