# Tests of the force Jacobian, the stiff stepper, mobility reuse and the
# stability suite (owned with lib/stepper; included from tests/CMakeLists.txt).
hf_add_unit_test(jacobian test_jacobian.c)
hf_add_unit_test(stiff test_stiff.c)
# The stepper's cell-list pair searches against the all-pairs loops.
hf_add_unit_test(pair_search test_pair_search.c)
# The step error's domain margins (gaps, bond windows), and a squeezed
# lubrication gap's local error against a tight reference.
hf_add_unit_test(domain_margin test_domain_margin.c)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test_stability.c)
  hf_add_unit_test(stability test_stability.c LABELS stability)
endif()
hf_add_unit_test(stability_far test_stability_far.c LABELS stability)
# Checkpoints: bit-identical resume, bad files, the scene run's resume.
hf_add_unit_test(checkpoint test_checkpoint.c)
# The gap floor of the driver (stop reason HF_STOP_GAP_FLOOR), and the stability
# cases with the multipole mobility (6, 8, 9, 12): short versions in CI, the
# full-length ones (label stability-long) only with -DHF_LONG_TESTS=ON.
hf_add_unit_test(gap_floor test_gap_floor.c)
# One ctest entry per case (a cmocka filter), so that each stays short: the
# executable is built as hf_add_unit_test() builds one, without its single entry.
add_executable(test_stability_contact test_stability_contact.c)
set_target_properties(test_stability_contact PROPERTIES C_EXTENSIONS OFF)
target_compile_features(test_stability_contact PRIVATE c_std_11)
target_compile_definitions(test_stability_contact PRIVATE _POSIX_C_SOURCE=200809L HF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_include_directories(test_stability_contact PRIVATE ${PROJECT_SOURCE_DIR}/lib ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(test_stability_contact PRIVATE ${HF_TEST_LIB} PkgConfig::HF_CMOCKA hf_build_flags m)
foreach(c 6 8 9 12_gap_floor 12_repulsion)
  add_test(NAME stability_contact_${c} COMMAND test_stability_contact "*case${c}*")
  set_tests_properties(stability_contact_${c} PROPERTIES ENVIRONMENT "OPENBLAS_NUM_THREADS=1" LABELS "unit;stability")
  if(HF_LONG_TESTS)
    add_test(NAME stability_contact_${c}_long COMMAND test_stability_contact --long "*case${c}*")
    set_tests_properties(stability_contact_${c}_long PROPERTIES ENVIRONMENT "OPENBLAS_NUM_THREADS=1"
                         LABELS "stability-long" TIMEOUT 7200)
  endif()
endforeach()
# hydrofiber run stops at the gap floor with exit status 3 and says why.
add_test(NAME cli_gap_floor COMMAND sh -c "rm -rf cli-gap-floor && printf 'mobility = rp\\nt_end = 50\\ngap_floor = 1e-3\\nbeads 4\\n0 0 0\\n1.01 0 0\\n2.02 0 0\\n3.03 0 0\\nbeads 1\\n1.01 0 1.05\\n' > cli-gap-floor.scene && \"$0\" run cli-gap-floor.scene --out cli-gap-floor 2> cli-gap-floor.err; s=$?; cat cli-gap-floor.err; test $s -eq 3 && grep -q 'stopped at the gap floor at t = .*fiber 1 bead 2 and fiber 2 bead 1' cli-gap-floor.err && grep -q '^stop_reason = gap_floor$' cli-gap-floor/run.txt && grep -q '^gap_pair = 1 4$' cli-gap-floor/run.txt" $<TARGET_FILE:hydrofiber_cli>)
set_tests_properties(cli_gap_floor PROPERTIES ENVIRONMENT "OPENBLAS_NUM_THREADS=1" LABELS "cli")
# Stop events inside a step (a grazing pass whose dip lasts less than a step):
# the stop time against the first row below the threshold of a fine-output run.
# Quick cases in CI (label grazing); the full matrix of thresholds, tolerances
# and steppers under the label grazing-long (with -DHF_LONG_TESTS=ON).
set(_hf_graze ${CMAKE_CURRENT_SOURCE_DIR}/grazing_stop.sh $<TARGET_FILE:hydrofiber_cli>)
add_test(NAME grazing_stop_ros34pw2 COMMAND sh ${_hf_graze} ros34pw2 1e-4 1e-6 118 1.461 +1e-4 +1e-6)
add_test(NAME grazing_stop_ros34pw2_default COMMAND sh ${_hf_graze} ros34pw2 1e-6 1e-8 118 1.461 +1e-6)
add_test(NAME grazing_stop_dopri5 COMMAND sh ${_hf_graze} dopri5 1e-4 1e-6 118 +1e-6)
set_tests_properties(grazing_stop_ros34pw2 grazing_stop_ros34pw2_default grazing_stop_dopri5
                     PROPERTIES ENVIRONMENT "OPENBLAS_NUM_THREADS=1" LABELS "cli;grazing" TIMEOUT 120)
if(HF_LONG_TESTS)
foreach(_c "ros34pw2;1e-6;1e-8" "ros34pw2;1e-3;1e-5" "dopri5;1e-6;1e-8" "dopri5;1e-3;1e-5")
  list(GET _c 0 _s)
  list(GET _c 1 _r)
  list(GET _c 2 _a)
  add_test(NAME grazing_stop_${_s}_${_r}_long COMMAND sh ${_hf_graze} ${_s} ${_r} ${_a} 118 1.461 1.460 +1e-4 +1e-5 +1e-6)
  set_tests_properties(grazing_stop_${_s}_${_r}_long PROPERTIES ENVIRONMENT "OPENBLAS_NUM_THREADS=1"
                       LABELS "grazing-long" TIMEOUT 1200)
endforeach()
endif()
# Benchmark (not a test): stiff_bench STEPS M1 [M2 ...]: the cost of a ros34pw2
# step beyond its mobility applies and the peak memory, dense W against fiber blocks.
add_executable(stiff_bench ${CMAKE_CURRENT_SOURCE_DIR}/stiff_bench.c)
set_target_properties(stiff_bench PROPERTIES C_EXTENSIONS OFF)
target_compile_features(stiff_bench PRIVATE c_std_11)
target_compile_definitions(stiff_bench PRIVATE _DEFAULT_SOURCE)
target_link_libraries(stiff_bench PRIVATE ${HF_TEST_LIB} hf_build_flags m)
