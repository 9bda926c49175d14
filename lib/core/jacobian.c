/* Analytic Jacobian of the potentials' forces, dF/dx = -d2U/dx2: dense
 * (3M x 3M, row-major) and Jacobian-vector products.
 *
 * Stretching: U(l) per bond b = x_{n+1} - x_n, l = |b|, e = b/l. With
 * phi = dU/dl and phi' = d2U/dl2 the Hessian with respect to b is
 *   H_b = phi' e e^T + (phi / l) (I - e e^T),
 * and the bond contributes -H_b to the diagonal blocks (n,n), (n+1,n+1) and
 * +H_b to (n,n+1), (n+1,n); phi and phi' come from hf__bond_law (potential.c),
 * the one place the FENE window and formula are coded.
 *
 * Bending: U = C beta^2 at bead n, a = x_n - x_{n-1}, b = x_{n+1} - x_n,
 * c = cos(beta). With g(c) = beta^2 (beta = arccos c):
 *   g'(c) = -2 beta / sin(beta),  g''(c) = 2 (sin beta - beta cos beta) / sin^3 beta,
 * both smooth at beta = 0 (limits -2 and 2/3; series below a threshold). With
 * u_a = dc/da = (b^ - c a^)/|a| and u_b = dc/db = (a^ - c b^)/|b| (computed from
 * cross products, accurate for nearly parallel bonds) the second derivatives of c are
 *   c_aa = -(a^ u_a^T + u_a a^T + c P_a/|a|)/|a|,    P_a = I - a^ a^T,
 *   c_ab = ((I - b^ b^T)/|b| - a^ u_b^T)/|a|,    c_ba = c_ab^T,
 *   c_bb = -(b^ u_b^T + u_b b^T + c P_b/|b|)/|b|,
 * and Hess(beta^2) over (a, b) is g'' (u u^T) + g' (c_xx). It is exact and
 * finite at beta = 0; beta^2 has a conical point at beta = pi (not smooth). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "internal/system_impl.h"
#include "internal/vec3.h"

/* 3x3 Hessian of a bond's energy with respect to its vector b (row-major);
 * the stretching law itself is hf__bond_law (potential.c). */
static int bond_hessian(const hf__potential *p, const double *b, double *H, size_t fib,
                        size_t n, hf__error *err) {
  const double l = sqrt(dot3(b, b));
  double phi, dphi;
  int rc = hf__bond_law(p, l, fib, n, NULL, &phi, &dphi, err);
  if (rc != HF_OK) return rc;
  if (!(l > 0.0))
    return hf__fail(err, HF_EDOMAIN, "beads %zu and %zu of fiber %zu coincide (from 1)", n + 1, n + 2,
                    fib + 1);
  const double e3[3] = {b[0] / l, b[1] / l, b[2] / l}, t = phi / l;
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++)
      H[3 * i + j] = (dphi - t) * e3[i] * e3[j] + (i == j ? t : 0.0);
  return HF_OK;
}

/* beta / sin(beta) and (sin beta - beta cos beta) / sin^3 beta, smooth at 0. */
static void bend_factors(double beta, double s, double c, double *q, double *r) {
  const double b2 = beta * beta;
  *q = beta < 1e-4 ? 1.0 + b2 / 6.0 : beta / s;
  /* series 1/3 + 2 b^2/15 + 2 b^4/63 (+ O(b^6)); the closed form cancels below 1e-2 */
  *r = beta < 1e-2 ? 1.0 / 3.0 + b2 * (2.0 / 15.0 + b2 * (2.0 / 63.0)) : (s - beta * c) / (s * s * s);
}

