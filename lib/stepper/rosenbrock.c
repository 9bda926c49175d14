/* Linearly implicit Rosenbrock-W stepper ROS34PW2 (Rang & Angermann 2005):
 * 4 stages, order 3, embedded order 2, stiffly accurate, L-stable, and a
 * W-method: it keeps order 3 with any approximation W of the Jacobian.
 *
 * For dx/dt = M(x) F(t, x) it uses W = M(x0) dF/dx(x0): the mobility frozen
 * at the start of the step (possibly the cached matrix of a nearby
 * configuration, see mobility_cache.c), (dM/dx) F neglected, the user force
 * callback explicit, and no time derivative. Each stage solves
 * (I - h gamma W) K_i = h f_i + h W sum_j g_ij K_j with one LU factorisation
 * of I - h gamma W per trial step (LAPACK dgetrf/dgetrs). In fiber-block mode
 * (hf_stepper_set_jacobian_mode) W keeps only the blocks of groups of close
 * fibers (a fiber alone, or fibers nearly touching): each group's own
 * mobility times its force Jacobian, factorised group by group. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <cblas.h>
#include <lapacke.h>

#include "internal/mobility_impl.h"
#include "internal/cells.h"
#include "internal/stepper_impl.h"
#include "internal/system_impl.h"

/* Rang & Angermann (2005), BIT 45: ROS34PW2, in the a/g form of stepper_impl.h.
 * The order conditions are checked by tests/test_stiff.c. */
const hf__ros_tableau hf__ros34pw2_tableau = {
    4, 3, 2, 4.3586652150845900e-01,
    {{0.0, 0.0, 0.0, 0.0},
     {8.7173304301691801e-01, 0.0, 0.0, 0.0},
     {8.4457060015369423e-01, -1.1299064236484185e-01, 0.0, 0.0},
     {0.0, 0.0, 1.0, 0.0}},
    {{0.0, 0.0, 0.0, 0.0},
     {-8.7173304301691801e-01, 0.0, 0.0, 0.0},
     {-9.0338057013044082e-01, 5.4180672388095326e-02, 0.0, 0.0},
     {2.4212380706095346e-01, -1.2232505839045147e+00, 5.4526025533510214e-01, 0.0}},
    {2.4212380706095346e-01, -1.2232505839045147e+00, 1.5452602553351020e+00, 4.3586652150845900e-01},
    {3.7810903145819369e-01, -9.6042292212423178e-02, 5.0e-01, 2.1793326075422950e-01}};

/* W = M J, exploiting the block sparsity of J (bonded neighbours only):
 * column block q of W is sum_p M[:, block p] J[block p, block q]. */
static void mobility_times_jacobian(size_t n3, const double *M, const double *J, double *W) {
  const size_t n = n3 / 3;
  memset(W, 0, n3 * n3 * sizeof *W);
  for (size_t p = 0; p < n; p++)
    for (size_t q = 0; q < n; q++) {
      const double *B = J + 3 * p * n3 + 3 * q;
      int nz = 0;
      for (int i = 0; i < 3 && !nz; i++)
        for (int j = 0; j < 3; j++)
          if (B[i * n3 + j] != 0.0) {
            nz = 1;
            break;
          }
      if (!nz) continue;
      for (size_t r = 0; r < n3; r++) {
        const double *m = M + r * n3 + 3 * p;
        double *w = W + r * n3 + 3 * q;
        for (int j = 0; j < 3; j++) w[j] += m[0] * B[j] + m[1] * B[n3 + j] + m[2] * B[2 * n3 + j];
      }
    }
}

/* W at y (unless still valid): the Jacobian, the mobility (cache), their product. */
static int build_w(hf_stepper *st, const double *y) {
  int rc = hf__stepper_alloc_implicit(st);
  if (rc != HF_OK) return rc;
  const size_t n3 = st->n3;
  if (st->have_w && memcmp(st->w_y, y, n3 * sizeof *y) == 0) return HF_OK;
  st->have_w = 0;
  if ((rc = hf__mobility_cache(st, y, hf__reuse_tol_w(st))) != HF_OK) return rc;
  st->njac++;
  if (st->jac_override != NULL) {
    rc = st->jac_override(st, y, st->wmat, st->jac_override_ctx);
    if (rc != HF_OK) return hf__fail(&st->err, rc, "Jacobian override failed (%d)", rc);
  } else {
    rc = hf__system_jacobian_origin(st->sys, y, st->origin, st->xscratch, NULL, st->jac, NULL);
    if (rc != HF_OK) return hf__propagate(&st->err, &st->sys->err);
    mobility_times_jacobian(n3, st->mob_mat, st->jac, st->wmat);
  }
  memcpy(st->w_y, y, n3 * sizeof *y);
  st->have_w = 1;
  return HF_OK;
}

