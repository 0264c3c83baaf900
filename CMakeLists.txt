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
  src/core/path_statistics.cc
  src/model/gauge.cc
  src/core/vertex_selection.cc
  src/io/path_io.cc
  src/io/file_io.cc
  src/energy/path_energy.cc
  src/solvers/path_newton.cc
  src/solvers/segment_groups.cc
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
  src/solvers/extrapolation_newton.cc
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
  src/core/rigid_blend.cc
  src/multires/prolongation.cc
  src/multires/multires_interpolation.cc
  src/linalg/serial_threads.cc
  src/linalg/supernodal_solve.cc
  src/linalg/cholmod_context.cc
  src/linalg/cholmod_views.cc
  src/linalg/fill_ordering.cc
  src/linalg/supernodal_cholesky.cc
  src/linalg/umfpack_lu.cc
  src/linalg/memory_budget.cc
  src/core/names.cc
  src/core/fixed_vertices.cc
  src/solvers/ceres_termination.cc
  src/calculus/pga.cc
  src/io/pga_model_io.cc
  src/io/summary_json.cc
  src/multires/mesh_hierarchy.cc
  src/multires/subdivision_levels.cc
  src/multires/level_restriction.cc
  src/multires/simultaneous_decimation.cc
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

include(GNUInstallDirs)
# Install rules without a COMPONENT belong to the tool's package (shellspace_runtime).
set(CMAKE_INSTALL_DEFAULT_COMPONENT_NAME shellspace_runtime)

# MPI (Debian: libopenmpi-dev, openmpi-bin) for `mpirun -np N shellspace ...`
# (src/distributed/, docs/scaling.md): AUTO uses it where CMake finds it, ON requires
# it, OFF leaves it out (the tool then runs every rank's work in its one process).
set(SHELLSPACE_MPI AUTO CACHE STRING "Build the tool with MPI: AUTO, ON or OFF")
set_property(CACHE SHELLSPACE_MPI PROPERTY STRINGS AUTO ON OFF)
set(SHELLSPACE_WITH_MPI OFF)
if(NOT SHELLSPACE_MPI STREQUAL "OFF")
  # MPI's C interface only, without the deprecated C++ bindings (libmpi_cxx).
  set(MPI_CXX_SKIP_MPICXX ON CACHE BOOL "Skip MPI's C++ bindings")
  find_package(MPI COMPONENTS CXX)
  if(MPI_CXX_FOUND)
    set(SHELLSPACE_WITH_MPI ON)
    message(STATUS "shellspace: MPI ${MPI_CXX_VERSION} (mpiexec: ${MPIEXEC_EXECUTABLE})")
  elseif(SHELLSPACE_MPI STREQUAL "ON")
    message(FATAL_ERROR "SHELLSPACE_MPI=ON needs MPI (Debian: libopenmpi-dev openmpi-bin)")
  else()
    message(STATUS "shellspace: no MPI (needs libopenmpi-dev): collections run in one process")
  endif()
endif()

# The distribution of a collection's items over processes (src/distributed/): the
# communicator (MPI or its one-process stand-in), the hand-out of items and the run's
# journal. Apart from the library, so that libshellspace.a and its consumers need no MPI.
add_library(shellspace_distributed STATIC
  src/distributed/communicator.cc
  src/distributed/journal.cc
  src/distributed/distributed_items.cc)
