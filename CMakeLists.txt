cmake_minimum_required(VERSION 3.18)
project(shellspace VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SHELLSPACE_BUILD_TESTS "Build the test suite" ON)
option(SHELLSPACE_BUILD_APPS "Build the command-line tool" ON)
option(SHELLSPACE_BUILD_BENCHMARKS "Build the benchmarks (Google Benchmark)" ON)

find_package(Ceres 2.1 REQUIRED)           # brings Eigen3 and glog
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(CGAL REQUIRED)                 # mesh I/O (OBJ, PLY ascii/binary), header-only here

# SuiteSparse (CHOLMOD for the Newton solvers' sparse Cholesky, UMFPACK/KLU for
# sparse LU), used through Eigen's CholmodSupport/UmfPackSupport/KLUSupport modules.
find_path(SUITESPARSE_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
set(SHELLSPACE_SUITESPARSE_LIBRARIES)
foreach(lib cholmod umfpack klu btf amd colamd camd ccolamd suitesparseconfig)
  find_library(SUITESPARSE_${lib}_LIBRARY ${lib} REQUIRED)
  list(APPEND SHELLSPACE_SUITESPARSE_LIBRARIES ${SUITESPARSE_${lib}_LIBRARY})
endforeach()

add_library(shellspace
  src/mesh_io.cc
  src/topology.cc
  src/shape.cc
  src/elastic_energy.cc
  src/reference.cc
  src/procedural.cc
  src/gauge.cc
  src/vertex_selection.cc
  src/path_io.cc
  src/path_energy.cc
  src/path_newton.cc
  src/interpolation.cc
  src/extrapolation.cc
)
add_library(shellspace::shellspace ALIAS shellspace)
target_include_directories(shellspace PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_include_directories(shellspace PUBLIC ${SUITESPARSE_INCLUDE_DIR})
target_link_libraries(shellspace PUBLIC Ceres::ceres Eigen3::Eigen ${SHELLSPACE_SUITESPARSE_LIBRARIES}
                      PRIVATE CGAL::CGAL)
target_compile_options(shellspace PRIVATE -Wall -Wextra)

if(SHELLSPACE_BUILD_APPS)
  find_package(CLI11 REQUIRED)
  find_package(nlohmann_json 3.10 REQUIRED)
  add_executable(shellspace_cli
    apps/shellspace.cc
    apps/commands/options.cc
    apps/commands/common.cc
    apps/commands/energy.cc
    apps/commands/interpolate.cc
    apps/commands/extrapolate.cc)
  target_include_directories(shellspace_cli PRIVATE apps)
  # The shipped meshes the commands' built-in examples read.
  target_compile_definitions(shellspace_cli PRIVATE SHELLSPACE_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
  set_target_properties(shellspace_cli PROPERTIES OUTPUT_NAME shellspace)
  target_link_libraries(shellspace_cli PRIVATE shellspace CLI11::CLI11 nlohmann_json::nlohmann_json)
  target_compile_options(shellspace_cli PRIVATE -Wall -Wextra)

  # Writes the procedural meshes shipped under data/.
  add_executable(shellspace_make_data apps/make_data.cc)
  target_link_libraries(shellspace_make_data PRIVATE shellspace CLI11::CLI11)
endif()

if(SHELLSPACE_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

if(SHELLSPACE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
