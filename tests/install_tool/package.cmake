# ctest script: builds the Debian packages of the existing build (cpack -G DEB into a
# temporary folder; nothing is compiled) and checks their file lists (dpkg-deb -c) and
# control fields (dpkg-deb -f). Says "skipped" (the test's SKIP_REGULAR_EXPRESSION)
# without dpkg-deb or dpkg-shlibdeps.
#   cmake -DBUILD_DIR=... -DWORK_DIR=... -DCPACK=... -DMAN_PAGE=ON|OFF -DPYTHON_MODULE=ON|OFF -P package.cmake
foreach(var BUILD_DIR WORK_DIR CPACK MAN_PAGE PYTHON_MODULE)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "package.cmake: -D${var}= is required")
  endif()
endforeach()
find_program(DPKG_DEB dpkg-deb)
find_program(DPKG_SHLIBDEPS dpkg-shlibdeps)
if(NOT DPKG_DEB OR NOT DPKG_SHLIBDEPS)
  message(STATUS "skipped: dpkg-deb or dpkg-shlibdeps (Debian: dpkg-dev) not found")  # SKIP_REGULAR_EXPRESSION
  return()
endif()
file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR})
include(${CMAKE_CURRENT_LIST_DIR}/expect.cmake)

# CPACK_CMAKE_GENERATOR=Ninja: CPack first builds the generator's "preinstall" target,
# which with Makefiles builds all; a test packages the build as it is (Ninja has none).
execute_process(COMMAND ${CPACK} -G DEB -B ${WORK_DIR} --config ${BUILD_DIR}/CPackConfig.cmake
                        -D CPACK_CMAKE_GENERATOR=Ninja
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
message(STATUS "cpack (exit ${rc}):\n${out}${err}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "cpack failed (${rc})")
endif()

function(deb name var)
  file(GLOB found ${WORK_DIR}/${name}_*.deb)
  list(LENGTH found n)
  if(NOT n EQUAL 1)
    message(FATAL_ERROR "expected one ${name}_*.deb in ${WORK_DIR}, found ${n}: ${found}")
  endif()
  set(${var} ${found} PARENT_SCOPE)
endfunction()

# ${var}_files: the package's paths (./usr/...), one per line; ${var}_depends: its Depends.
function(inspect file var)
  execute_process(COMMAND ${DPKG_DEB} -c ${file} OUTPUT_VARIABLE listing RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "dpkg-deb -c ${file} failed")
  endif()
  string(REGEX REPLACE "[^\n]* \\./" "./" paths "${listing}")
  string(REGEX REPLACE " -> [^\n]*" "" paths "${paths}")
  execute_process(COMMAND ${DPKG_DEB} -f ${file} Depends OUTPUT_VARIABLE depends RESULT_VARIABLE rc
                  OUTPUT_STRIP_TRAILING_WHITESPACE)
  message(STATUS "${file}:\n${paths}Depends: ${depends}")
  set(${var}_files "\n${paths}" PARENT_SCOPE)
  set(${var}_depends "${depends}" PARENT_SCOPE)
endfunction()

deb(shellspace tool)
deb(shellspace-dev dev)
inspect(${tool} tool)
inspect(${dev} dev)

set(tool_paths ./usr/bin/shellspace ./usr/share/shellspace/render.py ./usr/share/shellspace/data/plate.obj
    ./usr/share/shellspace/data/collection/shapes.txt ./usr/share/shellspace/data/scenes/interpolate_plate.json
    ./usr/share/bash-completion/completions/shellspace ./usr/share/doc/shellspace/README.md)
if(MAN_PAGE)
  list(APPEND tool_paths ./usr/share/man/man1/shellspace.1.gz)
endif()
if(PYTHON_MODULE)
  # The Python module at Debian's path of its python3's modules, not the prefix's
  # site-packages of `cmake --install`.
  list(APPEND tool_paths ./usr/lib/python3/dist-packages/shellspace/__init__.py
       ./usr/lib/python3/dist-packages/shellspace/__init__.pyi ./usr/lib/python3/dist-packages/shellspace/py.typed)
  string(REGEX MATCH "\n\\./usr/lib/python3/dist-packages/shellspace/_shellspace[^\n/]*\\.so\n" module
               "${tool_files}")
  if(NOT module)
    message(FATAL_ERROR "shellspace's files: no ./usr/lib/python3/dist-packages/shellspace/_shellspace*.so")
  endif()
  expect_lacks("shellspace's files" "${tool_files}" "site-packages")
endif()
foreach(p ${tool_paths})
  expect_contains("shellspace's files" "${tool_files}" "\n${p}\n")
endforeach()
expect_lacks("shellspace's files" "${tool_files}" "./usr/include")
expect_lacks("shellspace's files" "${tool_files}" "libshellspace.a")
# The executable's libraries (dpkg-shlibdeps) and render's Python and three.js.
foreach(d libc6 libstdc++6 libcholmod libgoogle-glog python3-matplotlib python3-numpy libjs-three)
  expect_contains("shellspace's Depends" "${tool_depends}" "${d}")
endforeach()

foreach(p ./usr/include/shellspace/embedding.h ./usr/lib/libshellspace.a ./usr/lib/cmake/shellspace/shellspaceConfig.cmake)
  expect_contains("shellspace-dev's files" "${dev_files}" "\n${p}\n")
endforeach()
expect_lacks("shellspace-dev's files" "${dev_files}" "./usr/bin/")
foreach(d libceres-dev libeigen3-dev libsuitesparse-dev)
  expect_contains("shellspace-dev's Depends" "${dev_depends}" "${d}")
endforeach()
# Nothing outside /usr.
foreach(files tool_files dev_files)
  string(REGEX MATCHALL "\n\\./[^u\n][^\n]*" outside "${${files}}")
  if(outside)
    message(FATAL_ERROR "files outside /usr: ${outside}")
  endif()
endforeach()
file(REMOVE_RECURSE ${WORK_DIR})