/* v (n3) gathered into / scattered from the bead order of group g. */
static void gather(const hf_stepper *st, size_t g, const double *v, double *out) {
  for (size_t q = st->gbstart[g]; q < st->gbstart[g + 1]; q++)
    memcpy(out + 3 * (q - st->gbstart[g]), v + 3 * st->gbead[q], 3 * sizeof *v);
}
static void scatter(const hf_stepper *st, size_t g, const double *in, double *v) {
  for (size_t q = st->gbstart[g]; q < st->gbstart[g + 1]; q++)
    memcpy(v + 3 * st->gbead[q], in + 3 * (q - st->gbstart[g]), 3 * sizeof *v);
}

static size_t uf_find(size_t *par, size_t a) {
  while (par[a] != a) a = par[a] = par[par[a]];
  return a;
}

/* The groups of fibers that share a block of W at the absolute positions x:
 * fibers with two beads closer than HF__BLOCK_JOIN radii (a surface gap
 * below one radius: their mutual mobility then carries one fiber's stiff
 * forces to the other, which a per-fiber W would leave explicit) are joined,
 * pair by pair in (i, j) order, as long as a group stays within
 * HF__BLOCK_MAX_BEADS beads. A group's root is its lowest fiber, groups are
 * numbered in the order of their roots, fibers in increasing order within. */
static int make_groups(hf_stepper *st, const double *x) {
  const hf_system *sys = st->sys;
  const size_t nf = sys->nfibers, n = st->n3 / 3;
  size_t *par = st->gscratch, *size = par + nf, *gid = par + 2 * nf;
  const size_t *fib_of = st->gfib_of;
  for (size_t f = 0; f < nf; f++) {
    par[f] = f;
    size[f] = sys->fiber_off[f + 1] - sys->fiber_off[f];
  }
  if (nf > 1 && hf__cell_pairs(n, x, HF__BLOCK_JOIN * sys->radius, &st->gpairs) != HF_OK)
    return hf__fail(&st->err, HF_ENOMEM, "out of memory for the block groups");
  for (size_t k = 0; nf > 1 && k < st->gpairs.n; k++) {
    const size_t a = uf_find(par, fib_of[st->gpairs.i[k]]), b = uf_find(par, fib_of[st->gpairs.j[k]]);
    if (a == b || size[a] + size[b] > HF__BLOCK_MAX_BEADS) continue;
    const size_t lo = a < b ? a : b, hi = a < b ? b : a; /* the root stays the set's lowest fiber */
    par[hi] = lo;
    size[lo] += size[hi];
  }
  size_t ng = 0;
  for (size_t f = 0; f < nf; f++) { /* a root comes before its members */
    const size_t r = uf_find(par, f);
    gid[f] = r == f ? ng++ : gid[r];
  }
  memset(st->gfstart, 0, (ng + 1) * sizeof *st->gfstart);
  memset(st->gbstart, 0, (ng + 1) * sizeof *st->gbstart);
  for (size_t f = 0; f < nf; f++) {
    st->gfstart[gid[f] + 1]++;
    st->gbstart[gid[f] + 1] += sys->fiber_off[f + 1] - sys->fiber_off[f];
  }
  for (size_t g = 0; g < ng; g++) {
    st->gfstart[g + 1] += st->gfstart[g];
    st->gbstart[g + 1] += st->gbstart[g];
  }
  size_t *fslot = size, *bslot = par; /* the union-find is done: reuse as fill pointers */
  for (size_t g = 0; g < ng; g++) {
    fslot[g] = st->gfstart[g];
    bslot[g] = st->gbstart[g];
  }
  for (size_t f = 0; f < nf; f++) {
    const size_t g = gid[f];
    st->gfib[fslot[g]++] = f;
    for (size_t b = sys->fiber_off[f]; b < sys->fiber_off[f + 1]; b++) st->gbead[bslot[g]++] = b;
  }
  st->ngroup = ng;
  return HF_OK;
}

/* The block W at y (unless still valid): per group G of fibers (make_groups),
 * W_G = M_G J_GG, M_G the evaluator's mobility of the group's beads alone
 * (at the positions the evaluator takes: absolute for evaluators that are
 * not translation invariant), J_GG block-diagonal with the fibers' blocks of
 * dF/dx. No 3M x 3M array. */
