# The SuiteSparse libraries shellspace links (CHOLMOD for sparse Cholesky, UMFPACK and
# KLU for sparse LU, and the ordering and support libraries they need), as the imported
# target shellspace::SuiteSparse. Debian's SuiteSparse 5 ships no CMake package, so
# this finds the headers and libraries directly. Included by the build and by the
# installed shellspaceConfig.cmake (consumers of the static library link these too).
# Sets SHELLSPACE_SUITESPARSE_FOUND, SHELLSPACE_SUITESPARSE_LIBRARIES and, when
# something is missing, SHELLSPACE_SUITESPARSE_MISSING.
set(SHELLSPACE_SUITESPARSE_FOUND TRUE)
set(SHELLSPACE_SUITESPARSE_MISSING)
set(SHELLSPACE_SUITESPARSE_LIBRARIES)
find_path(SUITESPARSE_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse)
if(NOT SUITESPARSE_INCLUDE_DIR)
  set(SHELLSPACE_SUITESPARSE_FOUND FALSE)
  list(APPEND SHELLSPACE_SUITESPARSE_MISSING cholmod.h)
endif()
foreach(lib cholmod umfpack klu btf amd colamd camd ccolamd suitesparseconfig)
  find_library(SUITESPARSE_${lib}_LIBRARY ${lib})
  if(SUITESPARSE_${lib}_LIBRARY)
    list(APPEND SHELLSPACE_SUITESPARSE_LIBRARIES ${SUITESPARSE_${lib}_LIBRARY})
  else()
    set(SHELLSPACE_SUITESPARSE_FOUND FALSE)
    list(APPEND SHELLSPACE_SUITESPARSE_MISSING lib${lib})
  endif()
endforeach()
if(SHELLSPACE_SUITESPARSE_FOUND AND NOT TARGET shellspace::SuiteSparse)
  add_library(shellspace::SuiteSparse INTERFACE IMPORTED)
  set_target_properties(shellspace::SuiteSparse PROPERTIES
    INTERFACE_INCLUDE_DIRECTORIES "${SUITESPARSE_INCLUDE_DIR}"
    INTERFACE_LINK_LIBRARIES "${SHELLSPACE_SUITESPARSE_LIBRARIES}")
endif()
