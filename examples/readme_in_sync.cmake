# cmake -DREADME=README.md -DEXAMPLE=examples/readme_example.cc -P readme_in_sync.cmake
# Fails unless the README contains the example program verbatim, as one ```cpp block.
file(READ "${README}" readme)
file(READ "${EXAMPLE}" example)
string(FIND "${readme}" "```cpp\n${example}```" position)
if(position EQUAL -1)
  message(FATAL_ERROR "${README} does not show ${EXAMPLE} verbatim in a ```cpp block: copy the file into it")
endif()
