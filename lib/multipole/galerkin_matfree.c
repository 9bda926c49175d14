/* Matrix-free Galerkin multipole mobility (internal/matfree.h, docs/matrix-free.md).
 *
 * Pair interaction G_ij c_j = D^T K(r) D c_j with the real Wigner matrices D of
 * the pair frame and the coaxial sector blocks K_m of galerkin_coax.c; both
 * directions of a pair share one D and one K (G_ji = G_ij^T). In the pair frame
 * the coaxial operator acts, per order q >= 1, as K_q on the even set
 * {Y^c, Psi^c, Phi^s} and identically on the odd set {Y^s, Psi^s, -Phi^c}
 * (galerkin_coax.c); the index maps of these sets are tabulated at creation. */
#define _DEFAULT_SOURCE /* madvise */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <lapacke.h>
#ifdef __linux__
#include <sys/mman.h>
#endif

#include "galerkin_impl.h"
#include "internal/cells.h"
#include "internal/galerkin_far.h"
#include "internal/laplace.h"
#include "internal/matfree.h"
#include "internal/threads.h"

/* g scalings of the Galerkin unknowns (galerkin.c): g_F = DF F, g_T = DT T */
static const double DF_ = 0.28209479177387814347;
static const double DT_ = -0.34549414947133547927;

typedef struct sector {
  int dm;                    /* kdim[q] */
  int ei[3 * HF__MP_LMAX];   /* local unknown of even-set entry k */
  int oi[3 * HF__MP_LMAX];   /* local unknown of odd-set entry k */
  double os[3 * HF__MP_LMAX];/* sign of the odd-set entry */
} sector;

struct hf__mf {
  hf__mp *mp;
  int L;
  size_t NL, H, wsize, ksize, psize; /* unknowns, h unknowns, per-pair D, K, D+K */
  size_t doff[HF__MP_LMAX + 2];      /* Wigner offsets per degree */
  sector sec[HF__MP_LMAX + 1];
  int gidx[6];                       /* local unknowns of Fx Fy Fz Tx Ty Tz */
  unsigned char *ish;                /* NL: 1 for h unknowns */
  double tol;
  size_t mem_cap;
  int threads;                       /* pair loops on this many threads (OpenMP builds) */
  size_t wssize;                     /* per-thread scratch: 4 NL pair work, psize pair data, Wigner work */
  double *tws;                       /* threads x wssize */
  size_t tws_cap;
  double *tbuf;                      /* per off-diagonal pair tile: its terms for the second block's rows */
  size_t tbuf_cap;
  char msg[256];
  /* configuration */
  int ready;                         /* prepare succeeded for (x, lubrication pairs) */
  size_t n, cap_n;
  double *x;
  int stored;                        /* 1: every pair stored */
  size_t nstored;                    /* pairs stored: the first nstored in (i, j) order */
  double *pd;                        /* psize per stored pair (i < j, lexicographic) */
  size_t pd_cap;
  double *blk;                       /* NL x NL pair block */
  /* lubrication */
  size_t nlub, lub_cap;
  size_t *li, *lj;
  double *ld;
  /* clusters: beads cl_bead[cl_start[c] .. cl_start[c+1]) */
  size_t ncl;
  size_t *cl_start, *cl_bead, *bead_cl;
  /* lubrication pairs inside cluster c: li/lj/ld index cl_lub[cl_lub_start[c] .. cl_lub_start[c+1]) */
  size_t *cl_lub_start, *cl_lub, cl_lub_start_cap, cl_lub_cap;
  double *fac;                       /* Cholesky factors, concatenated */
  size_t *foff, *zoff;               /* per cluster offsets into fac and piv */
  size_t fac_cap;
  hf__pairs near;
  /* Krylov work and warm start */
  double *kv;
  size_t kv_cap;
  double *x0;
  size_t x0_n, x0_cap;
  lapack_int *piv;                   /* LU pivots of the lubrication clusters */
  size_t piv_cap;
  int x0_mode;
  int iters;
  double resid;
  int nprod, nrelax;                 /* G products of the last apply, relaxed ones */
  /* far field through the FMM (docs/matrix-free.md "Far field") */
  int far_mode;                      /* HF__MF_FAR_AUTO / EXACT / FMM */
  double far_tol;                    /* its tolerance (0: the solver tolerance) */
  int far;                           /* 1: the last prepare chose the FMM */
  int replan;                        /* far-field settings changed: the next prepare plans again */
  int fmm_p;                         /* its order (acceptance parameter HF__MF_FMM_THETA) */
  int fmm_pe;                        /* the order of the next products (<= fmm_p: relaxed Krylov steps) */
  hf__fmm *fmm;
  hf__gfar *gfar;
  size_t fns, fnt;                   /* doubles a sphere: 4 source multipoles, 4 local expansions */
  double *xf;                        /* centres relative to their mean (the FMM's frame) */
  size_t xf_cap;
  size_t nnear;                      /* near pairs of the FMM (exact), their data stored as far as they fit */
  const size_t *ni, *nj;
  size_t nnstored;
  double *npd;
  size_t npd_cap;
  double *fsrc, *floc;
  size_t fsrc_cap, floc_cap;
  size_t *istart;                    /* near pairs k with ni[k] = i: istart[i] .. istart[i + 1] */
  size_t *jstart, *jpair;            /* near pairs with nj[k] = j: jpair[jstart[j] .. jstart[j + 1]] */
  size_t istart_cap, jstart_cap, jpair_cap;
  double *jbuf;                      /* per near pair: its terms for the second sphere's row */
  size_t jbuf_cap;
};

static int grow_d(double **p, size_t *cap, size_t want);
static int store_pairs(hf__mf *mf);
static int plan_far(hf__mf *mf);
static int near_rows(hf__mf *mf);
static double far_tolerance(const hf__mf *mf);
static int grow_z(size_t **p, size_t *cap, size_t want);
static int far_order(double tol, double theta);

static int fail(hf__mf *mf, int st, const char *what) {
  snprintf(mf->msg, sizeof mf->msg, "%s", what);
  return st;
}

const char *hf__mf_message(const hf__mf *mf) { return mf ? mf->msg : "no matrix-free handle"; }
int hf__mf_iterations(const hf__mf *mf) { return mf->iters; }
double hf__mf_residual(const hf__mf *mf) { return mf->resid; }
int hf__mf_products(const hf__mf *mf, int *relaxed) {
  if (relaxed) *relaxed = mf ? mf->nrelax : 0;
  return mf ? mf->nprod : 0;
}
int hf__mf_stored(const hf__mf *mf) { return mf->stored; }
size_t hf__mf_clusters(const hf__mf *mf) { return mf->ncl; }
void hf__mf_reset(hf__mf *mf) { mf->x0_n = 0; }
void hf__mf_set_memory(hf__mf *mf, size_t bytes) {
  mf->mem_cap = bytes;
  mf->ready = 0; /* the next prepare redoes the pair data */
}

int hf__mf_set_threads(hf__mf *mf, int threads) {
  if (threads < 1 || threads > HF__MF_MAX_THREADS) return fail(mf, HF_EINVAL, "thread count out of range");
  if (grow_d(&mf->tws, &mf->tws_cap, (size_t)threads * mf->wssize)) return fail(mf, HF_ENOMEM, "out of memory for the threads");
  if (mf->fmm && hf__fmm_set_threads(mf->fmm, threads))
    return fail(mf, HF_ENOMEM, "out of memory for the threads");
  mf->threads = threads;
  return HF_OK;
}
int hf__mf_threads(const hf__mf *mf) { return mf->threads; }

int hf__mf_set_far(hf__mf *mf, int mode, double tol) {
  if (mode != HF__MF_FAR_AUTO && mode != HF__MF_FAR_EXACT && mode != HF__MF_FAR_FMM)
    return fail(mf, HF_EINVAL, "unknown far-field mode");
  if (!(tol == 0.0 || (tol > 0.0 && tol < 1.0))) return fail(mf, HF_EINVAL, "far-field tolerance must be 0 or in (0, 1)");
  if (mode != mf->far_mode || tol != mf->far_tol) mf->replan = 1;
  mf->far_mode = mode;
  mf->far_tol = tol;
  return HF_OK;
}
int hf__mf_far_used(const hf__mf *mf) { return mf->far; }
int hf__mf_far_order(const hf__mf *mf) { return mf->far ? mf->fmm_p : 0; }
size_t hf__mf_far_m2l(const hf__mf *mf) { return mf->far ? hf__fmm_m2l_count(mf->fmm) : 0; }
size_t hf__mf_near_pairs(const hf__mf *mf) { return mf->far ? mf->nnear : mf->n * (mf->n - (mf->n > 0)) / 2; }

