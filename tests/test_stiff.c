/* The stiff stepper ros34pw2: order conditions of its coefficients, L-stability,
 * observed orders on a stiff problem with an exact solution with the exact and
 * with deliberately wrong Jacobians (the W-method property), step sizes
 * independent of the spring stiffness, convergence with the tolerance, and the
 * mobility reuse policy. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "hydrofiber.h"
#include "internal/stepper_impl.h"
#include "internal/system_impl.h"
#include "test_util.h"

/* ---- coefficients ---- */

static void test_order_conditions(void **state) {
  (void)state;
  const hf__ros_tableau *t = &hf__ros34pw2_tableau;
  const int s = t->stages;
  assert_int_equal(s, 4);
  double G[4][4], al[4], gs[4];
  for (int i = 0; i < s; i++) {
    al[i] = gs[i] = 0.0;
    for (int j = 0; j < s; j++) {
      G[i][j] = i == j ? t->gamma : (j < i ? t->g[i][j] : 0.0);
      if (j >= i) assert_true(t->a[i][j] == 0.0 && t->g[i][j] == 0.0);
      al[i] += t->a[i][j];
      gs[i] += G[i][j];
    }
  }
  /* W-method conditions (Steihaug & Wolfbrandt): elementary differentials
   * f, Jf, Wf, f''(f,f), JJf, JWf, WJf, WWf with J = f' and W arbitrary. */
  const double *w[2] = {t->b, t->bhat};
  for (int m = 0; m < 2; m++) {
    const double *b = w[m];
    double c1 = 0, c2a = 0, c2w = 0, c3a = 0, c3jj = 0, c3jw = 0, c3wj = 0, c3ww = 0;
    for (int i = 0; i < s; i++) {
      c1 += b[i];
      c2a += b[i] * al[i];
      c2w += b[i] * gs[i];
      c3a += b[i] * al[i] * al[i];
      for (int j = 0; j < s; j++) {
        c3jj += b[i] * t->a[i][j] * al[j];
        c3jw += b[i] * t->a[i][j] * gs[j];
        c3wj += b[i] * G[i][j] * al[j];
        c3ww += b[i] * G[i][j] * gs[j];
      }
    }
    assert_close(c1, 1.0, 1e-15);
    assert_close(c2a, 0.5, 1e-15);
    assert_close(c2w, 0.0, 1e-15);
    if (m == 0) { /* order 3 for the solution, whatever W */
      assert_close(c3a, 1.0 / 3.0, 1e-15);
      assert_close(c3jj, 1.0 / 6.0, 1e-15);
      assert_close(c3jw, 0.0, 1e-15);
      assert_close(c3wj, 0.0, 1e-15);
      assert_close(c3ww, 0.0, 1e-15);
    } else { /* the embedded solution is of order 2 only */
      assert_true(fabs(c3a - 1.0 / 3.0) > 1e-3 || fabs(c3jj - 1.0 / 6.0) > 1e-3);
    }
  }
  /* stiffly accurate: b_j = a_sj + g_sj */
  for (int j = 0; j < s; j++) assert_close(t->b[j], t->a[s - 1][j] + G[s - 1][j], 1e-15);
  /* stability function with W = J: R(z) = 1 + z b^T (I - z (A + G))^{-1} 1 */
  for (int k = 0; k < 400; k++) {
    double complex_re, complex_im;
    /* sample the imaginary axis and the far left half plane */
    if (k < 200) {
      complex_re = 0.0;
      complex_im = pow(10.0, -3.0 + 6.0 * k / 199.0);
    } else {
      complex_re = -pow(10.0, -2.0 + 10.0 * (k - 200) / 199.0);
      complex_im = (k % 3) * 0.5 * fabs(complex_re);
    }
    /* solve (I - z B) u = 1 by forward substitution (B lower triangular), complex */
    double ur[4], ui[4];
    for (int i = 0; i < s; i++) {
      double rr = 1.0, ri = 0.0;
      for (int j = 0; j < i; j++) {
        const double bij = t->a[i][j] + G[i][j];
        rr += bij * (complex_re * ur[j] - complex_im * ui[j]);
        ri += bij * (complex_re * ui[j] + complex_im * ur[j]);
      }
      const double dr = 1.0 - t->gamma * complex_re, di = -t->gamma * complex_im;
      const double dd = dr * dr + di * di;
      ur[i] = (rr * dr + ri * di) / dd;
      ui[i] = (ri * dr - rr * di) / dd;
    }
    double sr = 0, si = 0;
    for (int i = 0; i < s; i++) {
      sr += t->b[i] * ur[i];
      si += t->b[i] * ui[i];
    }
    const double Rr = 1.0 + complex_re * sr - complex_im * si, Ri = complex_re * si + complex_im * sr;
    const double R = sqrt(Rr * Rr + Ri * Ri);
    if (!(R <= 1.0 + 1e-12)) fail_msg("|R(%g%+gi)| = %.17g > 1", complex_re, complex_im, R);
    if (complex_re < -1e7) assert_true(R < 1e-6); /* L-stable: R(-inf) = 0 */
  }
}

/* ---- a stiff problem with an exact solution (Prothero–Robinson type) ----
 * Two beads on the x axis joined by a harmonic spring of constant k (in the
 * Jacobian), mobility the identity (free draining, a = 1, eta = 1/(6 pi)), and
 * a user force +-s(t) along x (explicit) chosen so that the bond length is
 * exactly r(t) = l0 + phi(t): dr/dt = -2 k (r - l0) + 2 s, s = (phi' + 2 k phi)/2.
 * The centroid stays put. */
typedef struct pr_ctx {
  double k;
} pr_ctx;
#define PR_L0 1.0
static double pr_phi(double t) { return 0.1 * sin(2.0 * t) + 0.05 * cos(t); }
static double pr_dphi(double t) { return 0.2 * cos(2.0 * t) - 0.05 * sin(t); }

static int pr_force(double t, size_t n, const double *x, double *f, void *ud) {
  (void)n;
  (void)x;
  const pr_ctx *c = ud;
  const double s = 0.5 * (pr_dphi(t) + 2.0 * c->k * pr_phi(t));
  f[0] -= s;
  f[3] += s;
  return 0;
}

typedef enum { JAC_EXACT, JAC_ZERO, JAC_WRONG } jac_kind;

/* W = 0, or W = 1.7 J + a fixed off-structure perturbation (mobility = I). */
static int wrong_jacobian(hf_stepper *st, const double *y, double *W, void *ctx) {
  const jac_kind kind = *(const jac_kind *)ctx;
  const size_t n3 = st->n3;
  if (kind == JAC_ZERO) {
    memset(W, 0, n3 * n3 * sizeof *W);
    return 0;
  }
  int rc = hf_system_force_jacobian(st->sys, y, W);
  if (rc != HF_OK) return rc;
  for (size_t i = 0; i < n3; i++)
    for (size_t j = 0; j < n3; j++)
      W[i * n3 + j] = 1.7 * W[i * n3 + j] + 0.3 * sin(1.0 + (double)(3 * i + 7 * j));
  return 0;
}

