/* Rotne–Prager–Yamakawa mobility of equal spheres (with the overlap form for
 * r < 2a, which keeps the matrix positive definite). LAPACK-free. */
#include <math.h>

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

static int rpy_apply(hf_mobility *m, void *impl, size_t n, const double *x, const double *f, double *u) {
  (void)impl;
  const double a = m->radius, mu0 = 1.0 / (6.0 * HF_PI * m->viscosity * a);
  for (size_t i = 0; i < 3 * n; i++) u[i] = mu0 * f[i];
  for (size_t i = 0; i < n; i++)
    for (size_t j = i + 1; j < n; j++) {
      const double r[3] = {x[3 * i] - x[3 * j], x[3 * i + 1] - x[3 * j + 1],
                           x[3 * i + 2] - x[3 * j + 2]};
      double B[9];
      hf__rpy_block(r, a, mu0, B, 3);
      /* B is symmetric and even in r: the same block acts both ways. */
      for (int p = 0; p < 3; p++)
        for (int q = 0; q < 3; q++) {
          u[3 * i + p] += B[3 * p + q] * f[3 * j + q];
          u[3 * j + p] += B[3 * p + q] * f[3 * i + q];
        }
    }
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
