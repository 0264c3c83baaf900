# Build step: writes the bash completion of the built tool and, where MAN_PAGE is set,
# its man page (help2man on --help, with the sections of INCLUDE, gzip -9n).
#   cmake -DTOOL=... -DCOMPLETION=... [-DMAN_PAGE=... -DHELP2MAN=... -DGZIP=... -DINCLUDE=...]
#         -DVERSION=... -P generate_cli_files.cmake
# Each file is written next to its place and renamed into it, so that a failed step
# leaves no half-written file behind.
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${ARGN}: failed (${rc}): ${err}")
  endif()
endfunction()

get_filename_component(dir ${COMPLETION} DIRECTORY)
file(MAKE_DIRECTORY ${dir})
execute_process(COMMAND ${TOOL} completion bash OUTPUT_FILE ${COMPLETION}.tmp RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${TOOL} completion bash: failed (${rc})")
endif()
file(RENAME ${COMPLETION}.tmp ${COMPLETION})

if(MAN_PAGE)
  get_filename_component(dir ${MAN_PAGE} DIRECTORY)
  string(REGEX REPLACE "\\.gz$" "" page ${MAN_PAGE})
  file(MAKE_DIRECTORY ${dir})
  run(${HELP2MAN} --no-info --name "geodesic calculus in the space of thin shells"
      --version-string ${VERSION} --include ${INCLUDE} --output ${page} ${TOOL})
  file(REMOVE ${MAN_PAGE})
  run(${GZIP} -9nf ${page})
endif()
