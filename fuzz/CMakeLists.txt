# Fuzz targets (libFuzzer; clang only): -DSHELLSPACE_FUZZ=ON. scripts/fuzz.sh
# configures, builds and runs them for a bounded time.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "SHELLSPACE_FUZZ needs clang (CMAKE_CXX_COMPILER=clang++)")
endif()
set(SHELLSPACE_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -g -O1)
# The readers and the topology checks, instrumented.
add_library(shellspace_fuzz_io STATIC ../src/mesh_io.cc ../src/topology.cc)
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