/* 6x6 Hessian of beta^2 over (a, b) (row-major, a first). */
static int bend_hessian(const double *a, const double *b, double *H, size_t fib, size_t n,
                        hf__error *err) {
  double w[3];
  cross3(a, b, w);
  const double la = sqrt(dot3(a, a)), lb = sqrt(dot3(b, b));
  if (!(la > 0.0 && lb > 0.0))
    return hf__fail(err, HF_EDOMAIN, "bead %zu of fiber %zu coincides with a neighbour (from 1)", n + 1,
                    fib + 1);
  const double lalb = la * lb;
  const double c = dot3(a, b) / lalb, s = sqrt(dot3(w, w)) / lalb;
  const double beta = atan2(s, c);
  double q, r;
  bend_factors(beta, s, c, &q, &r);
  const double g1 = -2.0 * q, g2 = 2.0 * r;
  double ah[3], bh[3], wa[3], bw[3], ua[3], ub[3];
  cross3(w, a, wa); /* (a x b) x a = b |a|^2 - a (a.b) */
  cross3(b, w, bw); /* b x (a x b) = a |b|^2 - b (a.b) */
  for (int i = 0; i < 3; i++) {
    ah[i] = a[i] / la;
    bh[i] = b[i] / lb;
    ua[i] = wa[i] / (la * la * lalb); /* (b^ - c a^)/|a| */
    ub[i] = bw[i] / (lb * lb * lalb); /* (a^ - c b^)/|b| */
  }
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) {
      const double id = i == j ? 1.0 : 0.0;
      const double caa = -(ah[i] * ua[j] + ua[i] * ah[j] + c * (id - ah[i] * ah[j]) / la) / la;
      const double cbb = -(bh[i] * ub[j] + ub[i] * bh[j] + c * (id - bh[i] * bh[j]) / lb) / lb;
      const double cab = ((id - bh[i] * bh[j]) / lb - ah[i] * ub[j]) / la;
      H[6 * i + j] = g2 * ua[i] * ua[j] + g1 * caa;
      H[6 * (i + 3) + j + 3] = g2 * ub[i] * ub[j] + g1 * cbb;
      H[6 * i + j + 3] = g2 * ua[i] * ub[j] + g1 * cab;
      H[6 * (j + 3) + i] = H[6 * i + j + 3];
    }
  return HF_OK;
}

/* Where Jacobian blocks go: the dense 3M x 3M matrix J (boff NULL), or only
 * the diagonal fiber blocks, fiber f's (3 n_f)^2 row-major block at J + boff[f]. */
typedef struct jsink {
  double *J;
  const hf_system *sys;
  const size_t *boff;
} jsink;

/* J[p, q] += s * B (3x3 block of bead p of fiber fp, bead q of fiber fq);
 * blocks between different fibers are dropped by a fiber-block sink. */
static void add_block(const jsink *sk, size_t fp, size_t fq, size_t p, size_t q, double s,
                      const double *B, size_t bstride) {
  double *J = sk->J;
  size_t ld = 3 * sk->sys->nbeads;
  if (sk->boff != NULL) {
    if (fp != fq) return;
    const size_t first = sk->sys->fiber_off[fp];
    J += sk->boff[fp];
    ld = 3 * (sk->sys->fiber_off[fp + 1] - first);
    p -= first;
    q -= first;
  }
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) J[(3 * p + i) * ld + 3 * q + j] += s * B[i * bstride + j];
}

static void mat3_vec(const double *H, size_t stride, const double *v, double *out) {
  for (int i = 0; i < 3; i++) out[i] = H[i * stride] * v[0] + H[i * stride + 1] * v[1] + H[i * stride + 2] * v[2];
}

