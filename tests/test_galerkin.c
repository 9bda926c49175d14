/* Tests of the Galerkin multipole mobility (lib/multipole/galerkin*.c) against
 * independent references: exact single-sphere results, the tables of
 * docs/reference-values.md (C1, C5, C6, C8), the Rotne-Prager-Yamakawa far forms,
 * a brute-force 2-D surface quadrature with finite-difference Lamb fields, and
 * structural invariants (symmetry, positivity, rotation/translation covariance). */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <lapacke.h>
/* Count heap calls in a window (glibc, no sanitizer): the executable's malloc
 * family interposes the C library's for every caller, BLAS included. */
#if defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(memory_sanitizer) || __has_feature(thread_sanitizer)
#define HF_TEST_NO_INTERPOSE 1
#endif
#endif
#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__) && !defined(HF_TEST_NO_INTERPOSE)
#define HAVE_MALLOC_COUNT 1
void *__libc_malloc(size_t);
void *__libc_calloc(size_t, size_t);
void *__libc_realloc(void *, size_t);
void __libc_free(void *);
static volatile int count_on = 0;
static volatile long count_calls = 0;
void *malloc(size_t n) {
  if (count_on) ++count_calls;
  return __libc_malloc(n);
}
void *calloc(size_t a, size_t b) {
  if (count_on) ++count_calls;
  return __libc_calloc(a, b);
}
void *realloc(void *p, size_t n) {
  if (count_on) ++count_calls;
  return __libc_realloc(p, n);
}
void free(void *p) { __libc_free(p); }
#endif
#include "internal/galerkin.h"

#define PI 3.14159265358979323846

static hf__mp *make(int L) {
  hf__mp *mp = NULL;
  assert_int_equal(hf__mp_create(&mp, L), HF_OK);
  assert_non_null(mp);
  return mp;
}

/* KK mobility scalars of a pair on the z axis (sphere 1 at 0, sphere 2 at s e_z):
 * x11a x12a y11a y12a y11b y12b x11c x12c y11c y12c */
static void pair_mobility(hf__mp *mp, double s, double v[10]) {
  double x[6] = {0, 0, 0, 0, 0, s}, M[144];
  assert_int_equal(hf__mp_grand(mp, 2, x, M), HF_OK);
#define E(r, c) M[(r) * 12 + (c)]
  v[0] = 6 * PI * E(2, 2); v[1] = 6 * PI * E(2, 8); v[2] = 6 * PI * E(0, 0); v[3] = 6 * PI * E(0, 6);
  v[4] = 4 * PI * E(3, 1); v[5] = 4 * PI * E(3, 7); v[6] = 8 * PI * E(5, 5); v[7] = 8 * PI * E(5, 11);
  v[8] = 8 * PI * E(3, 3); v[9] = 8 * PI * E(3, 9);
#undef E
}

/* ---------- C0: one sphere, every L ---------- */
static void test_one_sphere(void **state) {
  (void)state;
  for (int L = 1; L <= 12; ++L) {
    hf__mp *mp = make(L);
    double x[3] = {0.3, -1.0, 2.0}, M[36], Mt[9], f[3] = {1, 2, 3}, u[3];
    assert_int_equal(hf__mp_grand(mp, 1, x, M), HF_OK);
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j < 6; ++j) {
        double ex = i != j ? 0.0 : (i < 3 ? 1 / (6 * PI) : 1 / (8 * PI));
        assert_true(fabs(M[6 * i + j] - ex) < 1e-15);
      }
    assert_int_equal(hf__mp_translational(mp, 1, x, Mt), HF_OK);
    assert_int_equal(hf__mp_apply(mp, 1, x, f, u), HF_OK);
    for (int i = 0; i < 3; ++i) assert_true(fabs(u[i] - f[i] / (6 * PI)) < 1e-15);
    hf__mp_destroy(mp);
  }
}

