# libFuzzer targets (issue 10), built with clang by .ci/fuzz as a separate project around obstab:
#   fuzz_config  TOML text -> io::Config::merge_toml + validate over a schema with every key type
#   fuzz_cli     NUL/newline-separated words -> the obstab command line (every registered command)
# Inputs that throw obstab::InputError (or a CLI11 parse error) are fine; a crash, a sanitizer
# report or any other exception escaping is a finding.
cmake_minimum_required(VERSION 3.18)
project(obstab_fuzz LANGUAGES CXX)
set(OBSTAB_BUILD_TESTS OFF CACHE BOOL "" FORCE)
set(OBSTAB_BUILD_EXAMPLES OFF CACHE BOOL "" FORCE)
add_subdirectory(${CMAKE_CURRENT_SOURCE_DIR}/../.. obstab)

add_executable(fuzz_config fuzz_config.cpp)
target_link_libraries(fuzz_config PRIVATE obstab)
target_link_options(fuzz_config PRIVATE -fsanitize=fuzzer)

get_target_property(_cli_sources obstab_cli SOURCES)
list(FILTER _cli_sources EXCLUDE REGEX "/src/cli/main\\.cpp$")
add_executable(fuzz_cli fuzz_cli.cpp ${_cli_sources})
target_include_directories(fuzz_cli PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../../src)
target_link_libraries(fuzz_cli PRIVATE obstab fmt::fmt CLI11::CLI11 tomlplusplus::tomlplusplus
                      nlohmann_json::nlohmann_json)
target_link_options(fuzz_cli PRIVATE -fsanitize=fuzzer)
