/* Tests of the equal-sphere two-body functions (lib/multipole/jeffrey_onishi*.c).
 * Every reference here is independent of the library's evaluation path:
 *  - published coefficients and far-field terms (docs/reference-values.md C9),
 *  - the exact bispherical solutions, re-implemented below from the formulas of
 *    Stimson & Jeffery (1926), Maude (1961)/Brenner (1961) and Jeffery (1915),
 *  - tabulated values of docs/reference-values.md (C1 exact rows with the near-contact corrections,
 *    C2 Wilson, C3, C4), and the near-contact asymptotics of Jeffrey & Onishi (1984),
 *  - a generic Gauss-Jordan inversion of the 12x12 friction. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>
#include <cmocka.h>
#include "internal/jeffrey_onishi.h"

#define NF HF__JO_NFUNC
static const char *const fname[NF] = {"X11A", "X12A", "Y11A", "Y12A", "Y11B",
                                      "Y12B", "X11C", "X12C", "Y11C", "Y12C"};

static int close_to(double got, double want, double atol, double rtol, const char *what, double s)
{
  double err = fabs(got - want);
  if (!(err <= atol + rtol * fabs(want))) {
    print_error("%s at s = %.9g: got %.12g, want %.12g (err %.3g)\n", what, s, got, want, err);
    return 0;
  }
  return 1;
}

/* ---------- independent exact bispherical solutions (double precision) ---------- */
/* s = 2 cosh(alpha). Returns X11A, X12A, X11C, X12C. */
static void bispherical(double s, double out[4])
{
  double xi = s - 2.0;
  double sa = 0.5 * sqrt(xi * (4.0 + xi)), al = asinh(sa);
  double lsj = 0.0, lb = 0.0; /* Stimson-Jeffery (equal velocities), Brenner (approach) */
  for (int n = 1; n < 2000000; n++) {
    double N = 2.0 * n + 1.0, x = N * al, w = (double)n * (n + 1.0) / ((2.0 * n - 1.0) * (2.0 * n + 3.0));
    double sh = sinh(x / 2.0), ch = cosh(x / 2.0);
    double tsj = w * (1.0 - (4.0 * sh * sh - N * N * sa * sa) / (2.0 * sinh(x) + N * sinh(2.0 * al)));
    double tb = w * ((4.0 * ch * ch + N * N * sa * sa) / (2.0 * sinh(x) - N * sinh(2.0 * al)) - 1.0);
    lsj += tsj;
    lb += tb;
    if (x > 50.0 && fabs(tb) < 1e-18 * lb && fabs(tsj) < 1e-18 * lsj) break;
  }
  lsj *= 4.0 / 3.0 * sa;
  lb *= 4.0 / 3.0 * sa;
  double cm = 0.0, cp = 0.0; /* counter- and co-rotation about the line of centres */
  for (int n = 1; n < 2000000; n++) {
    double r = sa / sinh(n * al), t = r * r * r;
    cm += t;
    cp += (n % 2) ? t : -t;
    if (t < 1e-19) break;
  }
  out[0] = 0.5 * (lsj + lb);
  out[1] = 0.5 * (lsj - lb);
  out[2] = 0.5 * (cp + cm);
  out[3] = 0.5 * (cp - cm);
}

/* ---------- C9: series coefficients ---------- */
/* f_k reconstructed from the generated table: f_m = sigma 4^m (rho_m + S_m). */
static double table_fk(int f, int m)
{
  static const int sgn[NF] = {1, -1, 1, -1, 1, -1, 1, -1, 1, 1};
  int p = hf__jo_parity(f);
  if ((m - p) % 2 != 0 || m < p) return 0.0;
  double a = hf__jo_rho[f][(m - p) / 2] + hf__jo_singular_coef(f, m);
  return sgn[f] * ldexp(a, 2 * m);
}