static int build_w_blocks(hf_stepper *st, const double *y) {
  int rc = hf__stepper_alloc_blocks(st);
  if (rc != HF_OK) return rc;
  const size_t n3 = st->n3;
  if (st->have_bw && memcmp(st->bw_y, y, n3 * sizeof *y) == 0) return HF_OK;
  st->have_bw = 0;
  st->njac++;
  const hf_system *sys = st->sys;
  rc = hf__system_jacobian_blocks(st->sys, y, st->origin, st->xscratch, st->boff, st->bjac);
  if (rc != HF_OK) return hf__propagate(&st->err, &st->sys->err);
  const double *x = hf__mobility_positions(st, y, st->xscratch);
  if ((rc = make_groups(st, x)) != HF_OK) return rc;
  /* block offsets and storage */
  size_t need = 0;
  for (size_t g = 0; g < st->ngroup; g++) {
    const size_t m3 = 3 * (st->gbstart[g + 1] - st->gbstart[g]);
    st->goff[g] = need;
    need += m3 * m3;
  }
  st->goff[st->ngroup] = need;
  if (need > st->gcap) {
    double *p = realloc(st->gmob, 3 * need * sizeof *p);
    if (p == NULL) return hf__fail(&st->err, HF_ENOMEM, "cannot allocate the W blocks (%zu doubles)", 3 * need);
    st->gmob = p;
    st->gcap = need;
  }
  st->gw = st->gmob + st->gcap;
  st->glu = st->gmob + 2 * st->gcap;
  for (size_t g = 0; g < st->ngroup; g++) {
    const size_t b0 = st->gbstart[g], nb = st->gbstart[g + 1] - b0, o = st->goff[g];
    const int m3 = (int)(3 * nb);
    gather(st, g, x, st->gx);
    rc = hf_mobility_matrix(st->mob, nb, st->gx, st->gmob + o);
    if (rc != HF_OK) {
      hf__propagate(&st->err, &st->mob->err);
      return rc == HF_EINVAL ? hf__fail(&st->err, HF_EDOMAIN, "%s", st->mob->err.msg) : rc;
    }
    size_t col = 0; /* W_G[:, fiber f's columns] = M_G[:, those columns] J_ff */
    for (size_t k = st->gfstart[g]; k < st->gfstart[g + 1]; k++) {
      const size_t f = st->gfib[k];
      const int mf = (int)(3 * (sys->fiber_off[f + 1] - sys->fiber_off[f]));
      cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, m3, mf, mf, 1.0, st->gmob + o + col, m3,
                  st->bjac + st->boff[f], mf, 0.0, st->gw + o + col, m3);
      col += (size_t)mf;
    }
  }
  memcpy(st->bw_y, y, n3 * sizeof *y);
  st->have_bw = 1;
  return HF_OK;
}

/* W and the LU of I - h gamma W at y, dense or by fiber blocks. Row-major
 * I - h gamma W is factorised as its transpose in column-major storage (no
 * copy) and solved with trans = 'T'. */
static int factorize(hf_stepper *st, const double *y, double h, int blocks) {
  const double hg = h * hf__ros34pw2_tableau.gamma;
  int rc = blocks ? build_w_blocks(st, y) : build_w(st, y);
  if (rc != HF_OK) return rc;
  const size_t nblk = blocks ? st->ngroup : 1;
  for (size_t g = 0; g < nblk; g++) {
    const size_t m3 = blocks ? 3 * (st->gbstart[g + 1] - st->gbstart[g]) : st->n3;
    const double *w = blocks ? st->gw + st->goff[g] : st->wmat;
    double *lu = blocks ? st->glu + st->goff[g] : st->lu;
    lapack_int *ipiv = blocks ? (lapack_int *)st->bipiv + 3 * st->gbstart[g] : st->ipiv;
    for (size_t i = 0; i < m3 * m3; i++) lu[i] = -hg * w[i];
    for (size_t i = 0; i < m3; i++) lu[i * m3 + i] += 1.0;
    const lapack_int info = LAPACKE_dgetrf_work(LAPACK_COL_MAJOR, (lapack_int)m3, (lapack_int)m3, lu,
                                                (lapack_int)m3, ipiv);
    if (info != 0)
      return hf__fail(&st->err, info > 0 ? HF_ENUMERIC : HF_ELAPACK,
                      "I - h gamma W is singular at h = %.6g (dgetrf info %d%s)", h, (int)info,
                      blocks ? ", fiber block" : "");
  }
  return HF_OK;
}

