/* The plug-in interface through the public API: a user's mobility table
 * (evaluator.h) against the built-in model it wraps, the generic matrix, the
 * prepare hook, callback errors; user potentials against finite differences
 * and the built-in potential they copy; one owner for radius and viscosity;
 * create-time messages; the error record scoped to the latest call; the
 * version handshake. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "test_util.h"

/* ---- a plug-in evaluator that forwards to a built-in one ---- */
typedef struct wrap {
  hf_mobility *inner;
  int nprepare, napply, fail_apply, set_message;
  double last_x0; /* first coordinate the last prepare saw */
} wrap;

static int wrap_apply(hf_mobility *m, void *impl, size_t n, const double *x, const double *f, double *u) {
  wrap *w = impl;
  w->napply++;
  if (w->fail_apply)
    return w->set_message ? hf_mobility_set_error(m, HF_EDOMAIN, "wrap: bead below the floor") : HF_EDOMAIN;
  if (x[0] != w->last_x0) return hf_mobility_set_error(m, HF_EINVAL, "apply before prepare at these positions");
  return hf_mobility_apply(w->inner, n, x, f, u);
}

static int wrap_prepare(hf_mobility *m, void *impl, size_t n, const double *x) {
  (void)m, (void)n;
  wrap *w = impl;
  w->nprepare++;
  w->last_x0 = x[0];
  return HF_OK;
}

static void wrap_destroy(void *impl) {
  wrap *w = impl;
  hf_mobility_destroy(&w->inner);
  free(w);
}

static const hf_mobility_ops wrap_ops = {HF_MOBILITY_OPS_VERSION, sizeof(hf_mobility_ops), "wrapped-rp", 0,
                                         wrap_apply, NULL, NULL, wrap_prepare, wrap_destroy};

static hf_mobility *make_wrap(wrap **w_out) {
  wrap *w = calloc(1, sizeof *w);
  assert_non_null(w);
  assert_int_equal(hf_mobility_create(&w->inner, "rp", 0.5, 1 / T_PI), HF_OK);
  hf_mobility *m = NULL;
  assert_int_equal(hf_mobility_create_custom(&m, &wrap_ops, w, 0.5, 1 / T_PI), HF_OK);
  *w_out = w;
  return m;
}

static void random_beads(double *x, size_t n, uint64_t seed) {
  for (size_t i = 0; i < n; i++)
    for (int k = 0; k < 3; k++) x[3 * i + k] = 3.0 * (double)i * (k == 0) + 0.4 * t_rand(&seed);
}

static void test_custom_equals_builtin(void **state) {
  (void)state;
  enum { N = 5 };
  double x[3 * N], f[3 * N], u1[3 * N], u2[3 * N], A[9 * N * N], B[9 * N * N];
  random_beads(x, N, 7);
  uint64_t s = 11;
  for (int i = 0; i < 3 * N; i++) f[i] = t_rand(&s) - 0.5;
  wrap *w;
  hf_mobility *m = make_wrap(&w);
  hf_mobility *rp;
  assert_int_equal(hf_mobility_create(&rp, "rp", 0.5, 1 / T_PI), HF_OK);
  assert_string_equal(hf_mobility_name(m), "wrapped-rp");
  assert_int_equal(hf_mobility_apply(m, N, x, f, u1), HF_OK);
  assert_int_equal(hf_mobility_apply(rp, N, x, f, u2), HF_OK);
  for (int i = 0; i < 3 * N; i++) assert_true(u1[i] == u2[i]);
  /* the generic matrix (apply to unit forces) equals the built-in one */
  assert_int_equal(hf_mobility_matrix(m, N, x, A), HF_OK);
  assert_int_equal(hf_mobility_matrix(rp, N, x, B), HF_OK);
  double worst = 0.0;
  for (int i = 0; i < 9 * N * N; i++) worst = fmax(worst, fabs(A[i] - B[i]));
  if (!(worst <= 1e-15)) fail_msg("generic matrix differs from rp's by %g", worst);
  /* no grand mobility: HF_ENOTSUP with a message */
  const char *msg = NULL;
  double G[36 * N * N];
  assert_int_equal(hf_mobility_grand_matrix(m, N, x, G), HF_ENOTSUP);
  assert_int_equal(hf_mobility_last_error(m, &msg), HF_ENOTSUP);
  assert_non_null(strstr(msg, "wrapped-rp"));
  assert_int_equal(hf_mobility_num_evaluations(m), 2);
  /* the library checks the arguments before the callback sees them */
  const int before = w->napply;
  x[4] = NAN;
  assert_int_equal(hf_mobility_apply(m, N, x, f, u1), HF_EINVAL);
  assert_int_equal(w->napply, before);
  hf_mobility_destroy(&rp);
  hf_mobility_destroy(&m);
  assert_null(m);
}