static void test_coefficients_c9(void **state)
{
  (void)state;
  static const double XA[] = {1, 3, 9, 19, 93, 387, 1197, 5331, 19821, 76115, 320173, 1178451, 4918189, 18925651};
  static const double YA[] = {1, 1.5, 2.25, 7.375, 29.0625, 70.59375, 230.390625, 700.3359375, 2226.628906,
                              8694.130859, 32889.47754, 130304.1382, 496731.3401, 1871936.084};
  static const double YB[] = {0, 0, -6, -9, -13.5, -68.25, -210.375, -1101.5625, -4031.34375, -15903.51562,
                              -55368.02344, -185461.1602, -657459.4277, -2201539.673};
  static const double XC[] = {1, 0, 0, 8, 0, 0, 64, 0, 768, 512, 6144, 12288, 45056, 196608};
  static const double YC[] = {1, 0, 0, 4, 12, 18, 283, 184.5, 2988.75, 743.125, 31984.6875, 14026.03125,
                              449904.5469, 425811.0703};
  /* which table function carries f_k of each family (even k / odd k) */
  int ok = 1;
  for (int k = 0; k < 14; k++) {
    int e = (k % 2 == 0);
    ok &= close_to(table_fk(e ? HF__JO_X11A : HF__JO_X12A, k), XA[k], 1e-12, 1e-9, "f^XA", k);
    ok &= close_to(table_fk(e ? HF__JO_Y11A : HF__JO_Y12A, k), YA[k], 1e-12, 1e-9, "f^YA", k);
    ok &= close_to(table_fk(e ? HF__JO_Y12B : HF__JO_Y11B, k), YB[k], 1e-12, 1e-9, "f^YB", k);
    ok &= close_to(table_fk(e ? HF__JO_X11C : HF__JO_X12C, k), XC[k], 1e-12, 1e-9, "f^XC", k);
    ok &= close_to(table_fk(e ? HF__JO_Y11C : HF__JO_Y12C, k), YC[k], 1e-12, 1e-9, "f^YC", k);
  }
  /* k = 130 (C9 last row, 9 digits) */
  ok &= close_to(table_fk(HF__JO_X11A, 130), 4.69578664e+77, 0, 2e-9, "f^XA_130", 130);
  ok &= close_to(table_fk(HF__JO_Y11A, 130), 4.74509768e+75, 0, 2e-9, "f^YA_130", 130);
  ok &= close_to(table_fk(HF__JO_Y12B, 130), -7.08030529e+75, 0, 2e-9, "f^YB_130", 130);
  ok &= close_to(table_fk(HF__JO_X11C, 130), 5.37191797e+73, 0, 2e-9, "f^XC_130", 130);
  ok &= close_to(table_fk(HF__JO_Y11C, 130), 5.61528701e+75, 0, 2e-9, "f^YC_130", 130);
  assert_true(ok);
}

/* ---------- far field ---------- */
static void test_far_field(void **state)
{
  (void)state;
  int ok = 1;
  /* leading terms of Jeffrey & Onishi (1984), C9 of docs/reference-values.md, at s = 100 (error ~ next term) */
  double s = 100.0, r[NF];
  assert_int_equal(hf__jo_resistance(s, r), HF_OK);
  ok &= close_to(r[HF__JO_X11A], 1 + 9 / (4 * s * s) + 93 / (16 * pow(s, 4)), 2 * 1197 / (64 * pow(s, 6)), 0, "X11A far", s);
  ok &= close_to(r[HF__JO_X12A], -3 / (2 * s) - 19 / (8 * pow(s, 3)), 2 * 387 / (32 * pow(s, 5)), 0, "X12A far", s);
  ok &= close_to(r[HF__JO_Y11A], 1 + 9 / (16 * s * s), 2 * 29.0625 / (16 * pow(s, 4)), 0, "Y11A far", s);
  ok &= close_to(r[HF__JO_Y11B], -9 / (8 * pow(s, 3)), 2 * 68.25 / (32 * pow(s, 5)), 0, "Y11B far", s);
  ok &= close_to(r[HF__JO_Y12B], 3 / (2 * s * s), 2 * 13.5 / (16 * pow(s, 4)), 0, "Y12B far", s);
  /* the 14 published coefficients per family give all ten functions to ~1e-14 at s = 20 */
  static const double F[5][14] = {
    {1, 3, 9, 19, 93, 387, 1197, 5331, 19821, 76115, 320173, 1178451, 4918189, 18925651},
    {1, 1.5, 2.25, 7.375, 29.0625, 70.59375, 230.390625, 700.3359375, 2226.628906, 8694.130859, 32889.47754,
     130304.1382, 496731.3401, 1871936.084},
    {0, 0, -6, -9, -13.5, -68.25, -210.375, -1101.5625, -4031.34375, -15903.51562, -55368.02344,
     -185461.1602, -657459.4277, -2201539.673},
    {1, 0, 0, 8, 0, 0, 64, 0, 768, 512, 6144, 12288, 45056, 196608},
    {1, 0, 0, 4, 12, 18, 283, 184.5, 2988.75, 743.125, 31984.6875, 14026.03125, 449904.5469, 425811.0703}};
  static const int fam[NF] = {0, 0, 1, 1, 2, 2, 3, 3, 4, 4};
  static const int sgn[NF] = {1, -1, 1, -1, 1, -1, 1, -1, 1, 1};
  for (s = 20.0; s <= 60.0; s += 20.0) {
    assert_int_equal(hf__jo_resistance(s, r), HF_OK);
    for (int f = 0; f < NF; f++) {
      double v = 0.0;
      for (int k = hf__jo_parity(f); k < 14; k += 2) v += F[fam[f]][k] / pow(2 * s, k);
      ok &= close_to(r[f], sgn[f] * v, 2e-14, 0, fname[f], s);
    }
  }
  assert_true(ok);
}