int hf__mf_set_tolerance(hf__mf *mf, double tol) {
  if (!(tol > 0.0 && tol < 1.0)) return fail(mf, HF_EINVAL, "solver tolerance must be in (0, 1)");
  if (tol != mf->tol && mf->far_tol == 0.0) mf->replan = 1; /* the FMM's order follows it */
  mf->tol = tol;
  return HF_OK;
}

/* Approximate: the handle's growing buffers (not the Galerkin core's fixed tables). */
size_t hf__mf_bytes(const hf__mf *mf) {
  return sizeof *mf + sizeof(double) * (3 * mf->cap_n + mf->pd_cap + mf->tws_cap + mf->tbuf_cap + 144 * mf->lub_cap +
                                        mf->fac_cap + mf->kv_cap + mf->kv_cap / 8 + mf->xf_cap +
                                        mf->npd_cap + mf->fsrc_cap + mf->floc_cap + mf->jbuf_cap) +
         (mf->fmm ? hf__fmm_bytes(mf->fmm) : 0) +
         sizeof(size_t) * (2 * mf->lub_cap + 5 * mf->cap_n + 3) + mf->near.cap * (2 * sizeof(size_t) + sizeof(double));
}

void hf__mf_destroy(hf__mf *mf) {
  if (!mf) return;
  hf__mp_destroy(mf->mp);
  free(mf->ish);
  free(mf->x);
  free(mf->pd);
  free(mf->tws);
  free(mf->tbuf);
  free(mf->blk);
  free(mf->li);
  free(mf->lj);
  free(mf->ld);
  free(mf->cl_start);
  free(mf->cl_bead);
  free(mf->bead_cl);
  free(mf->cl_lub_start);
  free(mf->cl_lub);
  free(mf->fac);
  free(mf->foff);
  free(mf->zoff);
  hf__pairs_free(&mf->near);
  free(mf->kv);
  free(mf->x0);
  free(mf->piv);
  hf__fmm_destroy(mf->fmm);
  hf__gfar_destroy(mf->gfar);
  free(mf->xf);
  free(mf->npd);
  free(mf->fsrc);
  free(mf->floc);
  free(mf->istart);
  free(mf->jstart);
  free(mf->jpair);
  free(mf->jbuf);
  free(mf);
}

int hf__mf_create(hf__mf **out, int L) {
  if (!out) return HF_EINVAL;
  *out = NULL;
  hf__mf *mf = calloc(1, sizeof *mf);
  if (!mf) return HF_ENOMEM;
  int st = hf__mp_create(&mf->mp, L);
  if (st) {
    free(mf);
    return st;
  }
  hf__mp *mp = mf->mp;
  mf->L = L;
  mf->NL = mp->NL;
  mf->H = mp->NL - 6;
  mf->wsize = hf__mp_wigner_size(L);
  mf->ksize = mp->koff[L + 1];
  mf->psize = mf->wsize + mf->ksize;
  mf->tol = HF__MF_TOL;
  mf->mem_cap = HF__MF_MEMORY;
  mf->doff[1] = 0;
  for (int n = 1; n <= L; ++n) mf->doff[n + 1] = mf->doff[n] + (size_t)(2 * n + 1) * (2 * n + 1);
  mf->ish = malloc(mf->NL);
  mf->threads = 1;
  mf->wssize = 4 * mf->NL + mf->psize + HF__MP_WR_SIZE(L);
  mf->blk = malloc(sizeof(double) * mf->NL * mf->NL);
  if (!mf->ish || !mf->blk || !mp->poly || grow_d(&mf->tws, &mf->tws_cap, mf->wssize)) {
    hf__mf_destroy(mf);
    return HF_ENOMEM;
  }
  for (size_t k = 0; k < mf->NL; ++k) mf->ish[k] = mp->kind[k] == 0;
  for (int m = -1; m <= 1; ++m) { /* m = 1, -1, 0 are x, y, z */
    const int c = m == 1 ? 0 : (m == -1 ? 1 : 2);
    mf->gidx[c] = (int)hf__mp_idx(1, m, 0);
    mf->gidx[3 + c] = (int)hf__mp_idx(1, m, 2);
  }
  for (int q = 0; q <= L; ++q) {
    sector *s = &mf->sec[q];
    const int nmin = q > 1 ? q : 1;
    s->dm = mp->kdim[q];
    for (int n = nmin; n <= L; ++n)
      for (int f = 0; f < 3; ++f) {
        const int k = (n - nmin) * 3 + f;
        if (q == 0) {
          s->ei[k] = (int)hf__mp_idx(n, 0, f);
          s->oi[k] = -1;
          s->os[k] = 0.0;
        } else {
          s->ei[k] = (int)hf__mp_idx(n, f < 2 ? q : -q, f);
          s->oi[k] = (int)hf__mp_idx(n, f < 2 ? -q : q, f);
          s->os[k] = f < 2 ? 1.0 : -1.0;
        }
      }
  }
  snprintf(mf->msg, sizeof mf->msg, "no error");
  *out = mf;
  return HF_OK;
}

/* ---- one pair: data and action ---- */

/* Wigner matrices (wsize) then coaxial blocks (ksize) of the pair with
 * R_i - R_j = r e; ws: a thread's scratch (wssize). */
static void pair_wigner(const hf__mf *mf, const double e[3], double *D, double *ws) {
  double Q[9];
  hf__mp_frame(e, Q);
  hf__mp_wigner_ws(mf->mp, Q, D, ws + 4 * mf->NL + mf->psize);
}
static void pair_data(const hf__mf *mf, double r, const double e[3], double *P, double *ws) {
  pair_wigner(mf, e, P, ws);
  hf__mp_coax_into(mf->mp, r, mf->L, P + mf->wsize);
}

/* chat = D c (per degree n: chat[n, mu, f] = sum_m D_n[mu][m] c[n, m, f]) */
static void rot_fwd(const hf__mf *mf, const double *D, const double *restrict c, double *restrict ch) {
  for (int n = 1; n <= mf->L; ++n) {
    const int w = 2 * n + 1;
    const size_t o = hf__mp_idx(n, -n, 0);
    const double *Dn = D + mf->doff[n];
    for (int mu = 0; mu < w; ++mu) {
      double a0 = 0, a1 = 0, a2 = 0;
      const double *row = Dn + (size_t)mu * w;
      for (int m = 0; m < w; ++m) {
        const double d = row[m], *cm = c + o + 3 * m;
        a0 += d * cm[0];
        a1 += d * cm[1];
        a2 += d * cm[2];
      }
      double *t = ch + o + 3 * mu;
      t[0] = a0;
      t[1] = a1;
      t[2] = a2;
    }
  }
}

/* t += D^T th */
static void rot_back(const hf__mf *mf, const double *D, const double *restrict th, double *restrict t) {
  for (int n = 1; n <= mf->L; ++n) {
    const int w = 2 * n + 1;
    const size_t o = hf__mp_idx(n, -n, 0);
    const double *Dn = D + mf->doff[n];
    for (int mu = 0; mu < w; ++mu) {
      const double *row = Dn + (size_t)mu * w, *s = th + o + 3 * mu;
      const double s0 = s[0], s1 = s[1], s2 = s[2];
      for (int m = 0; m < w; ++m) {
        double *tm = t + o + 3 * m;
        tm[0] += row[m] * s0;
        tm[1] += row[m] * s1;
        tm[2] += row[m] * s2;
      }
    }
  }
}

