/* Status strings, versions, and every public function called with NULL
 * handles and bad arguments: a status (and a message), never a crash. */
#include <string.h>

#include "hydrofiber.h"
#include "test_util.h"

static void test_strerror_and_version(void **state) {
  (void)state;
  const int codes[] = {HF_OK, HF_EINVAL, HF_ENOMEM, HF_EDIM, HF_ENOTSUP, HF_ENUMERIC, HF_ENOCONV, HF_ESTEP,
                       HF_EUSER, HF_ELAPACK, HF_EVERSION, HF_EDOMAIN, HF_EUNDEFINED, HF_EIO, HF_EPARSE};
  for (size_t i = 0; i < sizeof codes / sizeof codes[0]; i++) {
    const char *s = hf_strerror(codes[i]);
    assert_non_null(s);
    assert_string_not_equal(s, "unknown status");
    for (size_t j = 0; j < i; j++) assert_string_not_equal(s, hf_strerror(codes[j]));
  }
  assert_string_equal(hf_strerror(12345), "unknown status");
  assert_string_equal(hf_version_string(), HF_VERSION_STRING);
  int M = -1, m = -1, p = -1;
  hf_version(&M, &m, &p);
  assert_int_equal(M, HF_VERSION_MAJOR);
  assert_int_equal(m, HF_VERSION_MINOR);
  assert_int_equal(p, HF_VERSION_PATCH);
  hf_version(NULL, NULL, NULL);
  assert_true(HF_VERSION_CHECK(0, 0, 1));
  assert_false(HF_VERSION_CHECK(HF_VERSION_MAJOR + 1, 0, 0));
}

