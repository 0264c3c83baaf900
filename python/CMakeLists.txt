# The Python module `shellspace` (pybind11, numpy): the package folder
# ${CMAKE_CURRENT_BINARY_DIR}/shellspace holds __init__.py, the stubs and the compiled
# _shellspace module, so PYTHONPATH=build/python makes `import shellspace` work from the
# build, and `cmake --install` puts the same folder into the prefix's site-packages.
set(SHELLSPACE_PYTHON_PACKAGE ${CMAKE_CURRENT_BINARY_DIR}/shellspace)

# The static library linked into a shared module needs position-independent code.
set_target_properties(shellspace PROPERTIES POSITION_INDEPENDENT_CODE ON)

pybind11_add_module(shellspace_python
  src/module.cc
  src/convert.cc
  src/energy.cc
  src/geodesics.cc
  src/transport.cc
  src/collections.cc
  src/pga.cc
  src/spline.cc)
# The summaries' builders and the other internal headers are included by their layer.
target_include_directories(shellspace_python PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(shellspace_python PRIVATE shellspace nlohmann_json::nlohmann_json)
target_compile_options(shellspace_python PRIVATE -Wall -Wextra)
set_target_properties(shellspace_python PROPERTIES
  OUTPUT_NAME _shellspace
  LIBRARY_OUTPUT_DIRECTORY ${SHELLSPACE_PYTHON_PACKAGE})

# The pure-Python part and the stubs, copied next to the compiled module.
set(SHELLSPACE_PYTHON_FILES __init__.py __init__.pyi py.typed)
foreach(file ${SHELLSPACE_PYTHON_FILES})
  configure_file(shellspace/${file} ${SHELLSPACE_PYTHON_PACKAGE}/${file} COPYONLY)
endforeach()

# Into the prefix's lib/python3.X/site-packages, where a python3 of that prefix (or a
# venv there, or PYTHONPATH) looks; component shellspace_python. (Debian's own scheme,
# local/lib/python3/dist-packages, is for its system interpreter only.)
set(SHELLSPACE_PYTHON_SITE lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/site-packages)
set(SHELLSPACE_PYTHON_INSTALL_DIR ${SHELLSPACE_PYTHON_SITE} CACHE STRING
    "Where cmake --install puts the Python package, relative to the prefix")
install(TARGETS shellspace_python LIBRARY DESTINATION ${SHELLSPACE_PYTHON_INSTALL_DIR}/shellspace
        COMPONENT shellspace_python)
foreach(file ${SHELLSPACE_PYTHON_FILES})
  install(FILES shellspace/${file} DESTINATION ${SHELLSPACE_PYTHON_INSTALL_DIR}/shellspace COMPONENT shellspace_python)
endforeach()
# The Debian package's copy, at Debian's path for modules of its python3,
# /usr/lib/python3/dist-packages: in the tool's component (package shellspace) but out
# of a full `cmake --install`, which keeps the prefix's site-packages above. CPack
# installs component by component, so the .deb gets this one and not that.
set(SHELLSPACE_PYTHON_DEBIAN_DIR lib/python3/dist-packages/shellspace)
install(TARGETS shellspace_python LIBRARY DESTINATION ${SHELLSPACE_PYTHON_DEBIAN_DIR}
        COMPONENT shellspace_runtime EXCLUDE_FROM_ALL)
foreach(file ${SHELLSPACE_PYTHON_FILES})
  install(FILES shellspace/${file} DESTINATION ${SHELLSPACE_PYTHON_DEBIAN_DIR} COMPONENT shellspace_runtime
          EXCLUDE_FROM_ALL)
endforeach()

if(SHELLSPACE_BUILD_TESTS)
  # pytest with the interpreter the module was built for, on the built package; the
  # comparisons with the command-line tool skip where it is not built.
  # The library's values of what the tool does not print (gradients, per-vertex data).
  add_executable(shellspace_python_reference tests/reference_values.cc)
  target_link_libraries(shellspace_python_reference PRIVATE shellspace nlohmann_json::nlohmann_json)
  set(SHELLSPACE_PYTHON_TEST_ENV
      "SHELLSPACE_REFERENCE=$<TARGET_FILE:shellspace_python_reference>"
      "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR}" "SHELLSPACE_DATA=${PROJECT_SOURCE_DIR}/data"
      "SHELLSPACE_EXAMPLES=${PROJECT_SOURCE_DIR}/examples/python" "MPLBACKEND=Agg")
  if(TARGET shellspace_cli)
    list(APPEND SHELLSPACE_PYTHON_TEST_ENV "SHELLSPACE_CLI=$<TARGET_FILE:shellspace_cli>")
  endif()
  add_test(NAME python
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python PROPERTIES ENVIRONMENT "${SHELLSPACE_PYTHON_TEST_ENV}" TIMEOUT 600)
endif()