/* W = scale * M J (mobility = c I): a mismatched stiff Jacobian. */
static int scaled_jacobian(hf_stepper *st, const double *y, double *W, void *ctx) {
  const double scale = *(const double *)ctx;
  int rc = hf_system_force_jacobian(st->sys, y, W);
  if (rc != HF_OK) return rc;
  const double mu = 1.0 / (6 * T_PI * hf_system_viscosity(st->sys) * hf_system_radius(st->sys));
  for (size_t i = 0; i < st->n3 * st->n3; i++) W[i] *= scale * mu;
  return 0;
}

/* Error in the bond length at T with fixed steps h (all trials accepted). */
static double pr_error(double k, double h, double T, jac_kind kind, int mode) {
  hf_system *sys;
  hf_mobility *mob;
  hf_stepper *st;
  pr_ctx c = {k};
  const double r0 = PR_L0 + pr_phi(0.0);
  const double x[6] = {-0.5 * r0, 0, 0, 0.5 * r0, 0, 0};
  hf_system_create(&sys);
  hf_system_set_radius(sys, 1.0);
  hf_system_set_viscosity(sys, 1.0 / (6 * T_PI));
  hf_system_add_fiber(sys, 2, x);
  hf_system_add_harmonic(sys, k, PR_L0);
  hf_system_set_force_fn(sys, pr_force, &c);
  hf_mobility_create(&mob, "free", 1.0, 1.0 / (6 * T_PI));
  assert_int_equal(hf_stepper_create(&st, "ros34pw2", sys, mob), HF_OK);
  assert_int_equal(hf_stepper_set_jacobian_mode(st, mode), HF_OK);
  if (kind != JAC_EXACT) {
    st->jac_override = wrong_jacobian;
    st->jac_override_ctx = &kind;
  }
  hf_stepper_set_tolerances(st, 1e6, 1e6);
  hf_stepper_set_dt(st, h);
  hf_stepper_set_dt_limits(st, 1e-12, h);
  double t = 0.0;
  const int n = (int)lround(T / h);
  for (int i = 1; i <= n; i++) {
    assert_int_equal(hf_stepper_step(st, &t, i * h), HF_OK);
    assert_close(hf_stepper_last_dt(st), h, 1e-12);
  }
  const double *p = hf_system_positions(sys);
  const double r = p[3] - p[0];
  assert_int_equal(hf_stepper_num_jacobian_evals(st), (size_t)n);
  assert_int_equal(hf_stepper_num_linear_solves(st), (size_t)(4 * n));
  hf_stepper_destroy(&st);
  hf_mobility_destroy(&mob);
  hf_system_destroy(&sys);
  return fabs(r - PR_L0 - pr_phi(T));
}

static double observed_order(double k, double h, double T, jac_kind kind, double *e_fine, int mode) {
  const double e2 = pr_error(k, h / 2, T, kind, mode), e3 = pr_error(k, h / 4, T, kind, mode);
  if (e_fine) *e_fine = e3;
  return log2(e2 / e3);
}

/* A second stiff problem, autonomous in its stiff part: a dimer with a stiff
 * harmonic spring (k = 1e4, in J) at rest length, driven by the explicit user
 * velocity field u = w e_z x x - lam z e_z (non-stiff, not in J) with both
 * beads at the same height. The exact motion is rigid: rotation about z at
 * rate w, heights decaying as exp(-lam t), the spring never loaded. */
#define DW 1.3
#define DLAM 0.7
static t_spin dimer_spin = {DW, DLAM};

static double dimer_error(double k, double h, double T, double jscale, int mode) {
  hf_system *sys;
  hf_mobility *mob;
  hf_stepper *st;
  const double x0[6] = {0.3, 0.2, 0.5, 0.3 + 0.6, 0.2 + 0.8, 0.5}; /* bond length 1 */
  hf_system_create(&sys);
  hf_system_set_radius(sys, 1.0 / 4);
  hf_system_set_viscosity(sys, 4.0 / (6 * T_PI));
  hf_system_add_fiber(sys, 2, x0);
  hf_system_add_harmonic(sys, k, 1.0);
  hf_system_set_force_fn(sys, t_spin_field, &dimer_spin);
  hf_mobility_create(&mob, "free", 1.0 / 4, 4.0 / (6 * T_PI));
  hf_stepper_create(&st, "ros34pw2", sys, mob);
  assert_int_equal(hf_stepper_set_jacobian_mode(st, mode), HF_OK);
  double scale = jscale;
  if (jscale != 1.0) {
    st->jac_override = scaled_jacobian;
    st->jac_override_ctx = &scale;
  }
  hf_stepper_set_tolerances(st, 1e6, 1e6);
  hf_stepper_set_dt(st, h);
  hf_stepper_set_dt_limits(st, 1e-12, h);
  double t = 0.0;
  const int n = (int)lround(T / h);
  for (int i = 1; i <= n; i++) assert_int_equal(hf_stepper_step(st, &t, i * h), HF_OK);
  const double *p = hf_system_positions(sys);
  double e = 0.0;
  for (int b = 0; b < 2; b++) {
    const double *q = x0 + 3 * b;
    const double ex[3] = {cos(DW * T) * q[0] - sin(DW * T) * q[1], sin(DW * T) * q[0] + cos(DW * T) * q[1],
                          exp(-DLAM * T) * q[2]};
    for (int a = 0; a < 3; a++) e = fmax(e, fabs(p[3 * b + a] - ex[a]));
  }
  hf_stepper_destroy(&st);
  hf_mobility_destroy(&mob);
  hf_system_destroy(&sys);
  return e;
}

static void test_observed_order(void **state) {
  (void)state;
  double e;
  /* non-stiff (k h ~ 0.1): order 3 with the exact, a zero and a wrong W */
  const double p_ex = observed_order(1.0, 0.1, 2.0, JAC_EXACT, &e, HF_JACOBIAN_AUTO);
  const double p_zero = observed_order(1.0, 0.1, 2.0, JAC_ZERO, NULL, HF_JACOBIAN_AUTO);
  const double p_wrong = observed_order(1.0, 0.1, 2.0, JAC_WRONG, NULL, HF_JACOBIAN_AUTO);
  print_message("Prothero-Robinson, k = 1: orders %.3f (exact W), %.3f (W = 0), %.3f (wrong W)\n", p_ex, p_zero, p_wrong);
  if (fabs(p_ex - 3.0) > 0.3 || fabs(p_zero - 3.0) > 0.3 || fabs(p_wrong - 3.0) > 0.3)
    fail_msg("non-stiff orders: exact W %.3f, W = 0 %.3f, wrong W %.3f (expected 3)", p_ex, p_zero, p_wrong);
  /* stiff (k h = 1e3 .. 2.5e2) with a stiff explicit forcing s(t) = O(k): the
   * omitted time derivative is a stiff Jacobian error, and the order drops to
   * 2 (known for W-methods without f_t); stable and accurate all the same */
  const double p_pr = observed_order(1e4, 0.1, 2.0, JAC_EXACT, &e, HF_JACOBIAN_AUTO);
  print_message("Prothero-Robinson, k = 1e4: order %.3f, error %.3g at h = 0.025\n", p_pr, e);
  if (!(p_pr > 1.8) || !(e < 1e-7)) fail_msg("stiff PR: observed order %.3f, error %.3g", p_pr, e);
  /* stiff spring, slow explicit drive: order 3, also with a 20 % wrong J */
  for (int w = 0; w < 2; w++) {
    const double sc = w ? 1.2 : 1.0;
    double ed[5];
    for (int i = 0; i < 5; i++) ed[i] = dimer_error(1e4, 0.1 / (1 << i), 2.0, sc, HF_JACOBIAN_AUTO);
    print_message("stiff dimer (k = 1e4, J x %.1f): errors %.3g %.3g %.3g %.3g %.3g\n", sc, ed[0], ed[1], ed[2], ed[3], ed[4]);
    const double p = log2(ed[3] / ed[4]);
    if (fabs(p - 3.0) > 0.35) fail_msg("stiff dimer: observed order %.3f", p);
  }
}

