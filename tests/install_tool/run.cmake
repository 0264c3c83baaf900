# ctest script: installs the tool (component shellspace_runtime) into a temporary
# prefix, moves the prefix elsewhere (the tool finds its files relative to itself), and
# runs the installed tool from an unrelated working directory: --version, energy, the
# built-in example of interpolate, render of its output, run of an installed scene,
# run --check of every installed scene; the bash completion and the man page; and the
# one-line error of a tool whose shared files are missing.
#   cmake -DBUILD_DIR=... -DWORK_DIR=... -DSOURCE_DIR=... -DVERSION=... -DMAN_PAGE=ON|OFF
#         -P run.cmake
foreach(var BUILD_DIR WORK_DIR SOURCE_DIR VERSION MAN_PAGE)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "run.cmake: -D${var}= is required")
  endif()
endforeach()
file(REMOVE_RECURSE ${WORK_DIR})
set(staged ${WORK_DIR}/staged)
set(prefix ${WORK_DIR}/moved/prefix)
set(elsewhere ${WORK_DIR}/elsewhere)
set(tool ${prefix}/bin/shellspace)
set(share ${prefix}/share/shellspace)
file(MAKE_DIRECTORY ${elsewhere} ${WORK_DIR}/moved)
include(${CMAKE_CURRENT_LIST_DIR}/expect.cmake)