static void test_prepare_once_per_configuration(void **state) {
  (void)state;
  enum { N = 3 };
  double x[3 * N], f[3 * N], u[3 * N], A[9 * N * N];
  random_beads(x, N, 3);
  for (int i = 0; i < 3 * N; i++) f[i] = 1.0;
  wrap *w;
  hf_mobility *m = make_wrap(&w);
  assert_int_equal(hf_mobility_apply(m, N, x, f, u), HF_OK);
  assert_int_equal(hf_mobility_apply(m, N, x, f, u), HF_OK);
  assert_int_equal(w->nprepare, 1); /* same positions: prepared once */
  assert_int_equal(hf_mobility_matrix(m, N, x, A), HF_OK);
  assert_int_equal(w->nprepare, 1); /* 3N applies, still one prepare */
  x[0] += 1e-3;
  assert_int_equal(hf_mobility_apply(m, N, x, f, u), HF_OK);
  assert_int_equal(w->nprepare, 2); /* new positions */
  const uint64_t g = hf_mobility_settings_generation(m);
  assert_int_equal(hf_mobility_settings_changed(m), HF_OK);
  assert_true(hf_mobility_settings_generation(m) > g);
  assert_int_equal(hf_mobility_prepare(m, N, x), HF_OK);
  assert_int_equal(w->nprepare, 3); /* new settings */
  assert_int_equal(hf_mobility_apply(m, N, x, f, u), HF_OK);
  assert_int_equal(w->nprepare, 3);
  hf_mobility_destroy(&m);
}

static void test_callback_errors(void **state) {
  (void)state;
  enum { N = 2 };
  double x[3 * N], f[3 * N] = {1, 0, 0, 0, 0, 1}, u[3 * N];
  random_beads(x, N, 5);
  wrap *w;
  hf_mobility *m = make_wrap(&w);
  const char *msg = NULL;
  w->fail_apply = 1;
  w->set_message = 1;
  assert_int_equal(hf_mobility_apply(m, N, x, f, u), HF_EDOMAIN);
  assert_int_equal(hf_mobility_last_error(m, &msg), HF_EDOMAIN);
  assert_string_equal(msg, "wrap: bead below the floor");
  w->set_message = 0; /* no message of its own: a generic one naming the evaluator */
  assert_int_equal(hf_mobility_apply(m, N, x, f, u), HF_EDOMAIN);
  assert_int_equal(hf_mobility_last_error(m, &msg), HF_EDOMAIN);
  assert_non_null(strstr(msg, "wrapped-rp"));
  assert_non_null(strstr(msg, "apply"));
  /* the record is scoped: a call that succeeds leaves HF_OK */
  w->fail_apply = 0;
  assert_int_equal(hf_mobility_apply(m, N, x, f, u), HF_OK);
  assert_int_equal(hf_mobility_last_error(m, &msg), HF_OK);
  assert_string_equal(msg, "success");
  hf_mobility_destroy(&m);
}

/* A table of a later version with more fields: accepted only when the version is known. */
typedef struct ops_v2 {
  hf_mobility_ops v1;
  int (*future)(void);
} ops_v2;

