/* The lubrication cut-off keeps its tolerance at every distance: the 12x12 grand
 * mobility of two spheres against the exact two-sphere (Jeffrey–Onishi) functions
 * from contact to s = 80, through the API and the CLI; the default tolerance is met
 * at every order; a tolerance that cannot be met is refused by name; the table's
 * non-convergence is an error. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hydrofiber.h"
#include "internal/jeffrey_onishi.h"
#include "internal/mobility_impl.h"
#include "test_util.h"

static hf_mobility *make(int L) {
  hf_mobility *m;
  assert_int_equal(hf_mobility_create(&m, "multipole", 1.0, 1.0), HF_OK);
  assert_int_equal(hf_mobility_set_order(m, L), HF_OK);
  assert_int_equal(hf_mobility_set_lubrication(m, 1), HF_OK);
  return m;
}

static double eps3(int i, int j, int k) { return (double)((i - j) * (j - k) * (k - i)) / 2.0; }

/* Exact grand mobility (a = 1, mu = 1) of spheres 0 at the origin and 1 at s e_z,
 * (U_0, Omega_0, U_1, Omega_1) against (F_0, T_0, F_1, T_1), from the ten
 * Kim–Karrila scalars. Relabelling the spheres reverses e: the 22 and 21 B-scalars
 * are minus the 11 and 12 ones; the U-per-T blocks are the transposes. */
static void exact_grand(double s, double G[144]) {
  double k[10];
  assert_int_equal(hf__jo_mobility(s, k), HF_OK);
  const double xa[2] = {k[0], k[1]}, ya[2] = {k[2], k[3]}, xc[2] = {k[6], k[7]}, yc[2] = {k[8], k[9]};
  const double yb[2][2] = {{k[4], k[5]}, {-k[5], -k[4]}};
  for (int r = 0; r < 12; r++)
    for (int c = 0; c < 12; c++) {
      const int bi = r / 6, bj = c / 6, ra = r % 6, ca = c % 6, same = bi == bj ? 0 : 1;
      double v;
      if (ra < 3 && ca < 3) v = ra != ca ? 0.0 : (ra == 2 ? xa[same] : ya[same]) / (6 * T_PI);
      else if (ra >= 3 && ca >= 3) v = ra != ca ? 0.0 : (ra == 5 ? xc[same] : yc[same]) / (8 * T_PI);
      else if (ra >= 3) v = yb[bi][bj] * eps3(ra - 3, ca, 2) / (4 * T_PI);
      else v = yb[bj][bi] * eps3(ca - 3, ra, 2) / (4 * T_PI);
      G[12 * r + c] = v;
    }
}

/* Largest entry error of G against the exact grand mobility, over its largest entry. */
static double grand_error(double s, const double G[144]) {
  double ex[144], err = 0.0, big = 0.0;
  exact_grand(s, ex);
  for (int i = 0; i < 144; i++) {
    err = fmax(err, fabs(G[i] - ex[i]));
    big = fmax(big, fabs(ex[i]));
  }
  return err / big;
}

static void test_sweep_to_80_every_order(void **state) {
  (void)state;
  for (int L = 1; L <= 4; L++) {
    hf_mobility *m = make(L);
    double worst = 0.0, at = 0.0;
    for (double s = 2.0002; s <= 80.0; s *= 1.01) {
      const double x[6] = {0, 0, 0, 0, 0, s};
      double G[144];
      assert_int_equal(hf_mobility_grand_matrix(m, 2, x, G), HF_OK);
      const double e = grand_error(s, G);
      if (e > worst) worst = e, at = s;
    }
    print_message("L = %d: cut-off %.6g radii, achieved tolerance %.3g, largest error %.3g (s = %.4g)\n", L,
                  hf_mobility_lubrication_cutoff(m), hf_mobility_lubrication_achieved_tolerance(m), worst, at);
    if (!(worst <= 2e-6)) fail_msg("L = %d: error %.3g of the largest entry at s = %.6g", L, worst, at);
    hf_mobility_destroy(&m);
  }
}

