/* The stepper's cell-list pair searches (lib/stepper/pair_search.c) against
 * the all-pairs loops they replace, on random clouds of fibers: the same pair,
 * the same gap and step fraction, bit for bit. */
#include <stdlib.h>
#include <string.h>

#include "hydrofiber.h"
#include "internal/stepper_impl.h"
#include "internal/system_impl.h"
#include "test_util.h"

static double urand(unsigned long long *s) {
  *s = *s * 6364136223846793005ULL + 1442695040888963407ULL;
  return (double)(*s >> 11) / 9007199254740992.0;
}

/* A stepper `name` (rp) on a random cloud: nf fibers of 1..maxb beads (bond
 * 1.01, random directions) with centres in a box of side box. */
static hf_stepper *random_cloud(unsigned long long *seed, size_t nf, double box, size_t maxb, const char *name) {
  hf_system *sys;
  hf_mobility *mob;
  hf_stepper *st;
  hf_system_create(&sys);
  for (size_t f = 0; f < nf; f++) {
    const double ctr[3] = {box * urand(seed), box * urand(seed), box * urand(seed)};
    const double th = acos(2.0 * urand(seed) - 1.0), ph = 2.0 * T_PI * urand(seed);
    const size_t nb = maxb == 4 ? 4 : 1 + (size_t)(urand(seed) * (double)maxb);
    assert_int_equal(hf_system_add_straight_fiber(sys, ctr, th, ph, nb, 1.01), HF_OK);
  }
  hf_mobility_create(&mob, "rp", 0.5, 1 / T_PI);
  assert_int_equal(hf_stepper_create(&st, name, sys, mob), HF_OK);
  return st;
}

static void free_cloud(hf_stepper *st) {
  hf_system *sys = st->sys;
  hf_mobility *mob = st->mob;
  hf_stepper_destroy(&st);
  hf_mobility_destroy(&mob);
  hf_system_destroy(&sys);
}

/* The all-pairs loops of lib/stepper/driver.c before cell lists. */
static int ref_below(const hf_system *sys, const double *x, double gfloor, size_t *bi, size_t *bj, double *gap) {
  const double dia = 2.0 * sys->radius, lim = (dia + gfloor) * (dia + gfloor);
  double best = INFINITY;
  for (size_t f = 0; f < sys->nfibers; f++)
    for (size_t i = sys->fiber_off[f]; i < sys->fiber_off[f + 1]; i++)
      for (size_t j = i + 1; j < sys->nbeads; j++) {
        if (j == i + 1 && j < sys->fiber_off[f + 1]) continue;
        const double dx = x[3 * i] - x[3 * j], dy = x[3 * i + 1] - x[3 * j + 1], dz = x[3 * i + 2] - x[3 * j + 2];
        const double d2 = dx * dx + dy * dy + dz * dz;
        if (!(d2 < lim)) continue;
        const double g = sqrt(d2) - dia;
        if (g < best) {
          best = g;
          *bi = i;
          *bj = j;
        }
      }
  *gap = best;
  return best < gfloor;
}

static int ref_inside(const hf_stepper *st, double gfloor, double *theta, size_t *bi, size_t *bj) {
  const hf_system *sys = st->sys;
  const double L = 2.0 * sys->radius + gfloor;
  int found = 0;
  for (size_t f = 0; f < sys->nfibers; f++)
    for (size_t i = sys->fiber_off[f]; i < sys->fiber_off[f + 1]; i++)
      for (size_t j = i + 1; j < sys->nbeads; j++) {
        if (j == i + 1 && j < sys->fiber_off[f + 1]) continue;
        if (!hf__interp_may_come_within(st, i, j, L)) continue;
        double th;
        if (hf__interp_first_below(st, i, j, L, &th) && (!found || th < *theta)) {
          *theta = th;
          *bi = i;
          *bj = j;
          found = 1;
        }
      }
  return found;
}

/* Random fibers of 1..5 beads (bond 1.01, random directions) with centres in
 * a box of side `box`, and random quartic motions of size `move` over the step. */
