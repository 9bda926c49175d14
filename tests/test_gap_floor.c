/* The gap floor of hf_stepper_integrate(): which pairs it watches, the clean
 * stop (status, stop reason, pair, message, observer, state), and that it is
 * off at 0. Rotne-Prager lets beads approach through contact (it has an
 * overlap form), so a bead above a fiber, dragged down by the fiber's flow,
 * reaches it in about 10 tau. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "hydrofiber.h"
#include "test_util.h"

/* Fiber 1: 4 beads, horizontal along x at the origin;
 * fiber 2: one bead above its bead 2, surface gap g, dragged down onto it by the fiber's flow. */
static hf_system *catch_up(double g) {
  hf_system *sys;
  const double c1[3] = {0, 0, 0}, x2[3] = {0, 0, 1.0 + g};
  assert_int_equal(hf_system_create(&sys), HF_OK);
  /* centre at x = 0.505: the fiber's bead 2 at x = 0, right below the lone bead */
  const double c1s[3] = {c1[0] + 0.505, c1[1], c1[2]};
  assert_int_equal(hf_system_add_straight_fiber(sys, c1s, T_PI / 2, 0, 4, 1.01), HF_OK);
  assert_int_equal(hf_system_add_fiber(sys, 1, x2), HF_OK);
  t_paper_material(sys);
  return sys;
}

typedef struct seen {
  size_t calls, last_k;
  double last_t;
} seen;

static int count(const hf_system *sys, double t, size_t k, void *ud) {
  (void)sys;
  seen *s = ud;
  s->calls++;
  s->last_k = k;
  s->last_t = t;
  return 0;
}

static double gap_of(const hf_system *sys, size_t i, size_t j) {
  const double *x = hf_system_positions(sys);
  double d = 0.0;
  for (int a = 0; a < 3; a++) d += (x[3 * i + a] - x[3 * j + a]) * (x[3 * i + a] - x[3 * j + a]);
  return sqrt(d) - 2.0 * hf_system_radius(sys);
}

static void test_default(void **state) {
  (void)state;
  hf_system *sys = catch_up(0.1);
  hf_mobility *mob;
  hf_stepper *st;
  assert_int_equal(hf_mobility_create(&mob, "rp", 0.5, 1 / T_PI), HF_OK);
  assert_int_equal(hf_stepper_create(&st, "dopri5", sys, mob), HF_OK);
  assert_true(hf_stepper_gap_floor(st) == HF_GAP_FLOOR_DEFAULT * 1.0);
  /* relative to the bead diameter */
  assert_int_equal(hf_system_set_radius(sys, 2.0), HF_OK);
  assert_true(hf_stepper_gap_floor(st) == HF_GAP_FLOOR_DEFAULT * 4.0);
  assert_int_equal(hf_stepper_set_gap_floor(st, 0.0), HF_OK);
  assert_true(hf_stepper_gap_floor(st) == 0.0);
  assert_int_equal(hf_stepper_set_gap_floor(st, 1e-3), HF_OK);
  assert_true(hf_stepper_gap_floor(st) == 1e-3);
  assert_int_equal(hf_stepper_set_gap_floor(st, -1.0), HF_EINVAL);
  assert_true(hf_stepper_gap_floor(st) == 1e-3);
  hf_stepper_destroy(&st);
  hf_mobility_destroy(&mob);
  hf_system_destroy(&sys);
}

