/* Spherical building blocks of the Galerkin multipole method: Gauss-Legendre
 * nodes, real orthonormal Legendre factors and harmonics, radial profiles of
 * the exterior Lamb modes, the single-layer map force density -> Lamb
 * coefficients, and the pair frame. Formulas: multipole.md sections 2 and 4. */
#include <math.h>
#include <string.h>
#include "internal/galerkin.h"

#define PI_ 3.14159265358979323846

size_t hf__mp_nunk(int L) { return (size_t)(3 * L * (L + 2)); }

void hf__mp_gauss_legendre(int n, double *x, double *w) {
  /* Newton on P_n from the Chebyshev-like initial guess; symmetric fill. */
  for (int i = 0; i < (n + 1) / 2; ++i) {
    double z = cos(PI_ * (i + 0.75) / (n + 0.5)), dp = 1.0;
    for (int it = 0; it < 100; ++it) {
      double p0 = 1.0, p1 = z;
      for (int k = 2; k <= n; ++k) {
        double p2 = ((2 * k - 1) * z * p1 - (k - 1) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      if (n == 1) { p1 = z; p0 = 1.0; }
      dp = n * (z * p1 - p0) / (z * z - 1.0);
      double dz = p1 / dp;
      z -= dz;
      if (fabs(dz) < 1e-16) break;
    }
    /* recompute derivative at the converged node for the weight */
    double p0 = 1.0, p1 = z;
    for (int k = 2; k <= n; ++k) {
      double p2 = ((2 * k - 1) * z * p1 - (k - 1) * p0) / k;
      p0 = p1;
      p1 = p2;
    }
    dp = n * (z * p1 - p0) / (z * z - 1.0);
    x[i] = -z;
    x[n - 1 - i] = z;
    w[i] = w[n - 1 - i] = 2.0 / ((1.0 - z * z) * dp * dp);
  }
  if (n % 2 == 1) x[n / 2] = 0.0; /* exact centre node */
}

void hf__mp_legtab_init(hf__mp_legtab *t, int L) {
  const int s = L + 1;
  t->L = L;
  double pmm = 1.0 / sqrt(4.0 * PI_);
  for (int m = 0; m <= L; ++m) {
    if (m > 0) pmm *= sqrt((2.0 * m + 1.0) / (2.0 * m));
    t->pmm[m] = (m > 0 ? sqrt(2.0) : 1.0) * pmm; /* sqrt2 of the real harmonics folded in */
    t->p1[m] = sqrt(2.0 * m + 3.0);
    for (int n = 0; n <= L; ++n) {
      t->A[n * s + m] = t->B[n * s + m] = t->dc[n * s + m] = 0.0;
      if (n >= m + 2) {
        t->A[n * s + m] = sqrt((4.0 * n * n - 1.0) / ((double)n * n - (double)m * m));
        t->B[n * s + m] = sqrt(((n - 1.0) * (n - 1.0) - (double)m * m) / (4.0 * (n - 1.0) * (n - 1.0) - 1.0));
      }
      if (m < n) t->dc[n * s + m] = sqrt((double)(n - m) * (n + m + 1)) * (m == 0 ? sqrt(0.5) : 1.0);
    }
  }
}

/* Pt_n^m / y^m (real-harmonic normalisation, no CS phase): table q[n*(L+1)+m],
 * degrees n <= L (L <= t->L). */
static void legendre_q(const hf__mp_legtab *t, int L, double x, double *q) {
  const int s = t->L + 1;
  for (int m = 0; m <= L; ++m) {
    const double pmm = t->pmm[m];
    q[m * s + m] = pmm;
    if (m + 1 <= L) q[(m + 1) * s + m] = t->p1[m] * x * pmm;
    for (int n = m + 2; n <= L; ++n)
      q[n * s + m] = t->A[n * s + m] * (x * q[(n - 1) * s + m] - t->B[n * s + m] * q[(n - 2) * s + m]);
  }
}

void hf__mp_legendre(const hf__mp_legtab *t, double x, double y, double *P, double *dP, double *mPs) {
  const int L = t->L, s = L + 1;
  legendre_q(t, L, x, P);
  /* P <- y^m q ; mPs = m P / y */
  double ym = 1.0, iy = 1.0 / y, cot = x / y;
  for (int m = 0; m <= L; ++m) {
    const double fm = m * ym * iy;
    for (int n = m; n <= L; ++n) {
      const double q = P[n * s + m];
      P[n * s + m] = ym * q;
      mPs[n * s + m] = fm * q;
    }
    ym *= y;
  }
  /* dPt_n^m/dtheta = m cot(theta) Pt_n^m - sqrt((n-m)(n+m+1)) r_m Pt_n^{m+1} */
  for (int n = 0; n <= L; ++n) {
    for (int m = 0; m < n; ++m) dP[n * s + m] = m * cot * P[n * s + m] - t->dc[n * s + m] * P[n * s + m + 1];
    dP[n * s + n] = n * cot * P[n * s + n];
  }
}

void hf__mp_ylm_real(const hf__mp_legtab *t, const double u[3], double *Y) { hf__mp_ylm_real_n(t, t->L, u, Y); }

void hf__mp_ylm_real_n(const hf__mp_legtab *t, int L, const double u[3], double *Y) {
  double q[(HF__MP_LMAX + 1) * (HF__MP_LMAX + 1)];
  const int s = t->L + 1;
  legendre_q(t, L, u[2], q);
  double cr = 1.0, ci = 0.0; /* (x + i y)^m */
  for (int m = 0; m <= L; ++m) {
    for (int n = m; n <= L; ++n) {
      const double v = q[n * s + m];
      if (m == 0) {
        Y[n * n + n] = v;
      } else {
        Y[n * n + n + m] = v * cr;
        Y[n * n + n - m] = v * ci;
      }
    }
    const double tt = cr * u[0] - ci * u[1];
    ci = cr * u[1] + ci * u[0];
    cr = tt;
  }
}

void hf__mp_lamb_radial(int n, double rho, double ab[5]) {
  const double ir = 1.0 / rho;
  double rn = ir;
  for (int k = 1; k < n; ++k) rn *= ir;
  ab[0] = (n + 1.0) / (2.0 * (2.0 * n - 1.0)) * rn;
  ab[1] = (2.0 - n) / (2.0 * n * (2.0 * n - 1.0)) * rn;
  ab[2] = -(n + 1.0) * rn * ir * ir;
  ab[3] = rn * ir * ir;
  ab[4] = -rn * ir;
}

/* 2x2 inverse helper */
static void inv2(const double a[4], double b[4]) {
  double det = a[0] * a[3] - a[1] * a[2];
  b[0] = a[3] / det;
  b[1] = -a[1] / det;
  b[2] = -a[2] / det;
  b[3] = a[0] / det;
}
static void mul2(const double a[4], const double b[4], double c[4]) {
  c[0] = a[0] * b[0] + a[1] * b[2];
  c[1] = a[0] * b[1] + a[1] * b[3];
  c[2] = a[2] * b[0] + a[3] * b[2];
  c[3] = a[2] * b[1] + a[3] * b[3];
}

void hf__mp_force_to_lamb(int n, double C[9]) {
  /* Continuity of velocity across r = 1 (exterior modes = interior regular
   * modes) and traction jump t_out - t_in = -f; rows Y, Psi; columns P, D. */
  const double dn = n;
  const double al = (dn + 1) / (2 * (2 * dn - 1)), be = (2 - dn) / (2 * dn * (2 * dn - 1));
  const double Me[4] = {al, -(dn + 1), be, 1.0};
  const double Mr[4] = {dn / (2 * (2 * dn + 3)), dn, (dn + 3) / (2 * (dn + 1) * (2 * dn + 3)), 1.0};
  const double Te[4] = {-1 - 2 * dn * al, 2 * (dn + 1) * (dn + 2), al - (dn + 1) * be, -2 * (dn + 2)};
  const double Tr[4] = {-1 + dn * (dn + 1) / (2 * dn + 3), 2 * dn * (dn - 1),
                        dn * (dn + 2) / ((dn + 1) * (2 * dn + 3)), 2 * (dn - 1)};
  double Mri[4], X[4], Y[4], J[4], Ji[4];
  inv2(Mr, Mri);
  mul2(Mri, Me, X); /* interior coefficients per exterior coefficient */
  mul2(Tr, X, Y);
  for (int k = 0; k < 4; ++k) J[k] = Te[k] - Y[k];
  inv2(J, Ji);
  memset(C, 0, 9 * sizeof(double));
  C[0] = -Ji[0];
  C[1] = -Ji[1];
  C[3] = -Ji[2];
  C[4] = -Ji[3];
  /* R family: (n+2) s + (n-1) s = -f^Phi */
  C[8] = -1.0 / (2 * dn + 1);
}

void hf__mp_frame(const double e[3], double Q[9]) {
  /* Rodrigues rotation taking e to e_z; for e_z component < 0 first flip by
   * diag(1,-1,-1) (a rotation by pi about x) to stay away from the antipode. */
  double f[3] = {e[0], e[1], e[2]}, F[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  if (e[2] < 0) {
    f[1] = -e[1];
    f[2] = -e[2];
    F[4] = -1;
    F[8] = -1;
  }
  /* v = f x e_z = (f_y, -f_x, 0), c = f_z; R = I + [v]x + [v]x^2/(1+c) */
  double vx = f[1], vy = -f[0], c = f[2], k = 1.0 / (1.0 + c);
  double R[9] = {1 - k * vy * vy, k * vx * vy, vy,
                 k * vx * vy, 1 - k * vx * vx, -vx,
                 -vy, vx, 1 - k * (vx * vx + vy * vy)};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      double s = 0;
      for (int l = 0; l < 3; ++l) s += R[3 * i + l] * F[3 * l + j];
      Q[3 * i + j] = s;
    }
}