/* ---------- exact bispherical x- and c-functions, all s ---------- */
static void test_bispherical(void **state)
{
  (void)state;
  int ok = 1;
  double worst[3] = {0, 0, 0};
  for (double lx = -6.0; lx <= 1.0; lx += 0.0625) {
    double s = 2.0 + pow(10.0, lx), r[NF], b[4];
    assert_int_equal(hf__jo_resistance(s, r), HF_OK);
    bispherical(s, b);
    double xi = s - 2.0;
    /* targets of the issue (relative): 1e-7 for s >= 2.01, 1e-6 down to 2.001, 1e-5 down to 2.0002;
     * observed errors are ~1e-9 and below, so test 1e-8 relative everywhere, pair modes included */
    double tol = 1e-8;
    const int id[4] = {HF__JO_X11A, HF__JO_X12A, HF__JO_X11C, HF__JO_X12C};
    for (int i = 0; i < 4; i++) ok &= close_to(r[id[i]], b[i], 0, tol, fname[id[i]], s);
    double pa = r[HF__JO_X11A] + r[HF__JO_X12A], pb = b[0] + b[1];
    double pc = r[HF__JO_X11C] + r[HF__JO_X12C], pd = b[2] + b[3];
    ok &= close_to(pa, pb, 0, tol, "X11A+X12A", s);
    ok &= close_to(pc, pd, 0, tol, "X11C+X12C", s);
    int band = xi < 0.01 ? (xi < 0.001 ? 2 : 1) : 0;
    double e = fmax(fabs(pa - pb) / pb, fabs(r[HF__JO_X11C] - b[2]) / b[2]);
    if (e > worst[band]) worst[band] = e;
  }
  print_message("bispherical: max rel. error of the pair modes: xi >= 0.01: %.2g, 0.001..0.01: %.2g, < 0.001: %.2g\n",
                worst[0], worst[1], worst[2]);
  /* contact limits: Stimson-Jeffery 0.6451414 (checks C4 corrections), 3 zeta(3)/4 */
  double r[NF];
  assert_int_equal(hf__jo_resistance(2.0 + 1e-9, r), HF_OK);
  ok &= close_to(r[HF__JO_X11A] + r[HF__JO_X12A], 1.0 / 1.550047, 0, 2e-6, "X11A+X12A contact", 2.0);
  ok &= close_to(r[HF__JO_X11C] + r[HF__JO_X12C], 0.75 * 1.2020569031595942, 1e-7, 0, "X11C+X12C contact", 2.0);
  ok &= close_to(r[HF__JO_X11C], 7.0 / 8.0 * 1.2020569031595942, 1e-7, 0, "X11C contact", 2.0);
  assert_true(ok);
}

/* ---------- near-contact asymptotics (Jeffrey & Onishi 1984) ---------- */
static void test_near_contact_asymptotics(void **state)
{
  (void)state;
  int ok = 1;
  const double xis[] = {1e-6, 1e-5, 1e-4};
  for (int i = 0; i < 3; i++) {
    double xi = xis[i], s = 2.0 + xi, L = log(1.0 / xi), r[NF];
    assert_int_equal(hf__jo_resistance(s, r), HF_OK);
    double a[NF] = {
      1 / (4 * xi) + 9.0 / 40 * L + 0.995419 + 3.0 / 112 * xi * L,
      -1 / (4 * xi) - 9.0 / 40 * L - 0.350153 - 3.0 / 112 * xi * L,
      L / 6 + 0.998317, -L / 6 - 0.273652,
      -L / 4 + 0.238920 - xi * L / 8, L / 4 - 0.001623 + xi * L / 8,
      7 * 1.2020569031595942 / 8 - xi * L / 8, -1.2020569031595942 / 8 + xi * L / 8,
      L / 5 + 0.702834 + 47.0 / 250 * xi * L, L / 20 - 0.027464 + 31.0 / 500 * xi * L};
    /* The printed constants come from the 130-term series and carry errors up to ~1.3e-4
     * (X^A: the pair mode must tend to 0.6451414, not 0.995419 - 0.350153 = 0.645266),
     * plus the O(xi) remainder. */
    for (int f = 0; f < NF; f++) ok &= close_to(r[f], a[f], 2e-4 + 20 * xi, 0, fname[f], s);
  }
  /* the pair mode X11A + X12A with the exact constant: error O(xi ln xi) */
  for (int i = 0; i < 3; i++) {
    double xi = xis[i], r[NF];
    assert_int_equal(hf__jo_resistance(2.0 + xi, r), HF_OK);
    ok &= close_to(r[HF__JO_X11A] + r[HF__JO_X12A], 1 / 1.550047, 2e-6 + 2 * xi * log(1 / xi), 0, "pair", 2 + xi);
  }
  assert_true(ok);
}

