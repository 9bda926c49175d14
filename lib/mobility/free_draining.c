/* Free draining: every bead moves with its own Stokes drag, M = I/(6 pi eta a).
 * The baseline that shows what hydrodynamic interactions change. */
#include <string.h>

#include "internal/mobility_impl.h"

static int free_apply(hf_mobility *m, void *impl, size_t n, const double *x, const double *f, double *u) {
  (void)x, (void)impl;
  const double mu0 = 1.0 / (6.0 * HF_PI * m->viscosity * m->radius);
  for (size_t i = 0; i < 3 * n; i++) u[i] = mu0 * f[i];
  return HF_OK;
}

static int free_matrix(hf_mobility *m, void *impl, size_t n, const double *x, double *mat) {
  (void)x, (void)impl;
  const double mu0 = 1.0 / (6.0 * HF_PI * m->viscosity * m->radius);
  memset(mat, 0, 9 * n * n * sizeof *mat);
  for (size_t i = 0; i < 3 * n; i++) mat[i * 3 * n + i] = mu0;
  return HF_OK;
}

static int free_grand(hf_mobility *m, void *impl, size_t n, const double *x, double *mat) {
  (void)x, (void)impl;
  const double a = m->radius, eta = m->viscosity;
  memset(mat, 0, 36 * n * n * sizeof *mat);
  for (size_t i = 0; i < 6 * n; i++)
    mat[i * 6 * n + i] = (i % 6) < 3 ? 1.0 / (6.0 * HF_PI * eta * a) : 1.0 / (8.0 * HF_PI * eta * a * a * a);
  return HF_OK;
}

const hf_mobility_ops hf__free_ops = {HF_MOBILITY_OPS_VERSION, sizeof(hf_mobility_ops), "free",
                                      HF_MOBILITY_CONSTANT | HF_MOBILITY_TRANSLATION_INVARIANT,
                                      free_apply, free_matrix, free_grand, NULL, NULL};
