# Tests of the force Jacobian, the stiff stepper, mobility reuse and the
# stability suite (owned with lib/stepper; included from tests/CMakeLists.txt).
hf_add_unit_test(jacobian test_jacobian.c)
hf_add_unit_test(stiff test_stiff.c)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test_stability.c)
  hf_add_unit_test(stability test_stability.c LABELS stability)
endif()
hf_add_unit_test(stability_far test_stability_far.c LABELS stability)
