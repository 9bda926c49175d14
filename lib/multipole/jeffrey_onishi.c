/* Exact two-sphere resistance and mobility functions for equal spheres (Jeffrey & Onishi 1984),
 * and the 12x12 pair friction (Kim & Karrila 1991). Method and accuracy: docs/jeffrey-onishi.md.
 * No state: everything comes from the const tables of jo_tables.c. */
#include <math.h>
#include <stddef.h>
#include "internal/jeffrey_onishi.h"

/* Below this q^m (m even) the remaining series terms are negligible: the rho_m are O(1) for
 * small m and decay like m^-3. */
#define HF__JO_SERIES_EPS 1e-18

static void remainder_series(double s, double R[HF__JO_NFUNC])
{
  const double q = 2.0 / s, q2 = q * q;
  double acc[HF__JO_NFUNC] = {0};
  double pe = 1.0; /* q^(2i) */
  for (int i = 0; i < HF__JO_NRHO; i++) {
    const double po = pe * q;
    acc[HF__JO_X11A] += hf__jo_rho[HF__JO_X11A][i] * pe;
    acc[HF__JO_X12A] += hf__jo_rho[HF__JO_X12A][i] * po;
    acc[HF__JO_Y11A] += hf__jo_rho[HF__JO_Y11A][i] * pe;
    acc[HF__JO_Y12A] += hf__jo_rho[HF__JO_Y12A][i] * po;
    acc[HF__JO_Y11B] += hf__jo_rho[HF__JO_Y11B][i] * po;
    acc[HF__JO_Y12B] += hf__jo_rho[HF__JO_Y12B][i] * pe;
    acc[HF__JO_X11C] += hf__jo_rho[HF__JO_X11C][i] * pe;
    acc[HF__JO_X12C] += hf__jo_rho[HF__JO_X12C][i] * po;
    acc[HF__JO_Y11C] += hf__jo_rho[HF__JO_Y11C][i] * pe;
    acc[HF__JO_Y12C] += hf__jo_rho[HF__JO_Y12C][i] * po;
    pe *= q2;
    if (pe < HF__JO_SERIES_EPS) break;
  }
  for (int f = 0; f < HF__JO_NFUNC; f++) R[f] = acc[f];
}

/* Clenshaw summation of the Chebyshev interpolants on xi in [0, HF__JO_XI_SW]. */
static void remainder_near(double xi, double R[HF__JO_NFUNC])
{
  const double x = 2.0 * xi / HF__JO_XI_SW - 1.0, x2 = 2.0 * x;
  double b1[HF__JO_NFUNC] = {0}, b2[HF__JO_NFUNC] = {0};
  /* the ten recurrences are independent: run them side by side */
  for (int k = HF__JO_NCHEB - 1; k >= 1; k--)
    for (int f = 0; f < HF__JO_NFUNC; f++) {
      double b0 = hf__jo_cheb[f][k] + x2 * b1[f] - b2[f];
      b2[f] = b1[f];
      b1[f] = b0;
    }
  for (int f = 0; f < HF__JO_NFUNC; f++) R[f] = hf__jo_cheb[f][0] + x * b1[f] - b2[f];
}

int hf__jo_resistance_form(double s, int form, double out[HF__JO_NFUNC])
{
  if (out == NULL || form < 0 || form > 2) return HF_EINVAL;
  if (!isfinite(s) || !(s > 2.0)) return HF_EDOMAIN;
  const double xi = s - 2.0; /* exact for s < 4 */
  if (form == 0) form = (xi < HF__JO_XI_SW) ? 1 : 2;
  if (form == 1 && xi > HF__JO_XI_SW) return HF_EDOMAIN;
  double S[HF__JO_NFUNC], R[HF__JO_NFUNC];
  hf__jo_singular(s, S);
  if (form == 1)
    remainder_near(xi, R);
  else
    remainder_series(s, R);
  for (int f = 0; f < HF__JO_NFUNC; f++) out[f] = S[f] + R[f];
  return HF_OK;
}

int hf__jo_resistance(double s, double out[HF__JO_NFUNC])
{
  return hf__jo_resistance_form(s, 0, out);
}

/* The pair friction splits into independent modes (e = e_z):
 *   axial translation / rotation, symmetric (+) and antisymmetric (-): 1x1 each;
 *   transverse: (U1x = U2x, Omega1y = -Omega2y) and (U1x = -U2x, Omega1y = Omega2y): 2x2 each,
 *   [[6 pi a, -4 pi b], [-4 pi b, 8 pi c]] with a = Y11A +- Y12A, b = Y11B +- Y12B,
 *   c = Y11C -+ Y12C. Inverting them gives the mobility scalars in closed form. */