/* wg = W g (dense, or block by block). */
static void w_times(const hf_stepper *st, int blocks, const double *g, double *wg) {
  if (!blocks) {
    cblas_dgemv(CblasRowMajor, CblasNoTrans, (int)st->n3, (int)st->n3, 1.0, st->wmat, (int)st->n3, g, 1, 0.0, wg, 1);
    return;
  }
  for (size_t q = 0; q < st->ngroup; q++) {
    const int m3 = (int)(3 * (st->gbstart[q + 1] - st->gbstart[q]));
    gather(st, q, g, st->gv);
    cblas_dgemv(CblasRowMajor, CblasNoTrans, m3, m3, 1.0, st->gw + st->goff[q], m3, st->gv, 1, 0.0, st->gwv, 1);
    scatter(st, q, st->gwv, wg);
  }
}

/* K <- (I - h gamma W)^{-1} K with the factorisation of factorize(). */
static int solve(hf_stepper *st, int blocks, double *K) {
  const size_t nblk = blocks ? st->ngroup : 1;
  for (size_t g = 0; g < nblk; g++) {
    const size_t first = blocks ? st->gbstart[g] : 0;
    const size_t m3 = blocks ? 3 * (st->gbstart[g + 1] - first) : st->n3;
    const double *lu = blocks ? st->glu + st->goff[g] : st->lu;
    const lapack_int *ipiv = blocks ? (const lapack_int *)st->bipiv + 3 * first : st->ipiv;
    double *v = blocks ? st->gv : K;
    if (blocks) gather(st, g, K, v);
    const lapack_int info = LAPACKE_dgetrs_work(LAPACK_COL_MAJOR, 'T', (lapack_int)m3, 1, lu, (lapack_int)m3,
                                                ipiv, v, (lapack_int)m3);
    if (info != 0) return hf__fail(&st->err, HF_ELAPACK, "dgetrs failed (info %d)", (int)info);
    if (blocks) scatter(st, g, v, K);
  }
  return HF_OK;
}

static int ros_trial(hf_stepper *st, double t, const double *y, double h, double *ynew,
                     double *err) {
  const hf__ros_tableau *tb = &hf__ros34pw2_tableau;
  const size_t n3 = st->n3;
  const int blocks = hf__stepper_uses_blocks(st);
  int rc = factorize(st, y, h, blocks);
  if (rc != HF_OK) return rc;
  double *const *K = st->k + 1; /* K[0..3] = st->k[1..4] */
  double *g = st->k[5], *wg = st->k[6];
  for (int i = 0; i < tb->stages; i++) {
    double *Ki = K[i];
    if (i == 0) {
      for (size_t m = 0; m < n3; m++) Ki[m] = h * st->k[0][m];
    } else {
      double ai = 0.0;
      for (size_t m = 0; m < n3; m++) {
        double s = 0.0, q = 0.0;
        for (int j = 0; j < i; j++) {
          s += tb->a[i][j] * K[j][m];
          q += tb->g[i][j] * K[j][m];
        }
        st->ytmp[m] = y[m] + s;
        g[m] = q;
      }
      for (int j = 0; j < i; j++) ai += tb->a[i][j];
      if ((rc = hf__stepper_rhs(st, t + ai * h, st->ytmp, Ki)) != HF_OK) return rc;
      w_times(st, blocks, g, wg);
      for (size_t m = 0; m < n3; m++) Ki[m] = h * (Ki[m] + wg[m]);
    }
    rc = solve(st, blocks, Ki);
    st->nlinsolve++;
    if (rc != HF_OK) return rc;
    if (!hf__all_finite(Ki, n3))
      return hf__fail(&st->err, HF_ENUMERIC, "stage %d of the step h = %.6g is not finite", i + 1, h);
  }
  for (size_t m = 0; m < n3; m++) {
    double s = 0.0, e = 0.0;
    for (int i = 0; i < tb->stages; i++) {
      s += tb->b[i] * K[i][m];
      e += (tb->b[i] - tb->bhat[i]) * K[i][m];
    }
    ynew[m] = y[m] + s;
    g[m] = e;
  }
  /* y1 is not a stage point: check that the forces accept it (bonds inside
   * their windows, finite callback forces), or the next step could not start.
   * A domain check, not a right-hand side: not counted in nforce. */
  rc = hf__system_forces_at(st->sys, t + h, ynew, st->origin, st->xscratch, st->force);
  if (rc != HF_OK) return hf__propagate(&st->err, &st->sys->err);
  return hf__step_error(st, g, y, ynew, err);
}

/* No continuous extension of its own (none is published with the method): the
 * cubic Hermite interpolant's error, O(h^4), is of the order of the step's own
 * local error (order 3), as tests/test_steppers.c measures at the midpoints. */
const hf__stepper_ops hf__ros34pw2_ops = {"ros34pw2", 3, 1, ros_trial, 0, 1, NULL};