/* ---------- tabulated values ---------- */
struct row { double s; double v[NF]; };

/* C1 exact rows (mobility, KK), s = 2.01 replaced by the near-contact correction; 7 decimals */
static const struct row c1[] = {
  {2.01, {0.7836863, 0.7649675, 0.9484187, 0.4549779, 0.0542541, -0.1314170, 0.9737937, 0.1341416, 0.7325775, 0.0203110}},
  {2.1, {0.8356135, 0.7007207, 0.9740645, 0.4176736, 0.0246345, -0.1159325, 0.9851886, 0.1119307, 0.8788242, -0.0230914}},
  {2.5, {0.9233833, 0.5626874, 0.9938963, 0.3324838, 0.0046209, -0.0802232, 0.9971682, 0.0642127, 0.9741872, -0.0278383}},
  {3.0, {0.9612797, 0.4707602, 0.9982367, 0.2685653, 0.0010625, -0.0555843, 0.9994183, 0.0370512, 0.9928935, -0.0178387}},
  {4.0, {0.9867694, 0.3604706, 0.9997163, 0.1953140, 0.0001202, -0.0312514, 0.9999478, 0.0156252, 0.9989144, -0.0077688}},
};

/* C2 Wilson (independent Lamb-solution code), 9 digits */
static const struct row c2w[] = {
  {2.05, {0.810899612, 0.732229252, 0.965055444, 0.434719331, 0.0346591516, -0.123164751, 0.980372852, 0.122611874, 0.830594326, -0.0114144684}},
  {2.1, {0.835613376, 0.700720594, 0.974064522, 0.417673571, 0.0246345087, -0.115932540, 0.985188610, 0.111930670, 0.878824263, -0.0230913871}},
  {2.5, {0.923383272, 0.562687387, 0.993896272, 0.332483820, 0.00462088768, -0.0802231641, 0.997168218, 0.0642126702, 0.974187210, -0.0278382986}},
  {3.0, {0.961279741, 0.470760170, 0.998236742, 0.268565327, 0.00106254081, -0.0555842955, 0.999418264, 0.0370511549, 0.992893534, -0.0178386690}},
  {4.0, {0.986769359, 0.360470571, 0.999716298, 0.195313979, 0.000120213740, -0.0312513965, 0.999947843, 0.0156252497, 0.998914403, -0.00776882817}},
};

/* C3 resistance (JO normalisation) for s >= 2.05 (the 130-term series is accurate there) */
static const struct row c3[] = {
  {2.05, {6.6796598, -6.0316281, 1.5031169, -0.7741825, -0.5431889, 0.7730489, 1.0362288, -0.1295979, 1.3430589, 0.1312619}},
  {2.1, {4.0320988, -3.3811988, 1.3930063, -0.6598753, -0.3945064, 0.6171439, 1.0283075, -0.1168296, 1.2330279, 0.1017399}},
  {2.2, {2.6410488, -1.9844944, 1.2880376, -0.5467510, -0.2618717, 0.4707344, 1.0187645, -0.0983003, 1.1398069, 0.0742610}},
  {2.5, {1.7226671, -1.0497516, 1.1648647, -0.4010789, -0.1241490, 0.2970307, 1.0070156, -0.0648468, 1.0527378, 0.0417154}},
  {3.0, {1.3684796, -0.6701750, 1.0921018, -0.2971759, -0.0567465, 0.1853881, 1.0019592, -0.0371454, 1.0179857, 0.0216647}},
  {4.0, {1.1694701, -0.4272119, 1.0433030, -0.2044769, -0.0203314, 0.0981523, 1.0002964, -0.0156307, 1.0042257, 0.0084580}},
  {6.0, {1.0674377, -0.2627160, 1.0171095, -0.1295731, -0.0055167, 0.0423985, 1.0000233, -0.0046297, 1.0006810, 0.0023925}},
};

