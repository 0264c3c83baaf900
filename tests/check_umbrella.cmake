# Fails unless include/shellspace/shellspace.h includes every public header
# (include/shellspace/*.h; the internal/ folder is not public). Run as
#   cmake -DINCLUDE_DIR=<repo>/include -P check_umbrella.cmake
file(READ "${INCLUDE_DIR}/shellspace/shellspace.h" umbrella)
file(GLOB headers RELATIVE "${INCLUDE_DIR}" "${INCLUDE_DIR}/shellspace/*.h")
set(missing "")
foreach(header IN LISTS headers)
  if(NOT header STREQUAL "shellspace/shellspace.h")
    string(FIND "${umbrella}" "#include \"${header}\"" at)
    if(at EQUAL -1)
      list(APPEND missing "${header}")
    endif()
  endif()
endforeach()
if(missing)
  message(FATAL_ERROR "shellspace/shellspace.h does not include: ${missing}")
endif()
