# cmake -DBUILD_DIR=... -DPREFIX=... -DCONSUMER_BUILD=... [-DCONFIG=...] -P install.cmake
# A fresh staging install: removes the previous one (and the consumer's build) first.
file(REMOVE_RECURSE "${PREFIX}" "${CONSUMER_BUILD}")
set(_config "")
if(CONFIG)
  set(_config --config "${CONFIG}")
endif()
execute_process(COMMAND "${CMAKE_COMMAND}" --install "${BUILD_DIR}" --prefix "${PREFIX}" ${_config}
                RESULT_VARIABLE result OUTPUT_QUIET)
if(NOT result EQUAL 0)
  message(FATAL_ERROR "cmake --install failed (${result})")
endif()
foreach(f include/obstab/error.hpp include/obstab/version.hpp include/obstab/io/config.hpp)
  if(NOT EXISTS "${PREFIX}/${f}")
    message(FATAL_ERROR "not installed: ${f}")
  endif()
endforeach()
message(STATUS "installed into ${PREFIX}")
