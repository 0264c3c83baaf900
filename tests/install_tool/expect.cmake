# Checks shared by run.cmake and package.cmake: fail unless `text` holds `needle`
# (expect_contains) or unless it does not (expect_lacks).
function(expect_contains what text needle)
  string(FIND "${text}" "${needle}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "${what}: expected '${needle}' in:\n${text}")
  endif()
endfunction()

function(expect_lacks what text needle)
  string(FIND "${text}" "${needle}" at)
  if(NOT at EQUAL -1)
    message(FATAL_ERROR "${what}: unexpected '${needle}' in:\n${text}")
  endif()
endfunction()
