/* Linearly implicit Rosenbrock-W stepper ROS34PW2 (Rang & Angermann 2005):
 * 4 stages, order 3, embedded order 2, stiffly accurate, L-stable, and a
 * W-method: it keeps order 3 with any approximation W of the Jacobian.
 *
 * For dx/dt = M(x) F(t, x) it uses W = M(x0) dF/dx(x0): the mobility frozen
 * at the start of the step (possibly the cached matrix of a nearby
 * configuration, see mobility_cache.c), (dM/dx) F neglected, the user force
 * callback explicit, and no time derivative. Each stage solves
 * (I - h gamma W) K_i = h f_i + h W sum_j g_ij K_j with one LU factorisation
 * of I - h gamma W per trial step (LAPACK dgetrf/dgetrs). */
#include <math.h>
#include <string.h>

#include <cblas.h>
#include <lapacke.h>

#include "internal/mobility_impl.h"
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

static int ros_trial(hf_stepper *st, double t, const double *y, double h, double *ynew,
                     double *err) {
  const hf__ros_tableau *tb = &hf__ros34pw2_tableau;
  const size_t n3 = st->n3;
  int rc = build_w(st, y);
  if (rc != HF_OK) return rc;
  /* I - h gamma W, row-major; factorised as its transpose in column-major
   * storage (no copy) and solved with trans = 'T'. */
  const double hg = h * tb->gamma;
  for (size_t i = 0; i < n3 * n3; i++) st->lu[i] = -hg * st->wmat[i];
  for (size_t i = 0; i < n3; i++) st->lu[i * n3 + i] += 1.0;
  lapack_int *ipiv = st->ipiv;
  lapack_int info = LAPACKE_dgetrf_work(LAPACK_COL_MAJOR, (lapack_int)n3, (lapack_int)n3, st->lu,
                                        (lapack_int)n3, ipiv);
  if (info != 0)
    return hf__fail(&st->err, info > 0 ? HF_ENUMERIC : HF_ELAPACK,
                    "I - h gamma W is singular at h = %.6g (dgetrf info %d)", h, (int)info);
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
      cblas_dgemv(CblasRowMajor, CblasNoTrans, (int)n3, (int)n3, 1.0, st->wmat, (int)n3, g, 1, 0.0, wg, 1);
      for (size_t m = 0; m < n3; m++) Ki[m] = h * (Ki[m] + wg[m]);
    }
    info = LAPACKE_dgetrs_work(LAPACK_COL_MAJOR, 'T', (lapack_int)n3, 1, st->lu, (lapack_int)n3,
                               ipiv, Ki, (lapack_int)n3);
    st->nlinsolve++;
    if (info != 0) return hf__fail(&st->err, HF_ELAPACK, "dgetrs failed (info %d)", (int)info);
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
  *err = hf__error_norm(st, g, y, ynew);
  return HF_OK;
}

/* No continuous extension of its own (none is published with the method): the
 * cubic Hermite interpolant's error, O(h^4), is of the order of the step's own
 * local error (order 3), as tests/test_steppers.c measures at the midpoints. */
const hf__stepper_ops hf__ros34pw2_ops = {"ros34pw2", 3, 1, ros_trial, 0, 1, NULL};