/* ---- the paper's fiber: step size against spring stiffness ---- */
typedef struct run_stats {
  size_t steps, rejected, nforce, nmob, nmat, nreuse, njac;
  double mean_dt, x[12];
} run_stats;

/* Integrate st from 0 to T; its counters, mean step and the first 4 beads'
 * positions; st, its system and mobility destroyed. */
static run_stats integrate_stats(hf_stepper *st, double T) {
  hf_system *sys = st->sys;
  hf_mobility *mob = st->mob;
  double t = 0.0;
  assert_int_equal(hf_stepper_integrate(st, &t, T, 0.0, NULL, NULL), HF_OK);
  run_stats r;
  r.steps = hf_stepper_num_steps(st);
  r.rejected = hf_stepper_num_rejected(st);
  r.nforce = hf_stepper_num_force_evals(st);
  r.nmob = hf_stepper_num_mobility_evals(st);
  r.nmat = hf_stepper_num_mobility_matrices(st);
  r.nreuse = hf_stepper_num_mobility_reuses(st);
  r.njac = hf_stepper_num_jacobian_evals(st);
  r.mean_dt = T / (double)r.steps;
  memcpy(r.x, hf_system_positions(sys), sizeof r.x);
  double *f = malloc(3 * hf_system_num_beads(sys) * sizeof *f);
  assert_int_equal(hf_system_forces(sys, t, NULL, f), HF_OK); /* bonds inside the window */
  free(f);
  hf_stepper_destroy(&st);
  hf_mobility_destroy(&mob);
  hf_system_destroy(&sys);
  return r;
}

static run_stats run_fiber(const char *stepper, double k, double rtol, double T, int reuse) {
  hf_system *sys;
  hf_mobility *mob;
  hf_stepper *st;
  const double c[3] = {0, 0, 0}, g[3] = {0, 0, -0.25};
  hf_system_create(&sys);
  hf_system_add_straight_fiber(sys, c, 110 * T_PI / 180, 0.3, 4, 1.01);
  hf_system_add_fene(sys, k, 1.01, 0.01);
  hf_system_add_bending(sys, 0.91809, 1.01);
  hf_system_add_constant_force(sys, g);
  hf_mobility_create(&mob, "rp", 0.5, 1 / T_PI);
  assert_int_equal(hf_stepper_create(&st, stepper, sys, mob), HF_OK);
  hf_stepper_set_tolerances(st, rtol, rtol * 1e-2);
  if (reuse >= 0) assert_int_equal(hf_stepper_set_mobility_reuse(st, reuse), HF_OK);
  return integrate_stats(st, T);
}

static double max_diff(const double *a, const double *b) {
  double e = 0.0;
  for (int i = 0; i < 12; i++) e = fmax(e, fabs(a[i] - b[i]));
  return e;
}

static void test_step_size_independent_of_k(void **state) {
  (void)state;
  const double T = 20.0;
  const run_stats soft = run_fiber("ros34pw2", 14.544, 1e-6, T, -1);
  const run_stats hard = run_fiber("ros34pw2", 1e4, 1e-6, T, -1);
  const run_stats dsoft = run_fiber("dopri5", 14.544, 1e-6, 2.0, -1);
  const run_stats dhard = run_fiber("dopri5", 1e4, 1e-6, 2.0, -1);
  print_message("ros34pw2 mean dt: k = 14.544 %.4g (%zu steps, %zu rejected), k = 1e4 %.4g (%zu, %zu)\n",
                soft.mean_dt, soft.steps, soft.rejected, hard.mean_dt, hard.steps, hard.rejected);
  print_message("dopri5   mean dt: k = 14.544 %.4g, k = 1e4 %.4g\n", dsoft.mean_dt, dhard.mean_dt);
  if (!(hard.mean_dt > 0.5 * soft.mean_dt && hard.mean_dt < 2.0 * soft.mean_dt))
    fail_msg("ros34pw2 mean dt depends on k: %g (k = 14.544) vs %g (k = 1e4)", soft.mean_dt, hard.mean_dt);
  if (!(dhard.mean_dt < 0.05 * dsoft.mean_dt))
    fail_msg("dopri5's steps should shrink with k: %g vs %g", dsoft.mean_dt, dhard.mean_dt);
  if (!(hard.mean_dt > 20.0 * dhard.mean_dt)) fail_msg("ros34pw2 not faster than dopri5 at k = 1e4");
}

static void test_converges_with_tolerance(void **state) {
  (void)state;
  const double T = 20.0;
  const run_stats ref = run_fiber("dopri5", 14.544, 1e-11, T, -1);
  double prev = INFINITY;
  for (double tol = 1e-4; tol >= 1e-8; tol *= 1e-2) {
    const run_stats r = run_fiber("ros34pw2", 14.544, tol, T, -1);
    const double e = max_diff(r.x, ref.x);
    print_message("ros34pw2 rtol %.0e: error %.3g, %zu steps\n", tol, e, r.steps);
    if (!(e < prev / 10)) fail_msg("rtol %g: error %g did not fall (previous %g)", tol, e, prev);
    if (!(e < 1e3 * tol)) fail_msg("rtol %g: error %g too large", tol, e);
    prev = e;
  }
}

/* ---- mobility reuse ---- */
static void test_mobility_reuse(void **state) {
  (void)state;
  const double T = 20.0;
  const run_stats on = run_fiber("ros34pw2", 14.544, 1e-6, T, 1);
  const run_stats off = run_fiber("ros34pw2", 14.544, 1e-6, T, 0);
  print_message("reuse on: %zu steps, %zu matrices, %zu applies, %zu reused; off: %zu steps, %zu matrices, %zu applies\n",
                on.steps, on.nmat, on.nmob - on.nmat, on.nreuse, off.steps, off.nmat, off.nmob - off.nmat);
  /* off: one matrix per step, which also gives y' at the step start */
  assert_true(off.nmat >= off.steps);
  assert_true(off.nreuse >= off.steps && off.nreuse <= off.nmat + 1);
  assert_int_equal(off.nmob - off.nmat, 3 * (off.steps + off.rejected));
  assert_true(on.nmat < off.nmat / 2);
  assert_int_equal(on.nforce, on.nmob - on.nmat + on.nreuse);
  const double d = max_diff(on.x, off.x);
  print_message("reuse on vs off: positions differ by %.3g (rtol 1e-6)\n", d);
  if (!(d < 2e-8)) fail_msg("reuse changed the result by %g (measured 1.95e-9)", d);
}

