# Consumers and API hardening (included by tests/CMakeLists.txt):
#  - headers:          every public header alone as C11 and C++17, C linkage under C++;
#  - api_table:        every public function with NULL handles, NULL arrays, bad sizes
#                      and values (cmocka), and api_table_complete: no function missing;
#  - example_cpp:      the C++ example (RAII) runs;
#  - fortran_*:        the Fortran module (names = headers = exports), the Fortran S1
#                      example against its C twin to 1e-12, callbacks and errors.
# HF_HAVE_CXX and HF_HAVE_FORTRAN come from lib/fortran/fortran.cmake.
if(HF_BUILD_FUZZERS)
  return()
endif()
set(_hf_bind_env "OPENBLAS_NUM_THREADS=1")

# ---- headers ----
set(_hf_cxx "")
if(HF_HAVE_CXX)
  set(_hf_cxx ${CMAKE_CXX_COMPILER})
endif()
add_test(NAME headers COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/headers/check_headers.sh
         ${CMAKE_C_COMPILER} "${_hf_cxx}" ${PROJECT_SOURCE_DIR}/include ${PROJECT_BINARY_DIR}/include)
set_tests_properties(headers PROPERTIES LABELS "bindings;cpp")

# ---- the API table ----
hf_add_unit_test(api_table test_api_table.c LABELS api)
# A 2^40-bead fiber must fail with HF_ENOMEM: let AddressSanitizer's allocator
# return NULL as malloc does, instead of aborting.
set_tests_properties(api_table PROPERTIES ENVIRONMENT
  "OPENBLAS_NUM_THREADS=1;ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:allocator_may_return_null=1")
add_test(NAME api_table_complete COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/headers/check_table.sh
         ${PROJECT_SOURCE_DIR}/include ${CMAKE_CURRENT_SOURCE_DIR}/test_api_table.c)
set_tests_properties(api_table_complete PROPERTIES LABELS "api")

# ---- C++ ----
if(HF_HAVE_CXX AND TARGET example_cpp)
  add_test(NAME example_cpp COMMAND example_cpp)
  set_tests_properties(example_cpp PROPERTIES LABELS "bindings;cpp;examples" ENVIRONMENT "${_hf_bind_env}")
endif()

# ---- Fortran ----
if(HF_HAVE_FORTRAN AND TARGET hydrofiber_fortran)
  set(HF_FORTRAN_TEST_TOL 1e-12 CACHE STRING "Largest relative difference between the Fortran and the C S1 runs")
  set(HF_FORTRAN_TEST_ARGS 20 1 CACHE STRING "T_END DT_OUT of the Fortran-vs-C S1 run")
  set(_hf_mod_files "${PROJECT_SOURCE_DIR}/lib/fortran/hydrofiber.f90 ${HF_FORTRAN_GEN}/hydrofiber_interfaces.inc ${HF_FORTRAN_GEN}/hydrofiber_constants.inc")
  if(HF_BUILD_SHARED)
    add_test(NAME fortran_names COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fortran/check_names.sh
             ${PROJECT_SOURCE_DIR}/include ${_hf_mod_files} $<TARGET_FILE:hydrofiber>)
  else()
    add_test(NAME fortran_names COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fortran/check_names.sh
             ${PROJECT_SOURCE_DIR}/include ${_hf_mod_files})
  endif()
  set_tests_properties(fortran_names PROPERTIES LABELS "bindings;fortran;abi")

  add_executable(s1_reference ${CMAKE_CURRENT_SOURCE_DIR}/fortran/s1_reference.c)
  set_target_properties(s1_reference PROPERTIES C_EXTENSIONS OFF)
  target_compile_features(s1_reference PRIVATE c_std_11)
  target_link_libraries(s1_reference PRIVATE hydrofiber::hydrofiber hf_build_flags m)
  add_test(NAME fortran_s1_vs_c COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fortran/compare.sh
           $<TARGET_FILE:example_fortran_s1> $<TARGET_FILE:s1_reference> ${HF_FORTRAN_TEST_TOL} ${HF_FORTRAN_TEST_ARGS})
  set_tests_properties(fortran_s1_vs_c PROPERTIES LABELS "bindings;fortran;examples" ENVIRONMENT "${_hf_bind_env}")

  add_executable(test_fortran_api ${CMAKE_CURRENT_SOURCE_DIR}/fortran/test_fortran_api.f90)
  set_target_properties(test_fortran_api PROPERTIES Fortran_MODULE_DIRECTORY ${PROJECT_BINARY_DIR}/fortran/mod-tests)
  target_compile_options(test_fortran_api PRIVATE ${HF_FORTRAN_FLAGS})
  target_link_libraries(test_fortran_api PRIVATE hydrofiber_fortran hf_build_flags)
  add_test(NAME fortran_api COMMAND test_fortran_api)
  set_tests_properties(fortran_api PROPERTIES LABELS "bindings;fortran" ENVIRONMENT "${_hf_bind_env}")
endif()

# ---- installed: C++ and Fortran consumers with find_package and pkg-config ----
# Not in sanitizer builds: outside consumers are built without the sanitizer
# runtime, which an instrumented static library needs.
if((HF_HAVE_CXX OR HF_HAVE_FORTRAN) AND NOT HF_SANITIZE)
  set(_hf_fc "")
  if(HF_HAVE_FORTRAN)
    set(_hf_fc ${CMAKE_Fortran_COMPILER})
  endif()
  add_test(NAME install_bindings COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fortran/install_bindings.sh
           ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR} "${CMAKE_C_COMPILER}" "${_hf_cxx}" "${_hf_fc}")
  set_tests_properties(install_bindings PROPERTIES LABELS "install;bindings" ENVIRONMENT "${_hf_bind_env}")
endif()