/* ---------- C1: two spheres vs L ---------- */
typedef struct { double s; int L; double v[10]; } c1row;
static const c1row C1[] = {
  {2.01, 1, {0.9969671, 0.6231251, 0.9992418, 0.4347061, 0.0000000, -0.1237593, 1.0000000, 0.1231436, 1.0000000, -0.0615718}},
  {2.01, 2, {0.9033760, 0.6515986, 0.9745889, 0.4393106, 0.0195885, -0.1265026, 0.9885697, 0.1245372, 0.9370658, -0.0629143}},
  {2.01, 3, {0.8668058, 0.6822189, 0.9671347, 0.4438093, 0.0281847, -0.1296146, 0.9822893, 0.1270434, 0.8921210, -0.0595291}},
  {2.01, 4, {0.8462718, 0.7026454, 0.9629649, 0.4469741, 0.0335712, -0.1316722, 0.9790006, 0.1292313, 0.8614095, -0.0528238}},
  {2.01, 6, {0.8230309, 0.7256722, 0.9575727, 0.4508961, 0.0404450, -0.1334708, 0.9761230, 0.1318187, 0.8227769, -0.0385187}},
  {2.01, 8, {0.8105772, 0.7380800, 0.9543626, 0.4529495, 0.0445834, -0.1339298, 0.9749893, 0.1329497, 0.7991089, -0.0269324}},
  {2.01, 12, {0.7979906, 0.7506637, 0.9512117, 0.4546152, 0.0490592, -0.1337558, 0.9741754, 0.1337601, 0.7714881, -0.0108435}},
  {2.1, 1, {0.9976681, 0.6063060, 0.9994170, 0.4111327, 0.0000000, -0.1133787, 1.0000000, 0.1079797, 1.0000000, -0.0539898}},
  {2.1, 2, {0.9115689, 0.6309648, 0.9815452, 0.4137695, 0.0142305, -0.1148590, 0.9919915, 0.1087641, 0.9523590, -0.0537472}},
  {2.1, 3, {0.8797578, 0.6569053, 0.9775190, 0.4158083, 0.0190278, -0.1161343, 0.9881216, 0.1099975, 0.9227148, -0.0489139}},
  {2.1, 4, {0.8632281, 0.6732897, 0.9759592, 0.4168514, 0.0213268, -0.1166512, 0.9864478, 0.1109009, 0.9056691, -0.0423627}},
  {2.1, 5, {0.8532025, 0.6832583, 0.9751432, 0.4173595, 0.0226336, -0.1167012, 0.9857419, 0.1114197, 0.8955957, -0.0365615}},
  {2.1, 6, {0.8468524, 0.6895259, 0.9746744, 0.4175893, 0.0234149, -0.1165654, 0.9854394, 0.1116856, 0.8894054, -0.0321610}},
  {2.1, 8, {0.8401513, 0.6961842, 0.9742562, 0.4177057, 0.0241795, -0.1162510, 0.9852443, 0.1118754, 0.8830219, -0.0269333}},
  {2.1, 10, {0.8373796, 0.6989553, 0.9741264, 0.4176997, 0.0244664, -0.1160678, 0.9852018, 0.1119178, 0.8804400, -0.0246164}},
  {2.1, 12, {0.8362700, 0.7000642, 0.9740852, 0.4176859, 0.0245737, -0.1159853, 0.9851918, 0.1119275, 0.8794221, -0.0236658}},
  {2.5, 1, {0.9991808, 0.5360000, 0.9997952, 0.3320000, 0.0000000, -0.0800000, 1.0000000, 0.0640000, 1.0000000, -0.0320000}},
  {2.5, 2, {0.9434071, 0.5477380, 0.9945468, 0.3323025, 0.0041200, -0.0801087, 0.9980306, 0.0640807, 0.9838249, -0.0312237}},
  {2.5, 3, {0.9292313, 0.5571726, 0.9940034, 0.3324366, 0.0045492, -0.0801786, 0.9973947, 0.0641611, 0.9773374, -0.0295839}},
  {2.5, 4, {0.9251434, 0.5609411, 0.9939163, 0.3324719, 0.0045973, -0.0802134, 0.9972226, 0.0641961, 0.9751566, -0.0285327}},
  {2.5, 6, {0.9235353, 0.5625421, 0.9938978, 0.3324828, 0.0046173, -0.0802242, 0.9971709, 0.0642114, 0.9742706, -0.0279133}},
  {2.5, 8, {0.9233952, 0.5626762, 0.9938964, 0.3324837, 0.0046205, -0.0802234, 0.9971683, 0.0642126, 0.9741939, -0.0278447}},
  {2.5, 12, {0.9233833, 0.5626873, 0.9938963, 0.3324838, 0.0046209, -0.0802232, 0.9971682, 0.0642127, 0.9741872, -0.0278383}},
  {3.0, 1, {0.9997257, 0.4629630, 0.9999314, 0.2685185, 0.0000000, -0.0555556, 1.0000000, 0.0370370, 1.0000000, -0.0185185}},
  {3.0, 2, {0.9677600, 0.4674504, 0.9984006, 0.2685515, 0.0011452, -0.0555561, 0.9995426, 0.0370446, 0.9946814, -0.0182681}},
  {3.0, 3, {0.9623470, 0.4699689, 0.9982689, 0.2685642, 0.0011008, -0.0555714, 0.9994409, 0.0370494, 0.9932612, -0.0179801}},
  {3.0, 4, {0.9614520, 0.4706056, 0.9982419, 0.2685655, 0.0010702, -0.0555809, 0.9994220, 0.0370508, 0.9929613, -0.0178733}},
  {3.0, 6, {0.9612842, 0.4707557, 0.9982368, 0.2685653, 0.0010627, -0.0555842, 0.9994183, 0.0370511, 0.9928955, -0.0178401}},
  {3.0, 8, {0.9612799, 0.4707601, 0.9982367, 0.2685653, 0.0010625, -0.0555843, 0.9994183, 0.0370512, 0.9928936, -0.0178387}},
  {4.0, 1, {0.9999512, 0.3593750, 0.9999878, 0.1953125, 0.0000000, -0.0312500, 1.0000000, 0.0156250, 1.0000000, -0.0078125}},
  {4.0, 2, {0.9880281, 0.3601780, 0.9997545, 0.1953136, 0.0001526, -0.0312491, 0.9999542, 0.0156252, 0.9990683, -0.0077863}},
  {4.0, 3, {0.9868800, 0.3604320, 0.9997234, 0.1953140, 0.0001259, -0.0312508, 0.9999485, 0.0156252, 0.9989316, -0.0077718}},
  {4.0, 4, {0.9867785, 0.3604664, 0.9997171, 0.1953140, 0.0001209, -0.0312513, 0.9999479, 0.0156252, 0.9989161, -0.0077692}},
  {4.0, 6, {0.9867694, 0.3604705, 0.9997163, 0.1953140, 0.0001202, -0.0312514, 0.9999478, 0.0156252, 0.9989144, -0.0077688}},
};
/* exact rows: C1 s = 2.01 corrected (bispherical / 1000-term), C2 [W] otherwise */
static const double C1X[5][11] = {
  {2.01, 0.7836863, 0.7649675, 0.9484187, 0.4549779, 0.0542541, -0.1314170, 0.9737937, 0.1341416, 0.7325775, 0.0203110},
  {2.1, 0.835613376, 0.700720594, 0.974064522, 0.417673571, 0.0246345087, -0.115932540, 0.985188610, 0.111930670, 0.878824263, -0.0230913871},
  {2.5, 0.923383272, 0.562687387, 0.993896272, 0.332483820, 0.00462088768, -0.0802231641, 0.997168218, 0.0642126702, 0.974187210, -0.0278382986},
  {3.0, 0.961279741, 0.470760170, 0.998236742, 0.268565327, 0.00106254081, -0.0555842955, 0.999418264, 0.0370511549, 0.992893534, -0.0178386690},
  {4.0, 0.986769359, 0.360470571, 0.999716298, 0.195313979, 0.000120213740, -0.0312513965, 0.999947843, 0.0156252497, 0.998914403, -0.00776882817},
};

static void test_two_spheres_c1(void **state) {
  (void)state;
  hf__mp *mp[13] = {0};
  for (size_t r = 0; r < sizeof C1 / sizeof C1[0]; ++r) {
    const int L = C1[r].L;
    if (!mp[L]) mp[L] = make(L);
    double v[10];
    pair_mobility(mp[L], C1[r].s, v);
    for (int k = 0; k < 10; ++k) {
      if (fabs(v[k] - C1[r].v[k]) > 1e-7)
        fail_msg("C1 s=%g L=%d entry %d: %.9f vs %.7f", C1[r].s, L, k, v[k], C1[r].v[k]);
    }
  }
  /* convergence toward the exact rows: the error at the highest tabulated L is
   * far below the error at L = 1, and at s >= 2.5 (L = 12) within 1e-7 */
  for (int e = 0; e < 5; ++e) {
    const double s = C1X[e][0];
    double v1[10], v12[10];
    pair_mobility(mp[1], s, v1);
    pair_mobility(mp[12], s, v12);
    for (int k = 0; k < 10; ++k) {
      const double e1 = fabs(v1[k] - C1X[e][k + 1]), e12 = fabs(v12[k] - C1X[e][k + 1]);
      if (k != 4 || s < 2.5) assert_true(e12 < 0.9 * e1 + 1e-9); /* y11b at L = 1 is 0 by symmetry */
      if (s >= 2.5 && e12 > 1e-7) fail_msg("s=%g k=%d L=12 %.9f exact %.9f", s, k, v12[k], C1X[e][k + 1]);
    }
  }
  for (int L = 0; L <= 12; ++L) hf__mp_destroy(mp[L]);
}