static void test_ops_versions(void **state) {
  (void)state;
  wrap *w = calloc(1, sizeof *w);
  assert_non_null(w);
  ops_v2 big = {wrap_ops, NULL};
  big.v1.struct_size = sizeof big; /* a larger table of version 1: fine */
  hf_mobility *m = NULL;
  char buf[256];
  assert_int_equal(hf_mobility_create_custom_ex(&m, &big.v1, w, 0.5, 1 / T_PI, buf, sizeof buf), HF_OK);
  hf_mobility_destroy(&m); /* destroys w */
  big.v1.version = 2;
  w = NULL;
  assert_int_equal(hf_mobility_create_custom_ex(&m, &big.v1, w, 0.5, 1 / T_PI, buf, sizeof buf), HF_EVERSION);
  assert_null(m);
  assert_non_null(strstr(buf, "version 2"));
  hf_mobility_ops small = wrap_ops;
  small.struct_size = offsetof(hf_mobility_ops, prepare); /* older, shorter layout */
  assert_int_equal(hf_mobility_create_custom_ex(&m, &small, NULL, 0.5, 1 / T_PI, buf, sizeof buf), HF_EVERSION);
  assert_non_null(strstr(buf, "struct_size"));
  /* the ops table is copied: the caller's may go away */
  hf_mobility_ops *heap = malloc(sizeof *heap);
  char *name = malloc(16);
  assert_true(heap && name);
  *heap = wrap_ops;
  heap->destroy = NULL;
  heap->prepare = NULL;
  heap->apply = NULL;
  strcpy(name, "copied");
  heap->name = name;
  heap->apply = wrap_ops.apply;
  wrap inner = {0};
  assert_int_equal(hf_mobility_create(&inner.inner, "free", 0.5, 1 / T_PI), HF_OK);
  assert_int_equal(hf_mobility_create_custom(&m, heap, &inner, 0.5, 1 / T_PI), HF_OK);
  memset(heap, 0, sizeof *heap);
  free(heap);
  strcpy(name, "XXXXXX");
  free(name);
  assert_string_equal(hf_mobility_name(m), "copied");
  double x[3] = {0, 0, 0}, f[3] = {1, 2, 3}, u[3];
  assert_int_equal(hf_mobility_apply(m, 1, x, f, u), HF_OK);
  assert_true(fabs(u[2] - 3.0 / (6.0 * T_PI * (1 / T_PI) * 0.5)) < 1e-15);
  hf_mobility_destroy(&m);
  hf_mobility_destroy(&inner.inner);
}

/* ---- one owner for radius and viscosity ---- */
static hf_system *small_system(double radius) {
  hf_system *sys = NULL;
  const double c[3] = {0, 0, 0}, g[3] = {0, 0, -0.25};
  assert_int_equal(hf_system_create(&sys), HF_OK);
  assert_int_equal(hf_system_set_radius(sys, radius), HF_OK);
  assert_int_equal(hf_system_add_straight_fiber(sys, c, 1.0, 0.2, 3, 4.04 * radius), HF_OK);
  assert_int_equal(hf_system_add_fene(sys, 14.544, 4.04 * radius, 0.04 * radius), HF_OK);
  assert_int_equal(hf_system_add_constant_force(sys, g), HF_OK);
  return sys;
}