target_include_directories(shellspace_distributed PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(shellspace_distributed PUBLIC shellspace)
target_compile_options(shellspace_distributed PRIVATE -Wall -Wextra)
if(SHELLSPACE_WITH_MPI)
  target_link_libraries(shellspace_distributed PUBLIC MPI::MPI_CXX)
  target_compile_definitions(shellspace_distributed PUBLIC SHELLSPACE_WITH_MPI=1)
endif()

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
    apps/commands/project.cc
    apps/commands/completion.cc
    apps/commands/collection_run.cc
    apps/commands/stop_signals.cc)
  # The CLI writes its files with the library's atomic writer (src/io/file_io.h).
  target_include_directories(shellspace_cli PRIVATE apps ${CMAKE_CURRENT_SOURCE_DIR}/src)
  # The tool finds its shared files (render.py, data/) relative to its own executable,
  # BINDIR/SHELLSPACE_SHARE_FROM_BIN (ShareDir in apps/commands/commands.h), never by a
  # source path. The build tree mirrors the install layout: build/BINDIR/shellspace
  # (build/shellspace links to it) and build/DATADIR/shellspace/{render.py,data},
  # symbolic links into the source tree made at configure time, so that edits to the
  # renderer and the shipped meshes take effect without a build.
  foreach(dir BINDIR DATADIR)
    if(IS_ABSOLUTE "${CMAKE_INSTALL_${dir}}")
      message(FATAL_ERROR "CMAKE_INSTALL_${dir} must be relative to the prefix (the tool finds its data relative to itself)")
    endif()
  endforeach()
  file(RELATIVE_PATH SHELLSPACE_SHARE_FROM_BIN /prefix/${CMAKE_INSTALL_BINDIR} /prefix/${CMAKE_INSTALL_DATADIR}/shellspace)
  set(SHELLSPACE_BUILD_SHARE ${PROJECT_BINARY_DIR}/${CMAKE_INSTALL_DATADIR}/shellspace)
  file(MAKE_DIRECTORY ${SHELLSPACE_BUILD_SHARE})
  file(CREATE_LINK ${PROJECT_SOURCE_DIR}/scripts/render.py ${SHELLSPACE_BUILD_SHARE}/render.py SYMBOLIC)
  file(CREATE_LINK ${PROJECT_SOURCE_DIR}/data ${SHELLSPACE_BUILD_SHARE}/data SYMBOLIC)
  file(CREATE_LINK ${CMAKE_INSTALL_BINDIR}/shellspace ${PROJECT_BINARY_DIR}/shellspace SYMBOLIC)
  target_compile_definitions(shellspace_cli PRIVATE SHELLSPACE_SHARE_FROM_BIN="${SHELLSPACE_SHARE_FROM_BIN}"
                                                    SHELLSPACE_VERSION="${PROJECT_VERSION}")
  set_target_properties(shellspace_cli PROPERTIES OUTPUT_NAME shellspace
                        RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/${CMAKE_INSTALL_BINDIR})
  target_link_libraries(shellspace_cli PRIVATE shellspace shellspace_distributed CLI11::CLI11 nlohmann_json::nlohmann_json)
  target_compile_options(shellspace_cli PRIVATE -Wall -Wextra)

  # The bash completion (`shellspace completion bash`) and the man page (help2man on
  # --help, with cmake/shellspace.h2m), generated from the built tool.
  find_program(SHELLSPACE_HELP2MAN help2man)
  find_program(SHELLSPACE_GZIP gzip)
  if(NOT SHELLSPACE_HELP2MAN OR NOT SHELLSPACE_GZIP)
    message(STATUS "help2man or gzip not found (Debian: help2man): no man page")
  endif()
  set(SHELLSPACE_COMPLETION ${PROJECT_BINARY_DIR}/${CMAKE_INSTALL_DATADIR}/bash-completion/completions/shellspace)
  set(cli_files ${SHELLSPACE_COMPLETION})
  if(SHELLSPACE_HELP2MAN AND SHELLSPACE_GZIP)
    set(SHELLSPACE_MAN_PAGE ${PROJECT_BINARY_DIR}/${CMAKE_INSTALL_MANDIR}/man1/shellspace.1.gz)
    list(APPEND cli_files ${SHELLSPACE_MAN_PAGE})
  endif()
  add_custom_command(OUTPUT ${cli_files}
    COMMAND ${CMAKE_COMMAND} -DTOOL=$<TARGET_FILE:shellspace_cli> -DCOMPLETION=${SHELLSPACE_COMPLETION}
            -DMAN_PAGE=${SHELLSPACE_MAN_PAGE} -DHELP2MAN=${SHELLSPACE_HELP2MAN} -DGZIP=${SHELLSPACE_GZIP}
            -DINCLUDE=${PROJECT_SOURCE_DIR}/cmake/shellspace.h2m -DVERSION=${PROJECT_VERSION}
            -P ${PROJECT_SOURCE_DIR}/cmake/generate_cli_files.cmake
    DEPENDS shellspace_cli ${PROJECT_SOURCE_DIR}/cmake/generate_cli_files.cmake ${PROJECT_SOURCE_DIR}/cmake/shellspace.h2m
    COMMENT "Generating the bash completion and the man page of shellspace" VERBATIM)
  add_custom_target(shellspace_cli_files ALL DEPENDS ${cli_files})

  # Writes the procedural meshes shipped under data/.
  add_executable(shellspace_make_data apps/make_data.cc)
  target_link_libraries(shellspace_make_data PRIVATE shellspace CLI11::CLI11)
endif()

if(SHELLSPACE_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

# Install: headers, the library and the CMake package (find_package(shellspace CONFIG),
# target shellspace::shellspace); all in the component shellspace_development.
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

# The tool, its renderer, the shipped meshes and scenes (PREFIX/share/shellspace/data
# mirrors data/, so the scenes' relative mesh paths hold), the bash completion, the
# man page and the docs: the component shellspace_runtime.
if(SHELLSPACE_BUILD_APPS)
  install(TARGETS shellspace_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT shellspace_runtime)
  install(PROGRAMS scripts/render.py DESTINATION ${CMAKE_INSTALL_DATADIR}/shellspace COMPONENT shellspace_runtime)
  install(DIRECTORY data/ DESTINATION ${CMAKE_INSTALL_DATADIR}/shellspace/data COMPONENT shellspace_runtime)
  install(FILES ${SHELLSPACE_COMPLETION} DESTINATION ${CMAKE_INSTALL_DATADIR}/bash-completion/completions
          COMPONENT shellspace_runtime)
  if(SHELLSPACE_MAN_PAGE)
    install(FILES ${SHELLSPACE_MAN_PAGE} DESTINATION ${CMAKE_INSTALL_MANDIR}/man1 COMPONENT shellspace_runtime)
  endif()
  install(FILES README.md DESTINATION ${CMAKE_INSTALL_DOCDIR} COMPONENT shellspace_runtime)
  install(DIRECTORY docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR}/docs COMPONENT shellspace_runtime
          PATTERN Doxyfile EXCLUDE PATTERN "*.sh" EXCLUDE PATTERN "*.py" EXCLUDE)
