find_package(benchmark REQUIRED)
add_executable(bench_energy bench_energy.cc)
target_link_libraries(bench_energy PRIVATE shellspace benchmark::benchmark)
target_compile_definitions(bench_energy PRIVATE SHELLSPACE_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")

add_executable(bench_extrapolation bench_extrapolation.cc)
target_link_libraries(bench_extrapolation PRIVATE shellspace benchmark::benchmark)
target_compile_definitions(bench_extrapolation PRIVATE SHELLSPACE_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data"
                           SHELLSPACE_DATA_DIR="${PROJECT_SOURCE_DIR}/data")

add_executable(bench_mesh_io bench_mesh_io.cc)
target_link_libraries(bench_mesh_io PRIVATE shellspace benchmark::benchmark)
target_compile_definitions(bench_mesh_io PRIVATE SHELLSPACE_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
                                                 SHELLSPACE_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")

add_executable(bench_interpolation bench_interpolation.cc)
target_link_libraries(bench_interpolation PRIVATE shellspace)
target_compile_definitions(bench_interpolation PRIVATE SHELLSPACE_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")

add_executable(bench_scene bench_scene.cc)
target_link_libraries(bench_scene PRIVATE shellspace)
target_compile_definitions(bench_scene PRIVATE SHELLSPACE_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")

add_executable(bench_transport bench_transport.cc)
target_link_libraries(bench_transport PRIVATE shellspace)
target_compile_definitions(bench_transport PRIVATE SHELLSPACE_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")

add_executable(study study.cc)
target_link_libraries(study PRIVATE shellspace)
target_compile_definitions(study PRIVATE SHELLSPACE_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
                                         SHELLSPACE_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")

add_executable(bench_collections bench_collections.cc)
target_link_libraries(bench_collections PRIVATE shellspace benchmark::benchmark)
target_compile_definitions(bench_collections PRIVATE SHELLSPACE_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")

add_executable(bench_mean bench_mean.cc)
target_link_libraries(bench_mean PRIVATE shellspace benchmark::benchmark)
target_compile_definitions(bench_mean PRIVATE SHELLSPACE_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")

# Statistical shape models: PGA against Euclidean PCA (docs/collections.md).
add_executable(pga_evaluation pga_evaluation.cc)
target_link_libraries(pga_evaluation PRIVATE shellspace)
target_compile_definitions(pga_evaluation PRIVATE SHELLSPACE_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
                                                  SHELLSPACE_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")

# Peak memory of ReadMesh against file and mesh size, each read in its own process.
add_executable(bench_read_memory bench_read_memory.cc)
target_link_libraries(bench_read_memory PRIVATE shellspace)
add_executable(bench_spline bench_spline.cc)
target_link_libraries(bench_spline PRIVATE shellspace benchmark::benchmark)
target_compile_definitions(bench_spline PRIVATE SHELLSPACE_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")

# The generated inputs of the robustness table (scripts/robustness.sh, docs/robustness.md).
add_executable(robustness_data robustness_data.cc)
target_link_libraries(robustness_data PRIVATE shellspace CLI11::CLI11)

# Multiresolution against single-level interpolation on subdivided plates and faces.
add_executable(bench_multires bench_multires.cc)
target_link_libraries(bench_multires PRIVATE shellspace)
target_include_directories(bench_multires PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_compile_definitions(bench_multires PRIVATE SHELLSPACE_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
                                                  SHELLSPACE_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")

# Building the mesh hierarchy: simultaneous decimation and exact subdivision levels.
add_executable(bench_hierarchy bench_hierarchy.cc)
target_link_libraries(bench_hierarchy PRIVATE shellspace benchmark::benchmark)
target_compile_definitions(bench_hierarchy PRIVATE SHELLSPACE_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