static void test_radius_viscosity_owner(void **state) {
  (void)state;
  hf_system *sys = small_system(2.0);
  hf_mobility *mob = NULL;
  hf_stepper *st = NULL;
  char buf[512];
  /* the review's case: a system of radius 2 with a mobility of radius 0.5 */
  assert_int_equal(hf_mobility_create(&mob, "rp", 0.5, hf_system_viscosity(sys)), HF_OK);
  assert_int_equal(hf_stepper_create_ex(&st, "dopri5", sys, mob, buf, sizeof buf), HF_EINVAL);
  assert_null(st);
  print_message("refused: %s\n", buf);
  assert_non_null(strstr(buf, "radius"));
  assert_non_null(strstr(buf, "0.5"));
  assert_non_null(strstr(buf, "system's 2 "));
  assert_int_equal(hf_stepper_create(&st, "ros34pw2", sys, mob), HF_EINVAL);
  hf_mobility_destroy(&mob);
  /* viscosity */
  assert_int_equal(hf_mobility_create(&mob, "rp", 2.0, 1.0), HF_OK);
  assert_int_equal(hf_stepper_create_ex(&st, "dopri5", sys, mob, buf, sizeof buf), HF_EINVAL);
  assert_non_null(strstr(buf, "viscosity"));
  assert_non_null(strstr(buf, "0.3183"));
  hf_mobility_destroy(&mob);
  /* round-off is no mismatch: 2 (1 + 4 eps) and 1/pi computed another way */
  const double a = 2.0 * (1.0 + 4.0 * 2.220446049250313e-16), eta = 1.0 / (4.0 * atan(1.0));
  assert_int_equal(hf_mobility_create(&mob, "rp", a, eta), HF_OK);
  assert_int_equal(hf_stepper_create_ex(&st, "dopri5", sys, mob, buf, sizeof buf), HF_OK);
  assert_string_equal(buf, "");
  double t = 0.0;
  assert_int_equal(hf_stepper_step(st, &t, 1.0), HF_OK);
  /* a later change of the system's radius: the next step refuses */
  assert_int_equal(hf_system_set_radius(sys, 2.5), HF_OK);
  const char *msg;
  assert_int_equal(hf_stepper_step(st, &t, 2.0), HF_EINVAL);
  assert_int_equal(hf_stepper_last_error(st, &msg), HF_EINVAL);
  assert_non_null(strstr(msg, "2.5"));
  assert_int_equal(hf_system_set_radius(sys, 2.0), HF_OK);
  assert_int_equal(hf_stepper_step(st, &t, 2.0), HF_OK);
  assert_int_equal(hf_stepper_last_error(st, &msg), HF_OK);
  /* a plug-in evaluator is checked the same way */
  hf_stepper_destroy(&st);
  hf_mobility_destroy(&mob);
  wrap *w;
  mob = make_wrap(&w); /* radius 0.5 */
  assert_int_equal(hf_stepper_create_ex(&st, "rk4", sys, mob, buf, sizeof buf), HF_EINVAL);
  assert_non_null(strstr(buf, "wrapped-rp"));
  hf_mobility_destroy(&mob);
  hf_system_destroy(&sys);
}

/* ---- create-time messages ---- */
static void test_create_messages(void **state) {
  (void)state;
  char buf[512];
  hf_mobility *m = NULL;
  assert_int_equal(hf_mobility_create_ex(&m, "rpy2", 0.5, 1.0, buf, sizeof buf), HF_EINVAL);
  assert_null(m);
  print_message("rpy2: %s\n", buf);
  assert_non_null(strstr(buf, "\"rpy2\""));
  assert_non_null(strstr(buf, "multipole")); /* the known names */
  assert_int_equal(hf_mobility_create_ex(&m, "rp", -1.0, 1.0, buf, sizeof buf), HF_EINVAL);
  assert_non_null(strstr(buf, "radius"));
  assert_int_equal(hf_mobility_create_ex(&m, "rp", 1.0, 0.0, buf, sizeof buf), HF_EINVAL);
  assert_non_null(strstr(buf, "viscosity"));
  /* a short buffer: truncated and terminated; no buffer: the status only */
  char tiny[8];
  memset(tiny, 'x', sizeof tiny);
  assert_int_equal(hf_mobility_create_ex(&m, "rpy2", 0.5, 1.0, tiny, sizeof tiny), HF_EINVAL);
  assert_int_equal((int)strlen(tiny), 7);
  assert_int_equal(hf_mobility_create_ex(&m, "rpy2", 0.5, 1.0, NULL, 0), HF_EINVAL);
  assert_int_equal(hf_mobility_create_ex(&m, "multipole", 0.5, 1.0, buf, sizeof buf), HF_OK);
  assert_string_equal(buf, "");
  hf_mobility_destroy(&m);
  hf_stepper *st = NULL;
  hf_system *sys = small_system(0.5);
  assert_int_equal(hf_mobility_create(&m, "rp", 0.5, hf_system_viscosity(sys)), HF_OK);
  assert_int_equal(hf_stepper_create_ex(&st, "ros34", sys, m, buf, sizeof buf), HF_EINVAL);
  assert_non_null(strstr(buf, "ros34pw2"));
  hf_mobility_destroy(&m);
  hf_system_destroy(&sys);
}