/* ---------- L = 1 mutual terms = RPY ---------- */
static void test_rpy_l1(void **state) {
  (void)state;
  hf__mp *mp = make(1);
  const double ss[] = {2.0 + 1e-6, 2.01, 2.3, 3.7, 10.0};
  for (int i = 0; i < 5; ++i) {
    const double s = ss[i];
    double v[10];
    pair_mobility(mp, s, v);
    const double ref[5] = {3 / (2 * s) - 1 / (s * s * s), 3 / (4 * s) + 1 / (2 * s * s * s), -1 / (2 * s * s),
                           1 / (s * s * s), -1 / (2 * s * s * s)};
    const double got[5] = {v[1], v[3], v[5], v[7], v[9]};
    for (int k = 0; k < 5; ++k)
      if (fabs(got[k] - ref[k]) > 1e-13) fail_msg("RPY s=%g k=%d %.15f vs %.15f", s, k, got[k], ref[k]);
  }
  hf__mp_destroy(mp);
}

/* ---------- C5: three spheres, gap 0.1, torque-free, equal forces (plain) ---------- */
static void test_three_spheres_c5(void **state) {
  (void)state;
  const int Ls[] = {1, 2, 3, 4, 8, 12, 16};
  /* chain along x: U1x, U2x (force x); U1z, U2z (force z); triangle: U1x (x), U1z (z) */
  const double chain_x[7][2] = {{1.944960, 2.207365}, {1.912492, 2.007167}, {1.902766, 1.981978},
                                {1.904517, 1.974779}, {1.908678, 1.958993}, {1.909401, 1.956480},
                                {1.909507, 1.956118}};
  const double chain_z[7][2] = {{1.595205, 1.820954}, {1.579397, 1.788803}, {1.578368, 1.784743},
                                {1.578180, 1.784261}, {1.578115, 1.782943}, {-1, -1}, {1.578086, 1.782561}};
  const double tri[7][2] = {{2.064119, 1.819933}, {1.947866, 1.788956}, {1.931758, 1.784827},
                            {1.927735, 1.782635}, {1.920539, 1.779086}, {1.919235, 1.778392},
                            {1.919032, 1.778284}};
  const double xc[9] = {-2.1, 0, 0, 0, 0, 0, 2.1, 0, 0};
  const double xt[9] = {0, 0, 0, 2.1, 0, 0, 1.05, 2.1 * sqrt(3.0) / 2, 0};
  for (int l = 0; l < 7; ++l) {
    hf__mp *mp = make(Ls[l]);
    double f[9], u[9];
    for (int d = 0; d < 2; ++d) {
      const int ax = d == 0 ? 0 : 2;
      memset(f, 0, sizeof f);
      for (int i = 0; i < 3; ++i) f[3 * i + ax] = 6 * PI; /* velocities in units F/(6 pi) */
      assert_int_equal(hf__mp_apply(mp, 3, xc, f, u), HF_OK);
      const double(*ref)[2] = d == 0 ? chain_x : chain_z;
      if (ref[l][0] > 0 && (fabs(u[ax] - ref[l][0]) > 1.5e-6 || fabs(u[3 + ax] - ref[l][1]) > 1.5e-6))
        fail_msg("C5 chain L=%d dir %d: %.7f %.7f vs %.6f %.6f", Ls[l], ax, u[ax], u[3 + ax], ref[l][0], ref[l][1]);
      assert_true(fabs(u[6 + ax] - u[ax]) < 1e-12); /* end spheres equal */
      assert_int_equal(hf__mp_apply(mp, 3, xt, f, u), HF_OK);
      if (fabs(u[ax] - tri[l][d]) > 1.5e-6) fail_msg("C5 triangle L=%d dir %d: %.7f vs %.6f", Ls[l], ax, u[ax], tri[l][d]);
    }
    hf__mp_destroy(mp);
  }
}

/* ---------- C6: rigid chain of 6 (nearly) touching spheres, L = 3, no lubrication ---------- */
static void test_rigid_chain_c6(void **state) {
  (void)state;
  hf__mp *mp = make(3);
  const size_t n = 6;
  double x[18] = {0}, M[36 * 36], Z[36 * 36];
  for (size_t i = 0; i < n; ++i) x[3 * i] = (2.0 + 1e-6) * i;
  assert_int_equal(hf__mp_grand(mp, n, x, M), HF_OK);
  memcpy(Z, M, sizeof Z);
  lapack_int ip[36];
  assert_int_equal(LAPACKE_dgetrf(LAPACK_ROW_MAJOR, 36, 36, Z, 36, ip), 0);
  assert_int_equal(LAPACKE_dgetri(LAPACK_ROW_MAJOR, 36, Z, 36, ip), 0);
  /* rigid-body friction about the centre: bead velocities V + W x r_i, Omega_i = W */
  const double xc = 0.5 * (x[0] + x[3 * (n - 1)]);
  double P[36 * 6] = {0}, K[36] = {0};
  for (size_t i = 0; i < n; ++i) {
    const double r[3] = {x[3 * i] - xc, 0, 0};
    for (int a = 0; a < 3; ++a) {
      P[(6 * i + a) * 6 + a] = 1;
      P[(6 * i + 3 + a) * 6 + 3 + a] = 1;
    }
    /* (W x r)_a = eps_abc W_b r_c */
    P[(6 * i + 0) * 6 + 4] = r[2]; P[(6 * i + 0) * 6 + 5] = -r[1];
    P[(6 * i + 1) * 6 + 3] = -r[2]; P[(6 * i + 1) * 6 + 5] = r[0];
    P[(6 * i + 2) * 6 + 3] = r[1]; P[(6 * i + 2) * 6 + 4] = -r[0];
  }
  for (int a = 0; a < 6; ++a)
    for (int b = 0; b < 6; ++b) {
      double s = 0;
      for (int k = 0; k < 36; ++k)
        for (int l = 0; l < 36; ++l) s += P[k * 6 + a] * Z[k * 36 + l] * P[l * 6 + b];
      K[6 * a + b] = s / (4 * PI); /* eta = 1/(4 pi) */
    }
  const double ref[4] = {3.286444, 4.295398, 9.889422, 94.68077};
  const double got[4] = {K[0], K[7], K[21], K[28]};
  for (int k = 0; k < 4; ++k)
    if (fabs(got[k] - ref[k]) > 3e-6 * (k == 3 ? 10 : 1)) fail_msg("C6 %d: %.8f vs %.7g", k, got[k], ref[k]);
  assert_true(fabs(K[14] - K[7]) < 1e-10 && fabs(K[35] - K[28]) < 1e-8);
  hf__mp_destroy(mp);
}

