# libFuzzer targets, built in the asan preset (clang, OBSTAB_FUZZ=ON; every object with
# -fsanitize=address,undefined, these sources, obstab::io and the CLI also with coverage
# instrumentation, -fsanitize=fuzzer-no-link):
#   fuzz_config  TOML text -> io::Config::merge_toml + validate over a schema with every key type
#   fuzz_cli     NUL/newline-separated words -> the obstab command line (every registered command)
# Inputs that throw obstab::InputError (or a CLI11 parse error) are fine; a crash, a sanitizer
# report or any other exception escaping is a finding. .ci/fuzz runs bounded fuzzing runs;
# the ctest tests below replay the seed corpus and the kept regression inputs on every asan run.
add_executable(fuzz_config fuzz_config.cpp)
target_link_libraries(fuzz_config PRIVATE obstab obstab_warnings)
target_compile_options(fuzz_config PRIVATE ${OBSTAB_FUZZ_COVERAGE_FLAGS})
target_link_options(fuzz_config PRIVATE -fsanitize=fuzzer)

add_executable(fuzz_cli fuzz_cli.cpp)
target_link_libraries(fuzz_cli PRIVATE obstab_cli_core obstab_warnings)
target_compile_options(fuzz_cli PRIVATE ${OBSTAB_FUZZ_COVERAGE_FLAGS})
target_link_options(fuzz_cli PRIVATE -fsanitize=fuzzer)

foreach(target config cli)
  set(_dirs ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target})
  if(IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${target})
    list(APPEND _dirs ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${target})
  endif()
  # -runs=0: execute every input of the directories once, then stop.
  add_test(NAME fuzz.${target}.replay COMMAND fuzz_${target} -runs=0 -close_fd_mask=3 ${_dirs})
endforeach()