static void test_tables_c1_c2_c3(void **state)
{
  (void)state;
  int ok = 1;
  double m[NF], r[NF];
  for (size_t i = 0; i < sizeof c1 / sizeof c1[0]; i++) {
    assert_int_equal(hf__jo_mobility(c1[i].s, m), HF_OK);
    /* the s = 2.1 row (130-term series) is off by 1.5e-7 in x11a: the exact bispherical value
     * is 0.83561335 (see test_bispherical), so allow 2e-7 there */
    double tol = c1[i].s == 2.1 ? 2e-7 : 1.01e-7;
    for (int f = 0; f < NF; f++) ok &= close_to(m[f], c1[i].v[f], tol, 0, "C1 mobility", c1[i].s);
  }
  /* Wilson's table: agreement to 2.4e-9 for s >= 2.5; closer to contact its own truncation
   * shows (6.6e-8 in x12a at s = 2.05, where the bispherical x-functions are exact) */
  for (size_t i = 0; i < sizeof c2w / sizeof c2w[0]; i++) {
    assert_int_equal(hf__jo_mobility(c2w[i].s, m), HF_OK);
    double tol = c2w[i].s >= 2.5 ? 5e-9 : 1e-7;
    for (int f = 0; f < NF; f++) ok &= close_to(m[f], c2w[i].v[f], tol, 0, "C2 Wilson", c2w[i].s);
  }
  for (size_t i = 0; i < sizeof c3 / sizeof c3[0]; i++) {
    assert_int_equal(hf__jo_resistance(c3[i].s, r), HF_OK);
    for (int f = 0; f < NF; f++) ok &= close_to(r[f], c3[i].v[f], 1.6e-6 * (c3[i].s < 2.06) + 1.01e-7, 0, fname[f], c3[i].s);
  }
  /* C3 corrected near-contact x- and c-values (exact bispherical, 7 decimals) */
  static const double cx[3][5] = {{2.0001, 2503.0677246, -2502.4225773, 1.0516923, -0.1501392},
                                  {2.001, 252.5499158, -251.9047163, 1.0510125, -0.1493657},
                                  {2.01, 27.0340079, -26.3882858, 1.0467746, -0.1441949}};
  for (int i = 0; i < 3; i++) {
    assert_int_equal(hf__jo_resistance(cx[i][0], r), HF_OK);
    ok &= close_to(r[HF__JO_X11A], cx[i][1], 1.01e-7, 0, "C3 X11A", cx[i][0]);
    ok &= close_to(r[HF__JO_X12A], cx[i][2], 1.01e-7, 0, "C3 X12A", cx[i][0]);
    ok &= close_to(r[HF__JO_X11C], cx[i][3], 1.01e-7, 0, "C3 X11C", cx[i][0]);
    ok &= close_to(r[HF__JO_X12C], cx[i][4], 1.01e-7, 0, "C3 X12C", cx[i][0]);
  }
  /* C3 y-values near contact come from the 130-term series: agree only to its accuracy */
  static const double cy[3][7] = {
    {2.0001, 2.5333905, -1.8087193, -2.0637330, 2.3010176, 2.5450850, 0.4331285},
    {2.001, 2.1497263, -1.4249776, -1.4890982, 1.7262471, 2.0859225, 0.3183588},
    {2.01, 1.7669598, -1.0414373, -0.9209658, 1.1567610, 1.6350543, 0.2055490}};
  for (int i = 0; i < 3; i++) {
    assert_int_equal(hf__jo_resistance(cy[i][0], r), HF_OK);
    for (int f = HF__JO_Y11A; f <= HF__JO_Y12B; f++)
      ok &= close_to(r[f], cy[i][1 + f - HF__JO_Y11A], 5e-5, 0, fname[f], cy[i][0]);
    ok &= close_to(r[HF__JO_Y11C], cy[i][5], 5e-5, 0, "Y11C", cy[i][0]);
    ok &= close_to(r[HF__JO_Y12C], cy[i][6], 5e-5, 0, "Y12C", cy[i][0]);
  }
  assert_true(ok);
}

/* ---------- C4 physical limits ---------- */
static void test_physical_c4(void **state)
{
  (void)state;
  int ok = 1;
  double m[NF], r[NF];
  /* along the line of centres, torque-free (corrected values) */
  static const double xa[5] = {1.536334, 1.548654, 1.549908, 1.550034, 1.550046};
  for (int i = 0; i < 5; i++) {
    double s = 2.0 + pow(10.0, -1 - i);
    assert_int_equal(hf__jo_mobility(s, m), HF_OK);
    ok &= close_to(m[HF__JO_X11A] + m[HF__JO_X12A], xa[i], 1.01e-6, 0, "x11a+x12a", s);
  }
  /* two independent evaluations agree on these ([JO] in docs/reference-values.md) */
  static const double sed[3][3] = {{2.02, 1.547265, 1.403225}, {2.002, 1.549769, 1.401374}, {2.0002, 1.550020, 1.397950}};
  for (int i = 0; i < 3; i++) {
    assert_int_equal(hf__jo_mobility(sed[i][0], m), HF_OK);
    ok &= close_to(m[HF__JO_X11A] + m[HF__JO_X12A], sed[i][1], 1.01e-6, 0, "along", sed[i][0]);
    ok &= close_to(m[HF__JO_Y11A] + m[HF__JO_Y12A], sed[i][2], 1.01e-6, 0, "across", sed[i][0]);
  }
  /* across, rotation suppressed: 1/(Y11A + Y12A) -> 1/0.7247; the checks' 1e-1..1e-3 values */
  /* (these come from the 130-term series, whose error is 1.4e-6 at xi = 1e-2 and 2.3e-6 at 1e-3) */
  static const double ya[3] = {1.364013, 1.378317, 1.379789};
  for (int i = 0; i < 3; i++) {
    double s = 2.0 + pow(10.0, -1 - i);
    assert_int_equal(hf__jo_resistance(s, r), HF_OK);
    ok &= close_to(1.0 / (r[HF__JO_Y11A] + r[HF__JO_Y12A]), ya[i], i < 1 ? 1.01e-6 : 3e-6, 0, "1/(Y11A+Y12A)", s);
  }
  /* [JO] rows of C4 for xi = 1e-1 ... 1e-5 (130-term series: good to ~3e-6 near contact) */
  static const double yt[5] = {1.391738, 1.403395, 1.400280, 1.397068, 1.394652};
  static const double yr[5] = {1.364013, 1.378317, 1.379789, 1.379936, 1.379951};
  for (int i = 0; i < 5; i++) {
    double s = 2.0 + pow(10.0, -1 - i);
    assert_int_equal(hf__jo_mobility(s, m), HF_OK);
    assert_int_equal(hf__jo_resistance(s, r), HF_OK);
    ok &= close_to(m[HF__JO_Y11A] + m[HF__JO_Y12A], yt[i], 5e-6, 0, "y11a+y12a torque-free", s);
    ok &= close_to(1.0 / (r[HF__JO_Y11A] + r[HF__JO_Y12A]), yr[i], 5e-6, 0, "1/(Y11A+Y12A)", s);
  }
  assert_int_equal(hf__jo_resistance(2.0 + 1e-8, r), HF_OK);
  ok &= close_to(r[HF__JO_Y11A] + r[HF__JO_Y12A], 0.7247, 1e-4, 0, "Y11A+Y12A contact", 2.0);
  assert_true(ok);
}