/* ---------- brute-force 2-D surface quadrature of a pair block ---------- */
static const double R1[4] = {0.57735026918962576451, 0.81649658092772603273, 0.81649658092772603273,
                             -0.57735026918962576451};

/* gradient of r^(-n-1) Y_nm(x/r) for all (n, m) by central differences at X */
static void grad_singular(const hf__mp_legtab *lt, int L, const double X[3], double *g /* [(L+1)^2][3] */) {
  const double h = 1e-4;
  const int nh = (L + 1) * (L + 1);
  double Yp[(HF__MP_LMAX + 1) * (HF__MP_LMAX + 1)], Ym[(HF__MP_LMAX + 1) * (HF__MP_LMAX + 1)];
  for (int c = 0; c < 3; ++c) {
    double Xp[3] = {X[0], X[1], X[2]}, Xm[3] = {X[0], X[1], X[2]};
    Xp[c] += h;
    Xm[c] -= h;
    double rp = sqrt(Xp[0] * Xp[0] + Xp[1] * Xp[1] + Xp[2] * Xp[2]), rm = sqrt(Xm[0] * Xm[0] + Xm[1] * Xm[1] + Xm[2] * Xm[2]);
    double up[3] = {Xp[0] / rp, Xp[1] / rp, Xp[2] / rp}, um[3] = {Xm[0] / rm, Xm[1] / rm, Xm[2] / rm};
    hf__mp_ylm_real(lt, up, Yp);
    hf__mp_ylm_real(lt, um, Ym);
    for (int n = 0; n <= L; ++n)
      for (int k = n * n; k < (n + 1) * (n + 1); ++k)
        g[3 * k + c] = (pow(rp, -n - 1) * Yp[k] - pow(rm, -n - 1) * Ym[k]) / (2 * h);
  }
  (void)nh;
}

static void cross(const double a[3], const double b[3], double c[3]) {
  c[0] = a[1] * b[2] - a[2] * b[1];
  c[1] = a[2] * b[0] - a[0] * b[2];
  c[2] = a[0] * b[1] - a[1] * b[0];
}

/* G_ij by brute force: tests on sphere i at dist * e, sources on sphere j at 0 */
static void brute_pair_block(int L, double dist, const double e[3], double *G) {
  const size_t NL = hf__mp_nunk(L);
  const int nt = 60, np = 120, nh = (L + 1) * (L + 1);
  hf__mp_legtab lt;
  hf__mp_legtab_init(&lt, L);
  double gx[60], gw[60];
  hf__mp_gauss_legendre(nt, gx, gw);
  double Ch[HF__MP_LMAX + 1][9];
  for (int n = 1; n <= L; ++n) { /* Lamb coefficients of unit normalised densities */
    double C[9];
    hf__mp_force_to_lamb(n, C);
    const double sN = sqrt(n * (n + 1.0));
    for (int s = 0; s < 3; ++s) {
      Ch[n][3 * s] = C[3 * s];
      Ch[n][3 * s + 1] = C[3 * s + 1] / sN;
      Ch[n][3 * s + 2] = C[3 * s + 2] / sN;
      if (n == 1) {
        double a = Ch[n][3 * s], b = Ch[n][3 * s + 1];
        Ch[n][3 * s] = a * R1[0] + b * R1[2];
        Ch[n][3 * s + 1] = a * R1[1] + b * R1[3];
      }
    }
  }
  double *src = malloc(sizeof(double) * NL * 3), *tst = malloc(sizeof(double) * NL * 3);
  double *gs = malloc(sizeof(double) * nh * 3), *gt = malloc(sizeof(double) * nh * 3);
  double Y[(HF__MP_LMAX + 1) * (HF__MP_LMAX + 1)];
  memset(G, 0, sizeof(double) * NL * NL);
  for (int a = 0; a < nt; ++a)
    for (int b = 0; b < np; ++b) {
      const double st = sqrt(1 - gx[a] * gx[a]), ph = 2 * PI * b / np, w = gw[a] * 2 * PI / np;
      const double er[3] = {st * cos(ph), st * sin(ph), gx[a]};
      const double X[3] = {dist * e[0] + er[0], dist * e[1] + er[1], dist * e[2] + er[2]};
      grad_singular(&lt, L, X, gs);  /* source harmonics about sphere j (origin) */
      grad_singular(&lt, L, er, gt); /* test harmonics about sphere i, at r = 1 */
      hf__mp_ylm_real(&lt, er, Y);
      const double r2 = X[0] * X[0] + X[1] * X[1] + X[2] * X[2];
      double Xr[3];
      for (int n = 1; n <= L; ++n)
        for (int m = -n; m <= n; ++m) {
          const int k = n * n + n + m;
          const double *gp = gs + 3 * k;
          double p = 0; /* r^(-n-1) Y at X, by the exact value (for the P-mode x p term) */
          {
            double rr = sqrt(r2), u[3] = {X[0] / rr, X[1] / rr, X[2] / rr}, Yx[(HF__MP_LMAX + 1) * (HF__MP_LMAX + 1)];
            hf__mp_ylm_real(&lt, u, Yx);
            p = pow(rr, -n - 1) * Yx[k];
          }
          double uP[3], uD[3], uR[3];
          for (int c = 0; c < 3; ++c) {
            uP[c] = (2.0 - n) / (2.0 * n * (2 * n - 1)) * r2 * gp[c] + (n + 1.0) / (n * (2.0 * n - 1)) * X[c] * p;
            uD[c] = gp[c];
          }
          cross(gp, X, uR); /* curl(x chi) = grad chi x x */
          for (int f = 0; f < 3; ++f)
            for (int c = 0; c < 3; ++c)
              src[3 * hf__mp_idx(n, m, f) + c] = Ch[n][f] * uP[c] + Ch[n][3 + f] * uD[c] + Ch[n][6 + f] * uR[c];
          /* tests: Yhat = Y e_r, Psihat = grad_s Y / sqrt(n(n+1)), grad_s Y = grad + (n+1) Y e_r */
          const double sN = sqrt(n * (n + 1.0));
          double ps[3], phi[3];
          for (int c = 0; c < 3; ++c) ps[c] = (gt[3 * k + c] + (n + 1) * Y[k] * er[c]) / sN;
          cross(er, ps, phi);
          for (int c = 0; c < 3; ++c) {
            double y = Y[k] * er[c];
            double t0 = y, t1 = ps[c];
            if (n == 1) {
              t0 = R1[0] * y + R1[1] * ps[c];
              t1 = R1[2] * y + R1[3] * ps[c];
            }
            tst[3 * hf__mp_idx(n, m, 0) + c] = t0;
            tst[3 * hf__mp_idx(n, m, 1) + c] = t1;
            tst[3 * hf__mp_idx(n, m, 2) + c] = phi[c];
          }
          (void)Xr;
        }
      for (size_t r = 0; r < NL; ++r)
        for (size_t c = 0; c < NL; ++c)
          G[r * NL + c] += w * (tst[3 * r] * src[3 * c] + tst[3 * r + 1] * src[3 * c + 1] + tst[3 * r + 2] * src[3 * c + 2]);
    }
  free(src); free(tst); free(gs); free(gt);
}