/* Nothing moves without gravity: the cached matrix serves every velocity. */
static void test_reuse_at_rest(void **state) {
  (void)state;
  hf_system *sys;
  hf_mobility *mob;
  hf_stepper *st;
  const double c[3] = {0, 0, 0};
  hf_system_create(&sys);
  hf_system_add_straight_fiber(sys, c, 1.0, 0.3, 5, 1.01);
  hf_system_add_fene(sys, 14.544, 1.01, 0.01);
  hf_system_add_bending(sys, 0.91809, 1.01);
  hf_mobility_create(&mob, "rp", 0.5, 1 / T_PI);
  hf_stepper_create(&st, "ros34pw2", sys, mob);
  assert_int_equal(hf_stepper_mobility_reuse(st), 1);
  double x0[15];
  memcpy(x0, hf_system_positions(sys), sizeof x0);
  double t = 0.0;
  assert_int_equal(hf_stepper_integrate(st, &t, 100.0, 10.0, NULL, NULL), HF_OK);
  assert_true(t == 100.0);
  for (int i = 0; i < 15; i++) assert_close(hf_system_positions(sys)[i], x0[i], 1e-12);
  assert_int_equal(hf_stepper_num_mobility_matrices(st), 1);
  assert_true(hf_stepper_num_mobility_reuses(st) + 2 >= hf_stepper_num_force_evals(st));
  /* errors and the explicit steppers */
  assert_int_equal(hf_stepper_set_mobility_reuse(st, 2), HF_EINVAL);
  assert_int_equal(hf_stepper_set_mobility_reuse(NULL, 1), HF_EINVAL);
  hf_stepper *ex;
  hf_stepper_create(&ex, "dopri5", sys, mob);
  assert_int_equal(hf_stepper_set_mobility_reuse(ex, 1), HF_ENOTSUP);
  assert_int_equal(hf_stepper_mobility_reuse(ex), 0);
  assert_int_equal(hf_stepper_num_jacobian_evals(ex), 0);
  hf_stepper_destroy(&ex);
  assert_string_equal(hf_stepper_name(st), "ros34pw2");
  assert_int_equal(hf_stepper_order(st), 3);
  assert_int_equal(hf_stepper_is_adaptive(st), 1);
  assert_int_equal(hf_stepper_reset(st), HF_OK);
  assert_int_equal(hf_stepper_num_jacobian_evals(st), 0);
  assert_int_equal(hf_stepper_num_linear_solves(st), 0);
  assert_int_equal(hf_stepper_num_mobility_matrices(st), 0);
  assert_int_equal(hf_stepper_num_mobility_reuses(st), 0);
  hf_stepper_destroy(&st);
  hf_mobility_destroy(&mob);
  hf_system_destroy(&sys);
}

/* A mobility that does not depend on the configuration ("free") is evaluated
 * once as a matrix, whatever the reuse policy, and gives the same result as an
 * apply at every stage would (dopri5 on the same problem). */
static void test_constant_mobility_once(void **state) {
  (void)state;
  double xs[3][12];
  size_t nmat[2], napply[2];
  for (int v = 0; v < 3; v++) {
    hf_system *sys;
    hf_mobility *mob;
    hf_stepper *st;
    const double c[3] = {0, 0, 0}, g[3] = {0, 0, -0.25};
    hf_system_create(&sys);
    hf_system_add_straight_fiber(sys, c, 110 * T_PI / 180, 0.3, 4, 1.01);
    hf_system_add_fene(sys, 14.544, 1.01, 0.01);
    hf_system_add_bending(sys, 0.91809, 1.01);
    hf_system_add_constant_force(sys, g);
    hf_mobility_create(&mob, "free", 0.5, 1 / T_PI);
    assert_int_equal(hf_stepper_create(&st, v == 2 ? "dopri5" : "ros34pw2", sys, mob), HF_OK);
    hf_stepper_set_tolerances(st, v == 2 ? 1e-11 : 1e-7, v == 2 ? 1e-13 : 1e-9);
    if (v < 2) assert_int_equal(hf_stepper_set_mobility_reuse(st, v), HF_OK);
    double t = 0.0;
    assert_int_equal(hf_stepper_integrate(st, &t, 50.0, 5.0, NULL, NULL), HF_OK);
    if (v < 2) {
      nmat[v] = hf_stepper_num_mobility_matrices(st);
      napply[v] = hf_stepper_num_mobility_evals(st) - nmat[v];
      assert_true(hf_stepper_num_steps(st) > 3);
    }
    memcpy(xs[v], hf_system_positions(sys), sizeof xs[v]);
    hf_stepper_destroy(&st);
    hf_mobility_destroy(&mob);
    hf_system_destroy(&sys);
  }
  print_message("free mobility, ros34pw2: %zu matrices, %zu applies (reuse off), %zu, %zu (on); vs dopri5 %.3g\n",
                nmat[0], napply[0], nmat[1], napply[1], max_diff(xs[1], xs[2]));
  assert_int_equal(nmat[0], 1);
  assert_int_equal(napply[0], 0);
  assert_int_equal(nmat[1], 1);
  assert_int_equal(napply[1], 0);
  assert_true(max_diff(xs[0], xs[1]) == 0.0);
  assert_true(max_diff(xs[1], xs[2]) < 1e-5);
}

/* Relative change near contact: the gap, not the absolute displacement. */
static void test_config_change(void **state) {
  (void)state;
  hf_system *sys;
  hf_mobility *mob;
  hf_stepper *st;
  const double x[6] = {0, 0, 0, 1.01, 0, 0};
  hf_system_create(&sys);
  hf_system_add_fiber(sys, 2, x);
  hf_mobility_create(&mob, "rp", 0.5, 1 / T_PI);
  hf_stepper_create(&st, "ros34pw2", sys, mob);
  double y[6];
  memcpy(y, x, sizeof y);
  y[3] = 1.01 + 1e-4; /* gap 0.01 changes by 1 % */
  assert_close(hf__config_change(st, y, x), 1e-2, 1e-12);
  memcpy(y, x, sizeof y);
  y[4] = 1e-4; /* direction turns by ~1e-4 rad */
  assert_close(hf__config_change(st, y, x), 1e-4 / 1.01, 1e-9);
  for (int i = 0; i < 6; i++) y[i] = x[i] + 5.0 * (i % 3 == 2); /* rigid translation */
  assert_true(hf__config_change(st, y, x) < 1e-15);
  hf_stepper_destroy(&st);
  hf_mobility_destroy(&mob);
  hf_system_destroy(&sys);
}

/* Pull the end beads apart along x with force 2 (explicit, not in W): the
 * stretched equilibrium is at 0.96 of the window, but a large linearly
 * implicit step aims at the linearised one, far outside. */
static int pull_ends(double t, size_t n, const double *x, double *f, void *ud) {
  (void)t;
  (void)x;
  (void)ud;
  f[0] -= 2.0;
  f[3 * (n - 1)] += 2.0;
  return 0;
}

/* A far too large first step: trials are refused (a stage leaves the window)
 * and retried smaller. */