/* ---------- continuity and overlap of the evaluation forms ---------- */
static void test_continuity(void **state)
{
  (void)state;
  int ok = 1;
  /* on [0.04, 0.05] both forms are valid (the 401-term series loses accuracy below): they
   * must agree to well below 1e-7 */
  double maxd = 0.0;
  for (double xi = 0.04; xi <= HF__JO_XI_SW; xi += 0.00025) {
    double a[NF], b[NF];
    assert_int_equal(hf__jo_resistance_form(2.0 + xi, 1, a), HF_OK);
    assert_int_equal(hf__jo_resistance_form(2.0 + xi, 2, b), HF_OK);
    for (int f = 0; f < NF; f++) {
      double d = fabs(a[f] - b[f]) / fmax(1.0, fabs(b[f]));
      if (d > maxd) maxd = d;
      ok &= close_to(a[f], b[f], 1e-9, 1e-9, fname[f], 2.0 + xi);
    }
  }
  print_message("near-contact vs series form on xi in [0.04, 0.05]: max difference %.2g\n", maxd);
  /* no jump at the switch */
  double s0 = 2.0 + HF__JO_XI_SW, lo[NF], hi[NF];
  assert_int_equal(hf__jo_resistance(nextafter(s0, 0.0), lo), HF_OK);
  assert_int_equal(hf__jo_resistance(nextafter(s0, 4.0), hi), HF_OK);
  for (int f = 0; f < NF; f++) ok &= close_to(lo[f], hi[f], 2e-9, 2e-9, fname[f], s0);
  /* the singular parts switch their formula for t and ln t at s = 3 */
  assert_int_equal(hf__jo_resistance(nextafter(3.0, 0.0), lo), HF_OK);
  assert_int_equal(hf__jo_resistance(3.0, hi), HF_OK);
  for (int f = 0; f < NF; f++) ok &= close_to(lo[f], hi[f], 1e-14, 1e-14, fname[f], 3.0);
  /* smoothness: third differences on a fine grid through the switch and near contact stay small */
  for (int pass = 0; pass < 2; pass++) {
    double c = pass == 0 ? s0 : 2.0 + 1e-3, h = pass == 0 ? 1e-3 : 1e-5;
    double v[4][NF];
    for (int k = 0; k < 4; k++) assert_int_equal(hf__jo_resistance(c + (k - 1.5) * h, v[k]), HF_OK);
    for (int f = 0; f < NF; f++) {
      double d3 = v[3][f] - 3 * v[2][f] + 3 * v[1][f] - v[0][f];
      double scale = fabs(v[3][f] - v[0][f]) + 1e-12;
      if (!(fabs(d3) < 1e-2 * scale + 1e-11)) {
        print_error("%s: third difference %.3g at s = %.9g\n", fname[f], d3, c);
        ok = 0;
      }
    }
  }
  assert_true(ok);
}

