# Complete programs that use the library: the README's example, and two that put
# shellspace's energy terms into their own Ceres problem (docs/embedding.md). Each test
# runs the program on a shipped mesh with the tolerances it must meet; the program exits
# non-zero when the solve does not converge or a target is missed.
foreach(example readme_example deform_handles fit_template)
  add_executable(example_${example} ${example}.cc)
  target_link_libraries(example_${example} PRIVATE shellspace::shellspace)
  target_compile_options(example_${example} PRIVATE -Wall -Wextra)
endforeach()

if(SHELLSPACE_BUILD_TESTS)
  add_test(NAME example_readme COMMAND example_readme_example ${PROJECT_SOURCE_DIR}/data)
  # The README shows readme_example.cc verbatim: this test fails when they drift apart.
  add_test(NAME example_readme_in_sync
           COMMAND ${CMAKE_COMMAND} -DREADME=${PROJECT_SOURCE_DIR}/README.md
                   -DEXAMPLE=${CMAKE_CURRENT_SOURCE_DIR}/readme_example.cc
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/readme_in_sync.cmake)
  add_test(NAME example_deform_handles
           COMMAND example_deform_handles ${PROJECT_SOURCE_DIR}/data/plate.obj --max-handle-error 1e-4)
  add_test(NAME example_fit_template
           COMMAND example_fit_template ${PROJECT_SOURCE_DIR}/data/plate.obj ${PROJECT_SOURCE_DIR}/data/plate_bent.obj
                   --max-error 1e-2)
endif()