static double maxabs(const double *a, size_t n) {
  double m = 0;
  for (size_t i = 0; i < n; ++i) m = fmax(m, fabs(a[i]));
  return m;
}

static void test_pair_block_bruteforce(void **state) {
  (void)state;
  const int L = 3;
  hf__mp *mp = make(L);
  const size_t NL = hf__mp_nunk(L);
  double *G = malloc(sizeof(double) * NL * NL), *B = malloc(sizeof(double) * NL * NL);
  const double cases[3][4] = {{2.0, 0, 0, 1}, {2.05, 0.48, -0.6, 0.64}, {2.41, -0.36, 0.8, -0.48}};
  for (int c = 0; c < 3; ++c) {
    const double e[3] = {cases[c][1], cases[c][2], cases[c][3]};
    assert_int_equal(hf__mp_pair_block(mp, cases[c][0], e, G), HF_OK);
    brute_pair_block(L, cases[c][0], e, B);
    double d = 0;
    for (size_t i = 0; i < NL * NL; ++i) d = fmax(d, fabs(G[i] - B[i]));
    if (d > 1e-7 * maxabs(B, NL * NL)) fail_msg("pair block vs brute force, D=%g: %.3e (max %.3e)", cases[c][0], d, maxabs(B, NL * NL));
  }
  free(G); free(B);
  hf__mp_destroy(mp);
}

/* ---------- fitted polynomial coaxial blocks vs a 200-node quadrature (C8) ---------- */
static void test_coax_nodes(void **state) {
  (void)state;
  const int Ls[4] = {1, 4, 12, 16};
  for (int l = 0; l < 4; ++l) {
    const int L = Ls[l];
    hf__mp *mp = make(L), *ref = NULL;
    assert_int_equal(hf__mp_create_nq(&ref, L, 200), HF_OK);
    const size_t NL = hf__mp_nunk(L);
    double *G = malloc(sizeof(double) * NL * NL), *R = malloc(sizeof(double) * NL * NL);
    const double Ds[] = {2.0, 2.0 + 1e-6, 2.5, 4.0, 6.0, 9.0, 40.0, 1e3};
    const double e[3] = {0.0, 0.6, 0.8};
    for (int k = 0; k < 8; ++k) {
      assert_int_equal(hf__mp_pair_block(mp, Ds[k], e, G), HF_OK);
      assert_int_equal(hf__mp_pair_block(ref, Ds[k], e, R), HF_OK);
      double d = 0;
      for (size_t i = 0; i < NL * NL; ++i) d = fmax(d, fabs(G[i] - R[i]));
      if (d > 1e-14 * maxabs(R, NL * NL)) fail_msg("L=%d D=%.8g coaxial error %.3e", L, Ds[k], d / maxabs(R, NL * NL));
    }
    free(G); free(R);
    hf__mp_destroy(mp);
    hf__mp_destroy(ref);
  }
}