static void test_refused_trials_retried(void **state) {
  (void)state;
  hf_system *sys;
  hf_mobility *mob;
  hf_stepper *st;
  const double c[3] = {0, 0, 0}, g[3] = {0, 0, -0.25};
  hf_system_create(&sys);
  hf_system_add_straight_fiber(sys, c, 0.5 * T_PI, 0, 4, 1.01);
  hf_system_set_force_fn(sys, pull_ends, NULL);
  hf_system_add_fene(sys, 14.544, 1.01, 0.01);
  hf_system_add_bending(sys, 0.91809, 1.01);
  hf_system_add_constant_force(sys, g);
  hf_mobility_create(&mob, "rp", 0.5, 1 / T_PI);
  hf_stepper_create(&st, "ros34pw2", sys, mob);
  hf_stepper_set_dt(st, 50.0);
  hf_stepper_set_tolerances(st, 1e-3, 1e-3);
  double t = 0.0;
  assert_int_equal(hf_stepper_integrate(st, &t, 100.0, 10.0, NULL, NULL), HF_OK);
  const char *msg;
  const int last = hf_stepper_last_error(st, &msg);
  print_message("refused trials: %zu rejected of %zu; last error: %s\n", hf_stepper_num_rejected(st),
                hf_stepper_num_steps(st), msg);
  assert_true(hf_stepper_num_rejected(st) > 0);
  /* the call succeeded: the refusals it recovered from leave no error record */
  assert_int_equal(last, HF_OK);
  assert_string_equal(msg, "success");
  double f[12];
  assert_int_equal(hf_system_forces(sys, t, NULL, f), HF_OK);
  const double *x = hf_system_positions(sys);
  const double eps = (x[3] - x[0] - 1.01) / 0.01; /* the stretched equilibrium */
  print_message("end bond at %.6f of the window\n", eps);
  assert_true(eps > 0.9 && eps < 1.0);
  hf_stepper_destroy(&st);
  hf_mobility_destroy(&mob);
  hf_system_destroy(&sys);
}

/* Scene S1 (two fibers mirror-symmetric about the plane y = -2) under rp at
 * rtol 1e-6: ros34pw2 damps the bond modes, so round-off cannot grow in them
 * and the mirror symmetry holds to round-off (x, z of bead i of fiber 1 equal
 * those of fiber 2). */
static void test_s1_symmetry(void **state) {
  (void)state;
  hf_system *sys;
  hf_mobility *mob;
  hf_stepper *st;
  const double c1[3] = {0, 0, 0}, c2[3] = {0, -4, 0}, g[3] = {0, 0, -0.25};
  hf_system_create(&sys);
  hf_system_add_straight_fiber(sys, c1, 110 * T_PI / 180, 0, 4, 1.01);
  hf_system_add_straight_fiber(sys, c2, 110 * T_PI / 180, 0, 4, 1.01);
  hf_system_add_fene(sys, 14.544, 1.01, 0.01);
  hf_system_add_bending(sys, 0.91809, 1.01);
  hf_system_add_constant_force(sys, g);
  hf_mobility_create(&mob, "rp", 0.5, 1 / T_PI);
  hf_stepper_create(&st, "ros34pw2", sys, mob);
  double t = 0.0;
  assert_int_equal(hf_stepper_integrate(st, &t, 200.0, 0.0, NULL, NULL), HF_OK);
  const double *x = hf_system_positions(sys);
  double asym = 0.0;
  for (int i = 0; i < 4; i++) {
    asym = fmax(asym, fabs(x[3 * i] - x[12 + 3 * i]));
    asym = fmax(asym, fabs(x[3 * i + 2] - x[12 + 3 * i + 2]));
    asym = fmax(asym, fabs((x[3 * i + 1] + 2.0) + (x[12 + 3 * i + 1] + 2.0)));
  }
  print_message("S1 under rp, rtol 1e-6, 200 tau: %zu steps, mirror asymmetry %.3g (fell %.1f)\n",
                hf_stepper_num_steps(st), asym, -x[2]);
  assert_true(asym < 1e-12);
  assert_true(-x[2] > 20.0);
  hf_stepper_destroy(&st);
  hf_mobility_destroy(&mob);
  hf_system_destroy(&sys);
}

/* Two fibers with 1000x stiffer springs under the multipole mobility with
 * lubrication (neighbouring beads at gap 0.01 d): the matrix path, its reuse
 * near contact, and convergence with the tolerance. */
static void run_multipole(double rtol, double *x, size_t *steps, size_t *mats) {
  hf_system *sys;
  hf_mobility *mob;
  hf_stepper *st;
  const double c1[3] = {0, 0, 0}, c2[3] = {0.6, 3.3, 0.05}, g[3] = {0, 0, -0.25};
  hf_system_create(&sys);
  hf_system_add_straight_fiber(sys, c1, 105 * T_PI / 180, 0, 4, 1.01);
  hf_system_add_straight_fiber(sys, c2, 119 * T_PI / 180, -45 * T_PI / 180, 4, 1.01);
  hf_system_add_fene(sys, 14544, 1.01, 0.01);
  hf_system_add_bending(sys, 0.91809, 1.01);
  hf_system_add_constant_force(sys, g);
  assert_int_equal(hf_mobility_create(&mob, "multipole", 0.5, 1 / T_PI), HF_OK);
  hf_stepper_create(&st, "ros34pw2", sys, mob);
  hf_stepper_set_tolerances(st, rtol, 1e-2 * rtol);
  double t = 0.0;
  assert_int_equal(hf_stepper_integrate(st, &t, 2.0, 0.0, NULL, NULL), HF_OK);
  memcpy(x, hf_system_positions(sys), 24 * sizeof *x);
  *steps = hf_stepper_num_steps(st);
  *mats = hf_stepper_num_mobility_matrices(st);
  hf_stepper_destroy(&st);
  hf_mobility_destroy(&mob);
  hf_system_destroy(&sys);
}

static void test_multipole_stiff(void **state) {
  (void)state;
  double x1[24], x2[24], x3[24];
  size_t s1, s2, s3, m1, m2, m3;
  run_multipole(1e-3, x1, &s1, &m1);
  run_multipole(1e-5, x2, &s2, &m2);
  run_multipole(1e-7, x3, &s3, &m3);
  double e1 = 0.0, e2 = 0.0;
  for (int i = 0; i < 24; i++) {
    e1 = fmax(e1, fabs(x1[i] - x3[i]));
    e2 = fmax(e2, fabs(x2[i] - x3[i]));
  }
  print_message("S2, k = 14544, multipole: %zu/%zu/%zu steps, %zu/%zu/%zu matrices; errors %.3g, %.3g\n", s1, s2,
                s3, m1, m2, m3, e1, e2);
  assert_true(e2 < 0.1 * e1);
  assert_true(s3 < 150); /* dopri5 needs ~100 steps per tau here */
}

/* The driver with ros34pw2: output times hit exactly, the stop event located. */
static int record_t(const hf_system *sys, double t, size_t k, void *ud) {
  (void)sys;
  double *ts = ud;
  if (k < 64) ts[k] = t;
  return 0;
}

static int approach(double t, size_t n, const double *x, double *f, void *ud) {
  (void)t; (void)x; (void)ud; (void)n;
  f[3] += -1.0;
  return 0;
}

