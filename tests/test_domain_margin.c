/* The domain margins of the step error (hf__step_error, docs/steppers.md
 * "Domain margins"): their values on configurations whose answer is known by
 * hand, and what they are for, measured against a reference: every accepted
 * step of two fibers squeezing a lubrication gap shut keeps its local error in
 * that gap below the margin's fraction of the gap (the RMS norm alone, at
 * these tolerances, let it reach 0.34-0.38 of the gap; 0.3.1). */
#include <stdlib.h>
#include <string.h>

#include "hydrofiber.h"
#include "internal/stepper_impl.h"
#include "internal/system_impl.h"
#include "test_util.h"

/* A stepper (rp, ros34pw2) on beads given as fibers of the given sizes. */
static hf_stepper *beads(size_t nf, const size_t *nb, const double *x) {
  hf_system *sys;
  hf_mobility *mob;
  hf_stepper *st;
  assert_int_equal(hf_system_create(&sys), HF_OK);
  for (size_t f = 0, o = 0; f < nf; o += nb[f++]) assert_int_equal(hf_system_add_fiber(sys, nb[f], x + 3 * o), HF_OK);
  assert_int_equal(hf_mobility_create(&mob, "rp", 0.5, 1 / T_PI), HF_OK);
  assert_int_equal(hf_stepper_create(&st, "ros34pw2", sys, mob), HF_OK);
  return st;
}

static void done(hf_stepper *st) {
  hf_system *sys = st->sys;
  hf_mobility *mob = st->mob;
  hf_stepper_destroy(&st);
  hf_mobility_destroy(&mob);
  hf_system_destroy(&sys);
}

/* Two single beads with a surface gap g along x; a third far away. */
static void test_gap_ratio(void **state) {
  (void)state;
  const double g = 1e-3;
  const double x[9] = {0, 0, 0, 1.0 + g, 0, 0, 10, 0, 0};
  const size_t nb[3] = {1, 1, 1};
  hf_stepper *st = beads(3, nb, x);
  double e[9] = {0}, r = -1.0;
  /* normal error 2 eps between the pair: 2 eps / (frac g) */
  e[0] = 1e-5;
  e[3] = -1e-5;
  assert_int_equal(hf__gap_margin_ratio(st, e, x, 0.25, &r), HF_OK);
  assert_true(fabs(r - 2e-5 / (0.25 * g)) < 1e-12 * r);
  /* a tangential error does not close the gap (to first order) */
  memset(e, 0, sizeof e);
  e[1] = 1e-3;
  assert_int_equal(hf__gap_margin_ratio(st, e, x, 0.25, &r), HF_OK);
  assert_true(r == 0.0);
  /* the far bead (gap 8 d) is not watched, whatever its error */
  memset(e, 0, sizeof e);
  e[6] = 1.0;
  assert_int_equal(hf__gap_margin_ratio(st, e, x, 0.25, &r), HF_OK);
  assert_true(r == 0.0);
  done(st);
  /* bonded neighbours are the bond margin's (their gap is the bond's window);
   * an overlapping pair is the evaluator's domain, not a margin */
  const double y[9] = {0, 0, 0, 1.01, 0, 0, -0.999, 0, 0}; /* bead 2 overlaps bead 0, 1.009 d from bead 1 */
  const size_t nb2[2] = {2, 1};
  st = beads(2, nb2, y);
  double e2[9] = {1e-4, 0, 0, -1e-4, 0, 0, -1e-4, 0, 0};
  assert_int_equal(hf__gap_margin_ratio(st, e2, y, 0.25, &r), HF_OK);
  assert_true(r == 0.0);
  done(st);
}

/* One FENE bond of length l0 + delta / 2: margin delta / 2. */
static void test_bond_ratio(void **state) {
  (void)state;
  const double l0 = 1.01, delta = 0.01, l = l0 + 0.5 * delta;
  const double x[6] = {0, 0, 0, l, 0, 0};
  const size_t nb[1] = {2};
  hf_stepper *st = beads(1, nb, x);
  double e[6] = {-1e-5, 0, 0, 1e-5, 0, 0};
  assert_true(hf__bond_margin_ratio(st->sys, e, x, x, 0.25) == 0.0); /* no FENE bond yet */
  assert_int_equal(hf_system_add_fene(st->sys, 14.544, l0, delta), HF_OK);
  const double r = hf__bond_margin_ratio(st->sys, e, x, x, 0.25);
  assert_true(fabs(r - 2e-5 / (0.25 * 0.5 * delta)) < 1e-9 * r);
  /* the smaller margin of the two ends counts */
  const double x0[6] = {0, 0, 0, l0 + 0.9 * delta, 0, 0};
  const double r0 = hf__bond_margin_ratio(st->sys, e, x0, x, 0.25);
  assert_true(fabs(r0 - 2e-5 / (0.25 * 0.1 * delta)) < 1e-6 * r0);
  /* an error across the bond does not change its length (to first order) */
  double et[6] = {0, 1e-5, 0, 0, -1e-5, 0};
  assert_true(hf__bond_margin_ratio(st->sys, et, x, x, 0.25) == 0.0);
  done(st);
}

/* hf__step_error: the RMS norm where the margins are slack, the margin where
 * it binds. */
