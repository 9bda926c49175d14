/* The public API table: every public function called with NULL handles, NULL
 * arrays, zero and huge sizes and indices, NaN and Inf entries, negative
 * radii and viscosities. Each must return the documented status, record it
 * with a message on its handle (hf_<object>_last_error), leave its handle
 * usable, and never crash or return a non-finite number.
 * The ctest api_table_complete checks that every HF_API function of the
 * headers is called here (tests/headers/check_table.sh). */
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hydrofiber.h"
#include "test_util.h"

#define HUGE_N (SIZE_MAX / 2)

/* rc == status, and the handle's last error holds status and a message. */
#define EXPECT_ERR(kind, h, status, call)                                                     \
  do {                                                                                        \
    int rc_ = (call);                                                                         \
    if (rc_ != (status)) fail_msg("%s returned %d (%s), expected %d", #call, rc_, hf_strerror(rc_), (int)(status)); \
    const char *m_ = NULL;                                                                    \
    int le_ = hf_##kind##_last_error((h), &m_);                                               \
    if (le_ != (status)) fail_msg("%s: last_error %d, expected %d", #call, le_, (int)(status)); \
    if (m_ == NULL || m_[0] == '\0') fail_msg("%s: no message", #call);                       \
  } while (0)

/* As EXPECT_ERR, where the header allows either of two statuses. */
#define EXPECT_ERR2(kind, h, s1, s2, call)                                                    \
  do {                                                                                        \
    int rc_ = (call);                                                                         \
    if (rc_ != (s1) && rc_ != (s2)) fail_msg("%s returned %d (%s), expected %d or %d", #call, rc_, hf_strerror(rc_), (int)(s1), (int)(s2)); \
    const char *m_ = NULL;                                                                    \
    int le_ = hf_##kind##_last_error((h), &m_);                                               \
    if (le_ != rc_) fail_msg("%s: last_error %d, expected %d", #call, le_, rc_);              \
    if (m_ == NULL || m_[0] == '\0') fail_msg("%s: no message", #call);                       \
  } while (0)

/* NULL handle: HF_EINVAL. */
#define EXPECT_NULL_EINVAL(call)                                                              \
  do {                                                                                        \
    int rc_ = (call);                                                                         \
    if (rc_ != HF_EINVAL) fail_msg("%s returned %d, expected HF_EINVAL", #call, rc_);         \
  } while (0)

#define assert_finite(x) assert_true(isfinite(x))

typedef struct fixture {
  hf_system *sys;   /* two fibers of 4 beads, FENE, bending, gravity */
  hf_system *empty; /* no beads */
  hf_mobility *rp, *free_, *mp;
  hf_stepper *dopri, *rk4;
  hf_scene *sc;
  double x[24];
} fixture;

static int setup(void **state) {
  fixture *F = calloc(1, sizeof *F);
  if (F == NULL) return -1;
  const double c1[3] = {0, 0, 0}, c2[3] = {0, -4, 0}, g[3] = {0, 0, -0.25};
  int rc = hf_system_create(&F->sys);
  rc |= hf_system_add_straight_fiber(F->sys, c1, 1.92, 0, 4, 1.01);
  rc |= hf_system_add_straight_fiber(F->sys, c2, 1.92, 0, 4, 1.01);
  rc |= hf_system_add_fene(F->sys, 14.544, 1.01, 0.01);
  rc |= hf_system_add_bending(F->sys, 0.91809, 1.01);
  rc |= hf_system_add_constant_force(F->sys, g);
  rc |= hf_system_create(&F->empty);
  rc |= hf_mobility_create(&F->rp, "rp", 0.5, 1 / T_PI);
  rc |= hf_mobility_create(&F->free_, "free", 0.5, 1 / T_PI);
  rc |= hf_mobility_create(&F->mp, "multipole", 0.5, 1 / T_PI);
  rc |= hf_stepper_create(&F->dopri, "dopri5", F->sys, F->rp);
  rc |= hf_stepper_create(&F->rk4, "rk4", F->sys, F->rp);
  rc |= hf_scene_create(&F->sc);
  rc |= hf_scene_parse_string(F->sc, "mobility = rp\nfiber 4 0 0 0 110 0\nfiber 4 0 -4 0 110 0\n", "fixture");
  if (rc != HF_OK) return -1;
  memcpy(F->x, hf_system_positions(F->sys), sizeof F->x);
  *state = F;
  return 0;
}

static int teardown(void **state) {
  fixture *F = *state;
  hf_stepper_destroy(&F->dopri);
  hf_stepper_destroy(&F->rk4);
  hf_mobility_destroy(&F->rp);
  hf_mobility_destroy(&F->free_);
  hf_mobility_destroy(&F->mp);
  hf_system_destroy(&F->sys);
  hf_system_destroy(&F->empty);
  hf_scene_destroy(&F->sc);
  free(F);
  return 0;
}

static int obs_noop(const hf_system *sys, double t, size_t k, void *ud) {
  (void)sys, (void)t, (void)k, (void)ud;
  return 0;
}
static int force_noop(double t, size_t n, const double *x, double *f, void *ud) {
  (void)t, (void)n, (void)x, (void)f, (void)ud;
  return 0;
}
static int force_nan(double t, size_t n, const double *x, double *f, void *ud) {
  (void)t, (void)x, (void)ud;
  for (size_t i = 0; i < 3 * n; i++) f[i] = NAN;
  return 0;
}
static int progress_noop(double t, double t_end, void *ud) {
  (void)t, (void)t_end, (void)ud;
  return 0;
}

/* ---- common.h ---- */
static void test_common(void **state) {
  (void)state;
  const int codes[] = {HF_OK,    HF_EINVAL,  HF_ENOMEM,   HF_EDIM,   HF_ENOTSUP,    HF_ENUMERIC, HF_ENOCONV, HF_ESTEP,
                       HF_EUSER, HF_ELAPACK, HF_EVERSION, HF_EDOMAIN, HF_EUNDEFINED, HF_EIO,      HF_EPARSE, HF_EEXIST, HF_ENOSPC};
  for (size_t i = 0; i < sizeof codes / sizeof codes[0]; i++) assert_string_not_equal(hf_strerror(codes[i]), "unknown status");
  const int odd[] = {1, -17, INT32_MAX, INT32_MIN, 12345};
  for (size_t i = 0; i < sizeof odd / sizeof odd[0]; i++) assert_string_equal(hf_strerror(odd[i]), "unknown status");
  assert_non_null(hf_version_string());
  int M = -1;
  hf_version(&M, NULL, NULL);
  assert_int_equal(M, HF_VERSION_MAJOR);
  hf_version(NULL, NULL, NULL);
}

/* ---- every function with NULL handles ---- */
static void test_null_handles(void **state) {
  fixture *F = *state;
  double v[24] = {0}, d = 0, mat[576];
  size_t a = 0, b = 0;
  const char *msg = NULL;
  char buf[64];
  hf_system *s = NULL;
  hf_mobility *m = NULL;
  hf_stepper *st = NULL;
  hf_scene *sc = NULL;

  /* create/destroy: NULL out-pointers, NULL and *h == NULL to destroy */
  EXPECT_NULL_EINVAL(hf_system_create(NULL));
  EXPECT_NULL_EINVAL(hf_mobility_create(NULL, "rp", 0.5, 1));
  EXPECT_NULL_EINVAL(hf_stepper_create(NULL, "rk4", F->sys, F->rp));
  EXPECT_NULL_EINVAL(hf_scene_create(NULL));
  hf_system_destroy(NULL);
  hf_system_destroy(&s);
  hf_mobility_destroy(NULL);
  hf_mobility_destroy(&m);
  hf_stepper_destroy(NULL);
  hf_stepper_destroy(&st);
  hf_scene_destroy(NULL);
  hf_scene_destroy(&sc);

  /* last_error of NULL: HF_EINVAL and "NULL handle"; msg may be NULL */
  assert_int_equal(hf_system_last_error(NULL, &msg), HF_EINVAL);
  assert_string_equal(msg, "NULL handle");
  msg = NULL;
  assert_int_equal(hf_mobility_last_error(NULL, &msg), HF_EINVAL);
  assert_non_null(msg);
  msg = NULL;
  assert_int_equal(hf_stepper_last_error(NULL, &msg), HF_EINVAL);
  assert_non_null(msg);
  msg = NULL;
  assert_int_equal(hf_scene_last_error(NULL, &msg), HF_EINVAL);
  assert_non_null(msg);
  assert_int_equal(hf_system_last_error(F->sys, NULL), hf_system_last_error(F->sys, &msg));

  /* system.h */
  EXPECT_NULL_EINVAL(hf_system_set_radius(NULL, 1));
  EXPECT_NULL_EINVAL(hf_system_set_viscosity(NULL, 1));
  assert_true(hf_system_radius(NULL) == 0.0);
  assert_true(hf_system_viscosity(NULL) == 0.0);
  assert_int_equal(hf_system_defaulted(NULL), 0);
  assert_int_equal(hf_system_unset(NULL), 0);
  EXPECT_NULL_EINVAL(hf_system_create_unset(NULL));
  EXPECT_NULL_EINVAL(hf_system_add_fiber(NULL, 1, v));
  EXPECT_NULL_EINVAL(hf_system_add_straight_fiber(NULL, v, 0, 0, 1, 1));
  assert_int_equal(hf_system_num_beads(NULL), 0);
  assert_int_equal(hf_system_num_fibers(NULL), 0);
  EXPECT_NULL_EINVAL(hf_system_fiber_range(NULL, 0, &a, &b));
  assert_null(hf_system_positions(NULL));
  EXPECT_NULL_EINVAL(hf_system_set_positions(NULL, v));
  EXPECT_NULL_EINVAL(hf_system_set_force_fn(NULL, force_noop, NULL));
  EXPECT_NULL_EINVAL(hf_system_forces(NULL, 0, v, v));
  EXPECT_NULL_EINVAL(hf_system_energy(NULL, v, &d));
  EXPECT_NULL_EINVAL(hf_system_force_jacobian(NULL, v, mat));
  EXPECT_NULL_EINVAL(hf_system_force_jvp(NULL, v, v, mat));
  /* potential.h */
  EXPECT_NULL_EINVAL(hf_system_add_fene(NULL, 1, 1, 0.1));
  EXPECT_NULL_EINVAL(hf_system_add_harmonic(NULL, 1, 1));
  EXPECT_NULL_EINVAL(hf_system_add_bending(NULL, 1, 1));
  EXPECT_NULL_EINVAL(hf_system_add_constant_force(NULL, v));
  EXPECT_NULL_EINVAL(hf_system_add_contact_repulsion(NULL, 1, 0.01));
  EXPECT_NULL_EINVAL(hf_system_add_fiber_fene(NULL, 0, 1, 1, 0.1));
  EXPECT_NULL_EINVAL(hf_system_add_fiber_harmonic(NULL, 0, 1, 1));
  EXPECT_NULL_EINVAL(hf_system_add_fiber_bending(NULL, 0, 1, 1));
  EXPECT_NULL_EINVAL(hf_system_add_fiber_constant_force(NULL, 0, v));
  assert_int_equal(hf_system_num_potentials(NULL), 0);
  EXPECT_NULL_EINVAL(hf_system_clear_potentials(NULL));
  /* observables.h */
  EXPECT_NULL_EINVAL(hf_fiber_centre(NULL, 0, v));
  EXPECT_NULL_EINVAL(hf_fiber_end_to_end(NULL, 0, v));
  EXPECT_NULL_EINVAL(hf_fiber_angles(NULL, 0, &d, &d));
  EXPECT_NULL_EINVAL(hf_fiber_theta_tilde(NULL, 0, &d));
  EXPECT_NULL_EINVAL(hf_pair_separation(NULL, 0, 1, &d, &d, &d));
  EXPECT_NULL_EINVAL(hf_pair_end_distance(NULL, 0, 1, &d));
  EXPECT_NULL_EINVAL(hf_pair_aligned_residuals(NULL, 0, 1, v));
  /* mobility.h */
  assert_string_equal(hf_mobility_name(NULL), "");
  EXPECT_NULL_EINVAL(hf_mobility_apply(NULL, 1, v, v, v + 3));
  EXPECT_NULL_EINVAL(hf_mobility_matrix(NULL, 1, v, mat));
  EXPECT_NULL_EINVAL(hf_mobility_grand_matrix(NULL, 1, v, mat));
  EXPECT_NULL_EINVAL(hf_mobility_set_order(NULL, 3));
  assert_int_equal(hf_mobility_order(NULL), 0);
  EXPECT_NULL_EINVAL(hf_mobility_set_lubrication(NULL, 1));
  assert_int_equal(hf_mobility_lubrication(NULL), 0);
  EXPECT_NULL_EINVAL(hf_mobility_set_lubrication_tolerance(NULL, 1e-6));
  assert_true(hf_mobility_lubrication_cutoff(NULL) == 0.0);
  assert_true(hf_mobility_lubrication_achieved_tolerance(NULL) == 0.0);
  assert_int_equal(hf_mobility_num_evaluations(NULL), 0);
  EXPECT_NULL_EINVAL(hf_mobility_set_solver(NULL, "auto"));
  assert_string_equal(hf_mobility_solver(NULL, 1), "");
  assert_int_equal(hf_mobility_solver_iterations(NULL), 0);
  EXPECT_NULL_EINVAL(hf_mobility_set_solver_tolerance(NULL, 1e-6));
  assert_true(hf_mobility_solver_tolerance(NULL) == 0.0);
  assert_int_equal(hf_mobility_far_field_order(NULL), 0);
  EXPECT_NULL_EINVAL(hf_mobility_set_threads(NULL, 2));
  assert_int_equal(hf_mobility_threads(NULL), 0);
  assert_true(hf_mobility_threads_available() == 0 || hf_mobility_threads_available() == 1);
  /* stepper.h */
  EXPECT_NULL_EINVAL(hf_stepper_create(&st, "rk4", NULL, F->rp));
  assert_null(st);
  EXPECT_NULL_EINVAL(hf_stepper_create(&st, "rk4", F->sys, NULL));
  assert_null(st);
  assert_string_equal(hf_stepper_name(NULL), "");
  assert_int_equal(hf_stepper_order(NULL), 0);
  assert_int_equal(hf_stepper_is_adaptive(NULL), 0);
  EXPECT_NULL_EINVAL(hf_stepper_set_dt(NULL, 0.1));
  EXPECT_NULL_EINVAL(hf_stepper_set_tolerances(NULL, 1e-6, 1e-8));
  EXPECT_NULL_EINVAL(hf_stepper_set_dt_limits(NULL, 1e-12, 0));
  EXPECT_NULL_EINVAL(hf_stepper_set_max_steps(NULL, 10));
  EXPECT_NULL_EINVAL(hf_stepper_set_stop_end_distance(NULL, 1));
  EXPECT_NULL_EINVAL(hf_stepper_reset(NULL));
  EXPECT_NULL_EINVAL(hf_stepper_step(NULL, &d, 1));
  EXPECT_NULL_EINVAL(hf_stepper_integrate(NULL, &d, 1, 1, obs_noop, NULL));
  assert_int_equal(hf_stepper_stop_reason(NULL), HF_STOP_NONE);
  assert_int_equal(hf_stepper_num_steps(NULL), 0);
  assert_int_equal(hf_stepper_num_rejected(NULL), 0);
  assert_int_equal(hf_stepper_num_force_evals(NULL), 0);
  assert_int_equal(hf_stepper_num_mobility_evals(NULL), 0);
  assert_true(hf_stepper_last_dt(NULL) == 0.0);
  EXPECT_NULL_EINVAL(hf_stepper_set_mobility_reuse(NULL, 1));
  assert_int_equal(hf_stepper_mobility_reuse(NULL), 0);
  EXPECT_NULL_EINVAL(hf_stepper_set_jacobian_mode(NULL, HF_JACOBIAN_DENSE));
  assert_int_equal(hf_stepper_jacobian_mode(NULL), 0);
  assert_int_equal(hf_stepper_num_jacobian_evals(NULL), 0);
  assert_int_equal(hf_stepper_num_linear_solves(NULL), 0);
  assert_int_equal(hf_stepper_num_mobility_matrices(NULL), 0);
  assert_int_equal(hf_stepper_num_mobility_reuses(NULL), 0);
  EXPECT_NULL_EINVAL(hf_stepper_save_checkpoint(NULL, 0.0, "ck"));
  EXPECT_NULL_EINVAL(hf_stepper_load_checkpoint(NULL, &d, "ck"));
  EXPECT_NULL_EINVAL(hf_stepper_save_checkpoint_extra(NULL, 0.0, "ck", NULL, 0));
  EXPECT_NULL_EINVAL(hf_stepper_load_checkpoint_extra(NULL, &d, "ck", NULL, 0, NULL));
  EXPECT_NULL_EINVAL(hf_stepper_set_step_callback(NULL, NULL, NULL));
  EXPECT_NULL_EINVAL(hf_stepper_set_gap_floor(NULL, 1e-10));
  EXPECT_NULL_EINVAL(hf_stepper_set_dense_output(NULL, 1));
  assert_int_equal(hf_stepper_dense_output(NULL), 0);
  assert_true(hf_stepper_gap_floor(NULL) == 0.0);
  EXPECT_NULL_EINVAL(hf_stepper_gap_stop(NULL, NULL, NULL, NULL, NULL, NULL));
  /* scene.h */
  EXPECT_NULL_EINVAL(hf_scene_load_file(NULL, "x.scene"));
  EXPECT_NULL_EINVAL(hf_scene_parse_string(NULL, "k = 1", "x"));
  EXPECT_NULL_EINVAL(hf_scene_set(NULL, "k", "1"));
  EXPECT_NULL_EINVAL(hf_scene_get(NULL, "k", buf, sizeof buf));
  assert_int_equal(hf_scene_num_fibers(NULL), 0);
  assert_int_equal(hf_scene_num_warnings(NULL), 0);
  EXPECT_NULL_EINVAL(hf_scene_warning(NULL, 0, buf, sizeof buf));
  EXPECT_NULL_EINVAL(hf_scene_stop_pair(NULL, &a, &b));
  s = (hf_system *)F; /* garbage that must be overwritten with NULL */
  EXPECT_NULL_EINVAL(hf_scene_build_system(NULL, &s));
  assert_null(s);
  m = (hf_mobility *)F;
  EXPECT_NULL_EINVAL(hf_scene_build_mobility(NULL, &m));
  assert_null(m);
  st = (hf_stepper *)F;
  EXPECT_NULL_EINVAL(hf_scene_build_stepper(NULL, F->sys, F->rp, &st));
  assert_null(st);
  EXPECT_NULL_EINVAL(hf_scene_run(NULL, "out", progress_noop, NULL, &d, NULL));
  EXPECT_NULL_EINVAL(hf_scene_resume(NULL, "out", progress_noop, NULL, &d, NULL));
  EXPECT_NULL_EINVAL(hf_scene_run_checked(NULL, "out", HF_OUTPUT_REFUSE, NULL, NULL, NULL, &d, NULL));
  EXPECT_NULL_EINVAL(hf_scene_planned_output(NULL, &d, &d));
  EXPECT_NULL_EINVAL(hf_scene_write_file(NULL, "x.scene"));
}

/* ---- valid handles, NULL arrays, strings and out-pointers ---- */
static void test_null_arguments(void **state) {
  fixture *F = *state;
  double v[24], d, mat[576];
  size_t a;
  hf_system *sys = F->sys;
  hf_mobility *m = NULL;
  hf_stepper *st = NULL;

  EXPECT_ERR(system, sys, HF_EINVAL, hf_system_add_fiber(sys, 1, NULL));
  EXPECT_ERR(system, sys, HF_EINVAL, hf_system_add_straight_fiber(sys, NULL, 0, 0, 3, 1));
  EXPECT_ERR(system, sys, HF_EINVAL, hf_system_set_positions(sys, NULL));
  EXPECT_ERR(system, sys, HF_EINVAL, hf_system_forces(sys, 0, NULL, NULL));
  EXPECT_ERR(system, sys, HF_EINVAL, hf_system_energy(sys, NULL, NULL));
  EXPECT_ERR(system, sys, HF_EINVAL, hf_system_force_jacobian(sys, NULL, NULL));
  EXPECT_ERR(system, sys, HF_EINVAL, hf_system_force_jvp(sys, NULL, NULL, v));
  EXPECT_ERR(system, sys, HF_EINVAL, hf_system_force_jvp(sys, NULL, v, NULL));
  EXPECT_ERR(system, sys, HF_EINVAL, hf_system_add_constant_force(sys, NULL));
  /* outputs that may be NULL */
  assert_int_equal(hf_system_fiber_range(sys, 0, &a, NULL), HF_OK);
  assert_int_equal(hf_system_fiber_range(sys, 0, NULL, &a), HF_OK);
  /* observables: NULL outputs (pair_separation accepts NULL outputs) */
  assert_int_equal(hf_fiber_centre(sys, 0, NULL), HF_EINVAL);
  assert_int_equal(hf_fiber_end_to_end(sys, 0, NULL), HF_EINVAL);
  assert_int_equal(hf_fiber_angles(sys, 0, NULL, &d), HF_OK);
  assert_int_equal(hf_fiber_angles(sys, 0, &d, NULL), HF_OK);
  assert_int_equal(hf_fiber_theta_tilde(sys, 0, NULL), HF_EINVAL);
  assert_int_equal(hf_pair_separation(sys, 0, 1, &d, NULL, NULL), HF_OK);
  assert_int_equal(hf_pair_separation(sys, 0, 1, NULL, &d, NULL), HF_OK);
  assert_int_equal(hf_pair_end_distance(sys, 0, 1, NULL), HF_EINVAL);
  assert_int_equal(hf_pair_aligned_residuals(sys, 0, 1, NULL), HF_EINVAL);
  /* mobility */
  assert_int_equal(hf_mobility_create(&m, NULL, 0.5, 1), HF_EINVAL);
  assert_null(m);
  assert_int_equal(hf_mobility_create(&m, "", 0.5, 1), HF_EINVAL);
  assert_null(m);
  assert_int_equal(hf_mobility_create(&m, "rp-but-longer-than-any-model-name-that-exists", 0.5, 1), HF_EINVAL);
  assert_null(m);
  EXPECT_ERR(mobility, F->rp, HF_EINVAL, hf_mobility_apply(F->rp, 8, NULL, F->x, v));
  EXPECT_ERR(mobility, F->rp, HF_EINVAL, hf_mobility_apply(F->rp, 8, F->x, NULL, v));
  EXPECT_ERR(mobility, F->rp, HF_EINVAL, hf_mobility_apply(F->rp, 8, F->x, F->x, NULL));
  EXPECT_ERR(mobility, F->rp, HF_EINVAL, hf_mobility_matrix(F->rp, 8, NULL, mat));
  EXPECT_ERR(mobility, F->rp, HF_EINVAL, hf_mobility_matrix(F->rp, 8, F->x, NULL));
  EXPECT_ERR(mobility, F->free_, HF_EINVAL, hf_mobility_grand_matrix(F->free_, 1, F->x, NULL));
  /* stepper */
  assert_int_equal(hf_stepper_create(&st, NULL, sys, F->rp), HF_EINVAL);
  assert_null(st);
  assert_int_equal(hf_stepper_create(&st, "no such stepper", sys, F->rp), HF_EINVAL);
  assert_null(st);
  EXPECT_ERR(stepper, F->rk4, HF_EINVAL, hf_stepper_step(F->rk4, NULL, 1));
  EXPECT_ERR(stepper, F->rk4, HF_EINVAL, hf_stepper_integrate(F->rk4, NULL, 1, 1, NULL, NULL));
  EXPECT_ERR(stepper, F->rk4, HF_EINVAL, hf_stepper_save_checkpoint(F->rk4, 0.0, NULL));
  EXPECT_ERR(stepper, F->rk4, HF_EINVAL, hf_stepper_load_checkpoint(F->rk4, NULL, "ck"));
  EXPECT_ERR(stepper, F->rk4, HF_EINVAL, hf_stepper_load_checkpoint(F->rk4, &d, NULL));
  EXPECT_ERR(stepper, F->rk4, HF_EINVAL, hf_stepper_set_gap_floor(F->rk4, -1e-10));
  /* dense output: fixed-step steppers land on their outputs; 0/1 only */
  EXPECT_ERR(stepper, F->rk4, HF_ENOTSUP, hf_stepper_set_dense_output(F->rk4, 1));
  assert_int_equal(hf_stepper_dense_output(F->rk4), 0);
  EXPECT_ERR(stepper, F->dopri, HF_EINVAL, hf_stepper_set_dense_output(F->dopri, 2));
  assert_int_equal(hf_stepper_dense_output(F->dopri), 1);
  assert_int_equal(hf_stepper_set_dense_output(F->dopri, 0), HF_OK);
  assert_int_equal(hf_stepper_dense_output(F->dopri), 0);
  assert_int_equal(hf_stepper_set_dense_output(F->dopri, 1), HF_OK);
  assert_int_equal(hf_stepper_set_dense_output(F->rk4, 0), HF_OK);
  /* no gap-floor stop yet: undefined, the outputs untouched (const handle: nothing recorded) */
  size_t gi = 7;
  assert_int_equal(hf_stepper_gap_stop(F->rk4, &gi, NULL, NULL, NULL, NULL), HF_EUNDEFINED);
  assert_int_equal(gi, 7);
  assert_true(hf_stepper_gap_floor(F->rk4) > 0.0);
  /* scene */
  EXPECT_ERR(scene, F->sc, HF_EINVAL, hf_scene_load_file(F->sc, NULL));
  EXPECT_ERR(scene, F->sc, HF_EINVAL, hf_scene_parse_string(F->sc, NULL, "x"));
  EXPECT_ERR(scene, F->sc, HF_EINVAL, hf_scene_set(F->sc, NULL, "1"));
  EXPECT_ERR(scene, F->sc, HF_EINVAL, hf_scene_set(F->sc, "k", NULL));
  assert_int_equal(hf_scene_get(F->sc, NULL, (char *)v, 8), HF_EINVAL);
  assert_int_equal(hf_scene_get(F->sc, "k", NULL, 8), HF_EINVAL);
  EXPECT_ERR(scene, F->sc, HF_EINVAL, hf_scene_build_system(F->sc, NULL));
  EXPECT_ERR(scene, F->sc, HF_EINVAL, hf_scene_build_mobility(F->sc, NULL));
  EXPECT_ERR(scene, F->sc, HF_EINVAL, hf_scene_build_stepper(F->sc, sys, F->rp, NULL));
  st = (hf_stepper *)F;
  EXPECT_ERR(scene, F->sc, HF_EINVAL, hf_scene_build_stepper(F->sc, NULL, F->rp, &st));
  assert_null(st);
  st = (hf_stepper *)F;
  EXPECT_ERR(scene, F->sc, HF_EINVAL, hf_scene_build_stepper(F->sc, sys, NULL, &st));
  assert_null(st);
  EXPECT_ERR(scene, F->sc, HF_EINVAL, hf_scene_run(F->sc, NULL, NULL, NULL, NULL, NULL));
  EXPECT_ERR(scene, F->sc, HF_EINVAL, hf_scene_resume(F->sc, NULL, NULL, NULL, NULL, NULL));
  EXPECT_ERR(scene, F->sc, HF_EINVAL, hf_scene_run_checked(F->sc, NULL, HF_OUTPUT_REFUSE, NULL, NULL, NULL, NULL, NULL));
  EXPECT_ERR(scene, F->sc, HF_EINVAL, hf_scene_run_checked(F->sc, "out", 3, NULL, NULL, NULL, NULL, NULL));
  EXPECT_ERR(scene, F->sc, HF_EINVAL, hf_scene_write_file(F->sc, NULL));
  /* nothing changed */
  assert_int_equal(hf_system_num_beads(sys), 8);
  assert_int_equal(hf_scene_num_fibers(F->sc), 2);
  assert_int_equal(hf_system_energy(sys, NULL, &d), HF_OK);
  assert_finite(d);
}

/* ---- zero and huge sizes and indices ---- */
static void test_sizes(void **state) {
  fixture *F = *state;
  double v[24] = {0}, d = 0, mat[576], r[4];
  size_t a, b;
  char buf[64];
  hf_system *sys = F->sys;

  EXPECT_ERR(system, sys, HF_EINVAL, hf_system_add_fiber(sys, 0, v));
  EXPECT_ERR(system, sys, HF_EINVAL, hf_system_add_fiber(sys, SIZE_MAX, v));
  EXPECT_ERR(system, sys, HF_EINVAL, hf_system_add_fiber(sys, HUGE_N, v));
  EXPECT_ERR(system, sys, HF_EINVAL, hf_system_add_straight_fiber(sys, v, 0, 0, 0, 1));
  EXPECT_ERR(system, sys, HF_EINVAL, hf_system_add_straight_fiber(sys, v, 0, 0, SIZE_MAX, 1));
  /* 2^40 beads pass the size checks; the allocation fails (the ctest lets
   * AddressSanitizer's allocator return NULL, as malloc does) */
  EXPECT_ERR(system, sys, HF_ENOMEM, hf_system_add_straight_fiber(sys, v, 0, 0, (size_t)1 << 40, 1));
  assert_int_equal(hf_system_num_beads(sys), 8);
  /* indices out of range */
  /* functions of a const handle return their status without recording it */
  assert_int_equal(hf_system_fiber_range(sys, 2, &a, &b), HF_EDIM);
  assert_int_equal(hf_system_fiber_range(sys, SIZE_MAX, &a, &b), HF_EDIM);
  const size_t bad_k[] = {2, 3, SIZE_MAX, HUGE_N};
  for (size_t i = 0; i < sizeof bad_k / sizeof bad_k[0]; i++) {
    const size_t k = bad_k[i];
    assert_int_equal(hf_fiber_centre(sys, k, v), HF_EDIM);
    assert_int_equal(hf_fiber_end_to_end(sys, k, v), HF_EDIM);
    assert_int_equal(hf_fiber_angles(sys, k, &d, &d), HF_EDIM);
    assert_int_equal(hf_fiber_theta_tilde(sys, k, &d), HF_EDIM);
    assert_int_equal(hf_pair_separation(sys, 0, k, &d, &d, &d), HF_EDIM);
    assert_int_equal(hf_pair_separation(sys, k, 0, &d, &d, &d), HF_EDIM);
    assert_int_equal(hf_pair_end_distance(sys, k, 1, &d), HF_EDIM);
    assert_int_equal(hf_pair_aligned_residuals(sys, 0, k, r), HF_EDIM);
  }
  /* observables of an empty system */
  assert_int_equal(hf_fiber_centre(F->empty, 0, v), HF_EDIM);
  assert_null(hf_system_positions(F->empty));
  assert_int_equal(hf_system_num_beads(F->empty), 0);
  /* mobility: zero beads is an empty product, huge counts are refused before any allocation */
  assert_int_equal(hf_mobility_apply(F->rp, 0, v, v, v + 3), HF_OK);
  assert_int_equal(hf_mobility_matrix(F->rp, 0, v, mat), HF_OK);
  EXPECT_ERR(mobility, F->rp, HF_EINVAL, hf_mobility_apply(F->rp, SIZE_MAX, v, v, v + 3));
  EXPECT_ERR(mobility, F->rp, HF_EINVAL, hf_mobility_apply(F->rp, HUGE_N, v, v, v + 3));
  EXPECT_ERR(mobility, F->rp, HF_EINVAL, hf_mobility_matrix(F->rp, SIZE_MAX, v, mat));
  EXPECT_ERR(mobility, F->rp, HF_EINVAL, hf_mobility_matrix(F->rp, (size_t)1 << 33, v, mat));
  EXPECT_ERR(mobility, F->free_, HF_EINVAL, hf_mobility_grand_matrix(F->free_, SIZE_MAX, v, mat));
  EXPECT_ERR(mobility, F->mp, HF_EINVAL, hf_mobility_apply(F->mp, SIZE_MAX, v, v, v + 3));
  EXPECT_ERR(mobility, F->mp, HF_EINVAL, hf_mobility_matrix(F->mp, (size_t)1 << 33, v, mat));
  /* orders and flags */
  EXPECT_ERR(mobility, F->mp, HF_EINVAL, hf_mobility_set_order(F->mp, 0));
  EXPECT_ERR(mobility, F->mp, HF_EINVAL, hf_mobility_set_order(F->mp, -1));
  EXPECT_ERR(mobility, F->mp, HF_EINVAL, hf_mobility_set_order(F->mp, HF_MULTIPOLE_MAX_ORDER + 1));
  EXPECT_ERR(mobility, F->mp, HF_EINVAL, hf_mobility_set_order(F->mp, INT32_MAX));
  assert_int_equal(hf_mobility_order(F->mp), 3);
  EXPECT_ERR(mobility, F->mp, HF_EINVAL, hf_mobility_set_lubrication(F->mp, 2));
  EXPECT_ERR(mobility, F->mp, HF_EINVAL, hf_mobility_set_lubrication(F->mp, -1));
  assert_int_equal(hf_mobility_lubrication(F->mp), 1);
  EXPECT_ERR(mobility, F->rp, HF_ENOTSUP, hf_mobility_set_order(F->rp, 3));
  EXPECT_ERR(mobility, F->rp, HF_ENOTSUP, hf_mobility_set_lubrication(F->rp, 1));
  EXPECT_ERR(mobility, F->rp, HF_ENOTSUP, hf_mobility_set_lubrication_tolerance(F->rp, 1e-6));
  EXPECT_ERR(mobility, F->rp, HF_ENOTSUP, hf_mobility_grand_matrix(F->rp, 1, v, mat));
  assert_int_equal(hf_mobility_order(F->rp), 0);
  assert_int_equal(hf_mobility_lubrication(F->rp), 0);
  assert_true(hf_mobility_lubrication_cutoff(F->rp) == 0.0);
  assert_finite(hf_mobility_lubrication_cutoff(F->mp));
  EXPECT_ERR(mobility, F->mp, HF_EINVAL, hf_mobility_set_solver(F->mp, "cholesky"));
  EXPECT_ERR(mobility, F->mp, HF_EINVAL, hf_mobility_set_solver(F->mp, NULL));
  assert_string_equal(hf_mobility_solver(F->mp, 256), "dense");
  assert_string_equal(hf_mobility_solver(F->mp, 257), "iterative");
  assert_int_equal(hf_mobility_set_solver(F->rp, "iterative"), HF_OK); /* accepted and ignored */
  assert_string_equal(hf_mobility_solver(F->rp, 10), "");
  assert_int_equal(hf_mobility_solver_iterations(F->rp), 0);
  assert_true(hf_mobility_solver_tolerance(F->mp) == HF_MOBILITY_SOLVER_TOLERANCE);
  EXPECT_ERR(mobility, F->mp, HF_EINVAL, hf_mobility_set_solver_tolerance(F->mp, 0.0));
  EXPECT_ERR(mobility, F->mp, HF_EINVAL, hf_mobility_set_solver_tolerance(F->mp, -1e-6));
  EXPECT_ERR(mobility, F->mp, HF_EINVAL, hf_mobility_set_solver_tolerance(F->mp, 0.5));
  EXPECT_ERR(mobility, F->mp, HF_EINVAL, hf_mobility_set_solver_tolerance(F->mp, NAN));
  EXPECT_ERR(mobility, F->mp, HF_EINVAL, hf_mobility_set_solver_tolerance(F->mp, INFINITY));
  assert_true(hf_mobility_solver_tolerance(F->mp) == HF_MOBILITY_SOLVER_TOLERANCE); /* unchanged */
  assert_int_equal(hf_mobility_set_solver_tolerance(F->rp, 1e-6), HF_OK); /* accepted and ignored */
  assert_true(hf_mobility_solver_tolerance(F->rp) == 0.0);
  assert_int_equal(hf_mobility_far_field_order(F->rp), 0);
  assert_int_equal(hf_mobility_far_field_order(F->mp), 0); /* no iterative call yet */
  EXPECT_ERR(mobility, F->mp, HF_EINVAL, hf_mobility_set_threads(F->mp, 0));
  EXPECT_ERR(mobility, F->mp, HF_EINVAL, hf_mobility_set_threads(F->mp, INT32_MIN));
  EXPECT_ERR(mobility, F->mp, HF_EINVAL, hf_mobility_set_threads(F->mp, HF_MOBILITY_MAX_THREADS + 1));
  assert_int_equal(hf_mobility_threads(F->mp), 1); /* unchanged by the refused calls */
  assert_true(hf_mobility_lubrication_achieved_tolerance(F->rp) == 0.0);
  assert_finite(hf_mobility_lubrication_achieved_tolerance(F->mp));
  /* stepper */
  assert_int_equal(hf_stepper_set_max_steps(F->dopri, SIZE_MAX), HF_OK);
  assert_int_equal(hf_stepper_set_max_steps(F->dopri, 0), HF_OK);
  EXPECT_ERR(stepper, F->rk4, HF_EINVAL, hf_stepper_set_mobility_reuse(F->rk4, 2));
  EXPECT_ERR(stepper, F->rk4, HF_ENOTSUP, hf_stepper_set_mobility_reuse(F->rk4, 1));
  assert_int_equal(hf_stepper_mobility_reuse(F->rk4), 0);
  EXPECT_ERR(stepper, F->rk4, HF_EINVAL, hf_stepper_set_jacobian_mode(F->rk4, 7));
  EXPECT_ERR(stepper, F->rk4, HF_ENOTSUP, hf_stepper_set_jacobian_mode(F->rk4, HF_JACOBIAN_DENSE));
  assert_int_equal(hf_stepper_jacobian_mode(F->rk4), 0);
  /* stepper on a system without beads */
  hf_stepper *st = (hf_stepper *)F;
  assert_int_equal(hf_stepper_create(&st, "rk4", F->empty, F->rp), HF_EINVAL);
  assert_null(st);
  /* scene: buffers of size 0 and 1 */
  assert_int_equal(hf_scene_get(F->sc, "k", buf, 0), HF_EDIM);
  assert_int_equal(hf_scene_get(F->sc, "k", buf, 1), HF_EDIM);
  assert_int_equal(hf_scene_get(F->sc, "k", buf, sizeof buf), HF_OK);
  assert_int_equal(hf_scene_get(F->sc, "no_such_key", buf, sizeof buf), HF_EINVAL);
  EXPECT_ERR(scene, F->sc, HF_EPARSE, hf_scene_parse_string(F->sc, "fiber 0 0 0 0 0 0\n", "s"));
  EXPECT_ERR(scene, F->sc, HF_EPARSE, hf_scene_parse_string(F->sc, "fiber 18446744073709551616 0 0 0 0 0\n", "s"));
  EXPECT_ERR(scene, F->sc, HF_EPARSE, hf_scene_parse_string(F->sc, "beads 3\n0 0 0\n", "s"));
  EXPECT_ERR(scene, F->sc, HF_EPARSE, hf_scene_parse_string(F->sc, "beads 1e300\n", "s"));
  assert_int_equal(hf_scene_num_fibers(F->sc), 2);
  /* a line longer than any buffer */
  char *longline = malloc(100000);
  assert_non_null(longline);
  memset(longline, 'k', 99999);
  longline[99999] = '\0';
  EXPECT_ERR(scene, F->sc, HF_EPARSE, hf_scene_parse_string(F->sc, longline, "long"));
  free(longline);
}

/* ---- NaN and Inf ---- */
static void test_nonfinite(void **state) {
  fixture *F = *state;
  const double bad[] = {NAN, INFINITY, -INFINITY};
  double v[24], mat[576], d;
  hf_system *sys = F->sys;
  for (size_t i = 0; i < 3; i++) {
    const double b = bad[i];
    double x[24];
    memcpy(x, F->x, sizeof x);
    x[7] = b;
    const double c[3] = {0, b, 0};
    EXPECT_ERR(system, sys, HF_EINVAL, hf_system_set_radius(sys, b));
    EXPECT_ERR(system, sys, HF_EINVAL, hf_system_set_viscosity(sys, b));
    EXPECT_ERR(system, sys, HF_EINVAL, hf_system_add_fiber(sys, 1, c));
    EXPECT_ERR(system, sys, HF_EINVAL, hf_system_add_straight_fiber(sys, c, 0, 0, 2, 1));
    EXPECT_ERR(system, sys, HF_EINVAL, hf_system_add_straight_fiber(sys, F->x, b, 0, 2, 1));
    EXPECT_ERR(system, sys, HF_EINVAL, hf_system_add_straight_fiber(sys, F->x, 0, b, 2, 1));
    EXPECT_ERR(system, sys, HF_EINVAL, hf_system_add_straight_fiber(sys, F->x, 0, 0, 2, b));
    EXPECT_ERR(system, sys, HF_EINVAL, hf_system_set_positions(sys, x));
    EXPECT_ERR(system, sys, HF_EINVAL, hf_system_add_fene(sys, b, 1, 0.1));
    EXPECT_ERR(system, sys, HF_EINVAL, hf_system_add_fene(sys, 1, b, 0.1));
    EXPECT_ERR(system, sys, HF_EINVAL, hf_system_add_fene(sys, 1, 1, b));
    EXPECT_ERR(system, sys, HF_EINVAL, hf_system_add_harmonic(sys, b, 1));
    EXPECT_ERR(system, sys, HF_EINVAL, hf_system_add_harmonic(sys, 1, b));
    EXPECT_ERR(system, sys, HF_EINVAL, hf_system_add_bending(sys, b, 1));
    EXPECT_ERR(system, sys, HF_EINVAL, hf_system_add_bending(sys, 1, b));
    EXPECT_ERR(system, sys, HF_EINVAL, hf_system_add_constant_force(sys, c));
    EXPECT_ERR(system, sys, HF_EINVAL, hf_system_add_contact_repulsion(sys, b, 0.01));
    EXPECT_ERR(system, sys, HF_EINVAL, hf_system_add_contact_repulsion(sys, 1, b));
    EXPECT_ERR(system, sys, HF_EINVAL, hf_system_add_fiber_fene(sys, 0, b, 1, 0.1));
    EXPECT_ERR(system, sys, HF_EINVAL, hf_system_add_fiber_harmonic(sys, 0, 1, b));
    EXPECT_ERR(system, sys, HF_EINVAL, hf_system_add_fiber_bending(sys, 0, b, 1));
    EXPECT_ERR(system, sys, HF_EINVAL, hf_system_add_fiber_constant_force(sys, 0, c));
    EXPECT_ERR(system, sys, HF_EDIM, hf_system_add_fiber_bending(sys, HUGE_N, 1, 1));
    /* non-finite positions are outside the model */
    EXPECT_ERR(system, sys, HF_EDOMAIN, hf_system_forces(sys, 0, x, v));
    EXPECT_ERR(system, sys, HF_EDOMAIN, hf_system_energy(sys, x, &d));
    EXPECT_ERR(system, sys, HF_EDOMAIN, hf_system_force_jacobian(sys, x, mat));
    EXPECT_ERR(system, sys, HF_EDOMAIN, hf_system_force_jvp(sys, x, F->x, v));
    EXPECT_ERR(system, sys, HF_EINVAL, hf_system_force_jvp(sys, F->x, x, v));
    /* the potentials do not depend on time: any t gives finite forces or a failure */
    if (hf_system_forces(sys, b, NULL, v) == HF_OK)
      for (size_t k = 0; k < 24; k++) assert_finite(v[k]);
    /* mobility */
    hf_mobility *m = (hf_mobility *)F;
    assert_int_equal(hf_mobility_create(&m, "rp", b, 1), HF_EINVAL);
    assert_null(m);
    assert_int_equal(hf_mobility_create(&m, "rp", 0.5, b), HF_EINVAL);
    assert_null(m);
    hf_mobility *ms[] = {F->rp, F->free_, F->mp};
    for (size_t j = 0; j < 3; j++) {
      EXPECT_ERR(mobility, ms[j], HF_EINVAL, hf_mobility_apply(ms[j], 8, x, F->x, v));
      EXPECT_ERR(mobility, ms[j], HF_EINVAL, hf_mobility_apply(ms[j], 8, F->x, x, v));
      EXPECT_ERR(mobility, ms[j], HF_EINVAL, hf_mobility_matrix(ms[j], 8, x, mat));
    }
    EXPECT_ERR(mobility, F->mp, HF_EINVAL, hf_mobility_set_lubrication_tolerance(F->mp, b));
    /* stepper settings */
    EXPECT_ERR(stepper, F->dopri, HF_EINVAL, hf_stepper_set_dt(F->dopri, b));
    EXPECT_ERR(stepper, F->dopri, HF_EINVAL, hf_stepper_set_tolerances(F->dopri, b, 1e-8));
    EXPECT_ERR(stepper, F->dopri, HF_EINVAL, hf_stepper_set_tolerances(F->dopri, 1e-6, b));
    EXPECT_ERR(stepper, F->dopri, HF_EINVAL, hf_stepper_set_dt_limits(F->dopri, b, 0));
    EXPECT_ERR(stepper, F->dopri, HF_EINVAL, hf_stepper_set_dt_limits(F->dopri, 1e-12, b == INFINITY ? NAN : b));
    EXPECT_ERR(stepper, F->dopri, HF_EINVAL, hf_stepper_set_stop_end_distance(F->dopri, b));
    EXPECT_ERR(stepper, F->dopri, HF_EINVAL, hf_stepper_set_gap_floor(F->dopri, b));
    assert_finite(hf_stepper_gap_floor(F->dopri));
    double t = b;
    EXPECT_ERR(stepper, F->rk4, HF_EINVAL, hf_stepper_step(F->rk4, &t, 1));
    t = 0;
    EXPECT_ERR(stepper, F->rk4, HF_EINVAL, hf_stepper_step(F->rk4, &t, b == -INFINITY ? NAN : b));
    t = b;
    EXPECT_ERR(stepper, F->rk4, HF_EINVAL, hf_stepper_integrate(F->rk4, &t, 1, 1, NULL, NULL));
    t = 0;
    EXPECT_ERR(stepper, F->rk4, HF_EINVAL, hf_stepper_integrate(F->rk4, &t, b, 1, NULL, NULL));
    EXPECT_ERR(stepper, F->rk4, HF_EINVAL, hf_stepper_integrate(F->rk4, &t, 1, b, NULL, NULL));
    assert_true(t == 0.0);
    /* scene values */
    const char *texts[] = {"nan", "inf", "-inf"};
    EXPECT_ERR2(scene, F->sc, HF_EINVAL, HF_EPARSE, hf_scene_set(F->sc, "radius", texts[i]));
    EXPECT_ERR2(scene, F->sc, HF_EINVAL, HF_EPARSE, hf_scene_set(F->sc, "k", texts[i]));
    EXPECT_ERR2(scene, F->sc, HF_EINVAL, HF_EPARSE, hf_scene_set(F->sc, "t_end", texts[i]));
    char line[64];
    snprintf(line, sizeof line, "viscosity = %s\n", texts[i]);
    EXPECT_ERR(scene, F->sc, HF_EPARSE, hf_scene_parse_string(F->sc, line, "nonfinite"));
    snprintf(line, sizeof line, "fiber 4 0 %s 0 90 0\n", texts[i]);
    EXPECT_ERR(scene, F->sc, HF_EPARSE, hf_scene_parse_string(F->sc, line, "nonfinite"));
    snprintf(line, sizeof line, "beads 1\n0 0 %s\n", texts[i]);
    EXPECT_ERR(scene, F->sc, HF_EPARSE, hf_scene_parse_string(F->sc, line, "nonfinite"));
  }
  /* nothing changed */
  assert_true(hf_system_radius(sys) == 0.5);
  assert_true(hf_system_viscosity(sys) == 1 / T_PI);
  assert_int_equal(hf_system_num_beads(sys), 8);
  assert_int_equal(hf_system_num_potentials(sys), 3);
  assert_memory_equal(hf_system_positions(sys), F->x, sizeof F->x);
  assert_true(hf_stepper_last_dt(F->dopri) == 0.0);
}

/* ---- negative and zero radii, viscosities, stiffnesses, lengths ---- */
static void test_negative(void **state) {
  fixture *F = *state;
  hf_system *sys = F->sys;
  const double neg[] = {-0.5, 0.0, -DBL_MIN, -DBL_MAX};
  for (size_t i = 0; i < sizeof neg / sizeof neg[0]; i++) {
    const double b = neg[i];
    EXPECT_ERR(system, sys, HF_EINVAL, hf_system_set_radius(sys, b));
    EXPECT_ERR(system, sys, HF_EINVAL, hf_system_set_viscosity(sys, b));
    hf_mobility *m = (hf_mobility *)F;
    assert_int_equal(hf_mobility_create(&m, "rp", b, 1), HF_EINVAL);
    assert_null(m);
    m = (hf_mobility *)F;
    assert_int_equal(hf_mobility_create(&m, "multipole", 0.5, b), HF_EINVAL);
    assert_null(m);
    EXPECT_ERR(system, sys, HF_EINVAL, hf_system_add_fene(sys, 1, b, 0.1));
    EXPECT_ERR(system, sys, HF_EINVAL, hf_system_add_fene(sys, 1, 1, b));
    EXPECT_ERR(system, sys, HF_EINVAL, hf_system_add_harmonic(sys, 1, b));
    EXPECT_ERR(system, sys, HF_EINVAL, hf_system_add_bending(sys, 1, b));
    EXPECT_ERR(system, sys, HF_EINVAL, hf_system_add_straight_fiber(sys, F->x, 0, 0, 3, b));
    EXPECT_ERR(system, sys, HF_EINVAL, hf_system_add_contact_repulsion(sys, 1, b));
    EXPECT_ERR(stepper, F->rk4, HF_EINVAL, hf_stepper_set_dt(F->rk4, b < 0 ? b : -1));
    EXPECT_ERR(stepper, F->dopri, HF_EINVAL, hf_stepper_set_stop_end_distance(F->dopri, b < 0 ? b : -1));
    EXPECT_ERR(mobility, F->mp, HF_EINVAL, hf_mobility_set_lubrication_tolerance(F->mp, b));
    if (b < 0) {
      EXPECT_ERR(system, sys, HF_EINVAL, hf_system_add_fene(sys, b, 1, 0.1));
      EXPECT_ERR(system, sys, HF_EINVAL, hf_system_add_harmonic(sys, b, 1));
      EXPECT_ERR(system, sys, HF_EINVAL, hf_system_add_bending(sys, b, 1));
      EXPECT_ERR(system, sys, HF_EINVAL, hf_system_add_contact_repulsion(sys, b, 0.01));
      EXPECT_ERR(stepper, F->dopri, HF_EINVAL, hf_stepper_set_tolerances(F->dopri, b, 1e-8));
      EXPECT_ERR(stepper, F->dopri, HF_EINVAL, hf_stepper_set_tolerances(F->dopri, 1e-6, b));
      EXPECT_ERR(stepper, F->dopri, HF_EINVAL, hf_stepper_set_dt_limits(F->dopri, b, 0));
      EXPECT_ERR(stepper, F->dopri, HF_EINVAL, hf_stepper_set_dt_limits(F->dopri, 1e-12, b));
    }
  }
  EXPECT_ERR(system, sys, HF_EINVAL, hf_system_add_fene(sys, 1, 1, 2)); /* delta > l0 */
  EXPECT_ERR(stepper, F->dopri, HF_EINVAL, hf_stepper_set_tolerances(F->dopri, 0, 0));
  EXPECT_ERR(mobility, F->mp, HF_EINVAL, hf_mobility_set_lubrication_tolerance(F->mp, 1));
  char line[64];
  const char *keys[] = {"radius", "viscosity", "l0", "dt_out"};
  for (size_t i = 0; i < sizeof keys / sizeof keys[0]; i++) {
    snprintf(line, sizeof line, "%s = -1\n", keys[i]);
    EXPECT_ERR(scene, F->sc, HF_EPARSE, hf_scene_parse_string(F->sc, line, "neg"));
    /* hf_scene_set: HF_EINVAL for a value out of range (HF_EPARSE for text that is no number) */
    EXPECT_ERR(scene, F->sc, HF_EINVAL, hf_scene_set(F->sc, keys[i], "0"));
    EXPECT_ERR(scene, F->sc, HF_EINVAL, hf_scene_set(F->sc, keys[i], "-1"));
  }
  EXPECT_ERR(scene, F->sc, HF_EINVAL, hf_scene_set(F->sc, "k", "-1"));
  EXPECT_ERR(scene, F->sc, HF_EINVAL, hf_scene_set(F->sc, "no_such_key", "1"));
  EXPECT_ERR2(scene, F->sc, HF_EINVAL, HF_EPARSE, hf_scene_set(F->sc, "k", "abc"));
  EXPECT_ERR(scene, F->sc, HF_EIO, hf_scene_load_file(F->sc, "/nonexistent/dir/x.scene"));
  EXPECT_ERR(scene, F->sc, HF_EIO, hf_scene_write_file(F->sc, "/nonexistent/dir/x.scene"));
  EXPECT_ERR(scene, F->sc, HF_EIO, hf_scene_run(F->sc, "/proc/hydrofiber-cannot-write-here", NULL, NULL, NULL, NULL));
  EXPECT_ERR(scene, F->sc, HF_EIO, hf_scene_resume(F->sc, "/proc/hydrofiber-cannot-write-here", NULL, NULL, NULL, NULL));
  /* checkpoints: bad times and paths; a failed load changes nothing */
  double tck = 0.0;
  EXPECT_ERR(stepper, F->dopri, HF_EINVAL, hf_stepper_save_checkpoint(F->dopri, NAN, "ck"));
  EXPECT_ERR(stepper, F->dopri, HF_EINVAL, hf_stepper_save_checkpoint(F->dopri, INFINITY, "ck"));
  EXPECT_ERR(stepper, F->dopri, HF_EINVAL, hf_stepper_save_checkpoint(F->dopri, 0.0, ""));
  EXPECT_ERR(stepper, F->dopri, HF_EIO, hf_stepper_save_checkpoint(F->dopri, 0.0, "/nonexistent/dir/ck"));
  EXPECT_ERR(stepper, F->dopri, HF_EIO, hf_stepper_load_checkpoint(F->dopri, &tck, "/nonexistent/dir/ck"));
  EXPECT_ERR(stepper, F->dopri, HF_EINVAL, hf_stepper_load_checkpoint(F->dopri, &tck, ""));
  assert_true(tck == 0.0);
  /* everything as it was */
  assert_true(hf_system_radius(sys) == 0.5);
  assert_int_equal(hf_system_num_potentials(sys), 3);
  char buf[64];
  assert_int_equal(hf_scene_get(F->sc, "radius", buf, sizeof buf), HF_OK);
  assert_true(atof(buf) == 0.5);
}

/* ---- the handles still work after all that, and results are finite ---- */
static void test_still_usable(void **state) {
  fixture *F = *state;
  double v[24], mat[576], d, th, ph, r[4];
  size_t a, b;
  hf_system *sys = F->sys;
  assert_string_equal(hf_mobility_name(F->rp), "rp");
  assert_int_equal(hf_mobility_apply(F->rp, 8, F->x, F->x, v), HF_OK);
  for (size_t i = 0; i < 24; i++) assert_finite(v[i]);
  assert_int_equal(hf_mobility_matrix(F->free_, 8, F->x, mat), HF_OK);
  assert_int_equal(hf_mobility_grand_matrix(F->free_, 1, F->x, mat), HF_OK);
  assert_true(hf_mobility_num_evaluations(F->rp) > 0);
  assert_int_equal(hf_system_fiber_range(sys, 1, &a, &b), HF_OK);
  assert_int_equal(a, 4);
  assert_int_equal(hf_system_forces(sys, 0, NULL, v), HF_OK);
  assert_int_equal(hf_system_force_jvp(sys, NULL, F->x, v), HF_OK);
  assert_int_equal(hf_fiber_centre(sys, 1, v), HF_OK);
  assert_int_equal(hf_fiber_end_to_end(sys, 1, v), HF_OK);
  assert_int_equal(hf_fiber_angles(sys, 1, &th, &ph), HF_OK);
  assert_int_equal(hf_fiber_theta_tilde(sys, 1, &d), HF_OK);
  assert_int_equal(hf_pair_end_distance(sys, 0, 1, &d), HF_OK);
  assert_int_equal(hf_pair_aligned_residuals(sys, 0, 1, r), HF_OK);
  assert_int_equal(hf_system_force_jacobian(sys, NULL, mat), HF_OK);
  for (size_t i = 0; i < 576; i++) assert_finite(mat[i]);
  /* a user force that returns NaN is refused, not propagated */
  assert_int_equal(hf_system_set_force_fn(sys, force_nan, NULL), HF_OK);
  EXPECT_ERR(system, sys, HF_EDOMAIN, hf_system_forces(sys, 0, NULL, v));
  double t = 0;
  assert_int_equal(hf_stepper_set_dt(F->rk4, 0.01), HF_OK);
  assert_true(hf_stepper_step(F->rk4, &t, 1) != HF_OK);
  assert_true(t == 0.0);
  assert_memory_equal(hf_system_positions(sys), F->x, sizeof F->x);
  assert_int_equal(hf_system_set_force_fn(sys, NULL, NULL), HF_OK);
  assert_int_equal(hf_stepper_reset(F->rk4), HF_OK);
  /* the stepper runs */
  assert_int_equal(hf_stepper_set_dt_limits(F->dopri, 1e-12, 0), HF_OK);
  assert_int_equal(hf_stepper_set_tolerances(F->dopri, 1e-6, 1e-8), HF_OK);
  assert_int_equal(hf_stepper_set_dt(F->dopri, 0), HF_OK);
  assert_int_equal(hf_stepper_set_stop_end_distance(F->dopri, 0), HF_OK);
  assert_int_equal(hf_stepper_set_max_steps(F->dopri, 0), HF_OK);
  t = 0;
  assert_int_equal(hf_stepper_step(F->dopri, &t, 0.5), HF_OK);
  assert_true(t > 0 && t <= 0.5);
  assert_int_equal(hf_stepper_integrate(F->dopri, &t, 1, 0.5, obs_noop, NULL), HF_OK);
  assert_int_equal(hf_stepper_stop_reason(F->dopri), HF_STOP_TEND);
  assert_true(t == 1.0);
  assert_true(hf_stepper_num_steps(F->dopri) > 0);
  assert_true(hf_stepper_num_force_evals(F->dopri) >= hf_stepper_num_steps(F->dopri));
  assert_true(hf_stepper_num_mobility_evals(F->dopri) > 0);
  assert_true(hf_stepper_num_rejected(F->dopri) < 1000);
  assert_finite(hf_stepper_last_dt(F->dopri));
  assert_int_equal(hf_stepper_num_jacobian_evals(F->dopri), 0);
  assert_int_equal(hf_stepper_num_linear_solves(F->dopri), 0);
  assert_int_equal(hf_stepper_num_mobility_matrices(F->dopri), 0);
  assert_int_equal(hf_stepper_num_mobility_reuses(F->dopri), 0);
  assert_int_equal(hf_stepper_order(F->dopri), 5);
  assert_int_equal(hf_stepper_is_adaptive(F->dopri), 1);
  assert_string_equal(hf_stepper_name(F->dopri), "dopri5");
  assert_int_equal(hf_system_set_positions(sys, F->x), HF_OK);
  assert_int_equal(hf_stepper_reset(F->dopri), HF_OK);
  assert_int_equal(hf_system_clear_potentials(F->empty), HF_OK);
  /* the scene builds */
  hf_system *s2 = NULL;
  hf_mobility *m2 = NULL;
  hf_stepper *st2 = NULL;
  assert_int_equal(hf_scene_build_system(F->sc, &s2), HF_OK);
  assert_int_equal(hf_scene_build_mobility(F->sc, &m2), HF_OK);
  assert_int_equal(hf_scene_build_stepper(F->sc, s2, m2, &st2), HF_OK);
  assert_int_equal(hf_system_num_beads(s2), 8);
  hf_stepper_destroy(&st2);
  hf_mobility_destroy(&m2);
  hf_system_destroy(&s2);
}

/* ---- the plug-in interface (evaluator.h, user potentials), *_create_ex, the version handshake ---- */
static int tbl_apply(hf_mobility *m, void *impl, size_t n, const double *x, const double *f, double *u) {
  (void)m, (void)impl, (void)x;
  for (size_t i = 0; i < 3 * n; i++) u[i] = f[i];
  return HF_OK;
}
static int tbl_forces(hf_system *sys, void *impl, size_t n, const double *x, double *f, double *U) {
  (void)sys, (void)impl, (void)x, (void)n, (void)f;
  if (U) *U += 1.0;
  return HF_OK;
}

static void test_plugin_api(void **state) {
  fixture *F = *state;
  char buf[512];
  hf_mobility *m = (hf_mobility *)&buf; /* must be overwritten with NULL */
  const hf_mobility_ops ops = {HF_MOBILITY_OPS_VERSION, sizeof(hf_mobility_ops), "ident", 0, tbl_apply,
                               NULL, NULL, NULL, NULL};
  EXPECT_NULL_EINVAL(hf_mobility_create_custom(NULL, &ops, NULL, 0.5, 1));
  EXPECT_NULL_EINVAL(hf_mobility_create_custom(&m, NULL, NULL, 0.5, 1));
  assert_null(m);
  hf_mobility_ops bad = ops;
  bad.version = HF_MOBILITY_OPS_VERSION + 1;
  assert_int_equal(hf_mobility_create_custom_ex(&m, &bad, NULL, 0.5, 1, buf, sizeof buf), HF_EVERSION);
  assert_null(m);
  assert_non_null(strstr(buf, "version"));
  bad = ops;
  bad.struct_size = 8;
  assert_int_equal(hf_mobility_create_custom(&m, &bad, NULL, 0.5, 1), HF_EVERSION);
  bad = ops;
  bad.flags = 0x100;
  assert_int_equal(hf_mobility_create_custom(&m, &bad, NULL, 0.5, 1), HF_EVERSION);
  bad = ops;
  bad.apply = NULL;
  assert_int_equal(hf_mobility_create_custom_ex(&m, &bad, NULL, 0.5, 1, buf, sizeof buf), HF_EINVAL);
  assert_non_null(strstr(buf, "apply"));
  bad = ops;
  bad.name = "";
  assert_int_equal(hf_mobility_create_custom(&m, &bad, NULL, 0.5, 1), HF_EINVAL);
  assert_int_equal(hf_mobility_create_custom(&m, &ops, NULL, -0.5, 1), HF_EINVAL);
  assert_int_equal(hf_mobility_create_custom(&m, &ops, NULL, 0.5, NAN), HF_EINVAL);
  assert_null(m);
  assert_int_equal(hf_mobility_create_custom_ex(&m, &ops, F, 0.5, 1, buf, sizeof buf), HF_OK);
  assert_string_equal(buf, "");
  assert_string_equal(hf_mobility_name(m), "ident");
  assert_ptr_equal(hf_mobility_impl(m), F);
  assert_null(hf_mobility_impl(F->rp));
  assert_null(hf_mobility_impl(NULL));
  assert_int_equal(hf_mobility_flags(m), 0);
  assert_int_equal(hf_mobility_flags(F->free_), HF_MOBILITY_CONSTANT | HF_MOBILITY_TRANSLATION_INVARIANT);
  assert_int_equal(hf_mobility_flags(F->rp), HF_MOBILITY_TRANSLATION_INVARIANT);
  assert_int_equal(hf_mobility_flags(NULL), 0);
  const uint64_t g = hf_mobility_settings_generation(m);
  assert_true(g >= 1);
  assert_int_equal(hf_mobility_settings_changed(m), HF_OK);
  assert_true(hf_mobility_settings_generation(m) == g + 1);
  assert_true(hf_mobility_settings_generation(NULL) == 0);
  EXPECT_NULL_EINVAL(hf_mobility_settings_changed(NULL));
  EXPECT_NULL_EINVAL(hf_mobility_set_error(NULL, HF_EDOMAIN, "x"));
  assert_int_equal(hf_mobility_set_error(m, HF_OK, "x"), HF_EINVAL);
  EXPECT_ERR(mobility, m, HF_EDOMAIN, hf_mobility_set_error(m, HF_EDOMAIN, NULL));
  EXPECT_NULL_EINVAL(hf_mobility_prepare(NULL, 1, F->x));
  EXPECT_ERR(mobility, m, HF_EINVAL, hf_mobility_prepare(m, 1, NULL));
  assert_int_equal(hf_mobility_prepare(m, 1, F->x), HF_OK);
  assert_true(hf_mobility_radius(m) == 0.5 && hf_mobility_viscosity(m) == 1.0);
  assert_true(hf_mobility_radius(NULL) == 0.0 && hf_mobility_viscosity(NULL) == 0.0);
  hf_mobility_destroy(&m);
  /* create_ex of the built-ins */
  assert_int_equal(hf_mobility_create_ex(&m, "rpy2", 0.5, 1, buf, sizeof buf), HF_EINVAL);
  assert_null(m);
  assert_non_null(strstr(buf, "rpy2"));
  assert_int_equal(hf_mobility_create_ex(&m, "rp", 0.5, 1, NULL, 0), HF_OK); /* no buffer: fine */
  hf_mobility_destroy(&m);
  assert_int_equal(hf_mobility_create_ex(NULL, "rp", 0.5, 1, buf, 4), HF_EINVAL);
  assert_true(strlen(buf) == 3); /* truncated, terminated */
  hf_system *sys = NULL;
  assert_int_equal(hf_system_create_ex(NULL, buf, sizeof buf), HF_EINVAL);
  assert_true(buf[0] != '\0');
  assert_int_equal(hf_system_create_ex(&sys, buf, sizeof buf), HF_OK);
  assert_string_equal(buf, "");
  hf_scene *sc = NULL;
  assert_int_equal(hf_scene_create_ex(NULL, buf, sizeof buf), HF_EINVAL);
  assert_true(buf[0] != '\0');
  assert_int_equal(hf_scene_create_ex(&sc, buf, sizeof buf), HF_OK);
  hf_scene_destroy(&sc);
  hf_stepper *st = NULL;
  assert_int_equal(hf_stepper_create_ex(&st, "rk4", F->empty, F->rp, buf, sizeof buf), HF_EINVAL);
  assert_non_null(strstr(buf, "no beads"));
  assert_int_equal(hf_stepper_create_ex(&st, "rk5", F->sys, F->rp, buf, sizeof buf), HF_EINVAL);
  assert_non_null(strstr(buf, "rk5"));
  assert_int_equal(hf_stepper_create_ex(&st, "rk4", F->sys, F->rp, buf, sizeof buf), HF_OK);
  hf_stepper_destroy(&st);
  /* user potentials */
  const hf_potential_ops pops = {HF_POTENTIAL_OPS_VERSION, sizeof(hf_potential_ops), "one", 0, tbl_forces,
                                 NULL, NULL, NULL};
  EXPECT_NULL_EINVAL(hf_system_add_potential(NULL, &pops, NULL));
  EXPECT_ERR(system, sys, HF_EINVAL, hf_system_add_potential(sys, NULL, NULL));
  hf_potential_ops pbad = pops;
  pbad.version = 0;
  EXPECT_ERR(system, sys, HF_EVERSION, hf_system_add_potential(sys, &pbad, NULL));
  pbad = pops;
  pbad.forces = NULL;
  EXPECT_ERR(system, sys, HF_EINVAL, hf_system_add_potential(sys, &pbad, NULL));
  assert_int_equal(hf_system_add_potential(sys, &pops, NULL), HF_OK);
  assert_int_equal(hf_system_num_potentials(sys), 1);
  EXPECT_NULL_EINVAL(hf_system_set_error(NULL, HF_EDOMAIN, "x"));
  EXPECT_ERR(system, sys, HF_EDOMAIN, hf_system_set_error(sys, HF_EDOMAIN, "x"));
  hf_system_destroy(&sys);
  /* the version handshake */
  assert_int_equal(hf_version_check(HF_VERSION_MAJOR, HF_VERSION_MINOR, HF_VERSION_PATCH), HF_OK);
  assert_int_equal(hf_version_check(HF_VERSION_MAJOR, HF_VERSION_MINOR, HF_VERSION_PATCH + 1), HF_EVERSION);
  assert_int_equal(hf_version_check(HF_VERSION_MAJOR + 1, 0, 0), HF_EVERSION);
  assert_int_equal(hf_version_check(-1, 0, 0), HF_EINVAL);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_common),
      cmocka_unit_test_setup_teardown(test_null_handles, setup, teardown),
      cmocka_unit_test_setup_teardown(test_null_arguments, setup, teardown),
      cmocka_unit_test_setup_teardown(test_sizes, setup, teardown),
      cmocka_unit_test_setup_teardown(test_nonfinite, setup, teardown),
      cmocka_unit_test_setup_teardown(test_negative, setup, teardown),
      cmocka_unit_test_setup_teardown(test_still_usable, setup, teardown),
      cmocka_unit_test_setup_teardown(test_plugin_api, setup, teardown),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
