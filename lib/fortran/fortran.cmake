# Language bindings, included by the top-level CMakeLists.txt after add_subdirectory(lib):
#  - C++ is enabled when a C++ compiler is found (header checks, examples/cpp);
#  - the Fortran 2008 module `hydrofiber` (library hydrofiber_fortran) is built
#    when a Fortran compiler is found, with its interfaces generated from the C
#    headers by gen_interfaces.awk; examples/fortran is built with it.
# A fuzzer build (HF_BUILD_FUZZERS, clang only) builds none of this.
option(HF_BUILD_FORTRAN "Build the Fortran module when a Fortran compiler is found" ON)
option(HF_BUILD_CXX "Use a C++ compiler, when found, for header checks and the C++ example" ON)
if(HF_BUILD_FUZZERS)
  return()
endif()

include(CheckLanguage)
set(HF_HAVE_CXX OFF)
if(HF_BUILD_CXX)
  check_language(CXX)
  if(CMAKE_CXX_COMPILER)
    enable_language(CXX)
    set(HF_HAVE_CXX ON)
  else()
    message(STATUS "hydrofiber: no C++ compiler: C++ header checks and example skipped (Debian: g++)")
  endif()
endif()

set(HF_HAVE_FORTRAN OFF)
if(HF_BUILD_FORTRAN)
  check_language(Fortran)
  if(CMAKE_Fortran_COMPILER)
    enable_language(Fortran)
    set(HF_HAVE_FORTRAN ON)
  else()
    message(STATUS "hydrofiber: no Fortran compiler: Fortran module skipped (Debian: gfortran)")
  endif()
endif()

if(HF_HAVE_CXX AND (HF_BUILD_EXAMPLES OR HF_BUILD_TESTS))
  add_executable(example_cpp ${PROJECT_SOURCE_DIR}/examples/cpp/settling_pair.cpp)
  set_target_properties(example_cpp PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON CXX_EXTENSIONS OFF)
  target_compile_options(example_cpp PRIVATE $<$<CXX_COMPILER_ID:GNU,Clang>:-pedantic -Wall -Wextra $<$<BOOL:${HF_WERROR}>:-Werror>>)
  target_link_libraries(example_cpp PRIVATE hydrofiber::hydrofiber hf_build_flags)
endif()

if(NOT HF_HAVE_FORTRAN)
  return()
endif()