/* In the pair frame: ti = Kcoax cj, tj = Kcoax^T ci (assigned, every entry). */
static void coax_act(const hf__mf *mf, const double *K, const double *ci, const double *cj, double *ti, double *tj) {
  for (int q = 0; q <= mf->L; ++q) {
    const sector *s = &mf->sec[q];
    const int dm = s->dm;
    const double *Kq = K + mf->mp->koff[q];
    double ei[3 * HF__MP_LMAX], ej[3 * HF__MP_LMAX], oi[3 * HF__MP_LMAX], oj[3 * HF__MP_LMAX];
    double tei[3 * HF__MP_LMAX], tej[3 * HF__MP_LMAX], toi[3 * HF__MP_LMAX], toj[3 * HF__MP_LMAX];
    for (int k = 0; k < dm; ++k) {
      ei[k] = ci[s->ei[k]];
      ej[k] = cj[s->ei[k]];
      tej[k] = 0.0;
      toj[k] = 0.0;
    }
    if (q == 0) {
      for (int r = 0; r < dm; ++r) {
        const double *kr = Kq + (size_t)r * dm;
        double a = 0.0;
        const double er = ei[r];
        for (int c = 0; c < dm; ++c) {
          a += kr[c] * ej[c];
          tej[c] += kr[c] * er;
        }
        tei[r] = a;
      }
      for (int k = 0; k < dm; ++k) {
        ti[s->ei[k]] = tei[k];
        tj[s->ei[k]] = tej[k];
      }
      continue;
    }
    for (int k = 0; k < dm; ++k) {
      oi[k] = s->os[k] * ci[s->oi[k]];
      oj[k] = s->os[k] * cj[s->oi[k]];
    }
    for (int r = 0; r < dm; ++r) {
      const double *kr = Kq + (size_t)r * dm;
      double a = 0.0, b = 0.0;
      const double er = ei[r], orr = oi[r];
      for (int c = 0; c < dm; ++c) {
        a += kr[c] * ej[c];
        b += kr[c] * oj[c];
        tej[c] += kr[c] * er;
        toj[c] += kr[c] * orr;
      }
      tei[r] = a;
      toi[r] = b;
    }
    for (int k = 0; k < dm; ++k) {
      ti[s->ei[k]] = tei[k];
      tj[s->ei[k]] = tej[k];
      ti[s->oi[k]] = s->os[k] * toi[k];
      tj[s->oi[k]] = s->os[k] * toj[k];
    }
  }
}

/* ti += G_ij cj, tj += G_ji ci = G_ij^T ci; ws: a thread's scratch */
static void pair_act_dk(const hf__mf *mf, const double *D, const double *K, const double *ci, const double *cj,
                        double *ti, double *tj, double *ws) {
  double *a = ws, *b = a + mf->NL, *c = b + mf->NL, *d = c + mf->NL;
  rot_fwd(mf, D, ci, a);
  rot_fwd(mf, D, cj, b);
  coax_act(mf, K, a, b, c, d);
  rot_back(mf, D, c, ti);
  rot_back(mf, D, d, tj);
}
/* the same with the pair data P = (D, K) */
static void pair_act(const hf__mf *mf, const double *P, const double *ci, const double *cj, double *ti, double *tj,
                     double *ws) {
  pair_act_dk(mf, P, P + mf->wsize, ci, cj, ti, tj, ws);
}

static void pair_geometry(const double *x, size_t i, size_t j, double *r, double e[3]) {
  const double d[3] = {x[3 * i] - x[3 * j], x[3 * i + 1] - x[3 * j + 1], x[3 * i + 2] - x[3 * j + 2]};
  *r = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  for (int k = 0; k < 3; ++k) e[k] = d[k] / *r;
}

/* Index of pair (i, j), i < j, in lexicographic order (the stored pair data). */
static size_t pair_index(size_t n, size_t i, size_t j) { return i * n - i * (i + 1) / 2 + (j - i - 1); }

/* Beads a block of the pair tiling: fixed by n alone (never by the thread
 * count), HF__MF_TILE or more so that there are at most HF__MF_BLOCKS blocks. */
static size_t tile_beads(size_t n) {
  const size_t b = (n + HF__MF_BLOCKS - 1) / HF__MF_BLOCKS;
  return b > HF__MF_TILE ? b : HF__MF_TILE;
}

/* Pair tile (bi, bj), bi <= bj, of blocks of B beads: every pair i < j with i
 * in block bi and j in block bj, in (i, j) order, both directions; the terms
 * for the rows of bi go to t, those for the rows of bj to tj (rows of bj
 * relative to its first bead; tj = t + first row of bj on the diagonal). */
static void tile_act(const hf__mf *mf, size_t B, size_t bi, size_t bj, const double *c, double *t, double *tj,
                     double *ws) {
  const size_t n = mf->n, NL = mf->NL, j0 = bj * B;
  const size_t i1 = (bi + 1) * B < n ? (bi + 1) * B : n, j1 = (bj + 1) * B < n ? (bj + 1) * B : n;
  double *pbuf = ws + 4 * NL;
  for (size_t i = bi * B; i < i1; ++i)
    for (size_t j = bi == bj ? i + 1 : j0; j < j1; ++j) {
      const size_t p = pair_index(n, i, j);
      const double *P;
      if (p < mf->nstored) {
        P = mf->pd + p * mf->psize;
      } else {
        double r, e[3];
        pair_geometry(mf->x, i, j, &r, e);
        pair_data(mf, r, e, pbuf, ws);
        P = pbuf;
      }
      pair_act(mf, P, c + i * NL, c + j * NL, t + i * NL, tj + (j - j0) * NL, ws);
    }
}

/* Threads for a loop of this many independent tasks (1 without OpenMP). */
static int team(const hf__mf *mf, size_t tasks) {
#ifdef _OPENMP
  return tasks > 1 && mf->threads > 1 ? mf->threads : 1;
#else
  (void)mf;
  (void)tasks;
  return 1;
#endif
}

/* t = self blocks of c, spheres i0 .. i1 - 1. */
static void self_apply(const hf__mf *mf, size_t i0, size_t i1, const double *c, double *t) {
  for (size_t i = i0; i < i1; ++i)
    for (int l = 1; l <= mf->L; ++l) {
      const double *S = mf->mp->self[l];
      for (int m = -l; m <= l; ++m) {
        const size_t o = i * mf->NL + hf__mp_idx(l, m, 0);
        for (int a = 0; a < 3; ++a) t[o + a] = S[3 * a] * c[o] + S[3 * a + 1] * c[o + 1] + S[3 * a + 2] * c[o + 2];
      }
    }
}

/* t = G c (full vectors of n NL unknowns).
 * Deterministic for any thread count: the beads are cut into nb blocks of B
 * (tile_beads: a function of n only). Phase 1, one task a block bi: the self
 * blocks of bi, then the tiles (bi, bj), bj >= bi, in order; the terms for
 * bi's rows go straight to t (only task bi writes them), those for bj's rows
 * to the tile's own buffer. Phase 2, one task a block bj: add the buffers of
 * the tiles (0, bj) .. (bj - 1, bj) in that order. Every row thus receives its
 * terms in the same order on 1, 2 or 16 threads: the result is the same bit
 * for bit. Two barriers a product, so a loaded machine costs little. */
static void galerkin_apply_exact(hf__mf *mf, const double *c, double *t) {
  const size_t n = mf->n, NL = mf->NL, B = tile_beads(n), nb = (n + B - 1) / B, slot = B * NL;
  const int nth = team(mf, nb);
  (void)nth; /* in the pragma only */
#ifdef _OPENMP
#pragma omp parallel num_threads(nth) if (nth > 1)
#endif
  {
    double *ws = mf->tws + (size_t)hf__thread_id() * mf->wssize;
#ifdef _OPENMP
#pragma omp for schedule(dynamic, 1)
#endif
    for (size_t bi = 0; bi < nb; ++bi) { /* the longest tasks (bi small) first */
      const size_t i1 = (bi + 1) * B < n ? (bi + 1) * B : n;
      self_apply(mf, bi * B, i1, c, t); /* self blocks: 3x3 per (degree, order) on the families */
      tile_act(mf, B, bi, bi, c, t, t + bi * slot, ws);
      for (size_t bj = bi + 1; bj < nb; ++bj) {
        double *buf = mf->tbuf + pair_index(nb, bi, bj) * slot;
        memset(buf, 0, slot * sizeof *buf);
        tile_act(mf, B, bi, bj, c, t, buf, ws);
      }
    }
#ifdef _OPENMP
#pragma omp for schedule(static)
#endif
    for (size_t bj = 1; bj < nb; ++bj) {
      const size_t len = ((bj + 1) * B < n ? B : n - bj * B) * NL;
      double *tj = t + bj * slot;
      for (size_t bi = 0; bi < bj; ++bi) {
        const double *buf = mf->tbuf + pair_index(nb, bi, bj) * slot;
        for (size_t k = 0; k < len; ++k) tj[k] += buf[k];
      }
    }
  }
}

/* t = G c with the far field through the FMM: self blocks, the FMM's near
 * pairs exactly, every other pair through four Laplace expansions a sphere
 * (source map, FMM, target map). The maps and the near pairs run on the team
 * row by row (each row written by one thread, its terms added in a fixed
 * order), the FMM level by level and target by target (hf__fmm_set_threads):
 * the result does not depend on the thread count. */