/* Bead 1 of fiber 1 catches fiber 2's bead: a clean stop at the floor. */
static void test_stop(void **state) {
  (void)state;
  const double floor_ = 1e-3;
  hf_system *sys = catch_up(0.05);
  hf_mobility *mob;
  hf_stepper *st;
  assert_int_equal(hf_mobility_create(&mob, "rp", 0.5, 1 / T_PI), HF_OK);
  assert_int_equal(hf_stepper_create(&st, "dopri5", sys, mob), HF_OK);
  assert_int_equal(hf_stepper_set_gap_floor(st, floor_), HF_OK);
  seen s = {0, 0, 0.0};
  double t = 0.0;
  assert_int_equal(hf_stepper_integrate(st, &t, 100.0, 1.0, count, &s), HF_OK);
  assert_int_equal(hf_stepper_stop_reason(st), HF_STOP_GAP_FLOOR);
  size_t i = 99, j = 99;
  double gap = 0, ts = 0;
  const char *msg = NULL;
  assert_int_equal(hf_stepper_gap_stop(st, &i, &j, &gap, &ts, &msg), HF_OK);
  print_message("stopped at t = %.6g after %zu steps: %s\n", t, hf_stepper_num_steps(st), msg);
  assert_int_equal(i, 1);
  assert_int_equal(j, 4);
  assert_true(gap < floor_ && gap > -0.05);
  assert_true(ts == t && t > 0.0 && t < 100.0);
  /* the system holds that accepted state, the observer saw it last */
  assert_close(gap_of(sys, i, j), gap, 1e-12);
  assert_true(s.last_t == t);
  assert_int_equal(s.last_k, (size_t)ceil(t));
  assert_non_null(strstr(msg, "fiber 1 bead 2 and fiber 2 bead 1"));
  assert_non_null(strstr(msg, "gap floor"));
  /* integrating again stops at once: the start state is below the floor */
  const size_t n0 = hf_stepper_num_steps(st);
  assert_int_equal(hf_stepper_integrate(st, &t, 100.0, 1.0, NULL, NULL), HF_OK);
  assert_int_equal(hf_stepper_stop_reason(st), HF_STOP_GAP_FLOOR);
  assert_int_equal(hf_stepper_num_steps(st), n0);
  /* off: the run goes on through contact (rp has an overlap form) to t_end */
  assert_int_equal(hf_stepper_set_gap_floor(st, 0.0), HF_OK);
  assert_int_equal(hf_stepper_integrate(st, &t, t + 2.0, 1.0, NULL, NULL), HF_OK);
  assert_int_equal(hf_stepper_stop_reason(st), HF_STOP_TEND);
  assert_int_equal(hf_stepper_gap_stop(st, &i, NULL, NULL, NULL, NULL), HF_EUNDEFINED);
  hf_stepper_destroy(&st);
  hf_mobility_destroy(&mob);
  hf_system_destroy(&sys);
}

/* Bonded neighbours are not watched (gap l0 - 2a = 5e-3 < floor 1e-2);
 * non-adjacent beads of one fiber are (beads 1 and 3 of a folded fiber). */
static void test_pairs(void **state) {
  (void)state;
  hf_system *sys;
  hf_mobility *mob;
  hf_stepper *st;
  const double c[3] = {0, 0, 0}, w[3] = {0, 0, -0.25};
  assert_int_equal(hf_system_create(&sys), HF_OK);
  assert_int_equal(hf_system_add_straight_fiber(sys, c, 1.0, 0.0, 4, 1.005), HF_OK);
  assert_int_equal(hf_system_add_fene(sys, 14.544, 1.005, 0.005), HF_OK);
  assert_int_equal(hf_system_add_constant_force(sys, w), HF_OK);
  assert_int_equal(hf_mobility_create(&mob, "rp", 0.5, 1 / T_PI), HF_OK);
  assert_int_equal(hf_stepper_create(&st, "rk4", sys, mob), HF_OK);
  assert_int_equal(hf_stepper_set_gap_floor(st, 1e-2), HF_OK);
  double t = 0.0;
  assert_int_equal(hf_stepper_integrate(st, &t, 1.0, 0.5, NULL, NULL), HF_OK);
  assert_int_equal(hf_stepper_stop_reason(st), HF_STOP_TEND);
  hf_stepper_destroy(&st);
  hf_system_destroy(&sys);
  /* folded: bead 3 at 1.01 from bead 2 and 1.006 from bead 1 */
  const double x[9] = {0, 0, 0, 1.01, 0, 0, 0.505, 0.87, 0};
  assert_int_equal(hf_system_create(&sys), HF_OK);
  assert_int_equal(hf_system_add_fiber(sys, 3, x), HF_OK);
  assert_int_equal(hf_system_add_fene(sys, 14.544, 1.01, 0.01), HF_OK);
  assert_int_equal(hf_stepper_create(&st, "rk4", sys, mob), HF_OK);
  assert_int_equal(hf_stepper_set_gap_floor(st, 1e-2), HF_OK);
  t = 0.0;
  assert_int_equal(hf_stepper_integrate(st, &t, 1.0, 0.5, NULL, NULL), HF_OK);
  assert_int_equal(hf_stepper_stop_reason(st), HF_STOP_GAP_FLOOR);
  size_t i, j;
  double gap;
  assert_int_equal(hf_stepper_gap_stop(st, &i, &j, &gap, NULL, NULL), HF_OK);
  assert_int_equal(i, 0);
  assert_int_equal(j, 2);
  assert_close(gap, sqrt(0.505 * 0.505 + 0.87 * 0.87) - 1.0, 1e-15);
  assert_true(t == 0.0);
  hf_stepper_destroy(&st);
  hf_mobility_destroy(&mob);
  hf_system_destroy(&sys);
}

