# libFuzzer targets (included by tests/CMakeLists.txt).
#
# A fuzzer build is its own configuration, made by tests/fuzz/run.sh with clang:
#   cmake -DCMAKE_C_COMPILER=clang -DHF_BUILD_FUZZERS=ON -DHF_SANITIZE="address;undefined;fuzzer-no-link" ...
# (the library and the CLI support are then instrumented for coverage and
# sanitized; the fuzz_* executables link libFuzzer's main).
#
# In an ordinary (non-sanitizer) build, the ctests fuzz_build, fuzz_scene and
# fuzz_positions (label "fuzz") run that script: it configures and builds
# the fuzzers in <build>/fuzz, then runs each for HF_FUZZ_TIME seconds on a
# copy of its seed corpus (tests/fuzz/corpus_*), and fails on any crash, leak,
# sanitizer report or timeout. They are skipped when clang or libFuzzer is
# missing. HF_FUZZ_TIME=0 registers none.
option(HF_BUILD_FUZZERS "Build the libFuzzer targets (needs clang)" OFF)
# Short by default: the README's test command runs these; long sessions: tests/fuzz/run.sh all SECONDS
set(HF_FUZZ_TIME 5 CACHE STRING "Seconds each fuzzer runs in the fuzz ctests (0: no fuzz ctests)")

if(HF_BUILD_FUZZERS)
  if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "hydrofiber: HF_BUILD_FUZZERS needs clang (-DCMAKE_C_COMPILER=clang), not ${CMAKE_C_COMPILER_ID}")
  endif()
  foreach(fz scene positions)
    add_executable(fuzz_${fz} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/fuzz_${fz}.c)
    set_target_properties(fuzz_${fz} PROPERTIES C_EXTENSIONS OFF)
    target_compile_features(fuzz_${fz} PRIVATE c_std_11)
    target_compile_definitions(fuzz_${fz} PRIVATE _POSIX_C_SOURCE=200809L)
    target_compile_options(fuzz_${fz} PRIVATE -fsanitize=fuzzer,address,undefined -g)
    target_link_options(fuzz_${fz} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_libraries(fuzz_${fz} PRIVATE ${HF_TEST_LIB} hf_build_flags m)
  endforeach()
  target_link_libraries(fuzz_positions PRIVATE hf_cli_support)
  return()
endif()

if(HF_FUZZ_TIME GREATER 0 AND NOT HF_SANITIZE)
  set(_hf_fuzz ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/run.sh)
  set(_hf_fuzz_dir ${PROJECT_BINARY_DIR}/fuzz)
  add_test(NAME fuzz_build COMMAND bash ${_hf_fuzz} build ${PROJECT_SOURCE_DIR} ${_hf_fuzz_dir})
  set_tests_properties(fuzz_build PROPERTIES LABELS "fuzz" FIXTURES_SETUP hf_fuzz SKIP_RETURN_CODE 77
                       RUN_SERIAL ON TIMEOUT 1200)
  foreach(fz scene positions)
    add_test(NAME fuzz_${fz} COMMAND bash ${_hf_fuzz} run ${PROJECT_SOURCE_DIR} ${_hf_fuzz_dir} ${fz} ${HF_FUZZ_TIME})
    math(EXPR _hf_fuzz_timeout "${HF_FUZZ_TIME} + 300")
    set_tests_properties(fuzz_${fz} PROPERTIES LABELS "fuzz" FIXTURES_REQUIRED hf_fuzz SKIP_RETURN_CODE 77
                         RUN_SERIAL ON TIMEOUT ${_hf_fuzz_timeout})
  endforeach()
endif()
