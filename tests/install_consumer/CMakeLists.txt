# An outside project that uses the installed shellspace package, as a user would.
cmake_minimum_required(VERSION 3.18)
project(shellspace_consumer LANGUAGES CXX)

find_package(shellspace 0.1 CONFIG REQUIRED)
message(STATUS "shellspace package: ${shellspace_DIR}")

add_executable(consumer consumer.cc)
target_link_libraries(consumer PRIVATE shellspace::shellspace)