static void galerkin_apply_far(hf__mf *mf, const double *c, double *t) {
  const size_t n = mf->n, NL = mf->NL;
  const int nth = team(mf, n);
  (void)nth;
#ifdef _OPENMP
#pragma omp parallel for num_threads(nth) if (nth > 1) schedule(static)
#endif
  for (size_t i = 0; i < n; ++i) hf__gfar_source(mf->gfar, c + i * NL, mf->xf + 3 * i, mf->fsrc + i * mf->fns);
  hf__fmm_eval_order(mf->fmm, mf->fsrc, mf->floc, mf->fmm_pe);
  /* phase 1, one task a row i: its self block, then its pairs (i, j > i) in
   * order, both directions at once (one pass over the pair data); the terms
   * for row j go to the pair's own slot of jbuf */
#ifdef _OPENMP
#pragma omp parallel for num_threads(nth) if (nth > 1) schedule(dynamic, 16)
#endif
  for (size_t i = 0; i < n; ++i) {
    double *ws = mf->tws + (size_t)hf__thread_id() * mf->wssize, *pbuf = ws + 4 * NL;
    self_apply(mf, i, i + 1, c, t);
    for (size_t k = mf->istart[i]; k < mf->istart[i + 1]; ++k) {
      const size_t j = mf->nj[k];
      const double *D;
      if (k < mf->nnstored) { /* stored: the Wigner matrices and the distance; K from its polynomials */
        D = mf->npd + k * (mf->wsize + 1);
        hf__mp_coax_into(mf->mp, D[mf->wsize], mf->L, pbuf + mf->wsize);
      } else {
        double r, e[3];
        pair_geometry(mf->x, i, j, &r, e);
        pair_data(mf, r, e, pbuf, ws);
        D = pbuf;
      }
      double *tj = mf->jbuf + k * NL;
      memset(tj, 0, NL * sizeof *tj);
      pair_act_dk(mf, D, pbuf + mf->wsize, c + i * NL, c + j * NL, t + i * NL, tj, ws);
    }
  }
  /* phase 2, one task a row j: the terms of its pairs (i < j, in order), then
   * its far field */
#ifdef _OPENMP
#pragma omp parallel for num_threads(nth) if (nth > 1) schedule(static)
#endif
  for (size_t j = 0; j < n; ++j) {
    double *tj = t + j * NL;
    for (size_t q = mf->jstart[j]; q < mf->jstart[j + 1]; ++q) {
      const double *s = mf->jbuf + mf->jpair[q] * NL;
      for (size_t l = 0; l < NL; ++l) tj[l] += s[l];
    }
    hf__gfar_target(mf->gfar, mf->floc + j * mf->fnt, mf->xf + 3 * j, tj);
  }
}

static void galerkin_apply(hf__mf *mf, const double *c, double *t) {
  mf->nprod++;
  mf->nrelax += mf->far && mf->fmm_pe < mf->fmm_p;
  if (mf->far)
    galerkin_apply_far(mf, c, t);
  else
    galerkin_apply_exact(mf, c, t);
}

int hf__mf_galerkin_apply(hf__mf *mf, const double *c, double *t) {
  if (!mf || !c || !t) return HF_EINVAL;
  mf->fmm_pe = mf->fmm_p;
  galerkin_apply(mf, c, t);
  return HF_OK;
}

/* ---- preparation: pair data, clusters, preconditioner factors ---- */

/* Large buffers ask for transparent huge pages where the kernel offers them
 * on request: their first touch (a prepare's pair data, factors) otherwise
 * costs one page fault every 4 KiB. */
static void huge_pages(void *p, size_t bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  if (bytes < ((size_t)4 << 20)) return;
  const uintptr_t a = ((uintptr_t)p + 4095) & ~(uintptr_t)4095, e = ((uintptr_t)p + bytes) & ~(uintptr_t)4095;
  if (e > a) (void)madvise((void *)a, e - a, MADV_HUGEPAGE); /* advice only: failure changes nothing */
#else
  (void)p;
  (void)bytes;
#endif
}

static int grow_d(double **p, size_t *cap, size_t want) {
  if (want <= *cap) return HF_OK;
  double *q = realloc(*p, want * sizeof *q);
  if (!q) return HF_ENOMEM;
  huge_pages(q, want * sizeof *q);
  *p = q;
  *cap = want;
  return HF_OK;
}

static int reserve(hf__mf *mf, size_t n) {
  if (n <= mf->cap_n) return HF_OK;
  double *x = realloc(mf->x, 3 * n * sizeof *x);
  if (x) mf->x = x;
  size_t *a = realloc(mf->cl_start, (n + 1) * sizeof *a);
  if (a) mf->cl_start = a;
  size_t *b = realloc(mf->cl_bead, n * sizeof *b);
  if (b) mf->cl_bead = b;
  size_t *c = realloc(mf->bead_cl, n * sizeof *c);
  if (c) mf->bead_cl = c;
  size_t *d = realloc(mf->foff, (n + 1) * sizeof *d);
  if (d) mf->foff = d;
  size_t *e = realloc(mf->zoff, (n + 1) * sizeof *e);
  if (e) mf->zoff = e;
  if (!x || !a || !b || !c || !d || !e) return HF_ENOMEM;
  mf->cap_n = n;
  return HF_OK;
}

/* Clusters: connected components of the near pairs (r < HF__MF_CLUSTER_DIST),
 * visited breadth first from the lowest bead and cut into chunks of at most
 * HF__MF_CLUSTER beads (so a chain is cut into consecutive pieces). */
static int make_clusters(hf__mf *mf) {
  const size_t n = mf->n, np = mf->near.n;
  size_t *deg = calloc(n + 1, sizeof *deg), *adj = malloc((2 * np + 1) * sizeof *adj), *fill = malloc((n + 1) * sizeof *fill);
  if (!deg || !adj || !fill) {
    free(deg);
    free(adj);
    free(fill);
    return HF_ENOMEM;
  }
  for (size_t k = 0; k < np; ++k) {
    deg[mf->near.i[k] + 1]++;
    deg[mf->near.j[k] + 1]++;
  }
  for (size_t i = 0; i < n; ++i) deg[i + 1] += deg[i];
  memcpy(fill, deg, (n + 1) * sizeof *fill);
  for (size_t k = 0; k < np; ++k) {
    adj[fill[mf->near.i[k]]++] = mf->near.j[k];
    adj[fill[mf->near.j[k]]++] = mf->near.i[k];
  }
  const size_t NONE = (size_t)-1;
  for (size_t i = 0; i < n; ++i) mf->bead_cl[i] = NONE;
  size_t nb = 0, ncl = 0; /* cl_bead doubles as the BFS queue */
  for (size_t s = 0; s < n; ++s) {
    if (mf->bead_cl[s] != NONE) continue;
    size_t head = nb, start = nb;
    mf->cl_bead[nb++] = s;
    mf->bead_cl[s] = 0;
    while (head < nb) {
      const size_t v = mf->cl_bead[head++];
      for (size_t k = deg[v]; k < deg[v + 1]; ++k)
        if (mf->bead_cl[adj[k]] == NONE) {
          mf->bead_cl[adj[k]] = 0;
          mf->cl_bead[nb++] = adj[k];
        }
    }
    for (size_t b = start; b < nb; b += HF__MF_CLUSTER) mf->cl_start[ncl++] = b;
  }
  mf->cl_start[ncl] = n;
  mf->ncl = ncl;
  for (size_t c = 0; c < ncl; ++c)
    for (size_t b = mf->cl_start[c]; b < mf->cl_start[c + 1]; ++b) mf->bead_cl[mf->cl_bead[b]] = c;
  free(deg);
  free(adj);
  free(fill);
  return HF_OK;
}

/* Dense Galerkin matrix of cluster c (k NL square, column-major = row-major:
 * symmetric), into A. */
static int cluster_galerkin(hf__mf *mf, size_t c, double *A) {
  const size_t *bead = mf->cl_bead + mf->cl_start[c], k = mf->cl_start[c + 1] - mf->cl_start[c];
  const size_t NL = mf->NL, ld = k * NL;
  double *B = mf->blk;
  memset(A, 0, sizeof(double) * ld * ld);
  for (size_t a = 0; a < k; ++a) {
    for (int l = 1; l <= mf->L; ++l)
      for (int m = -l; m <= l; ++m)
        for (int p = 0; p < 3; ++p)
          for (int q = 0; q < 3; ++q)
            A[(a * NL + hf__mp_idx(l, m, p)) * ld + a * NL + hf__mp_idx(l, m, q)] = mf->mp->self[l][3 * p + q];
    for (size_t b = a + 1; b < k; ++b) {
      double r, e[3];
      pair_geometry(mf->x, bead[a], bead[b], &r, e);
      int st = hf__mp_pair_block(mf->mp, r, e, B);
      if (st) return st;
      for (size_t p = 0; p < NL; ++p)
        for (size_t q = 0; q < NL; ++q) A[(a * NL + p) * ld + b * NL + q] = A[(b * NL + q) * ld + a * NL + p] = B[p * NL + q];
    }
  }
  return HF_OK;
}

