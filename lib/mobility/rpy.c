/* Rotne–Prager–Yamakawa mobility of equal spheres (with the overlap form for
 * r < 2a, which keeps the matrix positive definite). LAPACK-free. */
#include <math.h>
#include <stdlib.h>

#include "internal/mobility_impl.h"

void hf__rpy_block(const double *r, double a, double mu0, double *out, size_t stride) {
  const double d2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
  const double d = sqrt(d2);
  double c_iso, c_rr; /* M = mu0 [c_iso I + c_rr rhat rhat] */
  if (d >= 2.0 * a) {
    /* 1/(8 pi eta r) [(1 + 2a²/3r²) I + (1 - 2a²/r²) rr] = mu0 (3a/4r) [...] */
    const double s = 0.75 * a / d, q = a * a / d2;
    c_iso = s * (1.0 + 2.0 * q / 3.0);
    c_rr = s * (1.0 - 2.0 * q);
  } else {
    c_iso = 1.0 - 9.0 * d / (32.0 * a);
    c_rr = 3.0 * d / (32.0 * a);
  }
  double e[3] = {0, 0, 0};
  if (d > 0.0)
    for (int k = 0; k < 3; k++) e[k] = r[k] / d;
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++)
      out[i * stride + j] = mu0 * ((i == j ? c_iso : 0.0) + c_rr * (e[i] * e[j])); /* exactly symmetric */
}

/* Rows i of the pair sum, j > i, in structure-of-arrays form: one
 * branch-free loop (both RPY forms computed, the right one selected) that the
 * compiler vectorises; u_j is updated in the same pass (the pair block is
 * symmetric and even in r), the u_i sums go through tx, ty, tz so that no
 * floating-point reduction blocks the vectorisation. Per pair:
 * u_i += A f_j + B r (r . f_j), u_j += A f_i + B r (r . f_i) in units of mu0. */
static void rpy_row(size_t i, size_t n, double a, const double *restrict X, const double *restrict Y,
                    const double *restrict Z, const double *restrict FX, const double *restrict FY,
                    const double *restrict FZ, double *restrict UX, double *restrict UY, double *restrict UZ,
                    double *restrict tx, double *restrict ty, double *restrict tz) {
  const double xi = X[i], yi = Y[i], zi = Z[i], fxi = FX[i], fyi = FY[i], fzi = FZ[i];
  const double four_a2 = 4.0 * a * a, a2 = a * a, near_b = 3.0 / (32.0 * a), near_a = 9.0 / (32.0 * a);
  for (size_t j = i + 1; j < n; j++) {
    const double dx = xi - X[j], dy = yi - Y[j], dz = zi - Z[j];
    const double d2 = dx * dx + dy * dy + dz * dz;
    const double d = sqrt(d2);
    const double dsafe = d2 > 0.0 ? d : 1.0; /* coincident beads: B = 0 below */
    const double inv = 1.0 / dsafe, inv2 = inv * inv;
    const double s = 0.75 * a * inv, q = a2 * inv2;
    const double Af = s * (1.0 + (2.0 / 3.0) * q), Bf = s * (1.0 - 2.0 * q) * inv2;
    const double An = 1.0 - near_a * d, Bn = d2 > 0.0 ? near_b * inv : 0.0;
    const double A = d2 >= four_a2 ? Af : An, B = d2 >= four_a2 ? Bf : Bn;
    const double rfj = dx * FX[j] + dy * FY[j] + dz * FZ[j], rfi = dx * fxi + dy * fyi + dz * fzi;
    tx[j] = A * FX[j] + B * dx * rfj;
    ty[j] = A * FY[j] + B * dy * rfj;
    tz[j] = A * FZ[j] + B * dz * rfj;
    UX[j] += A * fxi + B * dx * rfi;
    UY[j] += A * fyi + B * dy * rfi;
    UZ[j] += A * fzi + B * dz * rfi;
  }
  double sx[4] = {0, 0, 0, 0}, sy[4] = {0, 0, 0, 0}, sz[4] = {0, 0, 0, 0};
  size_t j = i + 1;
  for (; j + 4 <= n; j += 4)
    for (int k = 0; k < 4; k++) {
      sx[k] += tx[j + k];
      sy[k] += ty[j + k];
      sz[k] += tz[j + k];
    }
  for (; j < n; j++) {
    sx[0] += tx[j];
    sy[0] += ty[j];
    sz[0] += tz[j];
  }
  UX[i] += (sx[0] + sx[1]) + (sx[2] + sx[3]);
  UY[i] += (sy[0] + sy[1]) + (sy[2] + sy[3]);
  UZ[i] += (sz[0] + sz[1]) + (sz[2] + sz[3]);
}

static int rpy_apply(hf_mobility *m, void *impl, size_t n, const double *x, const double *f, double *u) {
  (void)impl;
  const double a = m->radius, mu0 = 1.0 / (6.0 * HF_PI * m->viscosity * a);
  double *w = malloc(12 * n * sizeof *w);
  if (w == NULL && n > 0) return hf__fail(&m->err, HF_ENOMEM, "rp: cannot allocate work space for %zu beads", n);
  double *X = w, *Y = X + n, *Z = Y + n, *FX = Z + n, *FY = FX + n, *FZ = FY + n, *UX = FZ + n, *UY = UX + n,
         *UZ = UY + n, *tx = UZ + n, *ty = tx + n, *tz = ty + n;
  for (size_t i = 0; i < n; i++) {
    X[i] = x[3 * i];
    Y[i] = x[3 * i + 1];
    Z[i] = x[3 * i + 2];
    UX[i] = FX[i] = f[3 * i];
    UY[i] = FY[i] = f[3 * i + 1];
    UZ[i] = FZ[i] = f[3 * i + 2];
  }
  for (size_t i = 0; i + 1 < n; i++) rpy_row(i, n, a, X, Y, Z, FX, FY, FZ, UX, UY, UZ, tx, ty, tz);
  for (size_t i = 0; i < n; i++) {
    u[3 * i] = mu0 * UX[i];
    u[3 * i + 1] = mu0 * UY[i];
    u[3 * i + 2] = mu0 * UZ[i];
  }
  free(w);
  return HF_OK;
}

static int rpy_matrix(hf_mobility *m, void *impl, size_t n, const double *x, double *mat) {
  (void)impl;
  const double a = m->radius, mu0 = 1.0 / (6.0 * HF_PI * m->viscosity * a);
  const size_t ld = 3 * n;
  for (size_t i = 0; i < n; i++) {
    for (size_t j = 0; j < n; j++) {
      double *blk = mat + 3 * i * ld + 3 * j;
      if (i == j) {
        for (int p = 0; p < 3; p++)
          for (int q = 0; q < 3; q++) blk[p * ld + q] = p == q ? mu0 : 0.0;
      } else {
        const double r[3] = {x[3 * i] - x[3 * j], x[3 * i + 1] - x[3 * j + 1],
                             x[3 * i + 2] - x[3 * j + 2]};
        hf__rpy_block(r, a, mu0, blk, ld);
      }
    }
  }
  return HF_OK;
}

/* translational only: no grand mobility (HF_ENOTSUP) */
const hf_mobility_ops hf__rpy_ops = {HF_MOBILITY_OPS_VERSION, sizeof(hf_mobility_ops), "rp",
                                     HF_MOBILITY_TRANSLATION_INVARIANT, rpy_apply, rpy_matrix, NULL, NULL, NULL};