int hf__jo_mobility_from_resistance(const double r[HF__JO_NFUNC], double m[HF__JO_NFUNC])
{
  if (r == NULL || m == NULL) return HF_EINVAL;
  const double xap = r[HF__JO_X11A] + r[HF__JO_X12A], xam = r[HF__JO_X11A] - r[HF__JO_X12A];
  const double xcp = r[HF__JO_X11C] + r[HF__JO_X12C], xcm = r[HF__JO_X11C] - r[HF__JO_X12C];
  const double ap = r[HF__JO_Y11A] + r[HF__JO_Y12A], am = r[HF__JO_Y11A] - r[HF__JO_Y12A];
  const double bp = r[HF__JO_Y11B] + r[HF__JO_Y12B], bm = r[HF__JO_Y11B] - r[HF__JO_Y12B];
  const double cp = r[HF__JO_Y11C] + r[HF__JO_Y12C], cm = r[HF__JO_Y11C] - r[HF__JO_Y12C];
  const double dp = 3.0 * ap * cm - bp * bp, dm = 3.0 * am * cp - bm * bm;
  if (!(xap > 0.0 && xam > 0.0 && xcp > 0.0 && xcm > 0.0 && ap > 0.0 && am > 0.0 &&
        cp > 0.0 && cm > 0.0 && dp > 0.0 && dm > 0.0))
    return HF_EDOMAIN;
  const double sxa = 1.0 / xap, dxa = 1.0 / xam, sxc = 1.0 / xcp, dxc = 1.0 / xcm;
  const double sya = 3.0 * cm / dp, dya = 3.0 * cp / dm;  /* y11a + y12a, y11a - y12a */
  const double syb = -bp / dp, dyb = -bm / dm;             /* y11b + y12b, y11b - y12b */
  const double dyc = 3.0 * ap / dp, syc = 3.0 * am / dm;   /* y11c - y12c, y11c + y12c */
  m[HF__JO_X11A] = 0.5 * (sxa + dxa);
  m[HF__JO_X12A] = 0.5 * (sxa - dxa);
  m[HF__JO_Y11A] = 0.5 * (sya + dya);
  m[HF__JO_Y12A] = 0.5 * (sya - dya);
  m[HF__JO_Y11B] = 0.5 * (syb + dyb);
  m[HF__JO_Y12B] = 0.5 * (syb - dyb);
  m[HF__JO_X11C] = 0.5 * (sxc + dxc);
  m[HF__JO_X12C] = 0.5 * (sxc - dxc);
  m[HF__JO_Y11C] = 0.5 * (syc + dyc);
  m[HF__JO_Y12C] = 0.5 * (syc - dyc);
  return HF_OK;
}

int hf__jo_mobility(double s, double out[HF__JO_NFUNC])
{
  if (out == NULL) return HF_EINVAL;
  double r[HF__JO_NFUNC];
  int st = hf__jo_resistance(s, r);
  if (st != HF_OK) return st;
  return hf__jo_mobility_from_resistance(r, out);
}

void hf__pair_friction_matrix(const double sc[HF__JO_NFUNC], const double e[3], double Z[144])
{
  const double pi = 3.14159265358979323846;
  const double ka = 6.0 * pi, kb = 4.0 * pi, kc = 8.0 * pi;
  /* E v = v x e, E_ik = eps_ikl e_l */
  const double E[3][3] = {{0.0, e[2], -e[1]}, {-e[2], 0.0, e[0]}, {e[1], -e[0], 0.0}};
  double A11[3][3], A12[3][3], C11[3][3], C12[3][3], B11[3][3], B12[3][3];
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) {
      double p = e[i] * e[j], o = (i == j ? 1.0 : 0.0) - p;
      A11[i][j] = ka * (sc[HF__JO_X11A] * p + sc[HF__JO_Y11A] * o);
      A12[i][j] = ka * (sc[HF__JO_X12A] * p + sc[HF__JO_Y12A] * o);
      C11[i][j] = kc * (sc[HF__JO_X11C] * p + sc[HF__JO_Y11C] * o);
      C12[i][j] = kc * (sc[HF__JO_X12C] * p + sc[HF__JO_Y12C] * o);
      B11[i][j] = kb * sc[HF__JO_Y11B] * E[i][j];
      B12[i][j] = kb * sc[HF__JO_Y12B] * E[i][j];
    }
  /* Blocks (row block, column block) in the order (U1, W1, U2, W2) -> (F1, T1, F2, T2):
   * [[A11, B11^T, A12, B21^T], [B11, C11, B12, C12], [A12, B12^T, A11, B22^T], [B21, C12, B22, C11]]
   * with B22 = -B11, B21 = -B12. */
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) {
#define ZZ(I, J) Z[(size_t)(I) * 12 + (size_t)(J)]
      ZZ(i, j) = A11[i][j];
      ZZ(i, 3 + j) = B11[j][i];
      ZZ(i, 6 + j) = A12[i][j];
      ZZ(i, 9 + j) = -B12[j][i];
      ZZ(3 + i, j) = B11[i][j];
      ZZ(3 + i, 3 + j) = C11[i][j];
      ZZ(3 + i, 6 + j) = B12[i][j];
      ZZ(3 + i, 9 + j) = C12[i][j];
      ZZ(6 + i, j) = A12[i][j];
      ZZ(6 + i, 3 + j) = B12[j][i];
      ZZ(6 + i, 6 + j) = A11[i][j];
      ZZ(6 + i, 9 + j) = -B11[j][i];
      ZZ(9 + i, j) = -B12[i][j];
      ZZ(9 + i, 3 + j) = C12[i][j];
      ZZ(9 + i, 6 + j) = -B11[i][j];
      ZZ(9 + i, 9 + j) = C11[i][j];
#undef ZZ
    }
}