/* Lubrication corrections internal to cluster c, accumulated into the 6k
 * square Dl (row-major, bead slots in cluster order). */
static void cluster_delta(const hf__mf *mf, size_t c, double *Dl) {
  const size_t *bead = mf->cl_bead + mf->cl_start[c], k = mf->cl_start[c + 1] - mf->cl_start[c], N6 = 6 * k;
  memset(Dl, 0, N6 * N6 * sizeof *Dl);
  for (size_t u = mf->cl_lub_start[c]; u < mf->cl_lub_start[c + 1]; ++u) {
    const size_t q = mf->cl_lub[u], i = mf->li[q], j = mf->lj[q];
    size_t loc[2] = {0, 0};
    for (size_t a = 0; a < k; ++a) {
      if (bead[a] == i) loc[0] = 6 * a;
      if (bead[a] == j) loc[1] = 6 * a;
    }
    const double *D = mf->ld + 144 * q;
    for (int r = 0; r < 12; ++r)
      for (int t = 0; t < 12; ++t) Dl[(loc[r / 6] + r % 6) * N6 + loc[t / 6] + t % 6] += D[12 * r + t];
  }
}

/* Scale of g slot l (local unknown): DF for forces, DT for torques. */
static double gscale(const hf__mf *mf, size_t l) { return mf->mp->kind[l] == 1 ? DF_ : DT_; }
/* Component 0..5 (Fx..Tz) of g slot l. */
static int gcomp(const hf__mf *mf, size_t l) { return mf->mp->kind[l] == 1 ? mf->mp->sub[l] : 3 + mf->mp->sub[l]; }

/* The lubrication system restricted to cluster c (see system_apply), k NL
 * square, column-major into F: F = R G_cl E + I_g with E = identity on h
 * slots and c_g = -d Delta_cl V on the velocity slots, R = 1 on h rows and
 * -d on g rows. */
static void cluster_lub_matrix(const hf__mf *mf, size_t c, const double *G, const double *Dl, double *F) {
  const size_t k = mf->cl_start[c + 1] - mf->cl_start[c], NL = mf->NL, ld = k * NL, N6 = 6 * k;
  for (size_t col = 0; col < ld; ++col) {
    const size_t b = col / NL, lb = col % NL;
    double *out = F + col * ld;
    if (mf->ish[lb]) { /* G is symmetric: its column col is its row col (contiguous) */
      memcpy(out, G + col * ld, ld * sizeof *out);
    } else { /* V slot (b, kappa): c_g(a', kappa') = -d_kappa' Delta[(a', kappa'), (b, kappa)] */
      const size_t kap = 6 * b + (size_t)gcomp(mf, lb);
      for (size_t r = 0; r < ld; ++r) out[r] = 0.0;
      for (size_t a = 0; a < k; ++a)
        for (int q = 0; q < 6; ++q) {
          const size_t gcol = a * NL + (size_t)mf->gidx[q];
          const double w = -(q < 3 ? DF_ : DT_) * Dl[(6 * a + q) * N6 + kap];
          if (w == 0.0) continue;
          const double *gc = G + gcol * ld;
          for (size_t r = 0; r < ld; ++r) out[r] += w * gc[r];
        }
    }
    for (size_t r = 0; r < ld; ++r)
      if (!mf->ish[r % NL]) out[r] *= -gscale(mf, r % NL);
    if (!mf->ish[lb]) out[col] += 1.0;
  }
}

static int factor_clusters(hf__mf *mf) {
  const size_t NL = mf->NL, H = mf->H;
  const int lub = mf->nlub > 0;
  size_t total = 0, kmax = 0, piv = 0;
  for (size_t c = 0; c < mf->ncl; ++c) {
    const size_t k = mf->cl_start[c + 1] - mf->cl_start[c], d = lub ? k * NL : k * H;
    kmax = k > kmax ? k : kmax;
    mf->foff[c] = total;
    mf->zoff[c] = piv;
    total += d * d;
    piv += d;
  }
  mf->foff[mf->ncl] = total;
  mf->zoff[mf->ncl] = piv;
  /* scratch after the factors: one cluster's full G and its Delta */
  const size_t scratch = kmax * NL * kmax * NL + 36 * kmax * kmax;
  if (grow_d(&mf->fac, &mf->fac_cap, total + scratch)) return fail(mf, HF_ENOMEM, "out of memory for the preconditioner");
  if (lub && piv > mf->piv_cap) {
    lapack_int *p = realloc(mf->piv, piv * sizeof *p);
    if (!p) return fail(mf, HF_ENOMEM, "out of memory for the preconditioner");
    mf->piv = p;
    mf->piv_cap = piv;
  }
  if (lub) { /* each cluster's own lubrication pairs, in pair order (counting sort: O(pairs), not O(clusters x pairs)) */
    if (grow_z(&mf->cl_lub_start, &mf->cl_lub_start_cap, mf->ncl + 1) || grow_z(&mf->cl_lub, &mf->cl_lub_cap, mf->nlub))
      return fail(mf, HF_ENOMEM, "out of memory for the preconditioner");
    size_t *start = mf->cl_lub_start;
    memset(start, 0, (mf->ncl + 1) * sizeof *start);
    const size_t *cl = mf->bead_cl;
    for (size_t q = 0; q < mf->nlub; ++q)
      if (cl[mf->li[q]] == cl[mf->lj[q]]) start[cl[mf->li[q]] + 1]++;
    for (size_t c = 0; c < mf->ncl; ++c) start[c + 1] += start[c];
    for (size_t q = 0; q < mf->nlub; ++q) /* start[c] runs ahead as the fill pointer ... */
      if (cl[mf->li[q]] == cl[mf->lj[q]]) mf->cl_lub[start[cl[mf->li[q]]]++] = q;
    for (size_t c = mf->ncl; c > 0; --c) start[c] = start[c - 1]; /* ... and is put back */
    start[0] = 0;
  }
  double *A = mf->fac + total, *Dl = A + kmax * NL * kmax * NL;
  for (size_t c = 0; c < mf->ncl; ++c) {
    const size_t k = mf->cl_start[c + 1] - mf->cl_start[c], ld = k * NL;
    int st = cluster_galerkin(mf, c, A);
    if (st) return fail(mf, st, "pair block of a preconditioner cluster failed");
    double *F = mf->fac + mf->foff[c];
    if (lub) {
      cluster_delta(mf, c, Dl);
      cluster_lub_matrix(mf, c, A, Dl, F);
      if (LAPACKE_dgetrf_work(LAPACK_COL_MAJOR, (lapack_int)ld, (lapack_int)ld, F, (lapack_int)ld,
                              mf->piv + mf->zoff[c]) != 0)
        return fail(mf, HF_ENUMERIC, "cluster lubrication system of the preconditioner is singular");
    } else { /* h rows and columns only */
      const size_t lh = k * H;
      size_t r = 0;
      for (size_t a = 0; a < ld; ++a) {
        if (!mf->ish[a % NL]) continue;
        size_t t = 0;
        for (size_t b = 0; b < ld; ++b)
          if (mf->ish[b % NL]) F[r * lh + t++] = A[a * ld + b];
        ++r;
      }
      if (LAPACKE_dpotrf_work(LAPACK_COL_MAJOR, 'L', (lapack_int)lh, F, (lapack_int)lh) != 0)
        return fail(mf, HF_ENUMERIC, "cluster Galerkin block not positive definite");
    }
  }
  return HF_OK;
}