/* The exact reference is itself checked where the correction is applied: near the
 * 1e-15 level, so the signs and blocks of exact_grand are right. */
static void test_reference_inside_cutoff(void **state) {
  (void)state;
  hf_mobility *m = make(3);
  const double ss[] = {2.01, 2.5, 4.0, 7.0};
  for (size_t k = 0; k < sizeof ss / sizeof ss[0]; k++) {
    const double x[6] = {0, 0, 0, 0, 0, ss[k]};
    double G[144];
    assert_int_equal(hf_mobility_grand_matrix(m, 2, x, G), HF_OK);
    assert_true(grand_error(ss[k], G) < 1e-10);
  }
  hf_mobility_destroy(&m);
}

static void test_default_met_at_every_order(void **state) {
  (void)state;
  double prev = INFINITY;
  for (int L = 1; L <= HF_MULTIPOLE_MAX_ORDER; L++) {
    hf_mobility *m = make(L);
    const double cut = hf_mobility_lubrication_cutoff(m), got = hf_mobility_lubrication_achieved_tolerance(m);
    assert_true(got > 0.0 && got <= 1e-6);
    assert_true(cut > 2.5 && cut <= prev); /* higher orders need less correction */
    prev = cut;
    if (L == 1) assert_true(cut > 40.0);          /* beyond the old 20.5: the correction decays ~s^-4 */
    if (L == 3) assert_close(cut, 8.05, 1e-12);   /* unchanged: S1's default */
    hf_mobility_destroy(&m);
  }
}

static void test_smaller_tolerances(void **state) {
  (void)state;
  /* the cases of the review: each met, with the cut-off moving out as the tolerance falls */
  const int Ls[3] = {1, 2, 3};
  const double tols[3] = {1e-6, 1e-8, 1e-10};
  for (int k = 0; k < 3; k++) {
    hf_mobility *m = make(Ls[k]);
    assert_int_equal(hf_mobility_set_lubrication_tolerance(m, tols[k]), HF_OK);
    assert_true(hf_mobility_lubrication_cutoff(m) > 20.5);
    assert_true(hf_mobility_lubrication_achieved_tolerance(m) <= tols[k]);
    /* just past the cut-off the pair is uncorrected: the friction error there is
     * what the tolerance allows, seen in the mobility at the same order */
    const double s = hf_mobility_lubrication_cutoff(m) + 0.01, x[6] = {0, 0, 0, 0, 0, s};
    double G[144];
    assert_int_equal(hf_mobility_grand_matrix(m, 2, x, G), HF_OK);
    assert_true(grand_error(s, G) <= 2 * tols[k]);
    hf_mobility_destroy(&m);
  }
}

static void test_unmeetable_tolerance_refused(void **state) {
  (void)state;
  hf_mobility *m = make(1);
  const char *msg;
  assert_int_equal(hf_mobility_set_lubrication_tolerance(m, 1e-14), HF_EINVAL);
  hf_mobility_last_error(m, &msg);
  assert_non_null(strstr(msg, "tolerance 1e-14 cannot be met"));
  /* the old settings stay */
  assert_true(hf_mobility_lubrication_achieved_tolerance(m) > 1e-7 && hf_mobility_lubrication_cutoff(m) > 40.0);
  /* met at a higher order; refused again when the order falls back */
  assert_int_equal(hf_mobility_set_order(m, 2), HF_OK);
  assert_int_equal(hf_mobility_set_lubrication_tolerance(m, 1e-13), HF_OK);
  assert_true(hf_mobility_lubrication_achieved_tolerance(m) <= 1e-13);
  assert_int_equal(hf_mobility_set_order(m, 1), HF_OK); /* 1e-13 is met at L = 1 near s = 2500 */
  assert_int_equal(hf_mobility_set_order(m, 3), HF_OK);
  /* at L = 3 the table itself limits: 1e-14 is below its accuracy */
  assert_int_equal(hf_mobility_set_lubrication_tolerance(m, 1e-14), HF_EINVAL);
  hf_mobility_last_error(m, &msg);
  assert_non_null(strstr(msg, "1e-14"));
  hf_mobility_destroy(&m);
}

