/* Private layout of the Galerkin multipole handle, shared by galerkin*.c only. */
#ifndef HF_MULTIPOLE_GALERKIN_IMPL_H
#define HF_MULTIPOLE_GALERKIN_IMPL_H

#include <stddef.h>
#include "internal/multipole.h"

#define HF__MP_NCACHE 8
#define HF__MP_NSET 4 /* coaxial blocks kept, keyed by exact distance */

struct hf__mp {
  int L;
  size_t NL;          /* unknowns per sphere */
  char msg[256];
  /* coaxial 1-D quadrature (multipole.md 4.3): node sets by distance band
   * (D < 2.5, < 4, < 6, >= 6); the error decays geometrically in nq - L at a
   * rate growing with D (Bernstein ellipse parameter = D) */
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
  double *kbuf;                  /* koff[L+1] evaluation buffer */
  /* cache of coaxial blocks (quadrature mode) */
  double cache_d[HF__MP_NCACHE];
  int cache_m[HF__MP_NCACHE];    /* highest order stored (-1: empty) */
  double *cache_K;               /* HF__MP_NCACHE x koff[L+1] */
  int cache_next;
  /* exact quadrature for Wigner matrices (multipole.md 4.2) */
  int nw;
  double *wu;                    /* 3 x nw node directions */
  double *wy;                    /* nw x (L+1)^2: w_k Y(u_k) */
  double *wr;                    /* nw x (L+1)^2: Y(Q^T u_k), workspace */
  double *D;                     /* Wigner matrices, hf__mp_wigner_size */
  double *Z, *P;                 /* NL x NL pair workspaces */
  /* index map of local unknowns: kind 0 = h (sub = h number), 1 = force, 2 = torque (sub = xyz) */
  int *kind, *sub;
  /* N-body workspace, grown with n */
  size_t cap_n;
  double *A;                     /* nt x nt column-major Galerkin matrix, h first then g */
  double *vec;                   /* 2 nt */
};

/* Coaxial sector blocks K_m (m = 0..mmax) for centre distance D into K (layout koff);
 * returns a pointer to cached storage valid until the next call. */
const double *hf__mp_coax(hf__mp *mp, double D, int mmax);

#endif