/* ---------- 12x12 friction ---------- */
static int invert(int n, const double *A, double *X)
{
  double M[12][24];
  for (int i = 0; i < n; i++)
    for (int j = 0; j < 2 * n; j++) M[i][j] = j < n ? A[i * n + j] : (j - n == i);
  for (int c = 0; c < n; c++) {
    int p = c;
    for (int i = c + 1; i < n; i++)
      if (fabs(M[i][c]) > fabs(M[p][c])) p = i;
    if (M[p][c] == 0.0) return -1;
    for (int j = 0; j < 2 * n; j++) {
      double t = M[c][j];
      M[c][j] = M[p][j];
      M[p][j] = t;
    }
    double d = M[c][c];
    for (int j = 0; j < 2 * n; j++) M[c][j] /= d;
    for (int i = 0; i < n; i++)
      if (i != c) {
        double fct = M[i][c];
        for (int j = 0; j < 2 * n; j++) M[i][j] -= fct * M[c][j];
      }
  }
  for (int i = 0; i < n; i++)
    for (int j = 0; j < n; j++) X[i * n + j] = M[i][j + n];
  return 0;
}

static int cholesky_ok(const double *A)
{
  double L[144] = {0};
  for (int j = 0; j < 12; j++) {
    double d = A[j * 12 + j];
    for (int k = 0; k < j; k++) d -= L[j * 12 + k] * L[j * 12 + k];
    if (!(d > 0.0)) return 0;
    L[j * 12 + j] = sqrt(d);
    for (int i = j + 1; i < 12; i++) {
      double v = A[i * 12 + j];
      for (int k = 0; k < j; k++) v -= L[i * 12 + k] * L[j * 12 + k];
      L[i * 12 + j] = v / L[j * 12 + j];
    }
  }
  return 1;
}

static void test_pair_friction(void **state)
{
  (void)state;
  const double pi = 3.14159265358979323846;
  int ok = 1;
  const double ss[] = {2.000001, 2.0002, 2.001, 2.01, 2.05, 2.1, 2.5, 3.0, 4.0, 10.0};
  for (size_t i = 0; i < sizeof ss / sizeof ss[0]; i++) {
    double s = ss[i], r[NF], mob[NF], Z[144], M[144];
    const double ez[3] = {0, 0, 1};
    assert_int_equal(hf__jo_resistance(s, r), HF_OK);
    assert_int_equal(hf__jo_mobility(s, mob), HF_OK);
    hf__pair_friction_matrix(r, ez, Z);
    double zmax = 0.0;
    for (int k = 0; k < 144; k++) zmax = fmax(zmax, fabs(Z[k]));
    for (int a = 0; a < 12; a++)
      for (int b = 0; b < 12; b++)
        if (Z[a * 12 + b] != Z[b * 12 + a]) {
          print_error("Z not symmetric at s = %g (%d,%d)\n", s, a, b);
          ok = 0;
        }
    if (!cholesky_ok(Z)) {
      print_error("Z not positive definite at s = %g\n", s);
      ok = 0;
    }
    assert_int_equal(invert(12, Z, M), 0);
    /* KK definitions, e = e_z; index: U1 0-2, W1 3-5, U2 6-8, W2 9-11 */
#define MM(I, J) M[(I) * 12 + (J)]
    double want[NF] = {6 * pi * MM(2, 2), 6 * pi * MM(2, 8), 6 * pi * MM(0, 0), 6 * pi * MM(0, 6),
                       4 * pi * MM(3, 1), 4 * pi * MM(3, 7), 8 * pi * MM(5, 5), 8 * pi * MM(5, 11),
                       8 * pi * MM(3, 3), 8 * pi * MM(3, 9)};
    /* structural zeros and symmetries of the inverse (checks C10.4): Omega1 from F1 along e is 0 */
    ok &= close_to(MM(5, 2), 0.0, 1e-12, 0, "Omega1z/F1z", s);
    ok &= close_to(MM(4, 0), -MM(3, 1), 1e-12, 1e-9, "y11b axisymmetry", s);
#undef MM
    for (int f = 0; f < NF; f++)
      ok &= close_to(mob[f], want[f], 1e-12, 1e-7 * (s < 2.0001 ? 10 : 1e-2), fname[f], s);
    /* rotation covariance: Z(R e) = blockdiag(R) Z(e) blockdiag(R)^T for a rotation R */
    double th = 0.7, ph = 1.9;
    double Rm[3][3] = {{cos(ph) * cos(th), -sin(ph), cos(ph) * sin(th)},
                       {sin(ph) * cos(th), cos(ph), sin(ph) * sin(th)},
                       {-sin(th), 0.0, cos(th)}};
    double e2[3] = {Rm[0][2], Rm[1][2], Rm[2][2]}, Z2[144];
    hf__pair_friction_matrix(r, e2, Z2);
    for (int a = 0; a < 12; a++)
      for (int b = 0; b < 12; b++) {
        double v = 0.0;
        for (int k = 0; k < 3; k++)
          for (int l = 0; l < 3; l++)
            v += Rm[a % 3][k] * Z[(a / 3 * 3 + k) * 12 + (b / 3 * 3 + l)] * Rm[b % 3][l];
        ok &= close_to(Z2[a * 12 + b], v, 1e-11 * zmax, 0, "rotation covariance", s);
      }
  }
  /* the 6.2 assembly, inverted by brute force, against the tables directly (signs of 6.2) */
  {
    const struct row *refs[2] = {&c1[0], &c2w[3]}; /* s = 2.01 corrected row, Wilson s = 3 */
    const double tols[2] = {1.01e-7, 5e-9};
    for (int i = 0; i < 2; i++) {
      double r[NF], Z[144], M[144];
      const double ez[3] = {0, 0, 1};
      assert_int_equal(hf__jo_resistance(refs[i]->s, r), HF_OK);
      hf__pair_friction_matrix(r, ez, Z);
      assert_int_equal(invert(12, Z, M), 0);
      double got[NF] = {6 * pi * M[2 * 12 + 2], 6 * pi * M[2 * 12 + 8], 6 * pi * M[0], 6 * pi * M[6],
                        4 * pi * M[3 * 12 + 1], 4 * pi * M[3 * 12 + 7], 8 * pi * M[5 * 12 + 5],
                        8 * pi * M[5 * 12 + 11], 8 * pi * M[3 * 12 + 3], 8 * pi * M[3 * 12 + 9]};
      for (int f = 0; f < NF; f++) ok &= close_to(got[f], refs[i]->v[f], tols[i], 0, "inv(Z) vs table", refs[i]->s);
    }
  }
  /* y12b sign (the convention of docs/reference-values.md): negative, -0.1159 at s = 2.1 */
  double mob[NF];
  assert_int_equal(hf__jo_mobility(2.1, mob), HF_OK);
  assert_true(mob[HF__JO_Y12B] < -0.11 && mob[HF__JO_Y11B] > 0.0);
  /* a non-physical set of scalars is refused by the mobility inversion */
  double bad[NF] = {1, 2, 1, 0, 0, 0, 1, 0, 1, 0};
  assert_int_equal(hf__jo_mobility_from_resistance(bad, mob), HF_EDOMAIN);
  assert_true(ok);
}

