cmake_minimum_required(VERSION 3.18)
project(obstab VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Small-signal stability analysis of sensorless motor-drive observers")

# The C++ standard is a compile feature of the library targets (cxx_std_17, public: consumers get
# it too); the targets of this project compile without GNU extensions.
set(CMAKE_CXX_EXTENSIONS OFF)

# Tests, the command-line tool, the examples and -Werror default to ON only when obstab is the
# top-level project; a project that adds obstab with add_subdirectory gets the libraries only.
if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(OBSTAB_TOP_LEVEL ON)
else()
  set(OBSTAB_TOP_LEVEL OFF)
endif()
if(OBSTAB_TOP_LEVEL)
  set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
  if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
    set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
  endif()
endif()
option(OBSTAB_WERROR "Treat compiler warnings as errors" ${OBSTAB_TOP_LEVEL})
option(OBSTAB_BUILD_CLI "Build the obstab command-line tool (needs CLI11)" ${OBSTAB_TOP_LEVEL})
option(OBSTAB_BUILD_TESTS "Build the test suite (needs Catch2 and OBSTAB_BUILD_CLI)" ${OBSTAB_TOP_LEVEL})
option(OBSTAB_BUILD_EXAMPLES "Build the examples" ${OBSTAB_TOP_LEVEL})
option(OBSTAB_BUILD_PYTHON "Build the Python package obstab (python/: pybind11-dev, python3-dev, python3-numpy; needs OBSTAB_BUILD_CLI)" OFF)
option(OBSTAB_BUILD_BENCH "Build the Google Benchmark programs under tests/bench" OFF)
option(OBSTAB_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(OBSTAB_FUZZ "With OBSTAB_SANITIZE and clang: build the libFuzzer targets of tests/fuzz" OFF)
option(BUILD_SHARED_LIBS "Build the obstab libraries as shared libraries (default: static)" OFF)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(fmt REQUIRED)
include(cmake/obstabNLopt.cmake)
obstab_find_nlopt()  # -> OBSTAB_NLOPT_TARGET (see cmake/obstabNLopt.cmake)
find_package(tomlplusplus REQUIRED)       # io (configuration files), sim (scenario files)
find_package(nlohmann_json 3 REQUIRED)    # io (JSON tables; build only), the CLI
if(OBSTAB_BUILD_CLI)
  find_package(CLI11 REQUIRED)
endif()
if(OBSTAB_BUILD_TESTS AND NOT OBSTAB_BUILD_CLI)
  message(FATAL_ERROR "OBSTAB_BUILD_TESTS=ON needs OBSTAB_BUILD_CLI=ON (the end-to-end tests run the obstab program)")
endif()
# libmatio (Debian libmatio-dev) for --format mat (io): its header at compile time; the library is
# opened with dlopen by its soname on the first MAT write (src/io/binary_formats.cpp), so that the
# ~35 shared libraries it depends on (HDF5, libcurl, GnuTLS, ...) are not loaded by every process.
find_package(PkgConfig REQUIRED)
pkg_check_modules(MATIO REQUIRED matio)
find_library(OBSTAB_MATIO_LIBRARY NAMES matio HINTS ${MATIO_LIBRARY_DIRS} REQUIRED)
execute_process(COMMAND ${CMAKE_OBJDUMP} -p "${OBSTAB_MATIO_LIBRARY}" OUTPUT_VARIABLE _obstab_matio_dump
                RESULT_VARIABLE _obstab_matio_rc)
string(REGEX MATCH "SONAME +([^ \n]+)" _obstab_matio_match "${_obstab_matio_dump}")
set(OBSTAB_MATIO_SONAME "${CMAKE_MATCH_1}")
if(NOT _obstab_matio_rc EQUAL 0 OR NOT OBSTAB_MATIO_SONAME)
  message(FATAL_ERROR "libmatio: no soname in ${OBSTAB_MATIO_LIBRARY}")
endif()

# The warnings of every target of this project (the libraries take the flags directly: a
# link-only dependency on an INTERFACE target would end up in their export sets).
set(OBSTAB_WARNING_FLAGS -Wall -Wextra -Wpedantic $<$<BOOL:${OBSTAB_WERROR}>:-Werror>)
add_library(obstab_warnings INTERFACE)
target_compile_options(obstab_warnings INTERFACE ${OBSTAB_WARNING_FLAGS})
if(OBSTAB_SANITIZE)
  # OBSTAB_SANITIZE_FLAGS is also given to the package test's consumer project (tests/package),
  # which links the instrumented static libobstab.
  # UBSan without its null, pointer-overflow and object-size checks: AddressSanitizer already
  # reports the failures they guard against (a null dereference as a SEGV with its stack, an
  # access outside an object as a heap, stack or global buffer overflow), and the three checks
  # on every Eigen element access make up about a third of the instrumented build's compile time
  # (measured on src/core/polynomial.cpp, src/im/closed_loop.cpp, src/core/stability.cpp).
  set(OBSTAB_SANITIZE_FLAGS -fsanitize=address,undefined -fno-sanitize=null,pointer-overflow,object-size
      -fno-omit-frame-pointer -fno-sanitize-recover=all)
  if(OBSTAB_FUZZ)
    if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
      message(FATAL_ERROR "OBSTAB_FUZZ=ON needs clang (libFuzzer); CMAKE_CXX_COMPILER is ${CMAKE_CXX_COMPILER}")
    endif()
    # Coverage instrumentation for libFuzzer in the objects that read the fuzzed input: the
    # configuration reader (obstab::io), the command line (obstab_cli_core) and the fuzz targets
    # (target_compile_options below and in tests/fuzz). The numeric layers, tests and examples are
    # not instrumented: the comparison tracing quadruples the compile time of Eigen-heavy
    # sources and guides nothing there. Only the fuzz targets link libFuzzer itself
    # (-fsanitize=fuzzer); the other programs get the sanitizer runtime's no-op coverage callbacks.
    set(OBSTAB_FUZZ_COVERAGE_FLAGS -fsanitize=fuzzer-no-link)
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

# The libraries, one per layer (docs/architecture.md): obstab::core, obstab::io, obstab::pmsm,
# obstab::im, obstab::sim, obstab::tune, obstab::testing, and the umbrella obstab::obstab that
# links them all. A layer's sources are the .cpp files of its directory src/<layer>/; it links
# only the layers below it, so a call into a layer above fails to link (the link_check.<layer>
# tests link each library whole against its declared dependencies only).
# Dependencies: Eigen is public (in the headers); fmt, toml++ and NLopt are private (compiled
# libraries: a static libobstab_<layer> exports them as link-only dependencies, found again by
# obstabConfig.cmake); nlohmann_json is header-only and used by io's sources only.
# Keep nlopt.hpp, toml++ and nlohmann out of the public headers; a header that needs one makes it
# a PUBLIC dependency here and in obstabConfig.cmake.in.
set(OBSTAB_LAYERS core io pmsm im sim tune testing)
set(_obstab_layer_pch <complex> <string> <vector> <Eigen/Core> <Eigen/Eigenvalues> <fmt/format.h>)
function(obstab_add_layer layer)
  cmake_parse_arguments(PARSE_ARGV 1 arg "NO_PCH" "" "SOURCES;PUBLIC;PRIVATE")
  file(GLOB _sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/${layer}/*.cpp)
  set(target obstab_${layer})
  add_library(${target} ${_sources} ${arg_SOURCES})
  add_library(obstab::${layer} ALIAS ${target})
  target_compile_features(${target} PUBLIC cxx_std_17)
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${layer}
                        POSITION_INDEPENDENT_CODE ON
                        VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
  # Public headers in include/ (and the generated version.hpp); the private headers of every
  # layer under src/ (e.g. src/core/routh_hurwitz_kernels.hpp) for the library sources only.
  target_include_directories(${target}
    PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
           $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
           $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
    PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(${target} PUBLIC ${arg_PUBLIC} PRIVATE ${arg_PRIVATE})
  target_compile_options(${target} PRIVATE ${OBSTAB_WARNING_FLAGS})
  # A shared library must resolve every symbol from the layers and packages it links.
  if(BUILD_SHARED_LIBS AND NOT OBSTAB_SANITIZE AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang" AND NOT APPLE)
    target_link_options(${target} PRIVATE -Wl,--no-undefined)
  endif()
  # Headers (nearly) every source of a layer includes, parsed once per layer into a precompiled
  # header instead of once per source (build only, not exported).
  if(NOT arg_NO_PCH)
    target_precompile_headers(${target} PRIVATE ${_obstab_layer_pch})
  endif()
endfunction()

# The simulation scenarios of scenarios/pmsm and scenarios/im, embedded in obstab::sim for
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

obstab_add_layer(core SOURCES ${PROJECT_SOURCE_DIR}/src/version.cpp
                 PUBLIC Eigen3::Eigen PRIVATE fmt::fmt)
obstab_add_layer(io NO_PCH PRIVATE fmt::fmt tomlplusplus::tomlplusplus ${CMAKE_DL_LIBS})
target_include_directories(obstab_io SYSTEM PRIVATE ${MATIO_INCLUDE_DIRS})
set_property(SOURCE ${PROJECT_SOURCE_DIR}/src/io/binary_formats.cpp APPEND PROPERTY
             COMPILE_DEFINITIONS OBSTAB_MATIO_SONAME="${OBSTAB_MATIO_SONAME}")
# nlohmann_json is header-only: its headers for io's sources, nothing to link or export.
target_include_directories(obstab_io SYSTEM PRIVATE
                           $<TARGET_PROPERTY:nlohmann_json::nlohmann_json,INTERFACE_INCLUDE_DIRECTORIES>)
obstab_add_layer(pmsm PUBLIC obstab_core obstab_io PRIVATE fmt::fmt)
obstab_add_layer(im PUBLIC obstab_core obstab_io PRIVATE fmt::fmt)
obstab_add_layer(sim SOURCES ${OBSTAB_EMBEDDED_SCENARIOS}
                 PUBLIC obstab_pmsm obstab_im obstab_io PRIVATE fmt::fmt tomlplusplus::tomlplusplus)
obstab_add_layer(tune PUBLIC obstab_pmsm obstab_im obstab_core PRIVATE fmt::fmt ${OBSTAB_NLOPT_TARGET})
obstab_add_layer(testing NO_PCH PUBLIC obstab_pmsm obstab_im obstab_core PRIVATE fmt::fmt)
if(OBSTAB_FUZZ)
  target_compile_options(obstab_io PRIVATE ${OBSTAB_FUZZ_COVERAGE_FLAGS})
endif()

# The umbrella: every layer.
add_library(obstab INTERFACE)
add_library(obstab::obstab ALIAS obstab)
set_target_properties(obstab PROPERTIES EXPORT_NAME obstab)
foreach(layer ${OBSTAB_LAYERS})
  target_link_libraries(obstab INTERFACE obstab_${layer})
endforeach()

get_target_property(_obstab_type obstab_core TYPE)
if(_obstab_type STREQUAL "STATIC_LIBRARY")
  set(OBSTAB_STATIC ON)
else()
  set(OBSTAB_STATIC OFF)
endif()
configure_file(cmake/version.hpp.in ${PROJECT_BINARY_DIR}/include/obstab/version.hpp @ONLY)

# The command-line tool (OBSTAB_BUILD_CLI): src/cli/main.cpp, plus every other src/cli/*.cpp (the
# shared machinery cli.cpp and the modules' <module>_commands.cpp) in an internal static library
# that the CLI tests (tests/cli/test_cli.cpp) link as well. Installed, not exported.
if(OBSTAB_BUILD_CLI)
  file(GLOB OBSTAB_CLI_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/cli/*.cpp)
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
                        fmt::fmt tomlplusplus::tomlplusplus PRIVATE obstab_warnings ${OBSTAB_NLOPT_TARGET})
  # CLI11 and nlohmann_json (src/cli/cli.hpp) in every command source: one precompiled header.
  target_precompile_headers(obstab_cli_core PRIVATE <CLI/CLI.hpp> <nlohmann/json.hpp> <fmt/format.h>
                            <Eigen/Core> <Eigen/Eigenvalues> <string> <vector>)
  if(OBSTAB_FUZZ)
    target_compile_options(obstab_cli_core PRIVATE ${OBSTAB_FUZZ_COVERAGE_FLAGS})
  endif()
  add_executable(obstab_cli src/cli/main.cpp)
  set_target_properties(obstab_cli PROPERTIES OUTPUT_NAME obstab
                        INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
  target_link_libraries(obstab_cli PRIVATE obstab_cli_core obstab_warnings)
  install(TARGETS obstab_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

# Installation and the exported CMake package: find_package(obstab) -> obstab::obstab and the
# layers obstab::core, obstab::io, ... The same targets are exported from the build tree
# (obstabTargets.cmake and obstabConfig.cmake in the build directory): find_package(obstab) with
# obstab_DIR=<build directory> uses a build without installing it.
set(_obstab_targets obstab)
foreach(layer ${OBSTAB_LAYERS})
  list(APPEND _obstab_targets obstab_${layer})
endforeach()
install(TARGETS ${_obstab_targets} EXPORT obstabTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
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
# Build tree: the config file above (it finds obstabTargets.cmake and obstabNLopt.cmake next to
# itself) beside the exported targets.
export(EXPORT obstabTargets NAMESPACE obstab:: FILE ${PROJECT_BINARY_DIR}/obstabTargets.cmake)
configure_file(cmake/obstabNLopt.cmake ${PROJECT_BINARY_DIR}/obstabNLopt.cmake COPYONLY)

# The Python package (python/): the extension module obstab._obstab links the libraries and the
# command-line machinery (the CLI's configuration schema and option checks), hence position-
# independent code in obstab_cli_core. Before tests/: it picks the Python interpreter (one with
# numpy) that the tests use too.
if(OBSTAB_BUILD_PYTHON)
  if(NOT OBSTAB_BUILD_CLI)
    message(FATAL_ERROR "OBSTAB_BUILD_PYTHON=ON needs OBSTAB_BUILD_CLI=ON (the package uses the CLI's configuration schema)")
  endif()
  if(OBSTAB_SANITIZE)
    message(FATAL_ERROR "OBSTAB_BUILD_PYTHON=ON does not go with OBSTAB_SANITIZE=ON (an instrumented extension needs the sanitizer runtime preloaded into python3)")
  endif()
  set_target_properties(obstab_cli_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
  if(OBSTAB_BUILD_TESTS)
    enable_testing()
  endif()
  add_subdirectory(python)
endif()
if(OBSTAB_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(OBSTAB_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