static void test_random_clouds(void **state) {
  (void)state;
  unsigned long long seed = 2026;
  size_t nfound_at = 0, nfound_in = 0, ncases = 0;
  for (int c = 0; c < 60; c++) {
    const size_t nf = 5 + (size_t)(urand(&seed) * 40);
    const double box = 4.0 + 30.0 * urand(&seed);
    hf_stepper *st = random_cloud(&seed, nf, box, 5, "dopri5");
    const hf_system *sys = st->sys;
    const size_t n3 = st->n3;
    const double *x = hf_system_positions(sys);
    const double move = c % 3 == 0 ? 0.0 : 0.5 * urand(&seed);
    hf__interp *ip = &st->interp;
    for (size_t i = 0; i < n3; i++) {
      ip->y0[i] = x[i];
      double s = x[i];
      for (int k = 0; k < 4; k++) {
        ip->p[k][i] = move * (2.0 * urand(&seed) - 1.0) / (k + 1);
        s += ip->p[k][i];
      }
      ip->y1[i] = s;
    }
    const double floors[3] = {1e-10, 0.05, 0.4};
    for (int q = 0; q < 3; q++) {
      const double gf = floors[q];
      size_t ri = 0, rj = 0, ci = 0, cj = 0;
      double rg = 0, cg = 0;
      const int rb = ref_below(sys, ip->y1, gf, &ri, &rj, &rg);
      assert_int_equal(hf__gap_floor_search(sys, ip->y1, gf, &st->pairs, &ci, &cj, &cg), HF_OK);
      assert_int_equal(rb, cg < gf);
      assert_memory_equal(&rg, &cg, sizeof rg);
      if (isfinite(rg)) {
        assert_int_equal(ri, ci);
        assert_int_equal(rj, cj);
      }
      nfound_at += (size_t)rb;
      double rth = -1.0, cth = -1.0;
      int cfound = -1;
      ri = rj = ci = cj = 0;
      const int rf = ref_inside(st, gf, &rth, &ri, &rj);
      assert_int_equal(hf__gap_inside_search(st, gf, &st->pairs, &cth, &ci, &cj, &cfound), HF_OK);
      assert_int_equal(rf, cfound);
      if (rf) {
        assert_memory_equal(&rth, &cth, sizeof rth);
        assert_int_equal(ri, ci);
        assert_int_equal(rj, cj);
      }
      nfound_in += (size_t)rf;
      ncases++;
    }
    free_cloud(st);
  }
  print_message("%zu cases: %zu below the floor at the end, %zu inside the step; all as the all-pairs loops\n", ncases,
                nfound_at, nfound_in);
  /* the clouds exercise both outcomes */
  assert_true(nfound_at > 10 && nfound_at < ncases);
  assert_true(nfound_in > 10 && nfound_in < ncases);
}

/* The mobility-reuse test's configuration change (hf__config_change, cell
 * lists from 64 beads) against its all-pairs loop, for clouds of 64..400
 * beads and displacements from 0 to a bead diameter, some of them rigid
 * translations (no pair changes). */
static void test_config_change_clouds(void **state) {
  (void)state;
  unsigned long long seed = 77;
  size_t ncases = 0, ncells = 0;
  for (int c = 0; c < 40; c++) {
    const size_t nf = 16 + (size_t)(urand(&seed) * 85);
    const double box = 5.0 + 25.0 * urand(&seed);
    hf_stepper *st = random_cloud(&seed, nf, box, 4, "ros34pw2");
    const hf_system *sys = st->sys;
    const size_t n3 = st->n3;
    const double *x = hf_system_positions(sys);
    double *y = malloc(n3 * sizeof *y);
    const double scales[6] = {0.0, 1e-9, 1e-5, 1e-2, 0.3, 1.0};
    for (int q = 0; q < 8; q++) {
      const double sc = q < 6 ? scales[q] : 0.0;
      for (size_t i = 0; i < n3; i++) y[i] = x[i] + (q < 6 ? sc * (2.0 * urand(&seed) - 1.0) : 0.25 * (double)(i % 3 + 1));
      if (q == 7) /* one fiber moved rigidly: only pairs with other fibers change, often all far */
        for (size_t i = 0; i < n3; i++) y[i] = x[i] + (i < 12 ? 1e-3 * (double)(i % 3 + 1) : 0.0);
      const double ref = hf__config_change_all(st, y, x), got = hf__config_change(st, y, x);
      if (memcmp(&ref, &got, sizeof ref) != 0)
        fail_msg("case %d, %zu beads, scale %g: cells %.17g, all pairs %.17g", c, n3 / 3, sc, got, ref);
      ncases++;
      ncells += n3 / 3 >= 64;
    }
    free(y);
    free_cloud(st);
  }
  print_message("configuration change: %zu cases (%zu by cell lists), all equal to the all-pairs loop\n", ncases,
                ncells);
  assert_true(ncells > ncases / 2);
}

