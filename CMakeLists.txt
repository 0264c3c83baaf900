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
# AddressSanitizer + UndefinedBehaviorSanitizer on everything built (scripts/sanitize.sh).
option(SHELLSPACE_SANITIZE "Build with -fsanitize=address,undefined" OFF)
# libFuzzer targets for the readers (clang only; scripts/fuzz.sh).
option(SHELLSPACE_FUZZ "Build the fuzz targets in fuzz/" OFF)
if(SHELLSPACE_SANITIZE)
  # Eigen stops trusting malloc's 16-byte alignment under ASan and switches to its own
  # aligned allocator, which then frees Eigen objects that the uninstrumented libceres
  # allocated with plain malloc (ceres::GradientChecker's results): a false
  # heap-buffer-overflow at the library boundary. Keep the uninstrumented layout.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Ceres 2.1 REQUIRED)           # brings Eigen3 and glog
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(CGAL REQUIRED)                 # mesh I/O (OBJ, PLY ascii/binary), header-only here
# libgomp's API only, linked without -fopenmp (which would also turn on Eigen's own
# OpenMP parallelism): CHOLMOD is called with its OpenMP
# regions serialized, and OpenBLAS (looked up with dlsym) on one thread while the
# solvers run on theirs (src/linalg/serial_threads.h).
find_package(OpenMP REQUIRED COMPONENTS CXX)
# The saved PGA model's model.json (src/io/pga_model_io.cc; header-only) and the CLI.
find_package(nlohmann_json 3.10 REQUIRED)

# SuiteSparse (CHOLMOD for the Newton solvers' sparse Cholesky, UMFPACK/KLU for
# sparse LU), used through Eigen's CholmodSupport/UmfPackSupport/KLUSupport modules.
# The imported target shellspace::SuiteSparse; the installed package config finds
# them the same way.
include(cmake/shellspaceSuiteSparse.cmake)
if(NOT SHELLSPACE_SUITESPARSE_FOUND)
  message(FATAL_ERROR "SuiteSparse not found (Debian: libsuitesparse-dev); missing: ${SHELLSPACE_SUITESPARSE_MISSING}")
endif()