/* The scene key reaches the stepper, and scene runs record the stop. */
static void test_scene(void **state) {
  (void)state;
  hf_scene *sc;
  char buf[64];
  assert_int_equal(hf_scene_create(&sc), HF_OK);
  assert_int_equal(hf_scene_get(sc, "gap_floor", buf, sizeof buf), HF_OK);
  assert_string_equal(buf, "1e-10");
  assert_int_equal(hf_scene_parse_string(sc,
                                         "mobility = rp\nt_end = 50\ndt_out = 1\ngap_floor = 1e-3\n"
                                         "beads 4\n0 0 0\n1.01 0 0\n2.02 0 0\n3.03 0 0\n"
                                         "beads 1\n1.01 0 1.05\n",
                                         "gap"),
                   HF_OK);
  hf_system *sys;
  hf_mobility *mob;
  hf_stepper *st;
  assert_int_equal(hf_scene_build_system(sc, &sys), HF_OK);
  assert_int_equal(hf_scene_build_mobility(sc, &mob), HF_OK);
  assert_int_equal(hf_scene_build_stepper(sc, sys, mob, &st), HF_OK);
  assert_true(hf_stepper_gap_floor(st) == 1e-3);
  hf_stepper_destroy(&st);
  hf_mobility_destroy(&mob);
  hf_system_destroy(&sys);
  double tf;
  int stop;
  assert_int_equal(hf_scene_run(sc, "gap_floor_scene", NULL, NULL, &tf, &stop), HF_OK);
  assert_int_equal(stop, HF_STOP_GAP_FLOOR);
  assert_true(tf > 0.0 && tf < 50.0);
  FILE *f = fopen("gap_floor_scene/run.txt", "r");
  assert_non_null(f);
  char line[1024];
  int reason = 0, pair = 0, message = 0;
  while (fgets(line, sizeof line, f)) {
    reason |= strcmp(line, "stop_reason = gap_floor\n") == 0;
    pair |= strcmp(line, "gap_pair = 1 4\n") == 0;
    message |= strncmp(line, "message = surface gap", 21) == 0;
  }
  fclose(f);
  assert_true(reason && pair && message);
  hf_scene_destroy(&sc);
}

/* A gap that dips below the floor inside a step and recovers before its end
 * (issue 10 section 1): the grazing pass of an 8-bead fiber past a 2-bead one
 * 1.05 d to its side; at rtol 1e-4 the steps (~4 tau) outlast the closest
 * approach (~3 tau). Each floor just above the smallest gap must stop the run
 * (dt_out 10: no output in the dip) within 0.05 tau of the first row below it
 * of a dt_out 0.002 run of the same scene, with the gap at the stop at the
 * floor. Before the search on the interpolant, these ran to t_end. */
#define GRAZE_SCENE                                                                                     \
  "radius = 0.5\nviscosity = 0.3183098861837907\nbead_weight = 0.25\nk = 14.544\nA = 0.91809\n"         \
  "l0 = 1.01\nstretching = fene\nmobility = multipole\norder = 3\nlubrication = on\n"                  \
  "stepper = ros34pw2\nrtol = 1e-4\natol = 1e-6\nfiber 8 0 0 0 0 0\nfiber 2 1.05 0 -12 0 0\n"