static void test_driver(void **state) {
  (void)state;
  hf_system *sys;
  hf_mobility *mob;
  hf_stepper *st;
  const double a[3] = {0, 0, 0}, b[3] = {5, 0, 0};
  hf_system_create(&sys);
  hf_system_set_radius(sys, 1.0);
  hf_system_set_viscosity(sys, 1.0 / (6 * T_PI));
  hf_system_add_fiber(sys, 1, a);
  hf_system_add_fiber(sys, 1, b);
  hf_system_set_force_fn(sys, approach, NULL);
  hf_mobility_create(&mob, "rp", 1.0, 1.0 / (6 * T_PI));
  assert_int_equal(hf_stepper_create(&st, "ros34pw2", sys, mob), HF_OK);
  hf_stepper_set_tolerances(st, 1e-8, 1e-10);
  assert_int_equal(hf_stepper_set_stop_end_distance(st, 2.5), HF_OK);
  double ts[64] = {0}, t = 0.0;
  assert_int_equal(hf_stepper_integrate(st, &t, 100.0, 0.5, record_t, ts), HF_OK);
  assert_int_equal(hf_stepper_stop_reason(st), HF_STOP_EVENT);
  double d;
  hf_pair_end_distance(sys, 0, 1, &d);
  assert_close(d, 2.5, 1e-9);
  for (int k = 0; k < 3; k++) assert_true(ts[k] == 0.5 * k);
  assert_true(t > 1.0);
  /* the reference: the same approach integrated by dopri5 */
  hf_system *s2;
  hf_stepper *st2;
  hf_system_create(&s2);
  hf_system_set_radius(s2, 1.0);
  hf_system_set_viscosity(s2, 1.0 / (6 * T_PI));
  hf_system_add_fiber(s2, 1, a);
  hf_system_add_fiber(s2, 1, b);
  hf_system_set_force_fn(s2, approach, NULL);
  hf_stepper_create(&st2, "dopri5", s2, mob);
  hf_stepper_set_tolerances(st2, 1e-10, 1e-12);
  hf_stepper_set_stop_end_distance(st2, 2.5);
  double t2 = 0.0;
  assert_int_equal(hf_stepper_integrate(st2, &t2, 100.0, 0.5, NULL, NULL), HF_OK);
  assert_close(t, t2, 1e-6);
  hf_stepper_destroy(&st2);
  hf_system_destroy(&s2);
  hf_stepper_destroy(&st);
  hf_mobility_destroy(&mob);
  hf_system_destroy(&sys);
}

/* ---- the fiber-block W (hf_stepper_set_jacobian_mode) ---- */

/* Two fibers of the paper's material (S1's geometry, or closer), the
 * contact repulsion optional; mobility rp. */
static void make_pair(hf_system **sys, hf_mobility **mob, double k, double sep, int repulsion) {
  const double c1[3] = {0, 0, 0}, c2[3] = {0, -sep, 0}, g[3] = {0, 0, -0.25};
  hf_system_create(sys);
  hf_system_add_straight_fiber(*sys, c1, 110 * T_PI / 180, 0, 4, 1.01);
  hf_system_add_straight_fiber(*sys, c2, 100 * T_PI / 180, 0.2, 4, 1.01);
  hf_system_add_fene(*sys, k, 1.01, 0.01);
  hf_system_add_bending(*sys, 0.91809, 1.01);
  hf_system_add_constant_force(*sys, g);
  if (repulsion) hf_system_add_contact_repulsion(*sys, 1.0, 0.5);
  hf_mobility_create(mob, "rp", 0.5, 1 / T_PI);
}

/* The setter's errors, auto's choice, and the blocks against the dense
 * Jacobian: each fiber's block equals the dense Jacobian's diagonal block,
 * repulsion self-terms included. */
static void test_block_mode_api(void **state) {
  (void)state;
  hf_system *sys;
  hf_mobility *mob;
  hf_stepper *st, *ex;
  make_pair(&sys, &mob, 14.544, 1.3, 1);
  assert_int_equal(hf_stepper_create(&st, "ros34pw2", sys, mob), HF_OK);
  assert_int_equal(hf_stepper_jacobian_mode(st), HF_JACOBIAN_DENSE); /* auto, 8 beads, rp */
  assert_int_equal(hf_stepper_set_jacobian_mode(st, 3), HF_EINVAL);
  assert_int_equal(hf_stepper_set_jacobian_mode(st, -1), HF_EINVAL);
  assert_int_equal(hf_stepper_set_jacobian_mode(NULL, HF_JACOBIAN_DENSE), HF_EINVAL);
  assert_int_equal(hf_stepper_set_jacobian_mode(st, HF_JACOBIAN_FIBER_BLOCKS), HF_OK);
  assert_int_equal(hf_stepper_jacobian_mode(st), HF_JACOBIAN_FIBER_BLOCKS);
  assert_int_equal(hf_stepper_create(&ex, "dopri5", sys, mob), HF_OK);
  assert_int_equal(hf_stepper_set_jacobian_mode(ex, HF_JACOBIAN_DENSE), HF_ENOTSUP);
  assert_int_equal(hf_stepper_jacobian_mode(ex), 0);
  hf_stepper_destroy(&ex);
  /* the blocks against the dense Jacobian */
  const size_t n3 = 24, boff[3] = {0, 144, 288};
  double *J = malloc(n3 * n3 * sizeof *J), B[288], xs[24];
  assert_int_equal(hf_system_force_jacobian(sys, NULL, J), HF_OK);
  assert_int_equal(hf__system_jacobian_blocks(sys, hf_system_positions(sys), NULL, xs, boff, B), HF_OK);
  double scale = 0.0, diff = 0.0, rep = 0.0;
  for (size_t f = 0; f < 2; f++)
    for (size_t r = 0; r < 12; r++)
      for (size_t c = 0; c < 12; c++) {
        const double d = J[(12 * f + r) * n3 + 12 * f + c];
        scale = fmax(scale, fabs(d));
        diff = fmax(diff, fabs(B[boff[f] + 12 * r + c] - d));
      }
  for (size_t r = 0; r < 12; r++)
    for (size_t c = 0; c < 12; c++) rep = fmax(rep, fabs(J[r * n3 + 12 + c])); /* off-fiber: repulsion */
  print_message("fiber blocks vs dense Jacobian: max difference %.3g of %.3g (off-fiber entries up to %.3g)\n",
                diff, scale, rep);
  assert_true(rep > 0.0); /* the repulsion is on: the self-terms matter */
  assert_true(diff <= 1e-14 * scale);
  free(J);
  hf_stepper_destroy(&st);
  hf_mobility_destroy(&mob);
  hf_system_destroy(&sys);
}

/* Positions after fixed steps h to T of the stiff pair (k = 1e4) in a mode. */
static void pair_fixed(double k, double sep, double h, double T, int mode, double x[24], int *no_dense) {
  hf_system *sys;
  hf_mobility *mob;
  hf_stepper *st;
  make_pair(&sys, &mob, k, sep, 0);
  assert_int_equal(hf_stepper_create(&st, "ros34pw2", sys, mob), HF_OK);
  assert_int_equal(hf_stepper_set_jacobian_mode(st, mode), HF_OK);
  /* dense: no reuse (at these tolerances it would freeze the mobility) */
  if (mode == HF_JACOBIAN_DENSE) assert_int_equal(hf_stepper_set_mobility_reuse(st, 0), HF_OK);
  hf_stepper_set_tolerances(st, 1e6, 1e6);
  hf_stepper_set_dt(st, h);
  hf_stepper_set_dt_limits(st, 1e-12, h);
  double t = 0.0;
  const int n = (int)lround(T / h);
  for (int i = 1; i <= n; i++) assert_int_equal(hf_stepper_step(st, &t, i * h), HF_OK);
  memcpy(x, hf_system_positions(sys), 24 * sizeof *x);
  if (no_dense) *no_dense = st->jac == NULL && st->mob_mat == NULL && hf_stepper_num_mobility_matrices(st) == 0;
  hf_stepper_destroy(&st);
  hf_mobility_destroy(&mob);
  hf_system_destroy(&sys);
}