# Runs a command in ${elsewhere}; fails unless it exits with `expect` (0 unless given
# as EXPECT N); sets ${name}_out and ${name}_err.
function(step name)
  cmake_parse_arguments(PARSE_ARGV 1 arg "" "EXPECT" "COMMAND")
  if(NOT DEFINED arg_EXPECT)
    set(arg_EXPECT 0)
  endif()
  execute_process(COMMAND ${arg_COMMAND} WORKING_DIRECTORY ${elsewhere}
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  message(STATUS "${name} (exit ${rc}):\n${out}${err}")
  if(NOT rc STREQUAL arg_EXPECT)
    message(FATAL_ERROR "${name}: exit ${rc}, expected ${arg_EXPECT}")
  endif()
  set(${name}_out "${out}" PARENT_SCOPE)
  set(${name}_err "${err}" PARENT_SCOPE)
endfunction()

function(expect_file path)
  if(NOT EXISTS ${path})
    message(FATAL_ERROR "missing: ${path}")
  endif()
  file(SIZE ${path} size)
  if(size EQUAL 0)
    message(FATAL_ERROR "empty: ${path}")
  endif()
endfunction()

step(install COMMAND ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${staged} --component shellspace_runtime)
file(RENAME ${staged} ${prefix})
foreach(f bin/shellspace share/shellspace/render.py share/shellspace/data/plate.obj
          share/shellspace/data/collection/shapes.txt share/shellspace/data/scenes/energy_plate.json
          share/bash-completion/completions/shellspace share/doc/shellspace/README.md
          share/doc/shellspace/docs/cli.md)
  expect_file(${prefix}/${f})
endforeach()
# (Its lib/ holds only the Debian package's copy of the Python module, python3/dist-packages.)
if(EXISTS ${prefix}/include OR EXISTS ${prefix}/lib/libshellspace.a OR EXISTS ${prefix}/lib/cmake)
  message(FATAL_ERROR "the runtime component holds development files")
endif()
file(GLOB lib_entries RELATIVE ${prefix}/lib ${prefix}/lib/*)
if(lib_entries AND NOT lib_entries STREQUAL "python3")
  message(FATAL_ERROR "the runtime component's lib/ holds ${lib_entries}, expected python3/dist-packages only")
endif()

# The tool has no source path compiled in for its data or its renderer.
string(REGEX REPLACE "([][+.*?()^$|\\])" "\\\\\\1" source_pattern "${SOURCE_DIR}")
file(STRINGS ${tool} strings REGEX "${source_pattern}")
foreach(forbidden ${SOURCE_DIR}/data ${SOURCE_DIR}/scripts)
  expect_lacks("the installed tool's strings" "${strings}" "${forbidden}")
endforeach()

step(version COMMAND ${tool} --version)
expect_contains(--version "${version_out}" "shellspace ${VERSION}")

step(energy COMMAND ${tool} energy ${share}/data/plate.obj ${share}/data/plate_rolled.obj --json)
string(JSON total GET "${energy_out}" total)
if(NOT total GREATER 0)
  message(FATAL_ERROR "energy: total ${total}, expected > 0")
endif()

# Without shapes: the built-in example, on the installed meshes.
step(interpolate COMMAND ${tool} interpolate --out path --quiet)
expect_contains(interpolate "${interpolate_err}" "example: interpolate ${share}/data/plate.obj ${share}/data/plate_bent.obj")
expect_file(${elsewhere}/path/summary.json)

step(render COMMAND ${tool} render path)
foreach(f strip.png dissipation.png view.html dissipation.csv)
  expect_file(${elsewhere}/path/${f})
endforeach()

# A scene's mesh paths are relative to the scene file.
step(run COMMAND ${tool} run ${share}/data/scenes/energy_plate.json --json)
string(JSON scene_total GET "${run_out}" total)
if(NOT scene_total GREATER 0)
  message(FATAL_ERROR "run: total ${scene_total}, expected > 0")
endif()
file(GLOB scenes ${share}/data/scenes/*.json)
list(LENGTH scenes count)
if(count LESS 5)
  message(FATAL_ERROR "only ${count} installed scenes")
endif()
foreach(scene IN LISTS scenes)
  step(check COMMAND ${tool} run --check ${scene})
endforeach()

# Bash completion: complete WORDS... (the last being completed) and compare the replies.
function(expect_completion expected)
  string(JOIN " " words ${ARGN})
  list(LENGTH ARGN n)
  set(script ". ${prefix}/share/bash-completion/completions/shellspace; COMP_WORDS=(shellspace ${words}); COMP_CWORD=${n}; _shellspace; echo \"\${COMPREPLY[*]}\"")
  execute_process(COMMAND bash -c "${script}" WORKING_DIRECTORY ${elsewhere}
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err OUTPUT_STRIP_TRAILING_WHITESPACE)
  if(NOT rc EQUAL 0 OR NOT out STREQUAL "${expected}")
    message(FATAL_ERROR "completion of '${words}': '${out}' (exit ${rc}: ${err}), expected '${expected}'")
  endif()
endfunction()
expect_completion("interpolate" inter)
expect_completion("" comp)  # the hidden completion command is not offered
expect_completion("--steps" interpolate --ste)
expect_completion("membrane" energy --terms mem)
expect_completion("path" render pat)  # file names

if(MAN_PAGE)
  set(page ${prefix}/share/man/man1/shellspace.1.gz)
  expect_file(${page})
  execute_process(COMMAND gzip -dc ${page} OUTPUT_VARIABLE man RESULT_VARIABLE rc)
  expect_contains("man page" "${man}" ".TH SHELLSPACE")
  expect_contains("man page" "${man}" "interpolate")
  expect_contains("man page" "${man}" "share/shellspace/data")
  expect_lacks("man page" "${man}" "${BUILD_DIR}")
endif()

# The executable alone, without its shared files: one line naming what is missing.
file(MAKE_DIRECTORY ${WORK_DIR}/alone/bin)
file(COPY ${tool} DESTINATION ${WORK_DIR}/alone/bin)
step(alone_interpolate EXPECT 1 COMMAND ${WORK_DIR}/alone/bin/shellspace interpolate --out alone --quiet)
expect_contains("alone interpolate" "${alone_interpolate_err}" "${WORK_DIR}/alone/share/shellspace/data/plate.obj is missing")
step(alone_render EXPECT 1 COMMAND ${WORK_DIR}/alone/bin/shellspace render path)
expect_contains("alone render" "${alone_render_err}" "${WORK_DIR}/alone/share/shellspace/render.py is missing")
file(REMOVE_RECURSE ${WORK_DIR})