/* One potential's contribution to the sink's J (if sk->J != NULL) and/or Jv (may be NULL). */
static int potential_jacobian(const hf__potential *p, const hf_system *sys, const double *x,
                              const double *v, const jsink *sk, double *Jv, hf__error *err) {
  if (hf__potential_is_inert(p)) return HF_OK;
  double *const J = sk->J;
  size_t f0, f1; /* the fibers of a bond or bending potential */
  hf__potential_fibers(p, sys, &f0, &f1);
  switch (p->kind) {
  case HF__POT_CONSTANT_FORCE:
    return HF_OK; /* position-independent */
  case HF__POT_USER: /* needs absolute positions: hf__user_potential_jacobian */
    break;
  case HF__POT_FENE:
  case HF__POT_HARMONIC:
    for (size_t fib = f0; fib < f1; fib++) {
      const size_t first = sys->fiber_off[fib];
      for (size_t n = first; n + 1 < sys->fiber_off[fib + 1]; n++) {
        const double b[3] = {x[3 * n + 3] - x[3 * n], x[3 * n + 4] - x[3 * n + 1], x[3 * n + 5] - x[3 * n + 2]};
        double H[9] = {0};
        int rc = bond_hessian(p, b, H, fib, n - first, err);
        if (rc != HF_OK) return rc;
        if (J != NULL) {
          add_block(sk, fib, fib, n, n, -1.0, H, 3);
          add_block(sk, fib, fib, n + 1, n + 1, -1.0, H, 3);
          add_block(sk, fib, fib, n, n + 1, 1.0, H, 3);
          add_block(sk, fib, fib, n + 1, n, 1.0, H, 3);
        }
        if (Jv != NULL) {
          const double d[3] = {v[3 * n + 3] - v[3 * n], v[3 * n + 4] - v[3 * n + 1], v[3 * n + 5] - v[3 * n + 2]};
          double hd[3];
          mat3_vec(H, 3, d, hd);
          for (int i = 0; i < 3; i++) {
            Jv[3 * n + i] += hd[i];
            Jv[3 * n + 3 + i] -= hd[i];
          }
        }
      }
    }
    return HF_OK;
  case HF__POT_REPULSION: {
    /* pair potential U(r) = F0 lambda exp(-(r - 2a)/lambda): Hessian in d = x_i - x_j
     * H = U'' rr + (U'/r)(I - rr), and J_ii = J_jj = -H, J_ij = J_ji = +H */
    const double F0 = p->p[0], lam = p->p[1], dia = 2.0 * sys->radius;
    const double reach = dia + HF__REPULSION_REACH * lam;
    for (size_t fa = 0; fa < sys->nfibers; fa++)
      for (size_t fb = fa + 1; fb < sys->nfibers; fb++)
        for (size_t i = sys->fiber_off[fa]; i < sys->fiber_off[fa + 1]; i++)
          for (size_t j = sys->fiber_off[fb]; j < sys->fiber_off[fb + 1]; j++) {
            const double d[3] = {x[3 * i] - x[3 * j], x[3 * i + 1] - x[3 * j + 1], x[3 * i + 2] - x[3 * j + 2]};
            const double r = sqrt(dot3(d, d));
            if (r >= reach || !(r > 0.0)) continue;
            const double e = exp(-(r - dia) / lam), u1 = -F0 * e, u2 = F0 * e / lam;
            double H[9];
            for (int a = 0; a < 3; a++)
              for (int b = 0; b < 3; b++) {
                const double rr = d[a] * d[b] / (r * r);
                H[3 * a + b] = u2 * rr + (u1 / r) * ((a == b) - rr);
              }
            if (J != NULL) {
              add_block(sk, fa, fa, i, i, -1.0, H, 3);
              add_block(sk, fb, fb, j, j, -1.0, H, 3);
              add_block(sk, fa, fb, i, j, 1.0, H, 3);
              add_block(sk, fb, fa, j, i, 1.0, H, 3);
            }
            if (Jv != NULL) {
              const double dv[3] = {v[3 * i] - v[3 * j], v[3 * i + 1] - v[3 * j + 1], v[3 * i + 2] - v[3 * j + 2]};
              double hd[3];
              mat3_vec(H, 3, dv, hd);
              for (int a = 0; a < 3; a++) {
                Jv[3 * i + a] -= hd[a];
                Jv[3 * j + a] += hd[a];
              }
            }
          }
    return HF_OK;
  }
  case HF__POT_BENDING: {
    const double C = p->p[0] / (2.0 * p->p[1]);
    for (size_t fib = f0; fib < f1; fib++) {
      const size_t first = sys->fiber_off[fib], last = sys->fiber_off[fib + 1];
      for (size_t n = first + 1; n + 1 < last; n++) {
        double a[3], b[3], H[36] = {0};
        for (int i = 0; i < 3; i++) {
          a[i] = x[3 * n + i] - x[3 * (n - 1) + i];
          b[i] = x[3 * (n + 1) + i] - x[3 * n + i];
        }
        int rc = bend_hessian(a, b, H, fib, n - first, err);
        if (rc != HF_OK) return rc;
        /* a = x_n - x_{n-1}, b = x_{n+1} - x_n: coefficients of beads n-1, n, n+1 */
        static const double Da[3] = {-1.0, 1.0, 0.0}, Db[3] = {0.0, -1.0, 1.0};
        if (J != NULL) {
          for (int P = 0; P < 3; P++)
            for (int Q = 0; Q < 3; Q++) {
              double blk[9];
              for (int i = 0; i < 3; i++)
                for (int j = 0; j < 3; j++)
                  blk[3 * i + j] = Da[P] * Da[Q] * H[6 * i + j] + Da[P] * Db[Q] * H[6 * i + j + 3] +
                                   Db[P] * Da[Q] * H[6 * (i + 3) + j] +
                                   Db[P] * Db[Q] * H[6 * (i + 3) + j + 3];
              add_block(sk, fib, fib, n - 1 + (size_t)P, n - 1 + (size_t)Q, -C, blk, 3);
            }
        }
        if (Jv != NULL) {
          double da[3], db[3], ha[3], hb[3], t[3];
          for (int i = 0; i < 3; i++) {
            da[i] = v[3 * n + i] - v[3 * (n - 1) + i];
            db[i] = v[3 * (n + 1) + i] - v[3 * n + i];
          }
          mat3_vec(H, 6, da, ha);
          mat3_vec(H + 3, 6, db, t);
          for (int i = 0; i < 3; i++) ha[i] += t[i];
          mat3_vec(H + 18, 6, da, hb);
          mat3_vec(H + 21, 6, db, t);
          for (int i = 0; i < 3; i++) hb[i] += t[i];
          for (int i = 0; i < 3; i++) {
            Jv[3 * (n - 1) + i] -= -C * ha[i];
            Jv[3 * n + i] -= C * (ha[i] - hb[i]);
            Jv[3 * (n + 1) + i] -= C * hb[i];
          }
        }
      }
    }
    return HF_OK;
  }
  }
  return hf__fail(err, HF_EINVAL, "unknown potential kind %d", (int)p->kind);
}

