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
