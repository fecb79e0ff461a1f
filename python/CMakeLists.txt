# The Python package obstab (OBSTAB_BUILD_PYTHON): the extension module obstab._obstab (pybind11,
# src/*.cpp) beside the pure-Python files of obstab/, assembled in <build>/python/obstab so that
# PYTHONPATH=<build>/python imports the built package. `pip install --no-build-isolation ./python`
# installs it (setup.py: docs/python.md).

# The interpreter: the first of Python3_EXECUTABLE (when given), the python3 on PATH and
# /usr/bin/python3 that imports numpy (python3-numpy). The tests (tests/, python/tests) use it too.
set(_obstab_python_candidates "")
if(Python3_EXECUTABLE)
  list(APPEND _obstab_python_candidates ${Python3_EXECUTABLE})
endif()
find_program(_obstab_path_python3 NAMES python3 NO_CACHE)
if(_obstab_path_python3)
  list(APPEND _obstab_python_candidates ${_obstab_path_python3})
endif()
list(APPEND _obstab_python_candidates /usr/bin/python3)
set(_obstab_python "")
foreach(_candidate IN LISTS _obstab_python_candidates)
  if(EXISTS ${_candidate})
    execute_process(COMMAND ${_candidate} -c "import numpy" RESULT_VARIABLE _numpy_missing
                    OUTPUT_QUIET ERROR_QUIET)
    if(_numpy_missing EQUAL 0)
      set(_obstab_python ${_candidate})
      break()
    endif()
  endif()
endforeach()
if(NOT _obstab_python)
  message(FATAL_ERROR "OBSTAB_BUILD_PYTHON: no Python interpreter with numpy among ${_obstab_python_candidates} "
                      "(install python3-numpy, or give -DPython3_EXECUTABLE=...)")
endif()
set(Python3_EXECUTABLE ${_obstab_python} CACHE FILEPATH "Python interpreter (with numpy) of the tests and the package" FORCE)
set(Python_EXECUTABLE ${_obstab_python})
find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.6 CONFIG REQUIRED)

# Four translation units (module.cpp: configuration, errors, core; one per module group), so the
# two cores of a build compile them in parallel. NO_EXTRAS: no link-time optimisation.
pybind11_add_module(_obstab MODULE NO_EXTRAS
                    src/module.cpp src/bind_pmsm.cpp src/bind_im.cpp src/bind_sim_tune.cpp)
target_link_libraries(_obstab PRIVATE obstab_cli_core obstab_warnings)
target_include_directories(_obstab PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/src/cli)
# pybind11, CLI11 (src/cli/cli.hpp) and Eigen parsed once for the four sources.
target_precompile_headers(_obstab PRIVATE <pybind11/pybind11.h> <pybind11/numpy.h> <pybind11/stl.h>
                          <CLI/CLI.hpp> <nlohmann/json.hpp> <fmt/format.h> <Eigen/Core> <Eigen/Eigenvalues>)
set_target_properties(_obstab PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/obstab)

# The pure-Python files and the type stubs, copied next to the extension.
file(GLOB _obstab_py_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/obstab/*.py
     ${CMAKE_CURRENT_SOURCE_DIR}/obstab/*.pyi ${CMAKE_CURRENT_SOURCE_DIR}/obstab/py.typed)
set(_obstab_py_outputs "")
foreach(_file IN LISTS _obstab_py_files)
  get_filename_component(_name ${_file} NAME)
  set(_out ${CMAKE_CURRENT_BINARY_DIR}/obstab/${_name})
  add_custom_command(OUTPUT ${_out} COMMAND ${CMAKE_COMMAND} -E copy_if_different ${_file} ${_out}
                     DEPENDS ${_file} COMMENT "python/obstab/${_name}")
  list(APPEND _obstab_py_outputs ${_out})
endforeach()
add_custom_target(obstab_python_files ALL DEPENDS ${_obstab_py_outputs})
add_dependencies(_obstab obstab_python_files)

if(OBSTAB_BUILD_TESTS)
  # The package's tests (pytest, python3-pytest): every binding against the obstab program's
  # output of the same case, and the error mapping.
  set(_obstab_python_env "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR}" "OBSTAB_CLI=$<TARGET_FILE:obstab_cli>"
                         "PYTHONDONTWRITEBYTECODE=1")
  add_test(NAME python.pytest
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python.pytest PROPERTIES ENVIRONMENT "${_obstab_python_env}" LABELS python)
  # pip install --no-build-isolation of a copy of python/ (with the extension built here) into a
  # virtual environment with the system's site packages, then an import from outside the tree.
  add_test(NAME python.pip_install
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tests/pip_install_check.py
                   ${CMAKE_CURRENT_SOURCE_DIR} $<TARGET_FILE:_obstab>)
  set_tests_properties(python.pip_install PROPERTIES LABELS python)
  # The example project examples/python-consumer: its own pytest suite against the built package.
  add_test(NAME python.consumer_example
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   ${PROJECT_SOURCE_DIR}/examples/python-consumer/tests)
  set_tests_properties(python.consumer_example PROPERTIES ENVIRONMENT "${_obstab_python_env}" LABELS python)
endif()