/* ---- the error record is scoped to the latest call ---- */
typedef struct refuse_once {
  int calls, refused;
} refuse_once;

/* Refuses (asks for a smaller step) the first trial's second stage once. */
static int refuse_first(double t, size_t n, const double *x, double *f, void *ud) {
  (void)t, (void)n, (void)x, (void)f;
  refuse_once *r = ud;
  r->calls++;
  if (r->calls == 3 && !r->refused) {
    r->refused = 1;
    return 1;
  }
  return 0;
}

static void test_error_record_scoped(void **state) {
  (void)state;
  hf_system *sys = small_system(0.5);
  refuse_once r = {0, 0};
  assert_int_equal(hf_system_set_force_fn(sys, refuse_first, &r), HF_OK);
  hf_mobility *mob = NULL;
  hf_stepper *st = NULL;
  assert_int_equal(hf_mobility_create(&mob, "rp", 0.5, hf_system_viscosity(sys)), HF_OK);
  assert_int_equal(hf_stepper_create(&st, "dopri5", sys, mob), HF_OK);
  double t = 0.0;
  const char *msg = NULL;
  assert_int_equal(hf_stepper_step(st, &t, 1.0), HF_OK);
  assert_int_equal(r.refused, 1);
  assert_int_equal((int)hf_stepper_num_rejected(st), 1); /* a trial was refused and retried */
  /* before: HF_ESTEP "user force callback asked for a smaller step" */
  assert_int_equal(hf_stepper_last_error(st, &msg), HF_OK);
  assert_string_equal(msg, "success");
  assert_int_equal(hf_system_last_error(sys, &msg), HF_OK);
  /* a failed call is reported, the next successful call clears it */
  assert_int_equal(hf_stepper_set_dt(st, -1.0), HF_EINVAL);
  assert_int_equal(hf_stepper_last_error(st, &msg), HF_EINVAL);
  assert_int_equal(hf_stepper_set_dt(st, 0.0), HF_OK);
  assert_int_equal(hf_stepper_last_error(st, NULL), HF_OK);
  assert_int_equal(hf_system_set_radius(sys, -1.0), HF_EINVAL);
  assert_int_equal(hf_system_last_error(sys, NULL), HF_EINVAL);
  assert_int_equal(hf_system_set_radius(sys, 0.5), HF_OK);
  assert_int_equal(hf_system_last_error(sys, NULL), HF_OK);
  hf_stepper_destroy(&st);
  hf_mobility_destroy(&mob);
  hf_system_destroy(&sys);
}

/* ---- user potentials ---- */
/* A harmonic wall at z = 0 acting on beads with z < a: U = (k/2) (a - z)^2 —
 * and a smooth one, U = F0 lam exp(-(z - a)/lam). */
typedef struct wall {
  double F0, lam;
  int ndestroy;
} wall;

static int wall_forces(hf_system *sys, void *impl, size_t n, const double *x, double *f, double *U) {
  const wall *w = impl;
  const double a = hf_system_radius(sys);
  double e = 0.0;
  for (size_t i = 0; i < n; i++) {
    const double z = x[3 * i + 2];
    if (z <= 0.0) return hf_system_set_error(sys, HF_EDOMAIN, "wall: a bead centre is in the wall");
    const double ex = exp(-(z - a) / w->lam);
    e += w->F0 * w->lam * ex;
    if (f) f[3 * i + 2] += w->F0 * ex;
  }
  if (U) *U += e;
  return HF_OK;
}