int hf__mf_prepare(hf__mf *mf, size_t n, const double *x, size_t npairs, const size_t *pi, const size_t *pj,
                   const double *delta) {
  if (!mf) return HF_EINVAL;
  if (n > 0 && !x) return fail(mf, HF_EINVAL, "NULL positions");
  if (npairs > 0 && (!pi || !pj || !delta)) return fail(mf, HF_EINVAL, "NULL lubrication pairs");
  for (size_t i = 0; i < 3 * n; ++i)
    if (!isfinite(x[i])) {
      snprintf(mf->msg, sizeof mf->msg, "non-finite coordinate of sphere %zu", i / 3);
      return HF_EINVAL;
    }
  /* the same configuration again (a matrix built column by column, a stepper
   * repeating a stage): keep everything */
  if (mf->ready && !mf->replan && n > 0 && n == mf->n && npairs == mf->nlub && memcmp(x, mf->x, 3 * n * sizeof *x) == 0 &&
      (npairs == 0 || (memcmp(pi, mf->li, npairs * sizeof *pi) == 0 && memcmp(pj, mf->lj, npairs * sizeof *pj) == 0 &&
                       memcmp(delta, mf->ld, 144 * npairs * sizeof *delta) == 0)))
    return HF_OK;
  mf->ready = 0;
  mf->replan = 0;
  if (reserve(mf, n)) return fail(mf, HF_ENOMEM, "out of memory for the configuration");
  if (n != mf->n) mf->x0_n = 0;
  mf->n = n;
  memcpy(mf->x, x, 3 * n * sizeof *x);
  /* near pairs by cell list: overlap check and clusters */
  int st = hf__cell_pairs(n, x, HF__MF_CLUSTER_DIST, &mf->near);
  if (st) return fail(mf, st, "pair search failed");
  for (size_t k = 0; k < mf->near.n; ++k)
    if (!(mf->near.r[k] >= 2.0)) {
      snprintf(mf->msg, sizeof mf->msg, "spheres %zu and %zu overlap (centre distance %.17g < 2 radii)",
               mf->near.i[k], mf->near.j[k], mf->near.r[k]);
      return HF_EDOMAIN;
    }
  /* lubrication corrections */
  if (npairs > mf->lub_cap) {
    size_t *a = realloc(mf->li, npairs * sizeof *a);
    if (a) mf->li = a;
    size_t *b = realloc(mf->lj, npairs * sizeof *b);
    if (b) mf->lj = b;
    double *d = realloc(mf->ld, 144 * npairs * sizeof *d);
    if (d) mf->ld = d;
    if (!a || !b || !d) return fail(mf, HF_ENOMEM, "out of memory for the lubrication pairs");
    mf->lub_cap = npairs;
  }
  for (size_t q = 0; q < npairs; ++q)
    if (!(pi[q] < pj[q] && pj[q] < n)) return fail(mf, HF_EINVAL, "lubrication pair indices out of range");
  if (npairs) {
    memcpy(mf->li, pi, npairs * sizeof *pi);
    memcpy(mf->lj, pj, npairs * sizeof *pj);
    memcpy(mf->ld, delta, 144 * npairs * sizeof *delta);
  }
  if ((mf->nlub > 0) != (npairs > 0)) mf->x0_n = 0; /* other system: no warm start */
  mf->nlub = npairs;
  /* far field: the FMM when asked for, or (auto) from HF__MF_FMM_MIN spheres;
   * every pair exactly when the tolerance needs more than HF__MF_FMM_PMAX */
  mf->far = n >= 2 && (mf->far_mode == HF__MF_FAR_FMM || (mf->far_mode == HF__MF_FAR_AUTO && n >= HF__MF_FMM_MIN)) &&
            far_order(far_tolerance(mf), HF__MF_FMM_THETA) >= 0;
  if (mf->far) {
    if ((st = plan_far(mf))) return st;
  } else if ((st = store_pairs(mf))) {
    return st;
  }
  if ((st = make_clusters(mf))) return fail(mf, st, "out of memory for the clusters");
  if ((st = factor_clusters(mf))) return st;
  mf->ready = 1;
  return HF_OK;
}

/* Every pair's data, stored as far as they fit in the memory cap (the rest are
 * recomputed in every product), and the tile buffers of the exact product. */
static int store_pairs(hf__mf *mf) {
  const size_t n = mf->n;
  const double *x = mf->x;
  const size_t npair = n * (n - (n > 0)) / 2, fit = mf->mem_cap / (sizeof(double) * mf->psize);
  mf->nstored = npair < fit ? npair : fit;
  if (mf->nstored && grow_d(&mf->pd, &mf->pd_cap, mf->nstored * mf->psize)) mf->nstored = 0;
  mf->stored = npair > 0 && mf->nstored == npair;
  {
    const size_t ns = mf->nstored;
    const int nth = team(mf, n);
    (void)nth;
#ifdef _OPENMP
#pragma omp parallel for num_threads(nth) if (nth > 1) schedule(dynamic, 8)
#endif
    for (size_t i = 0; i < n; ++i) { /* every pair's data written by one thread: any thread count gives the same */
      double *ws = mf->tws + (size_t)hf__thread_id() * mf->wssize;
      for (size_t j = i + 1; j < n; ++j) {
        const size_t p = pair_index(n, i, j);
        if (p >= ns) break;
        double r, e[3];
        pair_geometry(x, i, j, &r, e);
        pair_data(mf, r, e, mf->pd + p * mf->psize, ws);
      }
    }
  }
  { /* tile buffers of the G product */
    const size_t B = tile_beads(n), nb = (n + B - 1) / B;
    if (nb > 1 && grow_d(&mf->tbuf, &mf->tbuf_cap, nb * (nb - 1) / 2 * B * mf->NL))
      return fail(mf, HF_ENOMEM, "out of memory for the pair tiles");
  }
  return HF_OK;
}

/* The far field's error bound on the Galerkin product (relative). */
static double far_tolerance(const hf__mf *mf) { return mf->far_tol > 0.0 ? mf->far_tol : HF__MF_FAR_PER_SOLVER * mf->tol; }

/* Order of the FMM for the far-field tolerance: the smallest p with
 * HF__MF_FMM_C theta^(p + 1) <= tol. The Galerkin product's measured
 * relative error on clouds of fibers follows C theta^(p + 1) with C up to
 * 0.05 at theta = 0.5 and the leaves of HF__MF_FMM_LEAF (0.072 at leaves of
 * 8; docs/matrix-free.md "One tolerance"): HF__MF_FMM_C is the largest
 * measured, so the bound holds on every cloud measured, and the velocities'
 * error is a tenth of the product's or less (measured: a twentieth); -1 if
 * it needs more than HF__MF_FMM_PMAX (then every pair is applied exactly). */
static int far_order(double tol, double theta) {
  const double p = ceil(log(tol / HF__MF_FMM_C) / log(theta)) - 1.0;
  return p < 0.0 ? 0 : (p > HF__MF_FMM_PMAX ? -1 : (int)p);
}

static int grow_z(size_t **p, size_t *cap, size_t want) {
  if (want <= *cap) return HF_OK;
  size_t *q = realloc(*p, want * sizeof *q);
  if (!q) return HF_ENOMEM;
  *p = q;
  *cap = want;
  return HF_OK;
}

/* The near pairs by first sphere (ranges: they are sorted by (i, j)) and by
 * second sphere (counting sort, in pair order), and the pairs' row buffer. */
static int near_rows(hf__mf *mf) {
  const size_t n = mf->n, np = mf->nnear;
  if (grow_z(&mf->istart, &mf->istart_cap, n + 1) || grow_z(&mf->jstart, &mf->jstart_cap, n + 1) ||
      grow_z(&mf->jpair, &mf->jpair_cap, np + 1) || grow_d(&mf->jbuf, &mf->jbuf_cap, np * mf->NL + 1))
    return fail(mf, HF_ENOMEM, "out of memory for the near pairs");
  size_t *is = mf->istart, *js = mf->jstart;
  memset(is, 0, (n + 1) * sizeof *is);
  memset(js, 0, (n + 1) * sizeof *js);
  for (size_t k = 0; k < np; ++k) {
    is[mf->ni[k] + 1]++;
    js[mf->nj[k] + 1]++;
  }
  for (size_t i = 0; i < n; ++i) {
    is[i + 1] += is[i];
    js[i + 1] += js[i];
  }
  for (size_t k = 0; k < np; ++k) mf->jpair[js[mf->nj[k]]++] = k;
  for (size_t i = n; i > 0; --i) js[i] = js[i - 1];
  js[0] = 0;
  return HF_OK;
}

/* The FMM's tree and lists for the configuration, its near pairs' data
 * (stored as far as they fit in the memory cap) and the expansion buffers. */
