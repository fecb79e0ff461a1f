# Finds NLopt for obstab (used by the build and by the installed obstabConfig.cmake) and sets
# OBSTAB_NLOPT_TARGET to the imported target to link.
#
# Debian 12 installs two CMake packages both named NLopt: lib/<arch>/cmake/nlopt (libnlopt, the C
# library; target NLopt::nlopt) and lib/<arch>/cmake/nlopt_cxx (libnlopt_cxx from
# libnlopt-cxx-dev: the same C API plus the C++ algorithms StoGO and AGS; target NLopt::nlopt_cxx).
# A plain find_package(NLopt) takes whichever it meets first (the C one on Debian 12). nlopt.hpp,
# the header-only C++ wrapper obstab uses, needs only the C API, so either library works; we prefer
# nlopt_cxx (all algorithms), fall back to nlopt, and finally to a plain header + library search.
macro(obstab_find_nlopt)
  if(NOT TARGET NLopt::nlopt_cxx AND NOT TARGET NLopt::nlopt)
    find_package(NLopt CONFIG QUIET NAMES nlopt_cxx CONFIGS NLoptConfig.cmake)
    if(NOT TARGET NLopt::nlopt_cxx)
      unset(NLopt_DIR CACHE)
      find_package(NLopt CONFIG QUIET)
    endif()
  endif()
  if(TARGET NLopt::nlopt_cxx)
    set(OBSTAB_NLOPT_TARGET NLopt::nlopt_cxx)
  elseif(TARGET NLopt::nlopt)
    set(OBSTAB_NLOPT_TARGET NLopt::nlopt)
  else()
    find_path(OBSTAB_NLOPT_INCLUDE_DIR nlopt.hpp)
    find_library(OBSTAB_NLOPT_LIBRARY NAMES nlopt_cxx nlopt)
    if(OBSTAB_NLOPT_INCLUDE_DIR AND OBSTAB_NLOPT_LIBRARY)
      add_library(NLopt::nlopt UNKNOWN IMPORTED)
      set_target_properties(NLopt::nlopt PROPERTIES IMPORTED_LOCATION "${OBSTAB_NLOPT_LIBRARY}"
                            INTERFACE_INCLUDE_DIRECTORIES "${OBSTAB_NLOPT_INCLUDE_DIR}")
      set(OBSTAB_NLOPT_TARGET NLopt::nlopt)
    endif()
  endif()
  if(NOT OBSTAB_NLOPT_TARGET)
    message(FATAL_ERROR "obstab: NLopt not found (Debian: apt-get install libnlopt-cxx-dev)")
  endif()
  # nlopt.hpp comes with libnlopt-cxx-dev only; without it the tuner cannot compile.
  get_target_property(_obstab_nlopt_inc ${OBSTAB_NLOPT_TARGET} INTERFACE_INCLUDE_DIRECTORIES)
  find_file(OBSTAB_NLOPT_HPP nlopt.hpp HINTS ${_obstab_nlopt_inc})
  if(NOT OBSTAB_NLOPT_HPP)
    message(FATAL_ERROR "obstab: nlopt.hpp not found (Debian: apt-get install libnlopt-cxx-dev)")
  endif()
  unset(_obstab_nlopt_inc)
endmacro()