static int wall_jacobian(hf_system *sys, void *impl, size_t n, const double *x, double *J) {
  const wall *w = impl;
  const double a = hf_system_radius(sys);
  for (size_t i = 0; i < n; i++) {
    const double z = x[3 * i + 2];
    J[(3 * i + 2) * 3 * n + 3 * i + 2] += -w->F0 / w->lam * exp(-(z - a) / w->lam);
  }
  return HF_OK;
}

static int wall_jvp(hf_system *sys, void *impl, size_t n, const double *x, const double *v, double *Jv) {
  const wall *w = impl;
  const double a = hf_system_radius(sys);
  for (size_t i = 0; i < n; i++) Jv[3 * i + 2] += -w->F0 / w->lam * exp(-(x[3 * i + 2] - a) / w->lam) * v[3 * i + 2];
  return HF_OK;
}

static void wall_destroy(void *impl) { ((wall *)impl)->ndestroy++; }

static void test_user_potential_jacobian(void **state) {
  (void)state;
  for (int variant = 0; variant < 3; variant++) { /* both callbacks, dense only, product only */
    hf_system *sys = small_system(0.5);
    double x[9];
    memcpy(x, hf_system_positions(sys), sizeof x);
    for (int i = 0; i < 3; i++) x[3 * i + 2] += 1.7; /* above the wall, the lowest bead within reach */
    assert_int_equal(hf_system_set_positions(sys, x), HF_OK);
    wall w = {1.0, 0.05, 0};
    hf_potential_ops ops = {HF_POTENTIAL_OPS_VERSION, sizeof(hf_potential_ops), "wall", 0, wall_forces,
                            variant != 2 ? wall_jacobian : NULL, variant != 1 ? wall_jvp : NULL, wall_destroy};
    assert_int_equal(hf_system_add_potential(sys, &ops, &w), HF_OK);
    /* J against central differences of the total forces */
    double J[81], Jp[81], f1[9], f2[9], v[9], Jv[9];
    assert_int_equal(hf_system_force_jacobian(sys, NULL, J), HF_OK);
    const double h = 1e-6;
    double worst = 0.0, scale = 0.0;
    for (int k = 0; k < 9; k++) {
      double xp[9], xm[9];
      memcpy(xp, x, sizeof x);
      memcpy(xm, x, sizeof x);
      xp[k] += h;
      xm[k] -= h;
      assert_int_equal(hf_system_forces(sys, 0.0, xp, f1), HF_OK);
      assert_int_equal(hf_system_forces(sys, 0.0, xm, f2), HF_OK);
      for (int r = 0; r < 9; r++) Jp[r * 9 + k] = (f1[r] - f2[r]) / (2 * h);
    }
    for (int i = 0; i < 81; i++) {
      worst = fmax(worst, fabs(J[i] - Jp[i]));
      scale = fmax(scale, fabs(Jp[i]));
    }
    if (!(worst <= 1e-6 * scale)) fail_msg("variant %d: J off finite differences by %g (scale %g)", variant, worst, scale);
    /* the product agrees with the dense Jacobian */
    uint64_t s = 3;
    for (int i = 0; i < 9; i++) v[i] = t_rand(&s) - 0.5;
    assert_int_equal(hf_system_force_jvp(sys, NULL, v, Jv), HF_OK);
    for (int r = 0; r < 9; r++) {
      double q = 0.0;
      for (int c = 0; c < 9; c++) q += J[r * 9 + c] * v[c];
      assert_true(fabs(q - Jv[r]) <= 1e-12 * scale);
    }
    /* energy: the wall's term is added */
    double U0, U1;
    assert_int_equal(hf_system_energy(sys, NULL, &U1), HF_OK);
    assert_int_equal(hf_system_clear_potentials(sys), HF_OK);
    assert_int_equal(w.ndestroy, 1); /* the system released it */
    const double g[3] = {0, 0, -0.25};
    assert_int_equal(hf_system_add_fene(sys, 14.544, 2.02, 0.02), HF_OK);
    assert_int_equal(hf_system_add_constant_force(sys, g), HF_OK);
    assert_int_equal(hf_system_energy(sys, NULL, &U0), HF_OK);
    double Uw = 0.0;
    for (int i = 0; i < 3; i++) Uw += 1.0 * 0.05 * exp(-(x[3 * i + 2] - 0.5) / 0.05);
    assert_true(fabs(U1 - U0 - Uw) <= 1e-14 * fmax(1.0, fabs(U1)));
    hf_system_destroy(&sys);
  }
  /* a callback's failure: its message, HF_EDOMAIN */
  hf_system *sys = small_system(0.5);
  wall w = {1.0, 0.05, 0};
  hf_potential_ops ops = {HF_POTENTIAL_OPS_VERSION, sizeof(hf_potential_ops), "wall", 0, wall_forces, NULL, NULL,
                          wall_destroy};
  assert_int_equal(hf_system_add_potential(sys, &ops, &w), HF_OK);
  double f[9];
  const char *msg;
  assert_int_equal(hf_system_forces(sys, 0.0, NULL, f), HF_EDOMAIN); /* a bead of the fiber has z < 0 */
  assert_int_equal(hf_system_last_error(sys, &msg), HF_EDOMAIN);
  assert_string_equal(msg, "wall: a bead centre is in the wall");
  hf_system_destroy(&sys);
  assert_int_equal(w.ndestroy, 1);
}