/* Smallest surface gap between beads that are not bonded neighbours. */
static double min_gap(const hf_system *sys) {
  const size_t nf = hf_system_num_fibers(sys), n = hf_system_num_beads(sys);
  double best = INFINITY;
  for (size_t f = 0; f < nf; f++) {
    size_t first, cnt;
    assert_int_equal(hf_system_fiber_range(sys, f, &first, &cnt), HF_OK);
    for (size_t i = first; i < first + cnt; i++)
      for (size_t j = i + 1; j < n; j++)
        if (!(j == i + 1 && j < first + cnt)) best = fmin(best, gap_of(sys, i, j));
  }
  return best;
}

typedef struct gap_rows {
  double floor, t_first, g_min;
} gap_rows;

static int watch_gap(const hf_system *sys, double t, size_t k, void *ud) {
  (void)k;
  gap_rows *r = ud;
  const double g = min_gap(sys);
  if (g < r->g_min) r->g_min = g;
  if (g < r->floor && !(r->t_first >= 0.0)) r->t_first = t;
  return 0;
}

/* Integrate the grazing scene to t = 118 with the gap floor gfloor (0: off). */
static int graze(double gfloor, double dt_out, gap_rows *rows, double *t, size_t *bi, size_t *bj, double *gap) {
  hf_scene *sc;
  hf_system *sys;
  hf_mobility *mob;
  hf_stepper *st;
  assert_int_equal(hf_scene_create(&sc), HF_OK);
  assert_int_equal(hf_scene_parse_string(sc, GRAZE_SCENE, "graze"), HF_OK);
  assert_int_equal(hf_scene_build_system(sc, &sys), HF_OK);
  assert_int_equal(hf_scene_build_mobility(sc, &mob), HF_OK);
  assert_int_equal(hf_scene_build_stepper(sc, sys, mob, &st), HF_OK);
  assert_int_equal(hf_stepper_set_gap_floor(st, gfloor), HF_OK);
  *t = 0.0;
  assert_int_equal(hf_stepper_integrate(st, t, 118.0, dt_out, rows ? watch_gap : NULL, rows), HF_OK);
  const int reason = hf_stepper_stop_reason(st);
  if (reason == HF_STOP_GAP_FLOOR) {
    assert_int_equal(hf_stepper_gap_stop(st, bi, bj, gap, NULL, NULL), HF_OK);
    assert_true(fabs(gap_of(sys, *bi, *bj) - *gap) < 1e-12); /* the state is the stop's */
  }
  hf_stepper_destroy(&st);
  hf_mobility_destroy(&mob);
  hf_system_destroy(&sys);
  hf_scene_destroy(&sc);
  return reason;
}

static void test_grazing(void **state) {
  (void)state;
  gap_rows fine = {-1.0, -1.0, INFINITY};
  double t, gap;
  size_t bi, bj;
  assert_int_equal(graze(0.0, 0.002, &fine, &t, &bi, &bj, &gap), HF_STOP_TEND);
  print_message("grazing pass: smallest gap %.10f d\n", fine.g_min);
  assert_true(fine.g_min > 0.4 && fine.g_min < 0.5);
  const double offsets[] = {1e-3, 1e-6};
  for (int o = 0; o < 2; o++) {
    gap_rows rows = {fine.g_min + offsets[o], -1.0, INFINITY};
    assert_int_equal(graze(0.0, 0.002, &rows, &t, &bi, &bj, &gap), HF_STOP_TEND);
    assert_true(rows.t_first > 0.0);
    assert_int_equal(graze(rows.floor, 10.0, NULL, &t, &bi, &bj, &gap), HF_STOP_GAP_FLOOR);
    print_message("  floor %.17g: stop at t = %.6f (first row below at %.3f), gap %.17g, beads %zu %zu\n",
                  rows.floor, t, rows.t_first, gap, bi, bj);
    assert_true(fabs(t - rows.t_first) <= 0.05);
    /* at the floor to rounding: the dip is located on the squared distance in
     * Bernstein form, the gap then measured from the interpolated state (a
     * few ulps apart) */
    assert_true(gap <= rows.floor + 1e-14 && gap > rows.floor - 1e-9);
  }
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_default),
      cmocka_unit_test(test_stop),
      cmocka_unit_test(test_pairs),
      cmocka_unit_test(test_scene),
      cmocka_unit_test(test_grazing),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
