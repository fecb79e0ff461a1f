# A drive team's own stability tests: finds the installed obstab package and Catch2 v2, reads the
# motor and the observer gains from TOML files with obstab's configuration API, and asserts margins
# with the matchers of obstab/testing.hpp. Built and run by the ctest test package.consumer_tests
# against a staging install (tests/package/CMakeLists.txt); on its own:
#   cmake -S examples/consumer-tests -B build-ct -DCMAKE_PREFIX_PATH=<obstab prefix>
#   cmake --build build-ct && ctest --test-dir build-ct
cmake_minimum_required(VERSION 3.18)
project(obstab_consumer_tests LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(obstab 0.1 REQUIRED)
find_package(Catch2 2 REQUIRED)

add_executable(drive_stability_tests test_drive_stability.cpp)
target_link_libraries(drive_stability_tests PRIVATE obstab::obstab Catch2::Catch2)
target_compile_options(drive_stability_tests PRIVATE -Wall -Wextra -Wpedantic -Werror)
target_compile_definitions(drive_stability_tests PRIVATE
                           DRIVE_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")

enable_testing()
# The drive's requirements: all must hold.
add_test(NAME drive.requirements COMMAND drive_stability_tests)
# The deliberately bad gain set (hidden tag [.bad]): the run must fail, and its Catch2 output must
# name the unstable speed interval of (38) and the worst eigenvalue.
add_test(NAME drive.bad_gains_are_caught COMMAND drive_stability_tests "[bad]")
set_tests_properties(drive.bad_gains_are_caught PROPERTIES
  PASS_REGULAR_EXPRESSION "FAILS: Re\\(lambda\\) > -1 rad/s for speed in \\[0\\.1, 0\\.35[0-9]*\\] p\\.u\\..*worst eigenvalue.*test cases: 1 \\| 1 failed")