/* The stop-distance searches over end beads (from 32 fibers by cell lists)
 * against the all-pairs loops of lib/stepper/driver.c. */
static void test_end_beads_clouds(void **state) {
  (void)state;
  unsigned long long seed = 99;
  size_t ncases = 0, ndips = 0;
  for (int c = 0; c < 30; c++) {
    const size_t nf = 32 + (size_t)(urand(&seed) * 60);
    const double box = 10.0 + 40.0 * urand(&seed);
    hf_stepper *st = random_cloud(&seed, nf, box, 5, "dopri5");
    const hf_system *sys = st->sys;
    const double *x = hf_system_positions(sys);
    hf__interp *ip = &st->interp;
    const double move = (c % 2 ? 0.1 : 1.5) * urand(&seed);
    for (size_t i = 0; i < st->n3; i++) {
      ip->y0[i] = x[i];
      double v = x[i];
      for (int k = 0; k < 4; k++) {
        ip->p[k][i] = move * (2.0 * urand(&seed) - 1.0) / (k + 1);
        v += ip->p[k][i];
      }
      ip->y1[i] = v;
    }
    /* all pairs of end beads of different fibers */
    double ref = INFINITY, ref_th = 2.0;
    const double Ds[3] = {1.005, 2.0, 4.0};
    int ref_found[3] = {0, 0, 0};
    double ref_ths[3] = {2.0, 2.0, 2.0};
    for (size_t f = 0; f < sys->nfibers; f++)
      for (size_t g = f + 1; g < sys->nfibers; g++) {
        const size_t ef[2] = {sys->fiber_off[f], sys->fiber_off[f + 1] - 1}, eg[2] = {sys->fiber_off[g], sys->fiber_off[g + 1] - 1};
        for (int a = 0; a < 2; a++)
          for (int b = 0; b < 2; b++) {
            const double *p = ip->y1 + 3 * ef[a], *q = ip->y1 + 3 * eg[b];
            const double d = sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) + (p[2] - q[2]) * (p[2] - q[2]));
            if (d < ref) ref = d;
            for (int q3 = 0; q3 < 3; q3++) {
              double th;
              if (hf__interp_first_below(st, ef[a], eg[b], Ds[q3], &th) && (!ref_found[q3] || th < ref_ths[q3])) {
                ref_ths[q3] = th;
                ref_found[q3] = 1;
              }
            }
          }
      }
    (void)ref_th;
    double got;
    assert_int_equal(hf__end_distance_search(sys, ip->y1, &st->pairs, &got), HF_OK);
    assert_memory_equal(&ref, &got, sizeof ref);
    for (int q3 = 0; q3 < 3; q3++) {
      double th = -1.0;
      int found = -1;
      assert_int_equal(hf__end_dip_search(st, Ds[q3], &st->pairs, &th, &found), HF_OK);
      assert_int_equal(found, ref_found[q3]);
      if (found) assert_memory_equal(&th, &ref_ths[q3], sizeof th);
      ndips += (size_t)found;
      ncases++;
    }
    free_cloud(st);
  }
  print_message("end beads: %zu dip searches (%zu found) and 30 closest distances, all as the all-pairs loops\n", ncases,
                ndips);
  assert_true(ndips > 10 && ndips < ncases);
}

int main(void) {
  const struct CMUnitTest tests[] = {cmocka_unit_test(test_random_clouds), cmocka_unit_test(test_config_change_clouds),
                                      cmocka_unit_test(test_end_beads_clouds)};
  return cmocka_run_group_tests(tests, NULL, NULL);
}
