find_package(GTest REQUIRED)
include(GoogleTest)

# Tests that read third-party meshes look for them here and skip when absent.
set(SHELLSPACE_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data")

function(shellspace_test name)
  add_executable(${name} ${name}.cc test_util.cc)
  target_link_libraries(${name} PRIVATE shellspace GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    SHELLSPACE_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
    SHELLSPACE_SHARED_DATA_DIR="${SHELLSPACE_SHARED_DATA}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

shellspace_test(test_mesh_io)
shellspace_test(test_topology)
shellspace_test(test_reference)
shellspace_test(test_functors)
shellspace_test(test_energy)
shellspace_test(test_gauge)
shellspace_test(test_interpolation)
shellspace_test(test_extrapolation)

if(SHELLSPACE_BUILD_APPS)
  shellspace_test(test_cli)
  target_link_libraries(test_cli PRIVATE nlohmann_json::nlohmann_json)
  target_compile_definitions(test_cli PRIVATE
    SHELLSPACE_TOOL="$<TARGET_FILE:shellspace_cli>"
    SHELLSPACE_MAKE_DATA="$<TARGET_FILE:shellspace_make_data>")
  add_dependencies(test_cli shellspace_cli shellspace_make_data)
endif()
