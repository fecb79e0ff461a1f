# The package tested the way a user consumes it (docs/architecture.md, "Tests"):
#   package.install     cmake --install of this build into a fresh staging prefix (fixture setup)
#   package.consumer    configures, builds and runs tests/package/consumer against that prefix
#   package.cli         runs the installed obstab binary
#   package.build_tree  the same consumer against this build tree (export(), no install)
#   package.public_headers  no kernel code in include/obstab (check_public_headers.py)
#   package.subproject  tests/package/subproject: obstab added with add_subdirectory (defaults
#                       of a subproject: no tests, CLI, examples or -Werror; CLI11 and Catch2 not
#                       searched), building and running a program on obstab::io only
set(OBSTAB_STAGING ${CMAKE_CURRENT_BINARY_DIR}/staging)
set(OBSTAB_CONSUMER_BUILD ${CMAKE_CURRENT_BINARY_DIR}/consumer-build)

add_test(NAME package.install
         COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DPREFIX=${OBSTAB_STAGING}
                 -DCONSUMER_BUILD=${OBSTAB_CONSUMER_BUILD} -DCONFIG=$<CONFIG>
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/install.cmake)
set_tests_properties(package.install PROPERTIES FIXTURES_SETUP obstab_staging)

# The consumer is built with the same compiler (and, in the asan preset, the same sanitizers,
# which a static instrumented libobstab needs at link time).
set(_consumer_flags "")
if(OBSTAB_SANITIZE)
  list(JOIN OBSTAB_SANITIZE_FLAGS " " _consumer_flags)
endif()
set(_consumer_build_type ${CMAKE_BUILD_TYPE})
if(NOT _consumer_build_type)
  set(_consumer_build_type Release)
endif()
# One `ctest --build-and-test` of a project that uses obstab, built with this build's compiler, build
# type and flags; it passes when the project's own tests all pass. The arguments after binary_dir
# are its extra -D options (where to find obstab).
function(obstab_build_and_test name source_dir binary_dir)
  add_test(NAME ${name}
           COMMAND ${CMAKE_CTEST_COMMAND}
                   --build-and-test ${source_dir} ${binary_dir}
                   --build-generator ${CMAKE_GENERATOR}
                   --build-options ${ARGN}
                                   -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}
                                   -DCMAKE_BUILD_TYPE=${_consumer_build_type}
                                   "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=${CMAKE_CXX_FLAGS_RELWITHDEBINFO}"
                                   "-DCMAKE_CXX_FLAGS=${_consumer_flags}"
                                   "-DCMAKE_EXE_LINKER_FLAGS=${_consumer_flags}"
                   --test-command ${CMAKE_CTEST_COMMAND} --output-on-failure)
  set_tests_properties(${name} PROPERTIES PASS_REGULAR_EXPRESSION "100% tests passed")
endfunction()

obstab_build_and_test(package.consumer ${CMAKE_CURRENT_SOURCE_DIR}/consumer ${OBSTAB_CONSUMER_BUILD}
                      -DCMAKE_PREFIX_PATH=${OBSTAB_STAGING} -DOBSTAB_EXPECTED_PREFIX=${OBSTAB_STAGING})
set_tests_properties(package.consumer PROPERTIES FIXTURES_REQUIRED obstab_staging)

add_test(NAME package.cli COMMAND ${OBSTAB_STAGING}/${CMAKE_INSTALL_BINDIR}/obstab report)
set_tests_properties(package.cli PROPERTIES FIXTURES_REQUIRED obstab_staging
                     PASS_REGULAR_EXPRESSION "^obstab [0-9.]+ stability report")

# examples/consumer-tests: a user's Catch2 stability tests (obstab/testing.hpp) against the install.
obstab_build_and_test(package.consumer_tests ${PROJECT_SOURCE_DIR}/examples/consumer-tests
                      ${CMAKE_CURRENT_BINARY_DIR}/consumer-tests-build -DCMAKE_PREFIX_PATH=${OBSTAB_STAGING})
set_tests_properties(package.consumer_tests PROPERTIES FIXTURES_REQUIRED obstab_staging)

# The build-tree export: find_package(obstab) with obstab_DIR = this build directory.
obstab_build_and_test(package.build_tree ${CMAKE_CURRENT_SOURCE_DIR}/consumer
                      ${CMAKE_CURRENT_BINARY_DIR}/build-tree-consumer -Dobstab_DIR=${PROJECT_BINARY_DIR}
                      -DOBSTAB_EXPECTED_PREFIX=${PROJECT_BINARY_DIR})

# obstab as a subproject (add_subdirectory). It compiles obstab::io (three sources) in its own
# build directory (with the compiler launcher of the environment, CMAKE_CXX_COMPILER_LAUNCHER).
obstab_build_and_test(package.subproject ${CMAKE_CURRENT_SOURCE_DIR}/subproject
                      ${CMAKE_CURRENT_BINARY_DIR}/subproject-build -DOBSTAB_SOURCE_DIR=${PROJECT_SOURCE_DIR})

# The installed headers hold the API only: no vector extensions, GCC pragmas or the thread loop
# (those are private headers under src/).
add_test(NAME package.public_headers
         COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/check_public_headers.py ${PROJECT_SOURCE_DIR})
