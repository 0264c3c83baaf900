find_package(GTest REQUIRED)
include(GoogleTest)

# Tests that read third-party meshes look for them here and skip when absent.
set(SHELLSPACE_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data")

# shellspace_test(NAME [PROPERTIES ...]): extra arguments go to gtest_discover_tests.
function(shellspace_test name)
  add_executable(${name} ${name}.cc test_util.cc)
  target_link_libraries(${name} PRIVATE shellspace GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    SHELLSPACE_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
    SHELLSPACE_SHARED_DATA_DIR="${SHELLSPACE_SHARED_DATA}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 ${ARGN})
endfunction()

shellspace_test(test_mesh_io)
# FIFOs among the inputs: a reader that blocks fails by the timeout instead of hanging.
shellspace_test(test_input_files PROPERTIES TIMEOUT 60)
shellspace_test(test_topology)
shellspace_test(test_vertex_selection)
shellspace_test(test_reference)
shellspace_test(test_functors)
shellspace_test(test_energy)
shellspace_test(test_gauge)
shellspace_test(test_interpolation)
shellspace_test(test_extrapolation)
shellspace_test(test_embedding)
shellspace_test(test_accuracy)
shellspace_test(test_subdivision)
shellspace_test(test_mesh_hierarchy)
target_include_directories(test_mesh_hierarchy PRIVATE ${PROJECT_SOURCE_DIR}/src)
shellspace_test(test_names)
shellspace_test(test_mean)
shellspace_test(test_spline)
# Internal guards (src/linalg/serial_threads.h), tested through the library's own header.
shellspace_test(test_serial_threads)
target_include_directories(test_serial_threads PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(test_serial_threads PRIVATE ${OpenMP_CXX_LIBRARIES} ${CMAKE_DL_LIBS})
# The Newton structure kept between path solves (src/solvers/path_newton.h), internal too.
shellspace_test(test_path_newton_cache)
target_include_directories(test_path_newton_cache PRIVATE ${PROJECT_SOURCE_DIR}/src)
# The energy over a graph of shapes and its Newton problem (src/model/shape_graph.h), internal too.
shellspace_test(test_shape_graph)
target_include_directories(test_shape_graph PRIVATE ${PROJECT_SOURCE_DIR}/src)
# The element graph (src/model/element_graph.h), internal too.
shellspace_test(test_element_graph)
target_include_directories(test_element_graph PRIVATE ${PROJECT_SOURCE_DIR}/src)
# Block-preconditioned CG and the line search (src/linalg/block_pcg.h, src/solvers/line_search.h).
shellspace_test(test_block_pcg)
target_include_directories(test_block_pcg PRIVATE ${PROJECT_SOURCE_DIR}/src)
# The reduced unknowns' maps (src/model/vertex_dofs.h).
shellspace_test(test_vertex_dofs)
target_include_directories(test_vertex_dofs PRIVATE ${PROJECT_SOURCE_DIR}/src)
# The parallel supernodal triangular solve (src/linalg/supernodal_solve.h), against cholmod_solve2.
shellspace_test(test_memory_budget)
target_include_directories(test_memory_budget PRIVATE ${PROJECT_SOURCE_DIR}/src)
shellspace_test(test_supernodal_solve)
target_include_directories(test_supernodal_solve PRIVATE ${PROJECT_SOURCE_DIR}/src)
# Prolongation and multiresolution interpolation (src/multires/), internal too.
shellspace_test(test_multires)
target_include_directories(test_multires PRIVATE ${PROJECT_SOURCE_DIR}/src)

# An outside project builds and runs against the installed package (install into a
# temporary prefix, find_package(shellspace CONFIG), link shellspace::shellspace).
# Not in sanitizer builds: the installed library is instrumented, an outside project
# is not.
if(NOT SHELLSPACE_SANITIZE)
add_test(NAME install_consumer
         COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR}
                 -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install_consumer
                 -DMESH=${PROJECT_SOURCE_DIR}/data/plate.obj -DCXX=${CMAKE_CXX_COMPILER}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/install_consumer/run.cmake)
set_tests_properties(install_consumer PROPERTIES TIMEOUT 900)
endif()

# The installed tool (tests/install_tool/run.cmake): install into a temporary prefix,
# move it, run energy, the built-in interpolate example, render, scenes, the completion
# and the man page from another working directory; and the Debian packages of this
# build (package.cmake: cpack -G DEB, their files and Depends).
if(SHELLSPACE_BUILD_APPS)
  if(SHELLSPACE_MAN_PAGE)
    set(man_page ON)
  else()
    set(man_page OFF)
  endif()
  add_test(NAME install_tool
           COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install_tool
                   -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DVERSION=${PROJECT_VERSION} -DMAN_PAGE=${man_page}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/install_tool/run.cmake)
  set_tests_properties(install_tool PROPERTIES TIMEOUT 300)
  add_test(NAME package_deb
           COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/package_deb
                   -DCPACK=${CMAKE_CPACK_COMMAND} -DMAN_PAGE=${man_page}
                   -DPYTHON_MODULE=$<IF:$<TARGET_EXISTS:shellspace_python>,ON,OFF>
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/install_tool/package.cmake)
  set_tests_properties(package_deb PROPERTIES TIMEOUT 300 SKIP_REGULAR_EXPRESSION "-- skipped: ")
endif()

# The umbrella header shellspace/shellspace.h includes every public header (the
# install_consumer test compiles against it).
add_test(NAME umbrella_header
         COMMAND ${CMAKE_COMMAND} -DINCLUDE_DIR=${PROJECT_SOURCE_DIR}/include
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/check_umbrella.cmake)

# The API reference (docs/Doxyfile) builds without a Doxygen warning; skipped (77)
# where doxygen is not installed.
add_test(NAME doxygen COMMAND sh ${PROJECT_SOURCE_DIR}/docs/build_docs.sh ${CMAKE_CURRENT_BINARY_DIR}/docs)
set_tests_properties(doxygen PROPERTIES SKIP_RETURN_CODE 77)
shellspace_test(test_transport)
shellspace_test(test_distances)
shellspace_test(test_procedural)
shellspace_test(test_rigid_blend)
shellspace_test(test_eigenmodes)
shellspace_test(test_pga)
shellspace_test(test_scene)
# Numerical stability at the extremes.
shellspace_test(test_extremes)

if(SHELLSPACE_BUILD_APPS)
  shellspace_test(test_cli)
  target_link_libraries(test_cli PRIVATE nlohmann_json::nlohmann_json)
  target_compile_definitions(test_cli PRIVATE
    SHELLSPACE_TOOL="$<TARGET_FILE:shellspace_cli>"
    SHELLSPACE_MAKE_DATA="$<TARGET_FILE:shellspace_make_data>")
  add_dependencies(test_cli shellspace_cli shellspace_make_data)
  shellspace_test(test_cli_transport)
  target_link_libraries(test_cli_transport PRIVATE nlohmann_json::nlohmann_json)
  target_compile_definitions(test_cli_transport PRIVATE SHELLSPACE_TOOL="$<TARGET_FILE:shellspace_cli>")
  add_dependencies(test_cli_transport shellspace_cli)
  # The embedding energies against `shellspace energy --json`.
  target_link_libraries(test_embedding PRIVATE nlohmann_json::nlohmann_json)
  target_compile_definitions(test_embedding PRIVATE SHELLSPACE_TOOL="$<TARGET_FILE:shellspace_cli>")
  add_dependencies(test_embedding shellspace_cli)
  # --accuracy presets end to end.
  shellspace_test(test_cli_accuracy)
  target_link_libraries(test_cli_accuracy PRIVATE nlohmann_json::nlohmann_json)
  target_compile_definitions(test_cli_accuracy PRIVATE SHELLSPACE_TOOL="$<TARGET_FILE:shellspace_cli>")
  add_dependencies(test_cli_accuracy shellspace_cli)
  # Scene files end to end (run, --save-scene, malformed scenes).
  shellspace_test(test_cli_scene)
  target_link_libraries(test_cli_scene PRIVATE nlohmann_json::nlohmann_json)
  target_compile_definitions(test_cli_scene PRIVATE SHELLSPACE_TOOL="$<TARGET_FILE:shellspace_cli>")
  add_dependencies(test_cli_scene shellspace_cli)
  # Local dissipation and `shellspace render`; the HTML view in headless
  # Chromium (skipped, 77, where /usr/bin/chromium is absent; scripts/deps.sh installs it).
  shellspace_test(test_render)
  target_link_libraries(test_render PRIVATE nlohmann_json::nlohmann_json)
  target_compile_definitions(test_render PRIVATE SHELLSPACE_TOOL="$<TARGET_FILE:shellspace_cli>"
    SHELLSPACE_IMAGE_STATS="${CMAKE_CURRENT_SOURCE_DIR}/browser/image_stats.py")
  add_dependencies(test_render shellspace_cli)
  add_test(NAME browser_view COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/browser/check_view.sh
           $<TARGET_FILE:shellspace_cli> ${CMAKE_CURRENT_BINARY_DIR}/browser_view)
  set_tests_properties(browser_view PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
  # pga and project end to end.
  shellspace_test(test_cli_pga)
  target_link_libraries(test_cli_pga PRIVATE nlohmann_json::nlohmann_json)
  target_compile_definitions(test_cli_pga PRIVATE SHELLSPACE_TOOL="$<TARGET_FILE:shellspace_cli>")
  add_dependencies(test_cli_pga shellspace_cli)
  # `distances` and the --list input of the collection commands.
  shellspace_test(test_cli_distances)
  target_link_libraries(test_cli_distances PRIVATE nlohmann_json::nlohmann_json)
  target_compile_definitions(test_cli_distances PRIVATE SHELLSPACE_TOOL="$<TARGET_FILE:shellspace_cli>")
  add_dependencies(test_cli_distances shellspace_cli)
  # The journal, --resume, SIGKILL / SIGTERM midway, and mpirun -np 1, 2, 3 (skipped
  # without MPI).
  shellspace_test(test_cli_resume PROPERTIES TIMEOUT 120)
  target_link_libraries(test_cli_resume PRIVATE nlohmann_json::nlohmann_json)
  if(SHELLSPACE_WITH_MPI)
    set(mpiexec "${MPIEXEC_EXECUTABLE}")
  else()
    set(mpiexec "")
  endif()
  target_compile_definitions(test_cli_resume PRIVATE SHELLSPACE_TOOL="$<TARGET_FILE:shellspace_cli>"
                                                     SHELLSPACE_MPIEXEC="${mpiexec}")
  add_dependencies(test_cli_resume shellspace_cli)
  # Non-converged runs leave --out alone unless --keep-unconverged.
  shellspace_test(test_cli_mean)
  target_link_libraries(test_cli_mean PRIVATE nlohmann_json::nlohmann_json)
  target_compile_definitions(test_cli_mean PRIVATE SHELLSPACE_TOOL="$<TARGET_FILE:shellspace_cli>")
  add_dependencies(test_cli_mean shellspace_cli)
  # Hostile input paths (FIFOs, /dev/zero, folders, size limit) through every command that reads.
  shellspace_test(test_cli_paths PROPERTIES TIMEOUT 120)
  target_link_libraries(test_cli_paths PRIVATE nlohmann_json::nlohmann_json)
  target_compile_definitions(test_cli_paths PRIVATE SHELLSPACE_TOOL="$<TARGET_FILE:shellspace_cli>")
  add_dependencies(test_cli_paths shellspace_cli)
  shellspace_test(test_cli_spline)
  target_link_libraries(test_cli_spline PRIVATE nlohmann_json::nlohmann_json)
  target_compile_definitions(test_cli_spline PRIVATE SHELLSPACE_TOOL="$<TARGET_FILE:shellspace_cli>")
  add_dependencies(test_cli_spline shellspace_cli)
  # The mean under mpirun (1, 2, 3 ranks) against one process; skipped without MPI.
  shellspace_test(test_cli_mpi_mean PROPERTIES TIMEOUT 300)
  target_link_libraries(test_cli_mpi_mean PRIVATE nlohmann_json::nlohmann_json)
  target_compile_definitions(test_cli_mpi_mean PRIVATE SHELLSPACE_TOOL="$<TARGET_FILE:shellspace_cli>")
  if(SHELLSPACE_WITH_MPI)
    target_compile_definitions(test_cli_mpi_mean PRIVATE SHELLSPACE_MPIEXEC="${MPIEXEC_EXECUTABLE}")
  endif()
  add_dependencies(test_cli_mpi_mean shellspace_cli)
  shellspace_test(test_cli_policy)
  target_link_libraries(test_cli_policy PRIVATE nlohmann_json::nlohmann_json)
  target_compile_definitions(test_cli_policy PRIVATE SHELLSPACE_TOOL="$<TARGET_FILE:shellspace_cli>")
  add_dependencies(test_cli_policy shellspace_cli)
endif()
