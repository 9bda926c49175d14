/* Private layout of the Galerkin multipole handle, shared by galerkin*.c only. */
#ifndef HF_MULTIPOLE_GALERKIN_IMPL_H
#define HF_MULTIPOLE_GALERKIN_IMPL_H

#include <stddef.h>
#include "internal/galerkin.h"

#define HF__MP_NCACHE 8
#define HF__MP_NSET 1 /* coaxial blocks kept, keyed by exact distance */

struct hf__mp {
  int L;
  size_t NL;          /* unknowns per sphere */
  char msg[256];
  /* coaxial 1-D quadrature (docs/multipole-core.md) */
  int nq[HF__MP_NSET];
  double *qx[HF__MP_NSET], *qy[HF__MP_NSET], *qw[HF__MP_NSET];
  int kdim[HF__MP_LMAX + 1];      /* sector size of order m: 3 (L - max(1,m) + 1) */
  size_t koff[HF__MP_LMAX + 2];   /* offsets of the sector blocks K_m */
  double *test[HF__MP_NSET];                /* per m: (3 nq) x kdim[m] test amplitudes, weighted */
  size_t toff[HF__MP_NSET][HF__MP_LMAX + 2];
  double *src;                   /* (3 nq) x kdim max, per-distance workspace */
  double *leg;                   /* (3 (L+1)^2 + 8) nq Legendre/node workspace */
  hf__mp_legtab lt;
  double Chat[HF__MP_LMAX + 1][9]; /* Lamb coefficients of the unit f-basis densities */
  double self[HF__MP_LMAX + 1][9]; /* self block per degree */
  /* exact representation of the coaxial blocks: entry (m; n', n) =
   * u^(n + n' - 1) (c0 + c1 u + c2 u^2 + c3 u^3), u = 2/D (addition theorem:
   * finite Laurent polynomials in D), fitted once from the quadrature */
  int poly;                      /* 1: evaluate K from kpoly, 0: quadrature (tests) */
  double *kpoly;                 /* 4 x koff[L+1] */
  unsigned char *kpow;           /* koff[L+1]: the power n + n' - 1 of u of each entry */
  double *kbuf;                  /* koff[L+1] evaluation buffer */
  /* cache of coaxial blocks (quadrature mode) */
  double cache_d[HF__MP_NCACHE];
  int cache_m[HF__MP_NCACHE];    /* highest order stored (-1: empty) */
  double *cache_K;               /* HF__MP_NCACHE x koff[L+1] */
  int cache_next;
  /* Wigner matrices by interpolation: for degree n the 2n+1 points v_k (at
   * offset n^2 - 1 of wu) and the inverse of Y_n(v_k) (at wigner offset) */
  double *wu;                    /* 3 x L(L+2) point directions */
  double *wyi;                   /* inverses, layout of the Wigner matrices */
  double *wr;                    /* (2L+1) x (L+1)^2 workspace */
  double *D;                     /* Wigner matrices, hf__mp_wigner_size */
  double *Z, *P;                 /* NL x NL pair workspaces */
  /* index map of local unknowns (hf__mp_idx order): kind 0 = h (sub = h number,
   * numbered in hf__mp_cidx order), 1 = force, 2 = torque (sub = xyz) */
  int *kind, *sub;
  /* N-body workspace, grown with n */
  size_t cap_n;
  double *A;                     /* nt x nt column-major Galerkin matrix (lower triangle), h first then g */
  double *vec;                   /* 2 nt */
  double *S;                     /* 2 (6n)^2: Schur complement and its factor */
};

/* Coaxial sector blocks K_m (m = 0..mmax) for centre distance D into K (layout koff);
 * returns a pointer to cached storage valid until the next call. */
const double *hf__mp_coax(hf__mp *mp, double D, int mmax);
/* Same into the caller's K, from the polynomial form (mp->poly only); touches
 * no workspace of mp, so threads may call it at once. */
void hf__mp_coax_into(const hf__mp *mp, double D, int mmax, double *K);
/* Wigner matrices of the rotation Q (hf__mp_wigner) with the caller's workspace
 * wr of HF__MP_WR_SIZE(L) doubles; touches no workspace of mp. */
#define HF__MP_WR_SIZE(L) ((size_t)(2 * (L) + 1) * (size_t)(2 * (L) + 1 + ((L) + 1) * ((L) + 1)))
int hf__mp_wigner_ws(const hf__mp *mp, const double Q[9], double *D, double *wr);

/* Set-up steps and kernels shared by galerkin.c and galerkin_coax.c. */
void hf__mp_chat(int n, double Ch[9]);              /* Lamb coefficients of the unit densities */
void hf__mp_init_tables(hf__mp *mp, int set);       /* test-function tables of a node set */
int hf__mp_fit_coax(hf__mp *mp);                    /* polynomial form of the coaxial blocks */
int hf__mp_init_wigner(hf__mp *mp);                 /* interpolation points of the Wigner matrices */
void hf__mp_rotate_block(hf__mp *mp, const double *K, const double *D, double *G);

/* Column order of the raw pair blocks: (n, f, m), contiguous in m. */
static inline size_t hf__mp_cidx(int n, int m, int f) {
  return (size_t)(3 * (n * n - 1) + f * (2 * n + 1) + (m + n));
}
/* Raw pair block: rows in hf__mp_idx order, columns in hf__mp_cidx order. */
void hf__mp_pair_block_raw(hf__mp *mp, double dist, const double e[3], double *G);

#endif
