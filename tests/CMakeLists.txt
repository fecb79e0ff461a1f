find_package(Catch2 2 REQUIRED)
# One Catch2 executable for the unit tests of every layer (tests/<layer>/*.cpp), with the shared
# test utilities of tests/support (its allocation counter replaces malloc in this executable).
file(GLOB_RECURSE OBSTAB_TEST_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/core/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/io/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/pmsm/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/im/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/tune/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/sim/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/testing/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/property/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cpp)
# Catch2's main (tests/test_main.cpp: Catch2's own implementation, no obstab code) compiled once
# for both executables, without optimisation and without sanitizer instrumentation: 25 s of -O3
# become about 10 s. The test sources
# themselves and everything they call stay optimised and instrumented.
add_library(obstab_catch_main OBJECT test_main.cpp)
target_link_libraries(obstab_catch_main PRIVATE Catch2::Catch2 obstab_warnings)
target_compile_features(obstab_catch_main PRIVATE cxx_std_17)
target_compile_options(obstab_catch_main PRIVATE -O0 $<$<BOOL:${OBSTAB_SANITIZE}>:-fno-sanitize=all>)
add_executable(obstab_tests $<TARGET_OBJECTS:obstab_catch_main> ${OBSTAB_TEST_SOURCES})
target_link_libraries(obstab_tests PRIVATE obstab obstab_warnings Catch2::Catch2 fmt::fmt
                      nlohmann_json::nlohmann_json tomlplusplus::tomlplusplus)
# The unit tests also test the private headers of the layers (src/core/parallel_for.hpp, ...).
target_include_directories(obstab_tests PRIVATE ${PROJECT_SOURCE_DIR}/src)
# Every test source includes catch.hpp and Eigen: parsed once into a precompiled header instead of
# once per source (about 1.5 s each of the ~45 sources, in both the release and the asan build).
target_precompile_headers(obstab_tests PRIVATE <catch2/catch.hpp> <Eigen/Core> <Eigen/Eigenvalues>)
# In the sanitizer build the test sources are compiled without optimisation (still instrumented):
# the Catch2 and Eigen code of ~70 test sources took about a third of that build at -O1 and three
# times less at -O0, while the code under test, the libraries, stays at -O1.
if(OBSTAB_SANITIZE)
  target_compile_options(obstab_tests PRIVATE -O0)
endif()
include(Catch)
catch_discover_tests(obstab_tests)