static void test_table_non_convergence_reported(void **state) {
  (void)state;
  hf_mobility *m = make(3);
  const char *msg;
  /* 32 nodes reach 1e-12 neither in s nor in 1/s on L = 4's [2, 6.25]; 256 do */
  assert_int_equal(hf__multipole_configure_nodes(m, 4, 1, 1e-6, 32), HF_ENUMERIC);
  hf_mobility_last_error(m, &msg);
  assert_non_null(strstr(msg, "did not converge"));
  assert_int_equal(hf_mobility_order(m), 3); /* refused: the old evaluator stays */
  assert_int_equal(hf__multipole_configure_nodes(m, 4, 1, 1e-6, 256), HF_OK);
  /* in 1/s, L = 1's long range [2, 44.7] needs only 32 */
  assert_int_equal(hf__multipole_configure_nodes(m, 1, 1, 1e-6, 32), HF_OK);
  assert_int_equal(hf__multipole_configure_nodes(m, 1, 1, 1e-6, 0), HF_EINVAL);
  hf_mobility_destroy(&m);
}

/* The CLI prints the same pair mobility (radius 1, viscosity 1) at s = 25, where
 * 0.1.1 left L = 1 uncorrected with an error of 1e-5 of the largest entry. */
static void test_cli_pair_mobility(void **state) {
  (void)state;
  FILE *p = popen("printf '0 0 0\\n0 0 25\\n' | " HF_CLI
                  " mobility --model multipole --order 1 --lubrication on --grand --radius 1 --viscosity 1",
                  "r");
  assert_non_null(p);
  double G[144];
  int n = 0;
  while (n < 144 && fscanf(p, "%lf", &G[n]) == 1) n++;
  assert_int_equal(pclose(p), 0);
  assert_int_equal(n, 144);
  const double e = grand_error(25.0, G);
  if (!(e <= 2e-6)) fail_msg("CLI, L = 1, s = 25: error %.3g of the largest entry", e);
}

/* run.txt reports the extended cut-off and the achieved tolerance beside it. */
static void test_run_txt_keys(void **state) {
  (void)state;
  char dir[] = "/tmp/hf_cutoff_XXXXXX", cmd[1024], path[256], line[256];
  assert_non_null(mkdtemp(dir));
  snprintf(cmd, sizeof cmd, "%s run %s/examples/scenes/S1.scene --t-end 0.1 --set order=1 --out %s/out >/dev/null 2>&1",
           HF_CLI, HF_SOURCE_DIR, dir);
  assert_int_equal(system(cmd), 0);
  snprintf(path, sizeof path, "%s/out/run.txt", dir);
  FILE *f = fopen(path, "r");
  assert_non_null(f);
  double cut = 0.0, got = -1.0;
  while (fgets(line, sizeof line, f)) {
    sscanf(line, "lubrication_cutoff_radii = %lf", &cut);
    sscanf(line, "lubrication_achieved_tolerance = %lf", &got);
  }
  fclose(f);
  assert_close(cut, 44.6608, 1e-4);
  assert_true(got > 0.0 && got <= 1e-6);
  snprintf(cmd, sizeof cmd, "rm -r %s", dir);
  assert_int_equal(system(cmd), 0);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_sweep_to_80_every_order),     cmocka_unit_test(test_reference_inside_cutoff),
      cmocka_unit_test(test_default_met_at_every_order),  cmocka_unit_test(test_smaller_tolerances),
      cmocka_unit_test(test_unmeetable_tolerance_refused), cmocka_unit_test(test_table_non_convergence_reported),
      cmocka_unit_test(test_cli_pair_mobility),           cmocka_unit_test(test_run_txt_keys),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