endif()

# Debian packages (cpack -G DEB in the build folder, docs/install.md): one per
# component, shellspace (the tool and everything else installed without a COMPONENT)
# and shellspace-dev (headers, library, CMake package). The tool's library
# dependencies come from dpkg-shlibdeps (Debian: dpkg-dev); render's are explicit.
set(CPACK_PACKAGE_NAME shellspace)
set(CPACK_PACKAGE_VENDOR "The shellspace developers")
set(CPACK_PACKAGE_CONTACT "The shellspace developers")
set(CPACK_GENERATOR DEB)
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_RELEASE 1)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_STRIP_FILES ON)
set(CPACK_DEBIAN_SHELLSPACE_RUNTIME_PACKAGE_NAME shellspace)
set(CPACK_COMPONENT_SHELLSPACE_RUNTIME_DESCRIPTION
    "command-line tool for geodesic calculus in the space of thin shells
shellspace computes discrete geodesics, extrapolation, parallel transport,
means, distance matrices and principal geodesic analysis of triangle meshes,
with a thin-shell elastic energy as the metric, and renders the results.")
find_program(SHELLSPACE_DPKG_SHLIBDEPS dpkg-shlibdeps)
if(SHELLSPACE_DPKG_SHLIBDEPS)
  set(CPACK_DEBIAN_SHELLSPACE_RUNTIME_PACKAGE_SHLIBDEPS ON)
else()
  message(STATUS "dpkg-shlibdeps not found (Debian: dpkg-dev): the .deb would lack its library dependencies")
endif()
set(CPACK_DEBIAN_SHELLSPACE_RUNTIME_PACKAGE_DEPENDS "python3, python3-numpy, python3-matplotlib, libjs-three")
set(CPACK_DEBIAN_SHELLSPACE_DEVELOPMENT_PACKAGE_NAME shellspace-dev)
set(CPACK_COMPONENT_SHELLSPACE_DEVELOPMENT_DESCRIPTION
    "C++ library for geodesic calculus in the space of thin shells (development)
The headers, the static library libshellspace.a and the CMake package
(find_package(shellspace CONFIG), target shellspace::shellspace).")
set(CPACK_DEBIAN_SHELLSPACE_DEVELOPMENT_PACKAGE_DEPENDS
    "libceres-dev (>= ${SHELLSPACE_CERES_MIN_VERSION}), libeigen3-dev (>= ${SHELLSPACE_EIGEN_MIN_VERSION}), libsuitesparse-dev")
set(CPACK_DEBIAN_SHELLSPACE_DEVELOPMENT_PACKAGE_SECTION libdevel)
include(CPack)

if(SHELLSPACE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# The Python module `shellspace` (python/): AUTO builds it where pybind11, the Python
# headers and numpy are found, ON requires them, OFF leaves it out.
set(SHELLSPACE_PYTHON AUTO CACHE STRING "Build the Python module: AUTO, ON or OFF")
set_property(CACHE SHELLSPACE_PYTHON PROPERTY STRINGS AUTO ON OFF)
if(NOT SHELLSPACE_PYTHON STREQUAL "OFF")
  # Debian's interpreter, which has python3-numpy and the headers pybind11-dev builds
  # for, rather than another python3 earlier on PATH (pyenv, a venv without numpy).
  if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python interpreter the module is built for")
  endif()
  find_package(Python3 COMPONENTS Interpreter Development.Module)
  if(Python3_FOUND)
    find_package(pybind11 2.6 CONFIG)  # finds its Python through the Python3 found above
    execute_process(COMMAND ${Python3_EXECUTABLE} -c "import numpy" RESULT_VARIABLE SHELLSPACE_NUMPY_MISSING
                    OUTPUT_QUIET ERROR_QUIET)
  endif()
  if(Python3_FOUND AND pybind11_FOUND AND NOT SHELLSPACE_NUMPY_MISSING)
    message(STATUS "shellspace: Python module for ${Python3_EXECUTABLE} (${Python3_VERSION})")
    add_subdirectory(python)
  elseif(SHELLSPACE_PYTHON STREQUAL "ON")
    message(FATAL_ERROR "SHELLSPACE_PYTHON=ON needs Python 3 with its headers, pybind11 and numpy "
                        "(Debian: python3-dev pybind11-dev python3-numpy)")
  else()
    message(STATUS "shellspace: no Python module (needs python3-dev, pybind11-dev and python3-numpy)")
  endif()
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