/* ---------- harmonics, frame and Wigner matrices ---------- */
static void test_harmonics_rotations(void **state) {
  (void)state;
  const int L = 6;
  hf__mp *mp = make(L);
  hf__mp_legtab lt;
  hf__mp_legtab_init(&lt, L);
  /* Y_1m: (x, y, z) ordering m = 1 (cos) -> x, -1 (sin) -> y, 0 -> z, times sqrt(3/(4 pi)) */
  const double u[3] = {0.36, -0.48, 0.8};
  double Y[49];
  hf__mp_ylm_real(&lt, u, Y);
  const double c = sqrt(3 / (4 * PI));
  assert_true(fabs(Y[3] - c * u[0]) < 1e-15 && fabs(Y[1] - c * u[1]) < 1e-15 && fabs(Y[2] - c * u[2]) < 1e-15);
  /* orthonormality by a product rule with 10 x 20 nodes */
  double gx[10], gw[10], Gram[49 * 49] = {0};
  hf__mp_gauss_legendre(10, gx, gw);
  for (int a = 0; a < 10; ++a)
    for (int b = 0; b < 20; ++b) {
      const double st = sqrt(1 - gx[a] * gx[a]), ph = 2 * PI * b / 20;
      const double v[3] = {st * cos(ph), st * sin(ph), gx[a]};
      hf__mp_ylm_real(&lt, v, Y);
      for (int i = 0; i < 49; ++i)
        for (int j = 0; j < 49; ++j) Gram[49 * i + j] += gw[a] * 2 * PI / 20 * Y[i] * Y[j];
    }
  for (int i = 0; i < 49; ++i)
    for (int j = 0; j < 49; ++j) assert_true(fabs(Gram[49 * i + j] - (i == j)) < 1e-13);
  /* Legendre derivative vs finite differences */
  double P[49], dP[49], mP[49], Pp[49], dPp[49], mPp[49], Pm[49], dPm[49], mPm[49];
  const double th = 1.1, h = 1e-5;
  hf__mp_legendre(&lt, cos(th), sin(th), P, dP, mP);
  hf__mp_legendre(&lt, cos(th + h), sin(th + h), Pp, dPp, mPp);
  hf__mp_legendre(&lt, cos(th - h), sin(th - h), Pm, dPm, mPm);
  for (int n = 0; n <= L; ++n)
    for (int m = 0; m <= n; ++m) {
      const int k = n * (L + 1) + m;
      assert_true(fabs(dP[k] - (Pp[k] - Pm[k]) / (2 * h)) < 1e-8);
      assert_true(fabs(mP[k] - m * P[k] / sin(th)) < 1e-13);
    }
  /* frame: orthogonal, det 1, Q e = e_z, also for e = -e_z and e near -e_z */
  const double es[4][3] = {{0, 0, 1}, {0, 0, -1}, {1e-9, 0, -1}, {0.48, -0.6, 0.64}};
  for (int k = 0; k < 4; ++k) {
    double e[3] = {es[k][0], es[k][1], es[k][2]}, nr = sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]), Q[9];
    for (int i = 0; i < 3; ++i) e[i] /= nr;
    hf__mp_frame(e, Q);
    for (int i = 0; i < 3; ++i) {
      double qe = Q[3 * i] * e[0] + Q[3 * i + 1] * e[1] + Q[3 * i + 2] * e[2];
      assert_true(fabs(qe - (i == 2)) < 1e-14);
      for (int j = 0; j < 3; ++j) {
        double s = 0;
        for (int l = 0; l < 3; ++l) s += Q[3 * i + l] * Q[3 * j + l];
        assert_true(fabs(s - (i == j)) < 1e-14);
      }
    }
    const double det = Q[0] * (Q[4] * Q[8] - Q[5] * Q[7]) - Q[1] * (Q[3] * Q[8] - Q[5] * Q[6]) + Q[2] * (Q[3] * Q[7] - Q[4] * Q[6]);
    assert_true(fabs(det - 1) < 1e-14);
    /* Wigner: orthogonal, and rotates harmonics: Y(Q^T v) = D^T Y(v)... check sum_m' D[m][m'] Y_m'(Q^T v)... */
    double *D = malloc(sizeof(double) * hf__mp_wigner_size(L));
    assert_int_equal(hf__mp_wigner(mp, Q, D), HF_OK);
    size_t off = 0;
    double v[3] = {0.6, 0.0, 0.8}, qv[3], Yv[49], Yq[49];
    for (int i = 0; i < 3; ++i) qv[i] = Q[i] * v[0] + Q[3 + i] * v[1] + Q[6 + i] * v[2]; /* Q^T v */
    hf__mp_ylm_real(&lt, v, Yv);
    hf__mp_ylm_real(&lt, qv, Yq);
    for (int n = 1; n <= L; ++n) {
      const int w = 2 * n + 1;
      for (int i = 0; i < w; ++i) {
        for (int j = 0; j < w; ++j) {
          double s = 0;
          for (int l = 0; l < w; ++l) s += D[off + i * w + l] * D[off + j * w + l];
          assert_true(fabs(s - (i == j)) < 1e-13);
        }
        /* D[m][m'] = <Y_m, Y_m'(Q^T .)> => Y_m'(Q^T v) = sum_m D[m][m'] Y_m(v) */
        double s = 0;
        for (int l = 0; l < w; ++l) s += D[off + l * w + i] * Yv[n * n + l];
        assert_true(fabs(s - Yq[n * n + i]) < 1e-13);
      }
      off += (size_t)w * w;
    }
    free(D);
  }
  hf__mp_destroy(mp);
  /* Wigner matrices orthogonal at the highest order too */
  mp = make(HF__MP_LMAX);
  {
    double Q[9], e[3] = {0.48, -0.6, 0.64};
    hf__mp_frame(e, Q);
    double *D = malloc(sizeof(double) * hf__mp_wigner_size(HF__MP_LMAX));
    assert_int_equal(hf__mp_wigner(mp, Q, D), HF_OK);
    size_t off = 0;
    for (int n = 1; n <= HF__MP_LMAX; ++n) {
      const int w = 2 * n + 1;
      for (int i = 0; i < w; ++i)
        for (int j = 0; j < w; ++j) {
          double s = 0;
          for (int l = 0; l < w; ++l) s += D[off + i * w + l] * D[off + j * w + l];
          if (fabs(s - (i == j)) > 1e-12) fail_msg("Wigner n=%d not orthogonal: %.3e", n, fabs(s - (i == j)));
        }
      off += (size_t)w * w;
    }
    free(D);
  }
  hf__mp_destroy(mp);
}

/* ---------- Galerkin symmetry of the blocks: G_ji = G_ij^T, self blocks symmetric ---------- */
static void test_block_symmetry(void **state) {
  (void)state;
  const int L = 5;
  hf__mp *mp = make(L);
  const size_t NL = hf__mp_nunk(L);
  double *G = malloc(sizeof(double) * NL * NL), *H = malloc(sizeof(double) * NL * NL);
  const double e[3] = {0.48, -0.6, 0.64}, me[3] = {-0.48, 0.6, -0.64};
  assert_int_equal(hf__mp_pair_block(mp, 2.2, e, G), HF_OK);
  assert_int_equal(hf__mp_pair_block(mp, 2.2, me, H), HF_OK);
  double d = 0;
  for (size_t i = 0; i < NL; ++i)
    for (size_t j = 0; j < NL; ++j) d = fmax(d, fabs(G[i * NL + j] - H[j * NL + i]));
  assert_true(d < 1e-13 * maxabs(G, NL * NL));
  for (int n = 1; n <= L; ++n) {
    double S[9];
    hf__mp_self_block(n, S);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) assert_true(fabs(S[3 * i + j] - S[3 * j + i]) < 1e-15);
    assert_true(fabs(S[8] - 1.0 / (2 * n + 1)) < 1e-15); /* toroidal single-layer eigenvalue */
  }
  double S1[9];
  hf__mp_self_block(1, S1);
  assert_true(fabs(S1[0] - 2.0 / 3) < 1e-15 && fabs(S1[1]) < 1e-15); /* uniform density: u = 2f/3 */
  free(G); free(H);
  hf__mp_destroy(mp);
}

/* ---------- N spheres: symmetry, positivity, covariance, apply ---------- */
static double urand(unsigned *s) {
  *s = *s * 1103515245u + 12345u;
  return ((*s >> 8) & 0xffffff) / 16777216.0;
}

static void random_config(unsigned *seed, size_t n, double *x) {
  for (size_t i = 0; i < n; ++i) {
    for (int tries = 0;; ++tries) {
      for (int c = 0; c < 3; ++c) x[3 * i + c] = 6 * urand(seed) - 3;
      int ok = 1;
      for (size_t j = 0; j < i; ++j) {
        double d2 = 0;
        for (int c = 0; c < 3; ++c) d2 += (x[3 * i + c] - x[3 * j + c]) * (x[3 * i + c] - x[3 * j + c]);
        if (d2 < 2.05 * 2.05) ok = 0;
      }
      if (ok) break;
    }
  }
}

static void rotation_matrix(unsigned *seed, double R[9]) {
  double q[4], nq = 0;
  for (int k = 0; k < 4; ++k) { q[k] = urand(seed) - 0.5; nq += q[k] * q[k]; }
  nq = sqrt(nq);
  for (int k = 0; k < 4; ++k) q[k] /= nq;
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  const double M[9] = {1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
                       2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
                       2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)};
  memcpy(R, M, sizeof M);
}