add_library(shellspace
  src/io/mesh_io.cc
  src/core/topology.cc
  src/core/shape.cc
  src/energy/elastic_energy.cc
  src/energy/embedding.cc
  src/derivatives/reference.cc
  src/core/procedural.cc
  src/model/gauge.cc
  src/core/vertex_selection.cc
  src/io/path_io.cc
  src/io/file_io.cc
  src/energy/path_energy.cc
  src/solvers/path_newton.cc
  src/solvers/newton_system.cc
  src/model/element_graph.cc
  src/model/shape_graph.cc
  src/derivatives/element_evaluation.cc
  src/derivatives/path_hessian_assembly.cc
  src/linalg/block_pcg.cc
  src/calculus/interpolation.cc
  src/model/model_reduction.cc
  src/calculus/extrapolation.cc
  src/calculus/extrapolation_ceres.cc
  src/derivatives/mixed_derivatives.cc
  src/model/system_structure.cc
  src/model/system_evaluator.cc
  src/solvers/reduced_system.cc
  src/solvers/newton_lu.cc
  src/solvers/metric_cholesky.cc
  src/solvers/anderson.cc
  src/calculus/transport.cc
  src/calculus/distance_matrix.cc
  src/calculus/eigenmodes.cc
  src/calculus/mean.cc
  src/calculus/spline.cc
  src/energy/dissipation.cc
  src/calculus/accuracy.cc
  src/core/subdivision.cc
  src/linalg/serial_threads.cc
  src/linalg/supernodal_solve.cc
  src/linalg/cholmod_context.cc
  src/linalg/cholmod_views.cc
  src/linalg/fill_ordering.cc
  src/linalg/supernodal_cholesky.cc
  src/linalg/umfpack_lu.cc
  src/core/names.cc
  src/core/fixed_vertices.cc
  src/solvers/ceres_termination.cc
  src/calculus/pga.cc
  src/io/pga_model_io.cc
)
add_library(shellspace::shellspace ALIAS shellspace)
target_include_directories(shellspace PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
# Internal headers are included by their layer: "linalg/serial_threads.h".
target_include_directories(shellspace PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
# CGAL is header-only inside the library (no CGAL symbol in libshellspace.a), so the
# installed package does not export it: consumers need no CGAL.
target_link_libraries(shellspace PUBLIC Ceres::ceres Eigen3::Eigen shellspace::SuiteSparse
                      PRIVATE $<BUILD_INTERFACE:CGAL::CGAL> $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>
                              ${OpenMP_CXX_LIBRARIES} ${CMAKE_DL_LIBS})
# The public headers need C++17 (std::optional, if constexpr): a usage requirement.
target_compile_features(shellspace PUBLIC cxx_std_17)
target_compile_options(shellspace PRIVATE -Wall -Wextra)

if(SHELLSPACE_BUILD_APPS)
  find_package(CLI11 REQUIRED)
  add_executable(shellspace_cli
    apps/shellspace.cc
    apps/commands/options.cc
    apps/commands/common.cc
    apps/commands/energy.cc
    apps/commands/interpolate.cc
    apps/commands/extrapolate.cc
    apps/commands/transport.cc
    apps/commands/modes.cc
    apps/commands/mean.cc
    apps/commands/spline.cc
    apps/commands/distances.cc
    apps/commands/scene.cc
    apps/commands/run.cc
    apps/commands/render.cc
    apps/commands/pga.cc
    apps/commands/project.cc)
  # The CLI writes its files with the library's atomic writer (src/io/file_io.h).
  target_include_directories(shellspace_cli PRIVATE apps ${CMAKE_CURRENT_SOURCE_DIR}/src)
  # The shipped meshes the commands' built-in examples read.
  target_compile_definitions(shellspace_cli PRIVATE SHELLSPACE_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
  # `shellspace render` runs this renderer (the tool is not installed, so the source path).
  target_compile_definitions(shellspace_cli PRIVATE SHELLSPACE_RENDER_SCRIPT="${PROJECT_SOURCE_DIR}/scripts/render.py")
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

# Install: headers, the library and the CMake package (find_package(shellspace CONFIG),
# target shellspace::shellspace); all in the component shellspace_development.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
set(SHELLSPACE_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/shellspace)
set(SHELLSPACE_CERES_MIN_VERSION 2.1)
set(SHELLSPACE_EIGEN_MIN_VERSION 3.3)
install(TARGETS shellspace EXPORT shellspaceTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT shellspace_development
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT shellspace_development)
install(DIRECTORY include/shellspace DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        COMPONENT shellspace_development FILES_MATCHING PATTERN "*.h")
install(EXPORT shellspaceTargets NAMESPACE shellspace:: DESTINATION ${SHELLSPACE_CMAKE_DIR}
        COMPONENT shellspace_development)
configure_package_config_file(cmake/shellspaceConfig.cmake.in ${PROJECT_BINARY_DIR}/shellspaceConfig.cmake
                              INSTALL_DESTINATION ${SHELLSPACE_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/shellspaceConfigVersion.cmake
                                 VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/shellspaceConfig.cmake ${PROJECT_BINARY_DIR}/shellspaceConfigVersion.cmake
              cmake/shellspaceSuiteSparse.cmake
        DESTINATION ${SHELLSPACE_CMAKE_DIR} COMPONENT shellspace_development)

if(SHELLSPACE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# Complete programs that use the embedding API (shellspace/embedding.h), each with a
# test that runs it and checks its result.
option(SHELLSPACE_BUILD_EXAMPLES "Build the embedding examples (examples/)" ON)
if(SHELLSPACE_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()

if(SHELLSPACE_FUZZ)
  add_subdirectory(fuzz)
endif()