int hf__potential_jacobian(const hf__potential *p, const hf_system *sys, const double *x,
                           const double *v, double *J, double *Jv, hf__error *err) {
  const jsink sk = {J, sys, NULL};
  return potential_jacobian(p, sys, x, v, &sk, Jv, err);
}

int hf__system_jacobian_blocks(hf_system *sys, const double *y, const double *origin, double *xabs,
                               const size_t *boff, double *B) {
  const size_t n3 = 3 * sys->nbeads, nb = boff[sys->nfibers];
  hf__clear(&sys->err);
  if (!hf__all_finite(y, n3)) return hf__fail(&sys->err, HF_EDOMAIN, "positions are not finite");
  memset(B, 0, nb * sizeof *B);
  const jsink sk = {B, sys, boff};
  double *D = NULL; /* a user potential's Jacobian comes dense (its callbacks' contract) */
  const double *x = hf__system_absolute(sys, y, origin, xabs);
  int rc = HF_OK;
  for (size_t i = 0; i < sys->npot && rc == HF_OK; i++) {
    const hf__potential *p = &sys->pot[i];
    if (p->kind != HF__POT_USER) {
      rc = potential_jacobian(p, sys, y, NULL, &sk, NULL, &sys->err);
      continue;
    }
    if (!hf__user_potential_has_jacobian(p, sys)) continue;
    if (D == NULL && (D = malloc(n3 * n3 * sizeof *D)) == NULL)
      return hf__fail(&sys->err, HF_ENOMEM, "out of memory for a user potential's %zu x %zu Jacobian", n3, n3);
    memset(D, 0, n3 * n3 * sizeof *D);
    rc = hf__user_potential_jacobian(p, sys, x, NULL, D, NULL, &sys->err);
    for (size_t f = 0; f < sys->nfibers && rc == HF_OK; f++) {
      const size_t first = sys->fiber_off[f], m3 = 3 * (sys->fiber_off[f + 1] - first);
      for (size_t r = 0; r < m3; r++)
        for (size_t c = 0; c < m3; c++) B[boff[f] + r * m3 + c] += D[(3 * first + r) * n3 + 3 * first + c];
    }
  }
  free(D);
  if (rc != HF_OK) return rc;
  if (!hf__all_finite(B, nb)) return hf__fail(&sys->err, HF_EDOMAIN, "the force Jacobian is not finite");
  return HF_OK;
}