static void test_nbody_invariants(void **state) {
  (void)state;
  unsigned seed = 12345;
  const int Ls[2] = {2, 4};
  for (int l = 0; l < 2; ++l) {
    hf__mp *mp = make(Ls[l]);
    for (size_t n = 3; n <= 5; ++n) {
      const size_t N6 = 6 * n;
      double x[15], y[15], R[9], t[3] = {1.5, -7.0, 0.25};
      double *M = malloc(sizeof(double) * N6 * N6), *M2 = malloc(sizeof(double) * N6 * N6), *W = malloc(sizeof(double) * N6 * N6);
      random_config(&seed, n, x);
      rotation_matrix(&seed, R);
      for (size_t i = 0; i < n; ++i)
        for (int a = 0; a < 3; ++a)
          y[3 * i + a] = R[3 * a] * x[3 * i] + R[3 * a + 1] * x[3 * i + 1] + R[3 * a + 2] * x[3 * i + 2] + t[a];
      assert_int_equal(hf__mp_grand(mp, n, x, M), HF_OK);
      assert_int_equal(hf__mp_grand(mp, n, y, M2), HF_OK);
      /* symmetric and positive definite */
      double eig[30];
      memcpy(W, M, sizeof(double) * N6 * N6);
      for (size_t i = 0; i < N6; ++i)
        for (size_t j = 0; j < N6; ++j) assert_true(fabs(M[i * N6 + j] - M[j * N6 + i]) < 1e-15);
      assert_int_equal(LAPACKE_dsyev(LAPACK_ROW_MAJOR, 'N', 'U', (lapack_int)N6, W, (lapack_int)N6, eig), 0);
      assert_true(eig[0] > 0);
      /* M(R x + t) = Rbig M(x) Rbig^T */
      double err = 0;
      for (size_t i = 0; i < 2 * n; ++i)
        for (size_t j = 0; j < 2 * n; ++j)
          for (int a = 0; a < 3; ++a)
            for (int b = 0; b < 3; ++b) {
              double s = 0;
              for (int c = 0; c < 3; ++c)
                for (int d = 0; d < 3; ++d) s += R[3 * a + c] * M[(3 * i + c) * N6 + 3 * j + d] * R[3 * b + d];
              err = fmax(err, fabs(s - M2[(3 * i + a) * N6 + 3 * j + b]));
            }
      if (err > 1e-13) fail_msg("covariance L=%d n=%zu: %.3e", Ls[l], n, err);
      /* permutation covariance: swap spheres 0 and 1 */
      double xs[15];
      memcpy(xs, x, sizeof(double) * 3 * n);
      for (int a = 0; a < 3; ++a) { xs[a] = x[3 + a]; xs[3 + a] = x[a]; }
      assert_int_equal(hf__mp_grand(mp, n, xs, M2), HF_OK);
      err = 0;
      for (size_t i = 0; i < N6; ++i)
        for (size_t j = 0; j < N6; ++j) {
          size_t pi = i < 6 ? i + 6 : (i < 12 ? i - 6 : i), pj = j < 6 ? j + 6 : (j < 12 ? j - 6 : j);
          err = fmax(err, fabs(M[i * N6 + j] - M2[pi * N6 + pj]));
        }
      assert_true(err < 1e-13);
      /* translational block and apply */
      const size_t N3 = 3 * n;
      double Mt[225], f[15], u[15];
      assert_int_equal(hf__mp_translational(mp, n, x, Mt), HF_OK);
      for (size_t i = 0; i < n; ++i)
        for (size_t j = 0; j < n; ++j)
          for (int a = 0; a < 3; ++a)
            for (int b = 0; b < 3; ++b) assert_true(fabs(Mt[(3 * i + a) * N3 + 3 * j + b] - M[(6 * i + a) * N6 + 6 * j + b]) < 1e-15);
      for (size_t i = 0; i < N3; ++i) f[i] = urand(&seed) - 0.5;
      assert_int_equal(hf__mp_apply(mp, n, x, f, u), HF_OK);
      for (size_t i = 0; i < N3; ++i) {
        double s = 0;
        for (size_t j = 0; j < N3; ++j) s += Mt[i * N3 + j] * f[j];
        assert_true(fabs(s - u[i]) < 1e-14);
      }
      free(M); free(M2); free(W);
    }
    hf__mp_destroy(mp);
  }
}

/* ---------- pair resistance = inverse of the two-sphere grand mobility ---------- */
static void test_pair_resistance(void **state) {
  (void)state;
  const int Ls[3] = {1, 3, 6};
  const double ss[3] = {2.0 + 1e-6, 2.1, 3.3};
  for (int l = 0; l < 3; ++l) {
    hf__mp *mp = make(Ls[l]);
    for (int k = 0; k < 3; ++k) {
      const double s = ss[k];
      double out[10], M[144];
      /* sphere 1 at the origin, sphere 2 on a tilted axis: read in the pair frame */
      const double e[3] = {0.0, 0.6, 0.8};
      double x[6] = {0, 0, 0, s * e[0], s * e[1], s * e[2]};
      assert_int_equal(hf__mp_pair_resistance(mp, s, out), HF_OK);
      assert_int_equal(hf__mp_grand(mp, 2, x, M), HF_OK);
      lapack_int ip[12];
      assert_int_equal(LAPACKE_dgetrf(LAPACK_ROW_MAJOR, 12, 12, M, 12, ip), 0);
      assert_int_equal(LAPACKE_dgetri(LAPACK_ROW_MAJOR, 12, M, 12, ip), 0);
      /* pair-frame basis: ez = e, ex = (1,0,0), ey = ez x ex */
      const double ez[3] = {e[0], e[1], e[2]}, ex[3] = {1, 0, 0};
      double ey[3];
      cross(ez, ex, ey);
      const double *b[3] = {ex, ey, ez};
      double Zf[12][12];
      for (int p = 0; p < 12; ++p)
        for (int q = 0; q < 12; ++q) {
          double sum = 0;
          for (int c = 0; c < 3; ++c)
            for (int d = 0; d < 3; ++d) sum += b[p % 3][c] * M[(3 * (p / 3) + c) * 12 + 3 * (q / 3) + d] * b[q % 3][d];
          Zf[p][q] = sum;
        }
      /* rows/cols: 0-2 F1/U1, 3-5 T1/W1, 6-8 F2/U2, 9-11 T2/W2 */
      const double ref[10] = {Zf[2][2] / (6 * PI), Zf[2][8] / (6 * PI), Zf[0][0] / (6 * PI), Zf[0][6] / (6 * PI),
                              -Zf[4][0] / (4 * PI), -Zf[4][6] / (4 * PI), Zf[5][5] / (8 * PI), Zf[5][11] / (8 * PI),
                              Zf[4][4] / (8 * PI), Zf[4][10] / (8 * PI)};
      for (int q = 0; q < 10; ++q)
        if (fabs(out[q] - ref[q]) > 1e-9 * fmax(1.0, fabs(ref[q])))
          fail_msg("pair resistance L=%d s=%g q=%d: %.12g vs %.12g", Ls[l], s, q, out[q], ref[q]);
      /* Y^B structure: T1 = 4 pi Y11B (U1 x e): the other component has the opposite sign */
      assert_true(fabs(Zf[3][1] / (4 * PI) - out[4]) < 1e-9 * fmax(1.0, fabs(out[4])));
    }
    hf__mp_destroy(mp);
  }
  /* large L at s = 3 converges to the Jeffrey-Onishi scalars (C3) */
  hf__mp *mp = make(10);
  double out[10];
  assert_int_equal(hf__mp_pair_resistance(mp, 3.0, out), HF_OK);
  const double jo[10] = {1.3684796, -0.6701750, 1.0921018, -0.2971759, -0.0567465, 0.1853881, 1.0019592, -0.0371454, 1.0179857, 0.0216647};
  for (int q = 0; q < 10; ++q)
    if (fabs(out[q] - jo[q]) > 1e-6) fail_msg("JO s=3 q=%d: %.8f vs %.7f", q, out[q], jo[q]);
  hf__mp_destroy(mp);
}