static double diff24(const double *a, const double *b) {
  double e = 0.0;
  for (int i = 0; i < 24; i++) e = fmax(e, fabs(a[i] - b[i]));
  return e;
}

/* The order tests in block mode: on one fiber (Prothero-Robinson, the stiff
 * dimer) the block W is the whole W; on two hydrodynamically coupled stiff
 * fibers it is not (the coupling is left out), and the order stays 3. */
static void test_block_mode_order(void **state) {
  (void)state;
  double e;
  const double p1 = observed_order(1.0, 0.1, 2.0, JAC_EXACT, &e, HF_JACOBIAN_FIBER_BLOCKS);
  const double p_pr = observed_order(1e4, 0.1, 2.0, JAC_EXACT, &e, HF_JACOBIAN_FIBER_BLOCKS);
  double ed[5];
  for (int i = 0; i < 5; i++) ed[i] = dimer_error(1e4, 0.1 / (1 << i), 2.0, 1.0, HF_JACOBIAN_FIBER_BLOCKS);
  const double p_d = log2(ed[3] / ed[4]);
  print_message("block W, one fiber: Prothero-Robinson order %.3f (k = 1), %.3f (k = 1e4); stiff dimer %.3f\n",
                p1, p_pr, p_d);
  assert_true(fabs(p1 - 3.0) < 0.3);
  assert_true(p_pr > 1.8);
  assert_true(fabs(p_d - 3.0) < 0.35);
  /* two fibers, fixed steps h = 0.4 ... 0.05 to T = 4; reference: the dense
   * W at h = 0.05 / 16. Close (2.2 d) with the paper's and a stiff spring,
   * and far (8 d) with the stiff one */
  const double T = 4.0, ks[3] = {14.544, 1e4, 1e4}, seps[3] = {2.2, 2.2, 8.0};
  for (int c = 0; c < 3; c++) {
    double ref[24], xb[24], xd[24], eb[4];
    int no_dense = 0;
    pair_fixed(ks[c], seps[c], 0.05 / 16, T, HF_JACOBIAN_DENSE, ref, NULL);
    for (int i = 0; i < 4; i++) {
      pair_fixed(ks[c], seps[c], 0.4 / (1 << i), T, HF_JACOBIAN_FIBER_BLOCKS, xb, i == 0 ? &no_dense : NULL);
      eb[i] = diff24(xb, ref);
    }
    pair_fixed(ks[c], seps[c], 0.05, T, HF_JACOBIAN_DENSE, xd, NULL);
    const double p2 = log2(eb[2] / eb[3]);
    print_message("block W, two coupled fibers (k = %g, %.1f d apart): errors %.3g %.3g %.3g %.3g (dense W at "
                  "h = 0.05: %.3g), orders %.3f, %.3f, %.3f\n", ks[c], seps[c], eb[0], eb[1], eb[2], eb[3],
                  diff24(xd, ref), log2(eb[0] / eb[1]), log2(eb[1] / eb[2]), p2);
    if (c == 0) {
      assert_true(fabs(p2 - 3.0) < 0.4);
    } else {
      /* k = 1e4: the stiff bond forces of one fiber drive the other through
       * the mobility left out of W (h k |M_12| >> 1): order reduction at
       * these steps, errors decreasing and small all the same (docs/steppers.md) */
      assert_true(eb[1] < eb[0] && eb[2] < eb[1] && eb[3] < eb[2]);
      assert_true(eb[3] < (c == 1 ? 1e-4 : 1e-5));
    }
    assert_true(no_dense); /* no 3M x 3M array, no whole-system matrix */
  }
}

/* Adaptive runs of two fibers: the accepted step in block mode stays nearly
 * independent of the spring constant (the stiff bonds are inside the blocks),
 * and block mode agrees with the dense mode to the tolerance. */
static run_stats run_pair(double k, double sep, int mode, double T) {
  hf_system *sys;
  hf_mobility *mob;
  hf_stepper *st;
  make_pair(&sys, &mob, k, sep, 0);
  assert_int_equal(hf_stepper_create(&st, "ros34pw2", sys, mob), HF_OK);
  assert_int_equal(hf_stepper_set_jacobian_mode(st, mode), HF_OK);
  hf_stepper_set_tolerances(st, 1e-6, 1e-8);
  return integrate_stats(st, T);
}

static void test_block_mode_stiffness(void **state) {
  (void)state;
  const double T = 20.0, seps[4] = {8.0, 4.0, 2.2, 1.4};
  for (int c = 0; c < 4; c++) {
    const run_stats soft = run_pair(14.544, seps[c], HF_JACOBIAN_FIBER_BLOCKS, T);
    const run_stats hard = run_pair(1e4, seps[c], HF_JACOBIAN_FIBER_BLOCKS, T);
    const run_stats dense = run_pair(14.544, seps[c], HF_JACOBIAN_DENSE, T);
    const run_stats dhard = run_pair(1e4, seps[c], HF_JACOBIAN_DENSE, T);
    print_message("two fibers %.1f d apart, mean dt: block W k = 14.544 %.4g (%zu steps, %zu rejected), "
                  "k = 1e4 %.4g (%zu, %zu); dense W %.4g, %.4g; block vs dense positions %.3g\n",
                  seps[c], soft.mean_dt, soft.steps, soft.rejected, hard.mean_dt, hard.steps, hard.rejected,
                  dense.mean_dt, dhard.mean_dt, max_diff(soft.x, dense.x));
    assert_true(soft.mean_dt > 0.8 * dense.mean_dt);
    assert_true(max_diff(soft.x, dense.x) < 1e-4);
    assert_int_equal(soft.nmat, 0);
    /* far: independent of k; close (2.2 d): the stiff coupling between the
     * fibers left out of W costs steps (measured 2.7x), bounded here; closer
     * (1.4 d, surface gap 0.8 radii) the two fibers share one block of W,
     * which is then the dense W: its steps, independent of k again */
    const double lim = seps[c] >= 8.0 ? 2.0 : seps[c] >= 4.0 ? 2.0 : seps[c] >= 2.0 ? 4.0 : 1.5;
    assert_true(hard.mean_dt > soft.mean_dt / lim && hard.mean_dt < 2.0 * soft.mean_dt);
    if (seps[c] < 2.0) {
      assert_true(hard.steps <= dhard.steps + 2 && hard.steps + 2 >= dhard.steps);
      assert_true(max_diff(hard.x, dhard.x) < 1e-4);
    }
  }
}

/* Auto under a matrix-free evaluator: the multipole evaluator (L = 3 +
 * lubrication) on its iterative path gives fiber blocks, no dense array, and
 * the run agrees with the dense path (dense solver, dense W) to the tolerance. */