/* ---------- domain and finiteness ---------- */
static void test_errors(void **state)
{
  (void)state;
  double r[NF];
  assert_int_equal(hf__jo_resistance(2.0, r), HF_EDOMAIN);
  assert_int_equal(hf__jo_resistance(1.5, r), HF_EDOMAIN);
  assert_int_equal(hf__jo_resistance(-3.0, r), HF_EDOMAIN);
  assert_int_equal(hf__jo_resistance(NAN, r), HF_EDOMAIN);
  assert_int_equal(hf__jo_resistance(INFINITY, r), HF_EDOMAIN);
  assert_int_equal(hf__jo_resistance(-INFINITY, r), HF_EDOMAIN);
  assert_int_equal(hf__jo_mobility(2.0, r), HF_EDOMAIN);
  assert_int_equal(hf__jo_mobility(NAN, r), HF_EDOMAIN);
  assert_int_equal(hf__jo_resistance(3.0, NULL), HF_EINVAL);
  assert_int_equal(hf__jo_mobility(3.0, NULL), HF_EINVAL);
  assert_int_equal(hf__jo_resistance_form(2.5, 1, r), HF_EDOMAIN);
  assert_int_equal(hf__jo_resistance_form(2.5, 3, r), HF_EINVAL);
  /* finite everywhere above contact, down to the smallest representable gap, and far away */
  const double ss[] = {nextafter(2.0, 3.0), 2.0 + 1e-12, 2.000001, 2.0 + 0.05, 3.999, 4.0, 1e3, 1e300};
  for (size_t i = 0; i < sizeof ss / sizeof ss[0]; i++) {
    double m[NF];
    assert_int_equal(hf__jo_resistance(ss[i], r), HF_OK);
    assert_int_equal(hf__jo_mobility(ss[i], m), HF_OK);
    for (int f = 0; f < NF; f++) {
      assert_true(isfinite(r[f]));
      assert_true(isfinite(m[f]));
    }
  }
  /* isolated spheres at infinity */
  assert_int_equal(hf__jo_resistance(1e300, r), HF_OK);
  assert_true(fabs(r[HF__JO_X11A] - 1.0) < 1e-15 && fabs(r[HF__JO_X12A]) < 1e-15);
}

int main(void)
{
  const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_coefficients_c9),
    cmocka_unit_test(test_far_field),
    cmocka_unit_test(test_bispherical),
    cmocka_unit_test(test_near_contact_asymptotics),
    cmocka_unit_test(test_tables_c1_c2_c3),
    cmocka_unit_test(test_physical_c4),
    cmocka_unit_test(test_continuity),
    cmocka_unit_test(test_pair_friction),
    cmocka_unit_test(test_errors),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
