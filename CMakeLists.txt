cmake_minimum_required(VERSION 3.18)
project(hydrofiber VERSION 0.3.2 LANGUAGES C
        DESCRIPTION "Elastic fibers settling in Stokes flow with precise hydrodynamic interactions")

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(HF_TOP_LEVEL ON)
else()
  set(HF_TOP_LEVEL OFF)
endif()

# BUILD_SHARED_LIBS (CMake's convention, default ON) is the default of
# HF_BUILD_SHARED: -DBUILD_SHARED_LIBS=OFF builds the static library only, and
# hydrofiber::hydrofiber is then the static one. HF_BUILD_SHARED/HF_BUILD_STATIC
# choose each library explicitly (both ON by default).
option(BUILD_SHARED_LIBS "Build shared libraries (the default of HF_BUILD_SHARED)" ON)
option(HF_BUILD_SHARED   "Build the shared library"             ${BUILD_SHARED_LIBS})
option(HF_BUILD_STATIC   "Build the static library"             ON)
option(HF_BUILD_TESTS    "Build the cmocka test suite"          ${HF_TOP_LEVEL})
option(HF_BUILD_EXAMPLES "Build the example programs"           ${HF_TOP_LEVEL})
# Warnings are errors only when asked (CI does): -DHF_WERROR=ON, or HF_WERROR=ON
# in the environment of the first configure (so that a plain `cmake -S . -B build`
# run by CI gets it too).
if(DEFINED ENV{HF_WERROR} AND "$ENV{HF_WERROR}")
  set(_hf_werror_default ON)
else()
  set(_hf_werror_default OFF)
endif()
option(HF_WERROR         "Treat compiler warnings as errors"    ${_hf_werror_default})
option(HF_OPENMP         "Run the matrix-free pair loops on threads with OpenMP when the compiler has it" ON)
option(HF_LONG_TESTS     "Register the full-length stability tests (ctest label stability-long)" OFF)
set(HF_SANITIZE "" CACHE STRING "Sanitizers to build with, e.g. address;undefined")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
if(NOT HF_BUILD_SHARED AND NOT HF_BUILD_STATIC)
  message(FATAL_ERROR "hydrofiber: enable at least one of HF_BUILD_SHARED, HF_BUILD_STATIC")
endif()

# ---- dependencies (Debian: libopenblas-dev liblapacke-dev libcmocka-dev pkg-config) ----
find_package(PkgConfig)
if(NOT PKG_CONFIG_FOUND)
  message(FATAL_ERROR "hydrofiber: pkg-config not found (Debian: apt-get install pkg-config)")
endif()
pkg_check_modules(HF_OPENBLAS IMPORTED_TARGET openblas)
if(NOT HF_OPENBLAS_FOUND)
  message(FATAL_ERROR "hydrofiber: OpenBLAS not found (Debian: apt-get install libopenblas-dev)")
endif()
pkg_check_modules(HF_LAPACKE IMPORTED_TARGET lapacke)
if(NOT HF_LAPACKE_FOUND)
  message(FATAL_ERROR "hydrofiber: LAPACKE not found (Debian: apt-get install liblapacke-dev)")
endif()

# OpenMP (optional; gcc: libgomp): the matrix-free engine's pair loops take
# hf_mobility_set_threads() threads. Without it everything runs on the calling thread.
set(HF_WITH_OPENMP OFF)
set(HF_PC_OPENMP "")
if(HF_OPENMP)
  find_package(OpenMP COMPONENTS C)
  if(OpenMP_C_FOUND)
    set(HF_WITH_OPENMP ON)
    set(HF_PC_OPENMP " ${OpenMP_C_FLAGS}") # what a static consumer links with (gcc: -fopenmp, libgomp)
  endif()
endif()
message(STATUS "hydrofiber: OpenMP threads ${HF_WITH_OPENMP}")

# ---- warnings and sanitizers, per target ----
add_library(hf_build_flags INTERFACE)
target_compile_options(hf_build_flags INTERFACE
  $<$<COMPILE_LANG_AND_ID:C,GNU,Clang>:-Wall -Wextra -Wshadow -Wstrict-prototypes -Wmissing-prototypes>
  $<$<COMPILE_LANG_AND_ID:CXX,GNU,Clang>:-Wall -Wextra>)
if(HF_WERROR)
  target_compile_options(hf_build_flags INTERFACE $<$<COMPILE_LANG_AND_ID:C,GNU,Clang>:-Werror>)
endif()
if(HF_SANITIZE)
  string(REPLACE ";" "," _hf_san "${HF_SANITIZE}")
  target_compile_options(hf_build_flags INTERFACE -fsanitize=${_hf_san} -fno-omit-frame-pointer
                         -fno-sanitize-recover=all)
  target_link_options(hf_build_flags INTERFACE -fsanitize=${_hf_san})
endif()

configure_file(include/hydrofiber/version.h.in
               ${PROJECT_BINARY_DIR}/include/hydrofiber/version.h @ONLY)

add_subdirectory(lib)
# Language bindings (Fortran module; owns lib/fortran/).
include(${PROJECT_SOURCE_DIR}/lib/fortran/fortran.cmake)

if(HF_BUILD_TESTS)
  include(CTest)
  enable_testing()
  add_subdirectory(tests)
endif()
if(HF_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
# The Python package and its tests (owns python/).
include(${PROJECT_SOURCE_DIR}/python/python.cmake)

# ---- install: headers, scenes, pkg-config, CMake package ----
install(FILES include/hydrofiber.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY include/hydrofiber DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        FILES_MATCHING PATTERN "*.h")
install(FILES ${PROJECT_BINARY_DIR}/include/hydrofiber/version.h
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/hydrofiber)
install(DIRECTORY examples/scenes/ DESTINATION ${CMAKE_INSTALL_DATADIR}/hydrofiber/scenes
        FILES_MATCHING PATTERN "*.scene")

# The .pc file finds its prefix from its own location, so that an install made
# with `cmake --install --prefix P` (or moved) still works.
if(IS_ABSOLUTE "${CMAKE_INSTALL_LIBDIR}")
  set(HF_PC_PREFIX "${CMAKE_INSTALL_PREFIX}")
  set(HF_PC_LIBDIR "${CMAKE_INSTALL_LIBDIR}")
else()
  file(RELATIVE_PATH _hf_up "/x/${CMAKE_INSTALL_LIBDIR}/pkgconfig" "/x")
  string(REGEX REPLACE "/$" "" _hf_up "${_hf_up}")
  set(HF_PC_PREFIX "\${pcfiledir}/${_hf_up}")
  set(HF_PC_LIBDIR "\${prefix}/${CMAKE_INSTALL_LIBDIR}")
endif()
if(IS_ABSOLUTE "${CMAKE_INSTALL_INCLUDEDIR}")
  set(HF_PC_INCLUDEDIR "${CMAKE_INSTALL_INCLUDEDIR}")
else()
  set(HF_PC_INCLUDEDIR "\${prefix}/${CMAKE_INSTALL_INCLUDEDIR}")
endif()
configure_file(pkgconfig/hydrofiber.pc.in ${PROJECT_BINARY_DIR}/hydrofiber.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/hydrofiber.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

install(EXPORT hydrofiberTargets NAMESPACE hydrofiber::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/hydrofiber)
configure_package_config_file(lib/cmake/hydrofiberConfig.cmake.in
  ${PROJECT_BINARY_DIR}/hydrofiberConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/hydrofiber)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/hydrofiberConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/hydrofiberConfig.cmake
              ${PROJECT_BINARY_DIR}/hydrofiberConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/hydrofiber)
