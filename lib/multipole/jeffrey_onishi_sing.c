/* Singular parts of the equal-sphere Jeffrey-Onishi resistance functions.
 * Shared by the evaluator and the table generator (which must not depend on the tables).
 *
 * With q = 2/s, t = 1 - q^2, l1 = ln t, l2 = ln((1+q)/(1-q)) = ln((s+2)/(s-2)), each function is
 * S_f = sum_b w[f][b] B_b(q) with the basis below; the weights are the exact rational
 * lubrication coefficients of Jeffrey & Onishi (1984) for lambda = 1.
 * Polynomial parts of the lubrication forms are left to the regular remainder. */
#include <math.h>
#include "internal/jeffrey_onishi.h"

enum { B_POLE_E, B_POLE_O, B_L1, B_TL1, B_L2, B_TL2, B_QL2, B_QL1, NB };

static const double W[HF__JO_NFUNC][NB] = {
  /* X11A = 1/(4t) - 9/40 l1 - 3/112 t l1 */
  [HF__JO_X11A] = {[B_POLE_E] = 0.25, [B_L1] = -9.0 / 40.0, [B_TL1] = -3.0 / 112.0},
  /* X12A = -(q/(4t) + 9/40 l2 + 3/112 t l2) */
  [HF__JO_X12A] = {[B_POLE_O] = -0.25, [B_L2] = -9.0 / 40.0, [B_TL2] = -3.0 / 112.0},
  [HF__JO_Y11A] = {[B_L1] = -1.0 / 6.0},
  [HF__JO_Y12A] = {[B_L2] = -1.0 / 6.0},
  [HF__JO_Y11B] = {[B_L2] = -0.25, [B_TL2] = -0.125},
  [HF__JO_Y12B] = {[B_L1] = -0.25, [B_TL1] = -0.125},
  /* X11C = (l1/2 + l2/s)/2, X12C = (l2/2 + l1/s)/2 (the -1/s of JO goes to the remainder) */
  [HF__JO_X11C] = {[B_L1] = 0.25, [B_QL2] = 0.25},
  [HF__JO_X12C] = {[B_L2] = 0.25, [B_QL1] = 0.25},
  [HF__JO_Y11C] = {[B_L1] = -0.2, [B_TL1] = -47.0 / 250.0},
  [HF__JO_Y12C] = {[B_L2] = 1.0 / 20.0, [B_TL2] = 31.0 / 500.0},
};

int hf__jo_parity(int f)
{
  /* 11-functions of A and C, and Y12B, carry even powers; the others odd ones. */
  switch (f) {
  case HF__JO_X11A: case HF__JO_Y11A: case HF__JO_Y12B: case HF__JO_X11C: case HF__JO_Y11C:
    return 0;
  default:
    return 1;
  }
}

/* Coefficient of q^m in basis function b. */
static double basis_coef(int b, int m)
{
  double dm = (double)m;
  switch (b) {
  case B_POLE_E: return (m % 2 == 0) ? 1.0 : 0.0;                 /* 1/t */
  case B_POLE_O: return (m % 2 == 1) ? 1.0 : 0.0;                 /* q/t */
  case B_L1: return (m % 2 == 0 && m >= 2) ? -2.0 / dm : 0.0;     /* ln(1-q^2) */
  case B_TL1:                                                     /* (1-q^2) ln(1-q^2) */
    if (m % 2 != 0 || m < 2) return 0.0;
    return m == 2 ? -1.0 : 4.0 / (dm * (dm - 2.0));
  case B_L2: return (m % 2 == 1) ? 2.0 / dm : 0.0;                /* ln((1+q)/(1-q)) */
  case B_TL2:                                                     /* (1-q^2) l2 */
    if (m % 2 != 1) return 0.0;
    return m == 1 ? 2.0 : 2.0 / dm - 2.0 / (dm - 2.0);
  case B_QL2: return (m % 2 == 0 && m >= 2) ? 2.0 / (dm - 1.0) : 0.0; /* q l2 */
  case B_QL1: return (m % 2 == 1 && m >= 3) ? -2.0 / (dm - 1.0) : 0.0; /* q l1 */
  default: return 0.0;
  }
}

double hf__jo_singular_coef(int f, int m)
{
  if (f < 0 || f >= HF__JO_NFUNC || m < 0) return 0.0;
  double c = 0.0;
  for (int b = 0; b < NB; b++)
    if (W[f][b] != 0.0) c += W[f][b] * basis_coef(b, m);
  return c;
}

void hf__jo_singular(double s, double out[HF__JO_NFUNC])
{
  /* xi = s - 2 is exact (Sterbenz) near contact; build t, 1/t, l1, l2 from it without
   * cancellation. */
  double xi = s - 2.0, q = 2.0 / s;
  double t = (s < 3.0) ? xi * (s + 2.0) / (s * s) : 1.0 - q * q;
  double l1 = (s < 3.0) ? log(t) : log1p(-q * q);
  double l2 = log1p(4.0 / xi);
  double B[NB];
  B[B_POLE_E] = 1.0 / t;
  B[B_POLE_O] = q / t;
  B[B_L1] = l1;
  B[B_TL1] = t * l1;
  B[B_L2] = l2;
  B[B_TL2] = t * l2;
  B[B_QL2] = q * l2;
  B[B_QL1] = q * l1;
  for (int f = 0; f < HF__JO_NFUNC; f++) {
    double v = 0.0;
    for (int b = 0; b < NB; b++) v += W[f][b] * B[b];
    out[f] = v;
  }
}
