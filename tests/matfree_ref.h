/* Dense references for the matrix-free tests and benchmark: the lubrication
 * corrections as the dense evaluator builds them (exact minus order-L pair
 * resistance, no taper) and the dense corrected solve (I + M_L Delta) v = M_L F,
 * one LU, as lib/mobility/multipole.c does. Internal API. */
#ifndef HF_TEST_MATFREE_REF_H
#define HF_TEST_MATFREE_REF_H

#include <lapacke.h>
#include <math.h>
#include <stdlib.h>

#include "internal/galerkin.h"
#include "internal/jeffrey_onishi.h"

typedef struct lub {
  size_t n, cap, *i, *j;
  double *d;
} lub;

static inline int lub_pairs(hf__mp *mp, size_t n, const double *x, double smax, lub *l) {
  l->n = 0;
  for (size_t i = 0; i < n; ++i)
    for (size_t j = i + 1; j < n; ++j) {
      const double d[3] = {x[3 * j] - x[3 * i], x[3 * j + 1] - x[3 * i + 1], x[3 * j + 2] - x[3 * i + 2]};
      const double s = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      if (s >= smax) continue;
      if (l->n == l->cap) {
        l->cap = l->cap ? 2 * l->cap : 256;
        l->i = realloc(l->i, l->cap * sizeof *l->i);
        l->j = realloc(l->j, l->cap * sizeof *l->j);
        l->d = realloc(l->d, 144 * l->cap * sizeof *l->d);
        if (!l->i || !l->j || !l->d) return -1;
      }
      double ex[10], ml[10], dl[10];
      if (hf__jo_resistance(s, ex) || hf__mp_pair_resistance(mp, s, ml)) return -1;
      for (int k = 0; k < 10; ++k) dl[k] = ex[k] - ml[k];
      const double e[3] = {d[0] / s, d[1] / s, d[2] / s};
      hf__pair_friction_matrix(dl, e, l->d + 144 * l->n);
      l->i[l->n] = i;
      l->j[l->n] = j;
      l->n++;
    }
  return 0;
}

static inline int dense_lub(hf__mp *mp, size_t n, const double *x, const lub *l, const double *f, double *u) {
  const size_t N6 = 6 * n;
  double *M = malloc(N6 * N6 * sizeof *M), *A = calloc(N6 * N6, sizeof *A), *v = calloc(N6, sizeof *v);
  lapack_int *ip = malloc(N6 * sizeof *ip);
  if (!M || !A || !v || !ip || hf__mp_grand(mp, n, x, M)) return -1;
  for (size_t k = 0; k < N6; ++k) A[k * N6 + k] = 1.0;
  for (size_t q = 0; q < l->n; ++q) {
    const size_t b[2] = {6 * l->i[q], 6 * l->j[q]};
    const double *D = l->d + 144 * q;
    for (size_t r = 0; r < N6; ++r)
      for (int c = 0; c < 12; ++c) {
        double s = 0.0;
        for (int k = 0; k < 12; ++k) s += M[r * N6 + b[k / 6] + k % 6] * D[12 * k + c];
        A[r * N6 + b[c / 6] + c % 6] += s;
      }
  }
  for (size_t r = 0; r < N6; ++r)
    for (size_t j = 0; j < n; ++j)
      for (int a = 0; a < 3; ++a) v[r] += M[r * N6 + 6 * j + a] * f[3 * j + a];
  if (LAPACKE_dgesv(LAPACK_ROW_MAJOR, (lapack_int)N6, 1, A, (lapack_int)N6, ip, v, 1)) return -1;
  for (size_t j = 0; j < n; ++j)
    for (int a = 0; a < 3; ++a) u[3 * j + a] = v[6 * j + a];
  free(M);
  free(A);
  free(v);
  free(ip);
  return 0;
}

static inline void lub_free(lub *l) {
  free(l->i);
  free(l->j);
  free(l->d);
}

#endif