static void test_step_error(void **state) {
  (void)state;
  const double g = 1e-4;
  const double x[6] = {0, 0, 0, 1.0 + g, 0, 0};
  const size_t nb[2] = {1, 1};
  hf_stepper *st = beads(2, nb, x);
  assert_int_equal(hf_stepper_set_tolerances(st, 1e-3, 1e-3), HF_OK);
  double e[6] = {0, 1e-3, 0, 0, 0, 0}, err = -1.0; /* tangential: RMS only */
  assert_int_equal(hf__step_error(st, e, x, x, &err), HF_OK);
  assert_true(fabs(err - sqrt(1.0 / 6.0)) < 1e-12); /* scale atol + rtol |0| = 1e-3 */
  e[1] = 0.0;
  e[3] = 1e-5; /* normal: the RMS is small, the gap margin 1e-5 / (0.25 g) = 0.4 */
  assert_int_equal(hf__step_error(st, e, x, x, &err), HF_OK);
  assert_true(fabs(err - 1e-5 / (HF__DOMAIN_FRAC * g)) < 1e-9);
  done(st);
}

/* A heavy fiber (bead weight 1) lying across a light one: the lubrication gap
 * between them closes at a nearly constant exponential rate. */
#define CROSSED_SCENE                                                                                   \
  "radius = 0.5\nviscosity = 0.3183098861837907\nbead_weight = 0.25\nk = 14.544\nA = 0.91809\n"         \
  "l0 = 1.01\nstretching = fene\nmobility = multipole\norder = 3\nlubrication = on\n"                  \
  "stepper = ros34pw2\natol = 1e-6\nfiber 4 0 0 1.3 90 0 bead_weight=1\nfiber 4 0 0 0 90 90\n"

static double bead_gap(const double *x, size_t i, size_t j) {
  double d2 = 0.0;
  for (int a = 0; a < 3; a++) d2 += (x[3 * i + a] - x[3 * j + a]) * (x[3 * i + a] - x[3 * j + a]);
  return sqrt(d2) - 1.0;
}

static void build(const char *rtol, const char *atol, hf_scene **sc, hf_system **sys, hf_mobility **mob,
                  hf_stepper **st) {
  assert_int_equal(hf_scene_create(sc), HF_OK);
  assert_int_equal(hf_scene_parse_string(*sc, CROSSED_SCENE, "crossed"), HF_OK);
  assert_int_equal(hf_scene_set(*sc, "rtol", rtol), HF_OK);
  assert_int_equal(hf_scene_set(*sc, "atol", atol), HF_OK);
  assert_int_equal(hf_scene_build_system(*sc, sys), HF_OK);
  assert_int_equal(hf_scene_build_mobility(*sc, mob), HF_OK);
  assert_int_equal(hf_scene_build_stepper(*sc, *sys, *mob, st), HF_OK);
}

static void destroy(hf_scene **sc, hf_system **sys, hf_mobility **mob, hf_stepper **st) {
  hf_stepper_destroy(st);
  hf_mobility_destroy(mob);
  hf_system_destroy(sys);
  hf_scene_destroy(sc);
}

/* Every step at rtol 1e-3 against the same step (same start, same end time)
 * at rtol 1e-9: the gap of the closest pair, while it is between 1e-7 and
 * 1e-2 d, has a relative local error below HF__DOMAIN_FRAC. */
static void test_squeezed_gap(void **state) {
  (void)state;
  hf_scene *sc, *rsc;
  hf_system *sys, *rsys;
  hf_mobility *mob, *rmob;
  hf_stepper *st, *rst;
  build("1e-3", "1e-6", &sc, &sys, &mob, &st);
  build("1e-9", "1e-12", &rsc, &rsys, &rmob, &rst);
  double t = 0.0, x0[24], worst = 0.0, gmin = INFINITY;
  size_t checked = 0;
  for (int k = 0; k < 400; k++) {
    memcpy(x0, hf_system_positions(sys), sizeof x0);
    const double t0 = t;
    assert_int_equal(hf_stepper_step(st, &t, 40.0), HF_OK);
    const double *x1 = hf_system_positions(sys);
    size_t bi = 0, bj = 4;
    double g = INFINITY;
    for (size_t i = 0; i < 4; i++)
      for (size_t j = 4; j < 8; j++)
        if (bead_gap(x1, i, j) < g) {
          g = bead_gap(x1, i, j);
          bi = i;
          bj = j;
        }
    if (g < 1e-7) break;
    if (g > 1e-2) continue;
    assert_int_equal(hf_system_set_positions(rsys, x0), HF_OK);
    assert_int_equal(hf_stepper_reset(rst), HF_OK);
    double tr = t0;
    assert_int_equal(hf_stepper_integrate(rst, &tr, t, 0.0, NULL, NULL), HF_OK);
    const double gr = bead_gap(hf_system_positions(rsys), bi, bj);
    worst = fmax(worst, fabs(g - gr) / gr);
    gmin = fmin(gmin, gr);
    checked++;
  }
  print_message("squeezed gap: %zu steps checked down to a gap of %.2g d, worst relative local error %.3f\n",
                checked, gmin, worst);
  assert_true(checked >= 10 && gmin < 1e-6);
  assert_true(worst < HF__DOMAIN_FRAC);
  destroy(&sc, &sys, &mob, &st);
  destroy(&rsc, &rsys, &rmob, &rst);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_gap_ratio),
      cmocka_unit_test(test_bond_ratio),
      cmocka_unit_test(test_step_error),
      cmocka_unit_test(test_squeezed_gap),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