/* The user potential sees absolute positions also inside the stepper, whose
 * state is relative to a moving origin: a bead settling onto the wall comes to
 * rest where the wall force balances its weight, z = a + lam ln(F0/w). */
static void test_user_potential_in_stepper(void **state) {
  (void)state;
  hf_system *sys = NULL;
  const double x0[3] = {0.3, -0.2, 3.0}, g[3] = {0, 0, -0.25};
  assert_int_equal(hf_system_create(&sys), HF_OK);
  assert_int_equal(hf_system_add_fiber(sys, 1, x0), HF_OK);
  assert_int_equal(hf_system_add_constant_force(sys, g), HF_OK);
  wall w = {1.0, 0.05, 0};
  hf_potential_ops ops = {HF_POTENTIAL_OPS_VERSION, sizeof(hf_potential_ops), "wall", 0, wall_forces,
                          wall_jacobian, NULL, NULL};
  assert_int_equal(hf_system_add_potential(sys, &ops, &w), HF_OK);
  hf_mobility *mob = NULL;
  assert_int_equal(hf_mobility_create(&mob, "free", hf_system_radius(sys), hf_system_viscosity(sys)), HF_OK);
  for (int k = 0; k < 2; k++) {
    hf_stepper *st = NULL;
    assert_int_equal(hf_stepper_create(&st, k ? "ros34pw2" : "dopri5", sys, mob), HF_OK);
    assert_int_equal(hf_system_set_positions(sys, x0), HF_OK);
    double t = 0.0;
    assert_int_equal(hf_stepper_integrate(st, &t, 60.0, 0.0, NULL, NULL), HF_OK);
    const double z = hf_system_positions(sys)[2], zeq = 0.5 + 0.05 * log(1.0 / 0.25);
    print_message("%s: rest height %.12f (expected %.12f), %zu steps\n", hf_stepper_name(st), z, zeq,
                  hf_stepper_num_steps(st));
    assert_true(fabs(z - zeq) < 1e-6);
    hf_stepper_destroy(&st);
  }
  hf_mobility_destroy(&mob);
  hf_system_destroy(&sys);
}

/* A plug-in mobility that depends on the absolute height: mu0 / (1 + z^2).
 * One bead under a weight w falls as z + z^3/3 = z0 + z0^3/3 - mu0 w t; the
 * steppers (whose state is relative to the bead centroid, i.e. always 0 for one
 * bead) must hand the evaluator absolute positions. */
static int height_apply(hf_mobility *m, void *impl, size_t n, const double *x, const double *f, double *u) {
  (void)impl;
  const double mu0 = 1.0 / (6.0 * T_PI * hf_mobility_viscosity(m) * hf_mobility_radius(m));
  for (size_t i = 0; i < n; i++)
    for (int k = 0; k < 3; k++) u[3 * i + k] = mu0 / (1.0 + x[3 * i + 2] * x[3 * i + 2]) * f[3 * i + k];
  return HF_OK;
}

