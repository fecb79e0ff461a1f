# A user's project: finds the obstab package and links obstab::obstab. Built by the ctest tests
# package.consumer against a staging install and package.build_tree against the build tree
# (tests/package/CMakeLists.txt).
cmake_minimum_required(VERSION 3.18)
project(obstab_consumer LANGUAGES CXX)

find_package(obstab 0.1 REQUIRED)
# The test passes the staging prefix (or the build tree): make sure we found that one. C++17
# comes with obstab::obstab (a compile feature of its targets).
if(DEFINED OBSTAB_EXPECTED_PREFIX)
  file(REAL_PATH "${obstab_DIR}" _found)
  file(REAL_PATH "${OBSTAB_EXPECTED_PREFIX}" _expected)
  string(FIND "${_found}/" "${_expected}/" _at)
  if(NOT _at EQUAL 0)
    message(FATAL_ERROR "found obstab in ${obstab_DIR}, expected under ${OBSTAB_EXPECTED_PREFIX}")
  endif()
endif()

add_executable(obstab_consumer main.cpp)
target_link_libraries(obstab_consumer PRIVATE obstab::obstab)
target_compile_options(obstab_consumer PRIVATE -Wall -Wextra -Wpedantic -Werror)
enable_testing()
add_test(NAME consumer COMMAND obstab_consumer)
