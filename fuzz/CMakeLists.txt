# Fuzz targets (libFuzzer; clang only): -DSHELLSPACE_FUZZ=ON. scripts/fuzz.sh
# configures, builds and runs them for a bounded time.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "SHELLSPACE_FUZZ needs clang (CMAKE_CXX_COMPILER=clang++)")
endif()
set(SHELLSPACE_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -g -O1)
# The readers and the topology checks, instrumented.
add_library(shellspace_fuzz_io STATIC ../src/io/mesh_io.cc ../src/core/topology.cc)
target_include_directories(shellspace_fuzz_io PUBLIC ../include)
target_link_libraries(shellspace_fuzz_io PUBLIC Eigen3::Eigen PRIVATE CGAL::CGAL)
target_compile_options(shellspace_fuzz_io PRIVATE -fsanitize=fuzzer-no-link,address,undefined -g -O1)
foreach(format obj ply)
  add_executable(fuzz_${format}_reader fuzz_mesh_reader.cc)
  target_compile_definitions(fuzz_${format}_reader PRIVATE SHELLSPACE_FUZZ_EXTENSION=".${format}")
  target_compile_options(fuzz_${format}_reader PRIVATE ${SHELLSPACE_FUZZ_FLAGS})
  target_link_options(fuzz_${format}_reader PRIVATE ${SHELLSPACE_FUZZ_FLAGS})
  target_link_libraries(fuzz_${format}_reader PRIVATE shellspace_fuzz_io)
endforeach()

# The scene reader: every task's ReadScene through CheckScene (run.cc). The command
# files are instrumented; the library they link for running the tasks is not (it is
# never called: checking a scene computes nothing). Eigen's allocator as in
# SHELLSPACE_SANITIZE (see the top-level CMakeLists.txt).
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
# The command files with a scene task (run.cc lists the tasks) and what they share.
set(SHELLSPACE_FUZZ_COMMANDS options common energy interpolate extrapolate transport modes scene run)
list(TRANSFORM SHELLSPACE_FUZZ_COMMANDS PREPEND ${PROJECT_SOURCE_DIR}/apps/commands/)
list(TRANSFORM SHELLSPACE_FUZZ_COMMANDS APPEND .cc)
add_executable(fuzz_scene_reader fuzz_scene_reader.cc ${SHELLSPACE_FUZZ_COMMANDS})
target_include_directories(fuzz_scene_reader PRIVATE ${PROJECT_SOURCE_DIR}/apps)
target_compile_definitions(fuzz_scene_reader PRIVATE SHELLSPACE_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
                           EIGEN_MALLOC_ALREADY_ALIGNED=1)
target_compile_options(fuzz_scene_reader PRIVATE ${SHELLSPACE_FUZZ_FLAGS})
target_link_options(fuzz_scene_reader PRIVATE ${SHELLSPACE_FUZZ_FLAGS})
target_link_libraries(fuzz_scene_reader PRIVATE shellspace CLI11::CLI11 nlohmann_json::nlohmann_json)