static int plan_far(hf__mf *mf) {
  const size_t n = mf->n;
  int st;
  if (!mf->gfar && (st = hf__gfar_create(&mf->gfar, mf->L))) return fail(mf, st, "out of memory for the far-field maps");
  if (!mf->fmm && (st = hf__fmm_create(&mf->fmm))) return fail(mf, st, "out of memory for the FMM");
  if ((st = hf__fmm_set_threads(mf->fmm, mf->threads)))
    return fail(mf, st, "out of memory for the FMM's threads");
  const int ps = hf__gfar_ps(mf->gfar), pt = hf__gfar_pt(mf->gfar);
  mf->fmm_p = far_order(far_tolerance(mf), HF__MF_FMM_THETA);
  if (mf->fmm_p < (ps > pt ? ps : pt)) mf->fmm_p = ps > pt ? ps : pt;
  mf->fmm_pe = mf->fmm_p;
  mf->fns = 4 * hf__lap_ncoef(ps);
  mf->fnt = 4 * hf__lap_ncoef(pt);
  if (grow_d(&mf->xf, &mf->xf_cap, 3 * n) || grow_d(&mf->fsrc, &mf->fsrc_cap, n * mf->fns) ||
      grow_d(&mf->floc, &mf->floc_cap, n * mf->fnt))
    return fail(mf, HF_ENOMEM, "out of memory for the far-field expansions");
  double mean[3] = {0, 0, 0}; /* the FMM's frame: centred, so psi's |C| factors stay small */
  for (size_t i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a) mean[a] += mf->x[3 * i + a] / (double)n;
  for (size_t i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a) mf->xf[3 * i + a] = mf->x[3 * i + a] - mean[a];
  st = hf__fmm_plan(mf->fmm, n, mf->xf, 1.0, ps, pt, mf->fmm_p, HF__MF_FMM_THETA, 4, HF__MF_FMM_LEAF);
  if (st) return fail(mf, st, hf__fmm_message(mf->fmm));
  mf->nnear = hf__fmm_near(mf->fmm, &mf->ni, &mf->nj);
  if ((st = near_rows(mf))) return st;
  const size_t per = mf->wsize + 1, fit = mf->mem_cap / (sizeof(double) * per);
  mf->nnstored = mf->nnear < fit ? mf->nnear : fit;
  if (mf->nnstored && grow_d(&mf->npd, &mf->npd_cap, mf->nnstored * per)) mf->nnstored = 0;
  mf->nstored = 0;
  mf->stored = mf->nnstored == mf->nnear;
  const size_t ns = mf->nnstored;
  const int nth = team(mf, ns);
  (void)nth;
#ifdef _OPENMP
#pragma omp parallel for num_threads(nth) if (nth > 1) schedule(static)
#endif
  for (size_t k = 0; k < ns; ++k) { /* every pair's data written by one thread */
    double *ws = mf->tws + (size_t)hf__thread_id() * mf->wssize, r, e[3], *D = mf->npd + k * per;
    pair_geometry(mf->x, mf->ni[k], mf->nj[k], &r, e);
    pair_wigner(mf, e, D, ws);
    D[mf->wsize] = r;
  }
  return HF_OK;
}

/* ---- Krylov solves ----
 * Without lubrication: PCG on G_hh c_h = -G_hg g (the forces are known).
 * With lubrication: the unknowns are z = (c_h, V) in one vector of n N_L
 * slots (h slots: densities, g slots: the velocities U, Omega); the multipole
 * force is q = F - Delta V (torque-free: T = 0), so
 *   (G [c_h; d q])_h = 0,   V = d (G [c_h; d q])_g,
 * a linear system A z = b in (c_h, V) with one G product per iteration and
 * the known forces on the right-hand side; right-preconditioned GMRES. */

/* z = P^-1 r with the cluster factors. */
static void precondition(hf__mf *mf, const double *r, double *z, double *buf) {
  const size_t NL = mf->NL;
  const int lub = mf->nlub > 0;
  for (size_t c = 0; c < mf->ncl; ++c) {
    const size_t *bead = mf->cl_bead + mf->cl_start[c], k = mf->cl_start[c + 1] - mf->cl_start[c];
    size_t len = 0;
    for (size_t a = 0; a < k; ++a)
      for (size_t l = 0; l < NL; ++l)
        if (lub || mf->ish[l]) buf[len++] = r[bead[a] * NL + l];
    if (lub)
      LAPACKE_dgetrs_work(LAPACK_COL_MAJOR, 'N', (lapack_int)len, 1, mf->fac + mf->foff[c], (lapack_int)len,
                          mf->piv + mf->zoff[c], buf, (lapack_int)len);
    else
      LAPACKE_dpotrs_work(LAPACK_COL_MAJOR, 'L', (lapack_int)len, 1, mf->fac + mf->foff[c], (lapack_int)len, buf,
                          (lapack_int)len);
    len = 0;
    for (size_t a = 0; a < k; ++a)
      for (size_t l = 0; l < NL; ++l) z[bead[a] * NL + l] = (lub || mf->ish[l]) ? buf[len++] : 0.0;
  }
}

static double dot(size_t len, const double *a, const double *b) {
  double s = 0.0;
  for (size_t i = 0; i < len; ++i) s += a[i] * b[i];
  return s;
}

/* Far-field accuracy of the next products: relative error delta (at most
 * the far-field tolerance's order, at least the points' own orders); nothing
 * without the FMM. */
static void far_accuracy(hf__mf *mf, double delta) {
  if (!mf->far) return;
  const int p = far_order(delta, HF__MF_FMM_THETA);
  mf->fmm_pe = p < 0 || p > mf->fmm_p ? mf->fmm_p : p;
}

/* y = (G v)_h with v_g = 0 (the CG system). */
static void hh_apply(hf__mf *mf, const double *v, double *y) {
  const size_t NL = mf->NL, nt = mf->n * NL;
  galerkin_apply(mf, v, y);
  for (size_t i = 0; i < nt; ++i)
    if (!mf->ish[i % NL]) y[i] = 0.0;
}

/* y = A v: CG: hh_apply; lubrication: the (c_h, V) system above (tmp: nt). */
static void system_apply(hf__mf *mf, const double *v, double *y, double *tmp) {
  const size_t NL = mf->NL, n = mf->n, nt = n * NL;
  if (mf->nlub == 0) {
    hh_apply(mf, v, y);
    return;
  }
  /* tmp = [c_h; -d Delta V] */
  memcpy(tmp, v, nt * sizeof *tmp);
  for (size_t i = 0; i < n; ++i)
    for (int a = 0; a < 6; ++a) tmp[i * NL + mf->gidx[a]] = 0.0;
  for (size_t q = 0; q < mf->nlub; ++q) {
    const size_t b[2] = {mf->li[q], mf->lj[q]};
    const double *D = mf->ld + 144 * q;
    for (int r = 0; r < 12; ++r) {
      double s = 0.0;
      for (int c = 0; c < 12; ++c) s += D[12 * r + c] * v[b[c / 6] * NL + mf->gidx[c % 6]];
      tmp[b[r / 6] * NL + mf->gidx[r % 6]] -= (r % 6 < 3 ? DF_ : DT_) * s;
    }
  }
  galerkin_apply(mf, tmp, y);
  for (size_t i = 0; i < n; ++i)
    for (int a = 0; a < 6; ++a) {
      const size_t g = i * NL + mf->gidx[a];
      y[g] = v[g] - y[g] * (a < 3 ? DF_ : DT_);
    }
}

static int finite_vec(const double *v, size_t len) {
  for (size_t i = 0; i < len; ++i)
    if (!isfinite(v[i])) return 0;
  return 1;
}

/* Preconditioned CG on G_hh; x holds the start and returns the solution. */
static int solve_cg(hf__mf *mf, const double *b, double *x, double *w, int maxit) {
  const size_t len = mf->n * mf->NL;
  double *r = w, *z = r + len, *p = z + len, *q = p + len, *buf = q + len;
  hh_apply(mf, x, q);
  for (size_t i = 0; i < len; ++i) r[i] = b[i] - q[i];
  const double bn = sqrt(dot(len, b, b));
  mf->iters = 0;
  mf->resid = 0.0;
  if (bn == 0.0) {
    memset(x, 0, len * sizeof *x);
    return HF_OK;
  }
  precondition(mf, r, z, buf);
  memcpy(p, z, len * sizeof *p);
  double rz = dot(len, r, z), rn = sqrt(dot(len, r, r));
  while (rn > mf->tol * bn) {
    if (mf->iters >= maxit) {
      snprintf(mf->msg, sizeof mf->msg, "CG did not converge in %d iterations (residual %.3g)", maxit, rn / bn);
      return HF_ENUMERIC;
    }
    hh_apply(mf, p, q);
    const double pq = dot(len, p, q);
    if (!(pq > 0.0)) return fail(mf, HF_ENUMERIC, "CG breakdown (matrix not positive definite)");
    const double al = rz / pq;
    for (size_t i = 0; i < len; ++i) {
      x[i] += al * p[i];
      r[i] -= al * q[i];
    }
    rn = sqrt(dot(len, r, r));
    mf->iters++;
    precondition(mf, r, z, buf);
    const double rz1 = dot(len, r, z), be = rz1 / rz;
    rz = rz1;
    for (size_t i = 0; i < len; ++i) p[i] = z[i] + be * p[i];
  }
  mf->resid = rn / bn;
  return HF_OK;
}

/* Right-preconditioned restarted GMRES (Saad & Schultz 1986; modified
 * Gram-Schmidt, Givens rotations): the residual it controls is the true one,
 * ||b - A x|| <= tol ||b||. */