# ---- the generated parts of the module ----
file(GLOB HF_FORTRAN_HEADERS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/include/hydrofiber/*.h)
list(SORT HF_FORTRAN_HEADERS)
list(APPEND HF_FORTRAN_HEADERS ${PROJECT_BINARY_DIR}/include/hydrofiber/version.h)
set(HF_FORTRAN_GEN ${PROJECT_BINARY_DIR}/fortran/gen)
set(HF_FORTRAN_MODDIR ${PROJECT_BINARY_DIR}/fortran/mod)
set(HF_FORTRAN_AWK ${PROJECT_SOURCE_DIR}/lib/fortran/gen_interfaces.awk)
find_program(HF_AWK NAMES awk mawk gawk REQUIRED)
add_custom_command(
  OUTPUT ${HF_FORTRAN_GEN}/hydrofiber_interfaces.inc ${HF_FORTRAN_GEN}/hydrofiber_constants.inc
  COMMAND ${CMAKE_COMMAND} -E make_directory ${HF_FORTRAN_GEN}
  COMMAND ${HF_AWK} -v what=interfaces -f ${HF_FORTRAN_AWK} ${HF_FORTRAN_HEADERS} > ${HF_FORTRAN_GEN}/hydrofiber_interfaces.inc
  COMMAND ${HF_AWK} -v what=constants -f ${HF_FORTRAN_AWK} ${HF_FORTRAN_HEADERS} > ${HF_FORTRAN_GEN}/hydrofiber_constants.inc
  DEPENDS ${HF_FORTRAN_HEADERS} ${HF_FORTRAN_AWK}
  COMMENT "Generating the Fortran interfaces from the C headers"
  VERBATIM)

# gfortran: strict Fortran 2008, every warning, run-time checks
set(HF_FORTRAN_FLAGS $<$<COMPILE_LANG_AND_ID:Fortran,GNU>:-std=f2008 -Wall -Wextra -Wimplicit-interface -fcheck=all $<$<BOOL:${HF_WERROR}>:-Werror>>)

if(HF_BUILD_SHARED)
  add_library(hydrofiber_fortran SHARED)
  if(PROJECT_VERSION_MAJOR EQUAL 0)
    set(_hf_f_soversion 0.${PROJECT_VERSION_MINOR})
  else()
    set(_hf_f_soversion ${PROJECT_VERSION_MAJOR})
  endif()
  set_target_properties(hydrofiber_fortran PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${_hf_f_soversion})
  target_link_libraries(hydrofiber_fortran PUBLIC hydrofiber)
else()
  add_library(hydrofiber_fortran STATIC)
  target_link_libraries(hydrofiber_fortran PUBLIC hydrofiber_static)
endif()
target_sources(hydrofiber_fortran PRIVATE ${PROJECT_SOURCE_DIR}/lib/fortran/hydrofiber.f90
               ${HF_FORTRAN_GEN}/hydrofiber_interfaces.inc ${HF_FORTRAN_GEN}/hydrofiber_constants.inc)
set_target_properties(hydrofiber_fortran PROPERTIES Fortran_MODULE_DIRECTORY ${HF_FORTRAN_MODDIR}
                      POSITION_INDEPENDENT_CODE ON)
target_include_directories(hydrofiber_fortran PRIVATE ${HF_FORTRAN_GEN}
  PUBLIC $<BUILD_INTERFACE:${HF_FORTRAN_MODDIR}>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/hydrofiber/fortran>)
target_compile_options(hydrofiber_fortran PRIVATE ${HF_FORTRAN_FLAGS})
target_link_libraries(hydrofiber_fortran PRIVATE $<BUILD_INTERFACE:hf_build_flags>)
add_library(hydrofiber::hydrofiber_fortran ALIAS hydrofiber_fortran)

install(TARGETS hydrofiber_fortran EXPORT hydrofiberTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# The .mod file is compiler-specific; the source is installed too, so that a
# program built with another compiler can compile the module itself.
install(FILES ${HF_FORTRAN_MODDIR}/hydrofiber.mod ${PROJECT_SOURCE_DIR}/lib/fortran/hydrofiber.f90
              ${HF_FORTRAN_GEN}/hydrofiber_interfaces.inc ${HF_FORTRAN_GEN}/hydrofiber_constants.inc
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/hydrofiber/fortran)

# pkg-config file of the Fortran module (relocatable, as hydrofiber.pc).
if(IS_ABSOLUTE "${CMAKE_INSTALL_LIBDIR}")
  set(HF_FPC_PREFIX "${CMAKE_INSTALL_PREFIX}")
  set(HF_FPC_LIBDIR "${CMAKE_INSTALL_LIBDIR}")
else()
  file(RELATIVE_PATH _hf_fup "/x/${CMAKE_INSTALL_LIBDIR}/pkgconfig" "/x")
  string(REGEX REPLACE "/$" "" _hf_fup "${_hf_fup}")
  set(HF_FPC_PREFIX "\${pcfiledir}/${_hf_fup}")
  set(HF_FPC_LIBDIR "\${prefix}/${CMAKE_INSTALL_LIBDIR}")
endif()
if(IS_ABSOLUTE "${CMAKE_INSTALL_INCLUDEDIR}")
  set(HF_FPC_INCLUDEDIR "${CMAKE_INSTALL_INCLUDEDIR}")
else()
  set(HF_FPC_INCLUDEDIR "\${prefix}/${CMAKE_INSTALL_INCLUDEDIR}")
endif()
configure_file(${PROJECT_SOURCE_DIR}/lib/fortran/hydrofiber-fortran.pc.in
               ${PROJECT_BINARY_DIR}/hydrofiber-fortran.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/hydrofiber-fortran.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

# ---- examples/fortran, and the Fortran test programs ----
if(HF_BUILD_EXAMPLES OR HF_BUILD_TESTS)
  add_executable(example_fortran_s1 ${PROJECT_SOURCE_DIR}/examples/fortran/s1.f90)
  set_target_properties(example_fortran_s1 PROPERTIES Fortran_MODULE_DIRECTORY ${PROJECT_BINARY_DIR}/fortran/mod-examples)
  target_compile_options(example_fortran_s1 PRIVATE ${HF_FORTRAN_FLAGS})
  target_link_libraries(example_fortran_s1 PRIVATE hydrofiber_fortran hf_build_flags)
endif()