int hf__system_jacobian_at(hf_system *sys, const double *x, const double *v, double *J,
                           double *Jv) {
  return hf__system_jacobian_origin(sys, x, NULL, NULL, v, J, Jv);
}

int hf__system_jacobian_origin(hf_system *sys, const double *y, const double *origin, double *xabs,
                               const double *v, double *J, double *Jv) {
  const size_t n3 = 3 * sys->nbeads;
  hf__clear(&sys->err); /* the record is that of the latest evaluation */
  if (n3 == 0) return HF_OK;
  if (!hf__all_finite(y, n3)) return hf__fail(&sys->err, HF_EDOMAIN, "positions are not finite");
  if (sys->unset && hf__system_uses_radius(sys) && hf__system_check_params(sys, 0, &sys->err) != HF_OK)
    return HF_EINVAL;
  if (J != NULL) memset(J, 0, n3 * n3 * sizeof *J);
  if (Jv != NULL) memset(Jv, 0, n3 * sizeof *Jv);
  const double *x = hf__system_absolute(sys, y, origin, xabs);
  for (size_t i = 0; i < sys->npot; i++) {
    const hf__potential *p = &sys->pot[i];
    int rc = p->kind == HF__POT_USER ? hf__user_potential_jacobian(p, sys, x, v, J, Jv, &sys->err)
                                     : hf__potential_jacobian(p, sys, y, v, J, Jv, &sys->err);
    if (rc != HF_OK) return rc;
  }
  if ((J != NULL && !hf__all_finite(J, n3 * n3)) || (Jv != NULL && !hf__all_finite(Jv, n3)))
    return hf__fail(&sys->err, HF_EDOMAIN, "the force Jacobian is not finite");
  return HF_OK;
}

int hf_system_force_jacobian(hf_system *sys, const double *x, double *J) {
  if (sys == NULL) return HF_EINVAL;
  hf__clear(&sys->err);
  if (J == NULL) return hf__fail(&sys->err, HF_EINVAL, "Jacobian array is NULL");
  return hf__system_jacobian_at(sys, x ? x : sys->x, NULL, J, NULL);
}

int hf_system_force_jvp(hf_system *sys, const double *x, const double *v, double *Jv) {
  if (sys == NULL) return HF_EINVAL;
  hf__clear(&sys->err);
  if (v == NULL || Jv == NULL) return hf__fail(&sys->err, HF_EINVAL, "vector array is NULL");
  if (v == Jv) return hf__fail(&sys->err, HF_EINVAL, "Jv must not alias v");
  if (!hf__all_finite(v, 3 * sys->nbeads)) return hf__fail(&sys->err, HF_EINVAL, "v must be finite");
  return hf__system_jacobian_at(sys, x ? x : sys->x, v, NULL, Jv);
}