# In-process tests of the CLI machinery (src/cli/cli.hpp): tests/cli/*.cpp.
file(GLOB OBSTAB_CLI_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
add_executable(obstab_cli_tests $<TARGET_OBJECTS:obstab_catch_main> ${OBSTAB_CLI_TEST_SOURCES})
target_link_libraries(obstab_cli_tests PRIVATE obstab_cli_core obstab_warnings Catch2::Catch2)
if(OBSTAB_SANITIZE)
  target_compile_options(obstab_cli_tests PRIVATE -O0)
endif()
catch_discover_tests(obstab_cli_tests TEST_PREFIX "cli: ")

# End-to-end tests of the obstab command: one ctest test per cases file tests/cli/cases/*.toml
# (table-driven; see tests/cli/run_cases.py for the keys of a case).
find_package(Python3 3.11 REQUIRED COMPONENTS Interpreter)  # tomllib
file(GLOB OBSTAB_CLI_CASES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/cases/*.toml)
foreach(cases ${OBSTAB_CLI_CASES})
  get_filename_component(name ${cases} NAME_WE)
  add_test(NAME cli.${name}
           COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/cli/run_cases.py
                   $<TARGET_FILE:obstab_cli> ${cases})
endforeach()

# The adversarial harness (tests/adversarial/run_adversarial.py, data in tests/adversarial/*.json):
# cases generated from `obstab keys` and every command's --help plus hand-written hostile files,
# output targets and signals; one ctest test per family so that `ctest -j` spreads them. The
# sanitizer build runs a bounded subset, every 16th case of each family except signals (their
# timing is that of the Release build), with 4x the CPU limit: about 190 cases instead of 3000.
set(OBSTAB_ADVERSARIAL_FAMILIES set.analysis set.pmsm set.im set.sim file options.pmsm options.im
    options.sim options.other toml out signals)
foreach(family ${OBSTAB_ADVERSARIAL_FAMILIES})
  if(OBSTAB_SANITIZE AND family STREQUAL "signals")
    continue()
  endif()
  set(subset "")
  if(OBSTAB_SANITIZE)
    set(subset --stride 16 --time-scale 4)
  endif()
  add_test(NAME adversarial.${family}
           COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/adversarial/run_adversarial.py
                   $<TARGET_FILE:obstab_cli> ${CMAKE_CURRENT_SOURCE_DIR}/adversarial --family ${family} ${subset})
endforeach()

# The npy and mat outputs read back with numpy and scipy.io against the CSV of the same run, and
# Ctrl-C during a long streamed sweep (python3-numpy, python3-scipy; about 3 s).
add_test(NAME cli.data_formats
         COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/cli/data_formats.py $<TARGET_FILE:obstab_cli>)

# The state-space export (pmsm ss, im ss) read back with numpy, scipy.io and scipy.signal: the
# closed-loop poles and margins obstab reports at the same points (about 2 s).
add_test(NAME cli.state_space
         COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/cli/state_space.py $<TARGET_FILE:obstab_cli>)

# Sharded runs: every command with --shard in 1, 2 and 7 shards merged byte-identical to its
# unsharded CSV (about 2.5 s CPU, ~200 short runs); the GNU parallel recipe of docs/scale-out.md
# as written (Debian's parallel); the Slurm recipe on a single-node Slurm that the test starts and
# stops (Debian's slurm-wlm and munge, as root): label slurm, not in the default run
# (`ctest --preset slurm`, docs/development.md).
add_test(NAME cli.shard_merge COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/shard_merge.sh $<TARGET_FILE:obstab_cli>)
find_program(OBSTAB_GNU_PARALLEL parallel)
if(OBSTAB_GNU_PARALLEL)
  add_test(NAME recipes.gnu_parallel
           COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/recipes/run_recipe.py
                   ${PROJECT_SOURCE_DIR}/docs/scale-out.md $<TARGET_FILE:obstab_cli> parallel)
endif()
add_test(NAME recipes.slurm
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/recipes/single_node_slurm.sh ${Python3_EXECUTABLE}
                 ${CMAKE_CURRENT_SOURCE_DIR}/recipes/run_recipe.py ${PROJECT_SOURCE_DIR}/docs/scale-out.md
                 $<TARGET_FILE:obstab_cli> slurm)
set_tests_properties(recipes.slurm PROPERTIES LABELS slurm SKIP_RETURN_CODE 77 TIMEOUT 300 RUN_SERIAL TRUE)

# Documentation: docs/configuration.md is the output of tests/docs/gen_configuration.py (fails
# with the regeneration command when stale), and the links between the Markdown files resolve.
add_test(NAME docs.configuration
         COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/docs/gen_configuration.py
                 $<TARGET_FILE:obstab_cli> --check ${PROJECT_SOURCE_DIR}/docs/configuration.md)
# docs/reliability.md: its limits table is run against the program, its harness counts against
# tests/adversarial.
add_test(NAME docs.reliability
         COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/docs/check_reliability.py
                 $<TARGET_FILE:obstab_cli> ${PROJECT_SOURCE_DIR}/docs/reliability.md
                 ${CMAKE_CURRENT_SOURCE_DIR}/adversarial)
# The C++ sources follow .clang-format (clang-format 14, Debian's; another major version formats
# some constructs differently, so the check runs only with that one).
find_program(OBSTAB_CLANG_FORMAT NAMES clang-format-14 clang-format)
if(OBSTAB_CLANG_FORMAT)
  execute_process(COMMAND ${OBSTAB_CLANG_FORMAT} --version OUTPUT_VARIABLE obstab_clang_format_version)
  if(obstab_clang_format_version MATCHES "version 14[.]")
    add_test(NAME style.clang_format
             COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/style/check_format.py
                     ${OBSTAB_CLANG_FORMAT} ${PROJECT_SOURCE_DIR})
  endif()
endif()
add_test(NAME docs.links
         COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/docs/check_links.py ${PROJECT_SOURCE_DIR})

# The layering (docs/architecture.md) at link time: each static layer library linked whole into an
# empty program with its declared dependencies only, as part of the build. A call from a layer
# into one above it (or into one it does not link) is an undefined reference, and the build fails.
# A shared build checks the same with -Wl,--no-undefined on each library (CMakeLists.txt).
if(OBSTAB_STATIC AND CMAKE_VERSION VERSION_GREATER_EQUAL 3.24)
  foreach(layer ${OBSTAB_LAYERS})
    add_executable(obstab_link_check_${layer} ${CMAKE_CURRENT_SOURCE_DIR}/package/link_check.cpp)
    target_link_libraries(obstab_link_check_${layer} PRIVATE "$<LINK_LIBRARY:WHOLE_ARCHIVE,obstab_${layer}>")
  endforeach()
endif()

# The package: installed, consumed by a tiny find_package(obstab) project, from the build tree,
# as a subproject.
add_subdirectory(package)

# Benchmarks (tests/bench): the Google Benchmark programs only with OBSTAB_BUILD_BENCH=ON and never
# run by ctest; the ~1 s correctness check of their numpy reference is a test in every build.
add_subdirectory(bench)

# libFuzzer targets (asan preset: clang + OBSTAB_FUZZ); their corpora replayed as ctest tests.
if(OBSTAB_FUZZ)
  add_subdirectory(fuzz)
endif()