static void test_plugin_gets_absolute_positions(void **state) {
  (void)state;
  const char *names[3] = {"dopri5", "ros34pw2", "rk4"};
  for (int k = 0; k < 3; k++) {
    hf_system *sys = NULL;
    const double x0[3] = {0.0, 0.0, 2.0}, g[3] = {0, 0, -0.25};
    assert_int_equal(hf_system_create(&sys), HF_OK);
    assert_int_equal(hf_system_add_fiber(sys, 1, x0), HF_OK);
    assert_int_equal(hf_system_add_constant_force(sys, g), HF_OK);
    const hf_mobility_ops ops = {HF_MOBILITY_OPS_VERSION, sizeof ops, "height", 0, height_apply, NULL, NULL, NULL, NULL};
    hf_mobility *mob = NULL;
    hf_stepper *st = NULL;
    assert_int_equal(hf_mobility_create_custom(&mob, &ops, NULL, hf_system_radius(sys), hf_system_viscosity(sys)), HF_OK);
    assert_int_equal(hf_stepper_create(&st, names[k], sys, mob), HF_OK);
    assert_int_equal(hf_stepper_set_tolerances(st, 1e-10, 1e-12), HF_OK);
    double t = 0.0;
    const double T = 30.0;
    assert_int_equal(hf_stepper_integrate(st, &t, T, 0.0, NULL, NULL), HF_OK);
    const double z = hf_system_positions(sys)[2], mu0 = 1.0 / 3.0; /* 1/(6 pi (1/pi) 0.5) */
    const double resid = z + z * z * z / 3.0 - (2.0 + 8.0 / 3.0 - mu0 * 0.25 * T);
    print_message("%s: z(T) = %.12f, residual of the exact solution %.2e\n", names[k], z, resid);
    assert_true(fabs(resid) < 3e-10); /* measured <= 2.3e-11 */
    hf_stepper_destroy(&st);
    hf_mobility_destroy(&mob);
    hf_system_destroy(&sys);
  }
}

/* ---- the version handshake ---- */
static void test_version_check(void **state) {
  (void)state;
  assert_int_equal(hf_version_check(HF_VERSION_MAJOR, HF_VERSION_MINOR, HF_VERSION_PATCH), HF_OK);
  assert_int_equal(hf_version_check(HF_VERSION_MAJOR, HF_VERSION_MINOR, 0), HF_OK);
  assert_int_equal(hf_version_check(HF_VERSION_MAJOR, HF_VERSION_MINOR, HF_VERSION_PATCH + 1), HF_EVERSION);
  assert_int_equal(hf_version_check(HF_VERSION_MAJOR, HF_VERSION_MINOR + 1, 0), HF_EVERSION);
  if (HF_VERSION_MAJOR == 0 && HF_VERSION_MINOR > 0) /* 0.x: another minor series is another ABI */
    assert_int_equal(hf_version_check(0, HF_VERSION_MINOR - 1, 0), HF_EVERSION);
  assert_int_equal(hf_version_check(HF_VERSION_MAJOR + 1, 0, 0), HF_EVERSION);
  assert_int_equal(hf_version_check(0, -1, 0), HF_EINVAL);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_custom_equals_builtin),
      cmocka_unit_test(test_prepare_once_per_configuration),
      cmocka_unit_test(test_callback_errors),
      cmocka_unit_test(test_ops_versions),
      cmocka_unit_test(test_radius_viscosity_owner),
      cmocka_unit_test(test_create_messages),
      cmocka_unit_test(test_error_record_scoped),
      cmocka_unit_test(test_user_potential_jacobian),
      cmocka_unit_test(test_user_potential_in_stepper),
      cmocka_unit_test(test_plugin_gets_absolute_positions),
      cmocka_unit_test(test_version_check),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