static void test_block_mode_auto_matfree(void **state) {
  (void)state;
  double x[2][24];
  size_t steps[2];
  for (int v = 0; v < 2; v++) {
    hf_system *sys;
    hf_mobility *mob, *rp;
    hf_stepper *st;
    make_pair(&sys, &rp, 14.544, 2.2, 0);
    hf_mobility_destroy(&rp);
    assert_int_equal(hf_mobility_create(&mob, "multipole", 0.5, 1 / T_PI), HF_OK);
    assert_int_equal(hf_mobility_set_solver(mob, v ? "iterative" : "dense"), HF_OK);
    assert_int_equal(hf_stepper_create(&st, "ros34pw2", sys, mob), HF_OK);
    assert_int_equal(hf_stepper_jacobian_mode(st), v ? HF_JACOBIAN_FIBER_BLOCKS : HF_JACOBIAN_DENSE);
    hf_stepper_set_tolerances(st, 1e-6, 1e-8);
    double t = 0.0;
    assert_int_equal(hf_stepper_integrate(st, &t, 5.0, 0.0, NULL, NULL), HF_OK);
    if (v) {
      assert_null(st->jac);
      assert_null(st->mob_mat);
      assert_int_equal(hf_stepper_num_mobility_matrices(st), 0);
    }
    steps[v] = hf_stepper_num_steps(st);
    memcpy(x[v], hf_system_positions(sys), sizeof x[v]);
    hf_stepper_destroy(&st);
    hf_mobility_destroy(&mob);
    hf_system_destroy(&sys);
  }
  const double d = diff24(x[0], x[1]);
  print_message("multipole iterative + auto (fiber blocks) vs dense: %zu vs %zu steps, positions differ by %.3g\n",
                steps[1], steps[0], d);
  assert_true(d < 1e-5);
}

/* A stiff user potential with a Jacobian: every bead's height tied to its
 * start by a spring K = 1e4 (J = -K on the z diagonal). The block W takes its
 * fiber blocks (from the dense callback): steps as with the dense W. */
typedef struct tether {
  double K, z0[24];
} tether;

static int tether_forces(hf_system *sys, void *impl, size_t n, const double *x, double *f, double *energy) {
  (void)sys;
  const tether *T = impl;
  for (size_t b = 0; b < n; b++) {
    const double dz = x[3 * b + 2] - T->z0[b];
    if (f) f[3 * b + 2] -= T->K * dz;
    if (energy) *energy += 0.5 * T->K * dz * dz;
  }
  return HF_OK;
}

static int tether_jacobian(hf_system *sys, void *impl, size_t n, const double *x, double *J) {
  (void)sys;
  (void)x;
  const tether *T = impl;
  for (size_t b = 0; b < n; b++) J[(3 * b + 2) * 3 * n + 3 * b + 2] -= T->K;
  return HF_OK;
}

static void test_block_mode_user_jacobian(void **state) {
  (void)state;
  size_t steps[2];
  double x[2][24];
  for (int v = 0; v < 2; v++) {
    hf_system *sys;
    hf_mobility *mob;
    hf_stepper *st;
    make_pair(&sys, &mob, 14.544, 8.0, 0);
    tether *T = malloc(sizeof *T);
    T->K = 1e4;
    for (int b = 0; b < 8; b++) T->z0[b] = hf_system_positions(sys)[3 * b + 2];
    const hf_potential_ops ops = {HF_POTENTIAL_OPS_VERSION, sizeof ops, "tether", 0, tether_forces, tether_jacobian,
                                  NULL, free};
    assert_int_equal(hf_system_add_potential(sys, &ops, T), HF_OK);
    assert_int_equal(hf_stepper_create(&st, "ros34pw2", sys, mob), HF_OK);
    assert_int_equal(hf_stepper_set_jacobian_mode(st, v ? HF_JACOBIAN_FIBER_BLOCKS : HF_JACOBIAN_DENSE), HF_OK);
    hf_stepper_set_tolerances(st, 1e-6, 1e-8);
    hf_stepper_set_max_steps(st, 100);
    double t = 0.0;
    assert_int_equal(hf_stepper_integrate(st, &t, 20.0, 0.0, NULL, NULL), HF_OK);
    steps[v] = hf_stepper_num_steps(st);
    memcpy(x[v], hf_system_positions(sys), sizeof x[v]);
    hf_stepper_destroy(&st);
    hf_mobility_destroy(&mob);
    hf_system_destroy(&sys);
  }
  print_message("stiff user potential with a Jacobian: %zu steps (block W), %zu (dense W); positions differ by %.3g\n",
                steps[1], steps[0], diff24(x[0], x[1]));
  assert_true(steps[1] < 2 * steps[0] + 5);
  assert_true(diff24(x[0], x[1]) < 1e-5);
}

/* A checkpoint in block mode (no dense arrays) resumes bit-identically. */
static void test_block_mode_checkpoint(void **state) {
  (void)state;
  hf_system *sys;
  hf_mobility *mob;
  hf_stepper *st;
  make_pair(&sys, &mob, 14.544, 2.2, 0);
  hf_stepper_create(&st, "ros34pw2", sys, mob);
  assert_int_equal(hf_stepper_set_jacobian_mode(st, HF_JACOBIAN_FIBER_BLOCKS), HF_OK);
  double t = 0.0;
  assert_int_equal(hf_stepper_integrate(st, &t, 5.0, 0.0, NULL, NULL), HF_OK);
  char path[] = "/tmp/hf_stiff_block_ckXXXXXX";
  const int fd = mkstemp(path);
  assert_true(fd >= 0);
  close(fd);
  assert_int_equal(hf_stepper_save_checkpoint(st, t, path), HF_OK);
  assert_int_equal(hf_stepper_integrate(st, &t, 10.0, 0.0, NULL, NULL), HF_OK);
  double x1[24];
  memcpy(x1, hf_system_positions(sys), sizeof x1);
  double t2 = 0.0;
  assert_int_equal(hf_stepper_load_checkpoint(st, &t2, path), HF_OK);
  assert_true(t2 == 5.0);
  assert_int_equal(hf_stepper_integrate(st, &t2, 10.0, 0.0, NULL, NULL), HF_OK);
  assert_memory_equal(x1, hf_system_positions(sys), sizeof x1);
  assert_null(st->jac);
  remove(path);
  hf_stepper_destroy(&st);
  hf_mobility_destroy(&mob);
  hf_system_destroy(&sys);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_order_conditions),
      cmocka_unit_test(test_observed_order),
      cmocka_unit_test(test_step_size_independent_of_k),
      cmocka_unit_test(test_converges_with_tolerance),
      cmocka_unit_test(test_mobility_reuse),
      cmocka_unit_test(test_reuse_at_rest),
      cmocka_unit_test(test_constant_mobility_once),
      cmocka_unit_test(test_config_change),
      cmocka_unit_test(test_driver),
      cmocka_unit_test(test_refused_trials_retried),
      cmocka_unit_test(test_s1_symmetry),
      cmocka_unit_test(test_multipole_stiff),
      cmocka_unit_test(test_block_mode_api),
      cmocka_unit_test(test_block_mode_order),
      cmocka_unit_test(test_block_mode_stiffness),
      cmocka_unit_test(test_block_mode_auto_matfree),
      cmocka_unit_test(test_block_mode_user_jacobian),
      cmocka_unit_test(test_block_mode_checkpoint),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
