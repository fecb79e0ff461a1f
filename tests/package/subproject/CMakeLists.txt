# A user's project that adds the obstab sources with add_subdirectory and links one layer,
# obstab::io. Built by the ctest test package.subproject (tests/package/CMakeLists.txt).
cmake_minimum_required(VERSION 3.18)
project(obstab_subproject LANGUAGES CXX)

if(NOT OBSTAB_SOURCE_DIR)
  message(FATAL_ERROR "pass -DOBSTAB_SOURCE_DIR=<obstab source directory>")
endif()
add_subdirectory(${OBSTAB_SOURCE_DIR} obstab EXCLUDE_FROM_ALL)

# As a subproject obstab builds its libraries only: no tests, CLI, examples or -Werror, and it
# does not look for the CLI's and the tests' dependencies.
foreach(option OBSTAB_BUILD_TESTS OBSTAB_BUILD_CLI OBSTAB_BUILD_EXAMPLES OBSTAB_WERROR)
  if(${option})
    message(FATAL_ERROR "${option} is ON in a subproject build; expected OFF by default")
  endif()
endforeach()
foreach(package CLI11 Catch2)
  if(DEFINED CACHE{${package}_DIR})
    message(FATAL_ERROR "obstab as a subproject searched for ${package}")
  endif()
endforeach()
if(TARGET obstab_cli OR TARGET obstab_tests)
  message(FATAL_ERROR "obstab as a subproject defined the CLI or the tests")
endif()
foreach(target obstab::obstab obstab::core obstab::io obstab::pmsm obstab::im obstab::sim
               obstab::tune obstab::testing)
  if(NOT TARGET ${target})
    message(FATAL_ERROR "obstab as a subproject did not define ${target}")
  endif()
endforeach()

add_executable(obstab_subproject main.cpp)
target_link_libraries(obstab_subproject PRIVATE obstab::io)
target_compile_options(obstab_subproject PRIVATE -Wall -Wextra -Wpedantic -Werror)
enable_testing()
add_test(NAME subproject COMMAND obstab_subproject)