static int solve_gmres(hf__mf *mf, const double *b, double *x, double *wk, int maxit) {
  const size_t len = mf->n * mf->NL;
  const int m = HF__MF_RESTART;
  double *V = wk, *Z = V + (size_t)(m + 1) * len, *tmp = Z + len, *buf = tmp + len;
  double Hs[(HF__MF_RESTART + 1) * HF__MF_RESTART], cs[HF__MF_RESTART], sn[HF__MF_RESTART], g[HF__MF_RESTART + 1],
      yv[HF__MF_RESTART];
  const double bn = sqrt(dot(len, b, b));
  mf->iters = 0;
  mf->resid = 0.0;
  if (bn == 0.0) {
    memset(x, 0, len * sizeof *x);
    return HF_OK;
  }
  int zero = 1; /* a cold start: A x = 0, no product */
  for (size_t i = 0; i < len && zero; ++i) zero = x[i] == 0.0;
  for (;;) {
    mf->fmm_pe = mf->fmm_p;
    if (zero) memcpy(V, b, len * sizeof *V);
    else {
      system_apply(mf, x, V, tmp);
      for (size_t i = 0; i < len; ++i) V[i] = b[i] - V[i];
    }
    zero = 0;
    double beta = sqrt(dot(len, V, V));
    mf->resid = beta / bn;
    if (beta <= mf->tol * bn) return HF_OK;
    if (mf->iters >= maxit) {
      snprintf(mf->msg, sizeof mf->msg, "GMRES did not converge in %d iterations (residual %.3g)", maxit, beta / bn);
      return HF_ENUMERIC;
    }
    for (size_t i = 0; i < len; ++i) V[i] /= beta;
    memset(g, 0, sizeof g);
    g[0] = beta;
    int j = 0;
    for (; j < m && mf->iters < maxit; ++j) {
      double *w = V + (size_t)(j + 1) * len;
      precondition(mf, V + (size_t)j * len, Z, buf);
      /* relaxed far field (Bouras & Fraysse 2005; Simoncini & Szyld 2003):
       * the product's error may grow as the residual falls, to
       * HF__MF_RELAX tol ||b|| / ||r_j||, never below the far-field
       * tolerance; the true residual that ends a cycle is at full accuracy */
      const double d0 = far_tolerance(mf), d = fabs(g[j]) > 0.0 ? HF__MF_RELAX * mf->tol * bn / fabs(g[j]) : d0;
      far_accuracy(mf, d > d0 ? d : d0);
      system_apply(mf, Z, w, tmp);
      mf->iters++;
      for (int i = 0; i <= j; ++i) {
        const double *vi = V + (size_t)i * len;
        const double h = dot(len, w, vi);
        Hs[i * m + j] = h;
        for (size_t t = 0; t < len; ++t) w[t] -= h * vi[t];
      }
      const double hn = sqrt(dot(len, w, w));
      Hs[(j + 1) * m + j] = hn;
      if (hn > 0.0)
        for (size_t t = 0; t < len; ++t) w[t] /= hn;
      for (int i = 0; i < j; ++i) { /* previous rotations on the new column */
        const double a = Hs[i * m + j], c = Hs[(i + 1) * m + j];
        Hs[i * m + j] = cs[i] * a + sn[i] * c;
        Hs[(i + 1) * m + j] = -sn[i] * a + cs[i] * c;
      }
      const double a = Hs[j * m + j], c = Hs[(j + 1) * m + j], r = hypot(a, c);
      cs[j] = r > 0.0 ? a / r : 1.0;
      sn[j] = r > 0.0 ? c / r : 0.0;
      Hs[j * m + j] = r;
      Hs[(j + 1) * m + j] = 0.0;
      g[j + 1] = -sn[j] * g[j];
      g[j] = cs[j] * g[j];
      if (fabs(g[j + 1]) <= 0.5 * mf->tol * bn || hn == 0.0) {
        ++j;
        break;
      }
    }
    for (int i = j - 1; i >= 0; --i) { /* y = H^-1 g, then x += P^-1 V y */
      double s = g[i];
      for (int t = i + 1; t < j; ++t) s -= Hs[i * m + t] * yv[t];
      yv[i] = s / Hs[i * m + i];
    }
    memset(tmp, 0, len * sizeof *tmp);
    for (int i = 0; i < j; ++i) {
      const double *vi = V + (size_t)i * len;
      for (size_t t = 0; t < len; ++t) tmp[t] += yv[i] * vi[t];
    }
    precondition(mf, tmp, Z, buf);
    for (size_t t = 0; t < len; ++t) x[t] += Z[t];
  }
}

/* Forces (and torques if t6) f: 3 per bead (or 6: F, T); velocities u: U (or
 * U, Omega). */
static int apply_ft(hf__mf *mf, const double *f, double *u, int t6) {
  if (!mf) return HF_EINVAL;
  const size_t n = mf->n, NL = mf->NL, nt = n * NL;
  if (n == 0) return HF_OK;
  if (!f || !u) return fail(mf, HF_EINVAL, "NULL argument");
  if (!mf->ready) return fail(mf, HF_EINVAL, "no prepared configuration (the last prepare failed)");
  const int nc = t6 ? 6 : 3; /* components a bead in f and u */
  if (!finite_vec(f, (size_t)nc * n)) return fail(mf, HF_EINVAL, "non-finite force");
  const int lub = mf->nlub > 0;
  size_t kmax = 0;
  for (size_t c = 0; c < mf->ncl; ++c)
    if (mf->cl_start[c + 1] - mf->cl_start[c] > kmax) kmax = mf->cl_start[c + 1] - mf->cl_start[c];
  const size_t need = (lub ? HF__MF_RESTART + 5 : 6) * nt + kmax * NL;
  if (grow_d(&mf->kv, &mf->kv_cap, need)) return fail(mf, HF_ENOMEM, "out of memory for the Krylov vectors");
  if (!mf->x0 || mf->x0_cap < nt) {
    double *p = realloc(mf->x0, nt * sizeof *p);
    if (!p) return fail(mf, HF_ENOMEM, "out of memory for the warm start");
    mf->x0 = p;
    mf->x0_cap = nt;
  }
  double *b = mf->kv, *wk = b + nt, *sol = mf->x0;
  const int warm = mf->x0_n == n && mf->x0_mode == lub;
  if (!warm) memset(sol, 0, nt * sizeof *sol);
  mf->x0_n = 0;
  const int maxit = 20 + (int)(nt < 2000 ? nt : 2000);
  mf->fmm_pe = mf->fmm_p;
  mf->nprod = mf->nrelax = 0;
  /* t = G [0; d F] (d T too with torques) */
  double *g = wk, *t = wk + nt;
  memset(g, 0, nt * sizeof *g);
  for (size_t i = 0; i < n; ++i)
    for (int a = 0; a < nc; ++a) g[i * NL + mf->gidx[a]] = (a < 3 ? DF_ : DT_) * f[(size_t)nc * i + a];
  galerkin_apply(mf, g, t);
  for (size_t i = 0; i < nt; ++i) b[i] = mf->ish[i % NL] ? -t[i] : 0.0;
  int st;
  if (!lub) {
    if ((st = solve_cg(mf, b, sol, wk, maxit))) return st;
    /* U = DF (G (c_h + g))_F, Omega = DT (G (c_h + g))_T */
    memcpy(g, sol, nt * sizeof *g);
    for (size_t i = 0; i < n; ++i)
      for (int a = 0; a < nc; ++a) g[i * NL + mf->gidx[a]] = (a < 3 ? DF_ : DT_) * f[(size_t)nc * i + a];
    galerkin_apply(mf, g, t);
    for (size_t i = 0; i < n; ++i)
      for (int a = 0; a < nc; ++a) u[(size_t)nc * i + a] = (a < 3 ? DF_ : DT_) * t[i * NL + mf->gidx[a]];
  } else {
    for (size_t i = 0; i < n; ++i)
      for (int a = 0; a < 6; ++a) b[i * NL + mf->gidx[a]] = t[i * NL + mf->gidx[a]] * (a < 3 ? DF_ : DT_);
    if ((st = solve_gmres(mf, b, sol, wk, maxit))) return st;
    for (size_t i = 0; i < n; ++i)
      for (int a = 0; a < nc; ++a) u[(size_t)nc * i + a] = sol[i * NL + mf->gidx[a]];
  }
  if (!finite_vec(u, (size_t)nc * n)) return fail(mf, HF_ENUMERIC, "non-finite result");
  mf->x0_n = n;
  mf->x0_mode = lub;
  return HF_OK;
}

int hf__mf_apply(hf__mf *mf, const double *f, double *u) { return apply_ft(mf, f, u, 0); }
int hf__mf_apply_grand(hf__mf *mf, const double *ft, double *uw) { return apply_ft(mf, ft, uw, 1); }