static void test_null_handles(void **state) {
  (void)state;
  double v[3] = {0, 0, 0}, d;
  size_t a, b;
  const char *msg = NULL;
  /* system */
  assert_int_equal(hf_system_create(NULL), HF_EINVAL);
  hf_system_destroy(NULL);
  assert_int_equal(hf_system_last_error(NULL, &msg), HF_EINVAL);
  assert_string_equal(msg, "NULL handle");
  assert_int_equal(hf_system_set_radius(NULL, 1), HF_EINVAL);
  assert_int_equal(hf_system_set_viscosity(NULL, 1), HF_EINVAL);
  assert_true(hf_system_radius(NULL) == 0.0 && hf_system_viscosity(NULL) == 0.0);
  assert_int_equal(hf_system_add_fiber(NULL, 1, v), HF_EINVAL);
  assert_int_equal(hf_system_add_straight_fiber(NULL, v, 0, 0, 1, 1), HF_EINVAL);
  assert_int_equal(hf_system_num_beads(NULL), 0);
  assert_int_equal(hf_system_num_fibers(NULL), 0);
  assert_int_equal(hf_system_fiber_range(NULL, 0, &a, &b), HF_EINVAL);
  assert_null(hf_system_positions(NULL));
  assert_int_equal(hf_system_set_positions(NULL, v), HF_EINVAL);
  assert_int_equal(hf_system_set_force_fn(NULL, NULL, NULL), HF_EINVAL);
  assert_int_equal(hf_system_forces(NULL, 0, v, v), HF_EINVAL);
  assert_int_equal(hf_system_energy(NULL, v, &d), HF_EINVAL);
  assert_int_equal(hf_system_add_fene(NULL, 1, 1, 0.1), HF_EINVAL);
  assert_int_equal(hf_system_add_harmonic(NULL, 1, 1), HF_EINVAL);
  assert_int_equal(hf_system_add_bending(NULL, 1, 1), HF_EINVAL);
  assert_int_equal(hf_system_add_constant_force(NULL, v), HF_EINVAL);
  assert_int_equal(hf_system_num_potentials(NULL), 0);
  assert_int_equal(hf_system_clear_potentials(NULL), HF_EINVAL);
  /* observables */
  assert_int_equal(hf_fiber_centre(NULL, 0, v), HF_EINVAL);
  assert_int_equal(hf_fiber_end_to_end(NULL, 0, v), HF_EINVAL);
  assert_int_equal(hf_fiber_angles(NULL, 0, &d, &d), HF_EINVAL);
  assert_int_equal(hf_fiber_theta_tilde(NULL, 0, &d), HF_EINVAL);
  assert_int_equal(hf_pair_separation(NULL, 0, 1, &d, &d, &d), HF_EINVAL);
  assert_int_equal(hf_pair_end_distance(NULL, 0, 1, &d), HF_EINVAL);
  assert_int_equal(hf_pair_aligned_residuals(NULL, 0, 1, v), HF_EINVAL);
  /* mobility */
  assert_string_equal(hf_mobility_name(NULL), "");
  assert_int_equal(hf_mobility_apply(NULL, 1, v, v, v), HF_EINVAL);
  assert_int_equal(hf_mobility_matrix(NULL, 1, v, v), HF_EINVAL);
  assert_int_equal(hf_mobility_num_evaluations(NULL), 0);
  /* stepper */
  assert_int_equal(hf_stepper_create(NULL, "rk4", NULL, NULL), HF_EINVAL);
  assert_string_equal(hf_stepper_name(NULL), "");
  assert_int_equal(hf_stepper_order(NULL), 0);
  assert_int_equal(hf_stepper_is_adaptive(NULL), 0);
  assert_int_equal(hf_stepper_last_error(NULL, &msg), HF_EINVAL);
  assert_int_equal(hf_stepper_set_dt(NULL, 1), HF_EINVAL);
  assert_int_equal(hf_stepper_set_tolerances(NULL, 1, 1), HF_EINVAL);
  assert_int_equal(hf_stepper_set_dt_limits(NULL, 1, 1), HF_EINVAL);
  assert_int_equal(hf_stepper_set_max_steps(NULL, 1), HF_EINVAL);
  assert_int_equal(hf_stepper_set_stop_end_distance(NULL, 1), HF_EINVAL);
  assert_int_equal(hf_stepper_reset(NULL), HF_EINVAL);
  assert_int_equal(hf_stepper_step(NULL, &d, 1), HF_EINVAL);
  assert_int_equal(hf_stepper_integrate(NULL, &d, 1, 1, NULL, NULL), HF_EINVAL);
  assert_int_equal(hf_stepper_num_steps(NULL) + hf_stepper_num_rejected(NULL) + hf_stepper_num_force_evals(NULL) +
                       hf_stepper_num_mobility_evals(NULL),
                   0);
  assert_true(hf_stepper_last_dt(NULL) == 0.0);
  /* scene */
  assert_int_equal(hf_scene_create(NULL), HF_EINVAL);
  hf_scene_destroy(NULL);
  assert_int_equal(hf_scene_last_error(NULL, &msg), HF_EINVAL);
  assert_int_equal(hf_scene_load_file(NULL, "x"), HF_EINVAL);
  assert_int_equal(hf_scene_parse_string(NULL, "", "x"), HF_EINVAL);
  assert_int_equal(hf_scene_set(NULL, "k", "1"), HF_EINVAL);
  char buf[8];
  assert_int_equal(hf_scene_get(NULL, "k", buf, sizeof buf), HF_EINVAL);
  assert_int_equal(hf_scene_num_fibers(NULL), 0);
  hf_system *sys = (hf_system *)&sys;
  assert_int_equal(hf_scene_build_system(NULL, &sys), HF_EINVAL);
  assert_null(sys);
  assert_int_equal(hf_scene_build_system(NULL, NULL), HF_EINVAL);
  assert_int_equal(hf_scene_build_mobility(NULL, NULL), HF_EINVAL);
  assert_int_equal(hf_scene_build_stepper(NULL, NULL, NULL, NULL), HF_EINVAL);
  assert_int_equal(hf_scene_run(NULL, "x", NULL, NULL, NULL, NULL), HF_EINVAL);
  assert_int_equal(hf_scene_write_file(NULL, "x"), HF_EINVAL);
}