/* ---------- domain and argument errors ---------- */
static void test_errors(void **state) {
  (void)state;
  hf__mp *mp = NULL;
  assert_int_equal(hf__mp_create(&mp, 0), HF_EINVAL);
  assert_null(mp);
  assert_int_equal(hf__mp_create(&mp, HF__MP_LMAX + 1), HF_EINVAL);
  assert_int_equal(hf__mp_create(NULL, 3), HF_EINVAL);
  mp = make(3);
  double M[144], x[6] = {0, 0, 0, 1.999, 0, 0}, f[6] = {1, 0, 0, 0, 0, 0}, u[6], out[10];
  assert_int_equal(hf__mp_grand(mp, 2, x, M), HF_EDOMAIN);
  assert_non_null(strstr(hf__mp_message(mp), "overlap"));
  assert_int_equal(hf__mp_apply(mp, 2, x, f, u), HF_EDOMAIN);
  assert_int_equal(hf__mp_translational(mp, 2, x, M), HF_EDOMAIN);
  assert_int_equal(hf__mp_pair_resistance(mp, 1.5, out), HF_EDOMAIN);
  assert_int_equal(hf__mp_pair_resistance(mp, NAN, out), HF_EINVAL);
  x[3] = NAN;
  int st = hf__mp_grand(mp, 2, x, M);
  assert_true(st == HF_EINVAL || st == HF_EDOMAIN);
  x[3] = INFINITY;
  st = hf__mp_apply(mp, 2, x, f, u);
  assert_true(st == HF_EINVAL || st == HF_EDOMAIN);
  /* n = 0 is a no-op; near contact is finite and continuous */
  assert_int_equal(hf__mp_grand(mp, 0, x, M), HF_OK);
  assert_int_equal(hf__mp_apply(mp, 0, NULL, NULL, NULL), HF_OK);
  double v1[10], v2[10];
  pair_mobility(mp, 2.0 + 1e-6, v1);
  pair_mobility(mp, 2.0 + 2e-6, v2);
  for (int k = 0; k < 10; ++k) {
    assert_true(isfinite(v1[k]));
    assert_true(fabs(v1[k] - v2[k]) < 1e-5);
  }
  assert_int_equal(hf__mp_pair_resistance(mp, 2.0 + 1e-6, out), HF_OK);
  for (int k = 0; k < 10; ++k) assert_true(isfinite(out[k]));
  hf__mp_destroy(mp);
  hf__mp_destroy(NULL);
}

/* ---------- no heap traffic per evaluation once the handle is warmed up ---------- */
static void test_no_alloc(void **state) {
  (void)state;
#ifdef HAVE_MALLOC_COUNT
  hf__mp *mp = make(3);
  double x[12] = {0, 0, 0, 2.1, 0, 0, 4.0, 1.0, 0, 5.0, 2.9, 0.5}, f[12] = {1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 1};
  double M[576], Mt[144], u[12], out[10];
  for (int r = 0; r < 2; ++r) { /* warm-up: buffers, BLAS internals */
    assert_int_equal(hf__mp_grand(mp, 4, x, M), HF_OK);
    assert_int_equal(hf__mp_translational(mp, 4, x, Mt), HF_OK);
    assert_int_equal(hf__mp_apply(mp, 4, x, f, u), HF_OK);
    assert_int_equal(hf__mp_pair_resistance(mp, 2.3, out), HF_OK);
  }
  int st = 0;
  count_calls = 0;
  count_on = 1;
  for (int r = 0; r < 3; ++r) {
    x[0] += 1e-3;
    st |= hf__mp_grand(mp, 4, x, M);
    st |= hf__mp_translational(mp, 3, x, Mt); /* smaller n reuses the buffers */
    st |= hf__mp_apply(mp, 4, x, f, u);
    st |= hf__mp_pair_resistance(mp, 2.3 + r, out);
  }
  count_on = 0;
  assert_int_equal(st, HF_OK);
  /* OpenBLAS may allocate a few internal buffers on its own now and then (seen: 3
   * in a loaded run); an allocation in our code would show up in every one of the
   * 12 evaluations. */
  if (count_calls >= 12) fail_msg("%ld heap allocations in 12 warmed-up evaluations", (long)count_calls);
  hf__mp_destroy(mp);
#else
  skip();
#endif
}

int main(void) {
  const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_one_sphere),
    cmocka_unit_test(test_harmonics_rotations),
    cmocka_unit_test(test_block_symmetry),
    cmocka_unit_test(test_pair_block_bruteforce),
    cmocka_unit_test(test_coax_nodes),
    cmocka_unit_test(test_two_spheres_c1),
    cmocka_unit_test(test_rpy_l1),
    cmocka_unit_test(test_three_spheres_c5),
    cmocka_unit_test(test_rigid_chain_c6),
    cmocka_unit_test(test_nbody_invariants),
    cmocka_unit_test(test_pair_resistance),
    cmocka_unit_test(test_errors),
    cmocka_unit_test(test_no_alloc),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
