cmake_minimum_required(VERSION 3.18)
project(obstab VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Small-signal stability analysis of sensorless motor-drive observers")

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(OBSTAB_WERROR "Treat compiler warnings as errors" OFF)
option(OBSTAB_BUILD_TESTS "Build the Catch2 test suite" ON)
option(OBSTAB_BUILD_EXAMPLES "Build the examples" ON)
option(OBSTAB_BUILD_BENCH "Build the Google Benchmark programs under tests/bench" OFF)
option(OBSTAB_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(OBSTAB_FUZZ "With OBSTAB_SANITIZE and clang: build the libFuzzer targets of tests/fuzz" OFF)
option(BUILD_SHARED_LIBS "Build libobstab as a shared library (default: static)" OFF)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(fmt REQUIRED)
include(cmake/obstabNLopt.cmake)
obstab_find_nlopt()  # -> OBSTAB_NLOPT_TARGET (see cmake/obstabNLopt.cmake)
find_package(CLI11 REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
# libmatio (Debian libmatio-dev) for --format mat.
find_package(PkgConfig REQUIRED)
pkg_check_modules(MATIO REQUIRED matio)

add_library(obstab_warnings INTERFACE)
target_compile_options(obstab_warnings INTERFACE -Wall -Wextra -Wpedantic
                       $<$<BOOL:${OBSTAB_WERROR}>:-Werror>)
if(OBSTAB_SANITIZE)
  # OBSTAB_SANITIZE_FLAGS is also given to the package test's consumer project (tests/package),
  # which links the instrumented static libobstab.
  set(OBSTAB_SANITIZE_FLAGS -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  if(OBSTAB_FUZZ)
    if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
      message(FATAL_ERROR "OBSTAB_FUZZ=ON needs clang (libFuzzer); CMAKE_CXX_COMPILER is ${CMAKE_CXX_COMPILER}")
    endif()
    # Coverage instrumentation for libFuzzer in every object; only the fuzz targets link
    # libFuzzer itself (-fsanitize=fuzzer). The other programs get the sanitizer runtime's no-op
    # coverage callbacks.
    list(APPEND OBSTAB_SANITIZE_FLAGS -fsanitize=fuzzer-no-link)
  endif()
  add_compile_options(${OBSTAB_SANITIZE_FLAGS})
  add_link_options(-fsanitize=address,undefined)
  # GCC 12 reports false -Wmaybe-uninitialized inside libstdc++ (std::regex, std::function) when
  # the sanitizers are on (GCC documents that -fsanitize can cause such false positives); it made
  # -Werror fail on tests/test_main.cpp. The warning stays on in the other presets.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    add_compile_options(-Wno-maybe-uninitialized)
  endif()
elseif(OBSTAB_FUZZ)
  message(FATAL_ERROR "OBSTAB_FUZZ=ON needs OBSTAB_SANITIZE=ON (use the asan preset)")
endif()

# The library: every .cpp under src/ except the command-line front end in src/cli/.
file(GLOB_RECURSE OBSTAB_LIB_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/*.cpp)
list(FILTER OBSTAB_LIB_SOURCES EXCLUDE REGEX "/src/cli/")
# The simulation scenarios of scenarios/pmsm and scenarios/im, embedded in the library for
# `obstab simulate --scenario NAME` and sim::embedded_scenario (cmake/embed_files.cmake).
set(OBSTAB_EMBEDDED_SCENARIOS "")
foreach(drive pmsm im)
  file(GLOB _scenario_files CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/scenarios/${drive}/*.toml)
  set(_out ${PROJECT_BINARY_DIR}/generated/${drive}_scenarios.cpp)
  add_custom_command(OUTPUT ${_out}
    COMMAND ${CMAKE_COMMAND} -DOUTPUT=${_out} -DDIR=${PROJECT_SOURCE_DIR}/scenarios/${drive}
            -DPATTERN=*.toml -DNAMESPACE=obstab::sim::detail -DFUNCTION=${drive}_scenario_files
            -P ${PROJECT_SOURCE_DIR}/cmake/embed_files.cmake
    DEPENDS ${_scenario_files} ${PROJECT_SOURCE_DIR}/cmake/embed_files.cmake
    COMMENT "Embedding scenarios/${drive}/*.toml")
  list(APPEND OBSTAB_EMBEDDED_SCENARIOS ${_out})
endforeach()
add_library(obstab ${OBSTAB_LIB_SOURCES} ${OBSTAB_EMBEDDED_SCENARIOS})
add_library(obstab::obstab ALIAS obstab)
target_include_directories(obstab PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# Public: Eigen (in the headers). Private: fmt, toml++, NLopt, libmatio (compiled libraries: a static
# libobstab exports them as link-only dependencies, found again by obstabConfig.cmake) and the
# header-only nlohmann_json (build only). Keep nlopt.hpp, toml++ and nlohmann out of the public
# headers; a header that needs one makes it a PUBLIC dependency here and in obstabConfig.cmake.in.
target_link_libraries(obstab
  PUBLIC Eigen3::Eigen
  PRIVATE $<BUILD_INTERFACE:obstab_warnings> fmt::fmt tomlplusplus::tomlplusplus
          $<BUILD_INTERFACE:nlohmann_json::nlohmann_json> ${OBSTAB_NLOPT_TARGET} ${MATIO_LINK_LIBRARIES})
set_target_properties(obstab PROPERTIES POSITION_INDEPENDENT_CODE ON
                      VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
# Headers (nearly) every library source includes, parsed once into a precompiled header instead of
# once per source (build only, not exported; saves about 1-2 s of CPU per source, twice in CI).
target_precompile_headers(obstab PRIVATE <complex> <string> <vector> <Eigen/Core> <Eigen/Eigenvalues>
                          <fmt/format.h>)
get_target_property(_obstab_type obstab TYPE)
if(_obstab_type STREQUAL "STATIC_LIBRARY")
  set(OBSTAB_STATIC ON)
else()
  set(OBSTAB_STATIC OFF)
endif()
configure_file(cmake/version.hpp.in ${PROJECT_BINARY_DIR}/include/obstab/version.hpp @ONLY)

# The command-line tool: src/cli/main.cpp, plus every other src/cli/*.cpp (the shared machinery
# cli.cpp and the modules' <module>_commands.cpp) in an internal static library that the CLI
# tests (tests/cli/test_cli.cpp) link as well. Not installed, not exported.
file(GLOB_RECURSE OBSTAB_CLI_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/cli/*.cpp)
# The gnuplot scripts of analysis/, embedded for `obstab reproduce` (cmake/embed_files.cmake).
file(GLOB OBSTAB_ANALYSIS_SCRIPTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/analysis/*.gp)
set(OBSTAB_EMBEDDED_SCRIPTS ${PROJECT_BINARY_DIR}/generated/analysis_scripts.cpp)
add_custom_command(OUTPUT ${OBSTAB_EMBEDDED_SCRIPTS}
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${OBSTAB_EMBEDDED_SCRIPTS} -DDIR=${PROJECT_SOURCE_DIR}/analysis
          -P ${PROJECT_SOURCE_DIR}/cmake/embed_files.cmake
  DEPENDS ${OBSTAB_ANALYSIS_SCRIPTS} ${PROJECT_SOURCE_DIR}/cmake/embed_files.cmake
  COMMENT "Embedding analysis/*.gp")
list(FILTER OBSTAB_CLI_SOURCES EXCLUDE REGEX "/src/cli/main\\.cpp$")
add_library(obstab_cli_core STATIC ${OBSTAB_CLI_SOURCES} ${OBSTAB_EMBEDDED_SCRIPTS})
target_include_directories(obstab_cli_core PUBLIC ${PROJECT_SOURCE_DIR}/src/cli
                           PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(obstab_cli_core PUBLIC obstab CLI11::CLI11 nlohmann_json::nlohmann_json
                      fmt::fmt tomlplusplus::tomlplusplus PRIVATE obstab_warnings)
# CLI11 and nlohmann_json (src/cli/cli.hpp) in every command source: one precompiled header.
target_precompile_headers(obstab_cli_core PRIVATE <CLI/CLI.hpp> <nlohmann/json.hpp> <fmt/format.h>
                          <Eigen/Core> <Eigen/Eigenvalues> <string> <vector>)
add_executable(obstab_cli src/cli/main.cpp)
set_target_properties(obstab_cli PROPERTIES OUTPUT_NAME obstab
                      INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
target_link_libraries(obstab_cli PRIVATE obstab_cli_core obstab_warnings)

# Installation and the exported CMake package: find_package(obstab) -> obstab::obstab.
install(TARGETS obstab EXPORT obstabTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS obstab_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/obstab DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${PROJECT_BINARY_DIR}/include/obstab/version.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/obstab)
install(EXPORT obstabTargets NAMESPACE obstab:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/obstab)
configure_package_config_file(cmake/obstabConfig.cmake.in ${PROJECT_BINARY_DIR}/obstabConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/obstab)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/obstabConfigVersion.cmake COMPATIBILITY SameMajorVersion)
install(FILES ${PROJECT_BINARY_DIR}/obstabConfig.cmake ${PROJECT_BINARY_DIR}/obstabConfigVersion.cmake
              cmake/obstabNLopt.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/obstab)
install(FILES LICENSE DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/obstab)

if(OBSTAB_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(OBSTAB_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