static void test_bad_arguments(void **state) {
  (void)state;
  hf_system *sys;
  const char *msg;
  assert_int_equal(hf_system_create(&sys), HF_OK);
  const double bad[3] = {0, INFINITY, 0}, ok[3] = {0, 0, 0};
  double v[3], d;
  assert_int_equal(hf_system_set_radius(sys, -1), HF_EINVAL);
  hf_system_last_error(sys, &msg);
  assert_non_null(strstr(msg, "radius"));
  assert_int_equal(hf_system_set_radius(sys, NAN), HF_EINVAL);
  assert_int_equal(hf_system_set_viscosity(sys, 0), HF_EINVAL);
  hf_system_last_error(sys, &msg);
  assert_non_null(strstr(msg, "viscosity"));
  assert_true(hf_system_radius(sys) == 0.5); /* unchanged */
  assert_int_equal(hf_system_add_fiber(sys, 0, ok), HF_EINVAL);
  assert_int_equal(hf_system_add_fiber(sys, 1, NULL), HF_EINVAL);
  assert_int_equal(hf_system_add_fiber(sys, 1, bad), HF_EINVAL);
  assert_int_equal(hf_system_add_fiber(sys, (size_t)-1, ok), HF_EINVAL);
  assert_int_equal(hf_system_add_straight_fiber(sys, ok, NAN, 0, 3, 1), HF_EINVAL);
  assert_int_equal(hf_system_add_straight_fiber(sys, ok, 0, 0, 3, -1), HF_EINVAL);
  assert_int_equal(hf_system_add_straight_fiber(sys, NULL, 0, 0, 3, 1), HF_EINVAL);
  assert_int_equal(hf_system_add_straight_fiber(sys, ok, 0, 0, (size_t)1 << 62, 1), HF_EINVAL);
  assert_int_equal(hf_system_num_beads(sys), 0);
  assert_int_equal(hf_system_add_fiber(sys, 1, ok), HF_OK);
  assert_int_equal(hf_system_set_positions(sys, bad), HF_EINVAL);
  assert_int_equal(hf_system_set_positions(sys, NULL), HF_EINVAL);
  assert_int_equal(hf_system_forces(sys, 0, NULL, NULL), HF_EINVAL);
  assert_int_equal(hf_system_energy(sys, NULL, NULL), HF_EINVAL);
  assert_int_equal(hf_system_forces(sys, 0, bad, v), HF_EDOMAIN);
  assert_int_equal(hf_system_fiber_range(sys, 3, NULL, NULL), HF_EDIM);
  assert_int_equal(hf_fiber_centre(sys, 1, v), HF_EDIM);
  assert_int_equal(hf_fiber_centre(sys, 0, NULL), HF_EINVAL);
  assert_int_equal(hf_fiber_theta_tilde(sys, 0, NULL), HF_EINVAL);
  assert_int_equal(hf_pair_end_distance(sys, 0, 0, NULL), HF_EINVAL);
  assert_int_equal(hf_pair_end_distance(sys, 0, 1, &d), HF_EDIM);
  hf_stepper *st = (hf_stepper *)&st;
  hf_mobility *mob;
  hf_mobility_create(&mob, "rp", 0.5, 1);
  hf_system *empty;
  hf_system_create(&empty);
  assert_int_equal(hf_stepper_create(&st, "rk4", empty, mob), HF_EINVAL); /* no beads */
  assert_null(st);
  hf_system_destroy(&empty);
  hf_mobility_destroy(&mob);
  hf_system_destroy(&sys);
  assert_null(sys);
  hf_system_destroy(&sys);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_strerror_and_version),
      cmocka_unit_test(test_null_handles),
      cmocka_unit_test(test_bad_arguments),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
