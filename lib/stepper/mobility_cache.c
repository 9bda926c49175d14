/* The mobility cache of implicit steppers: the dense mobility matrix at a
 * configuration, reused while the configuration changes little (docs/steppers.md). */
#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <lapacke.h>

#include "internal/cells.h"
#include "internal/mobility_impl.h"
#include "internal/stepper_impl.h"
#include "internal/system_impl.h"

/* The W matrix tolerates a stale mobility (W-method): 1 % relative change. */
#define HF__REUSE_W_FLOOR 1e-2

int hf__stepper_alloc_implicit(hf_stepper *st) {
  if (st->jac != NULL) return HF_OK;
  const size_t n3 = st->n3;
  /* 4 n3^2 + 2 n3 doubles; BLAS and LAPACK take int dimensions */
  if (n3 > (size_t)INT_MAX || n3 > SIZE_MAX / sizeof(double) / 5 / n3)
    return hf__fail(&st->err, HF_ENOMEM, "system too large for a dense Jacobian (%zu beads)", n3 / 3);
  double *buf = malloc((4 * n3 * n3 + 2 * n3) * sizeof *buf);
  lapack_int *ipiv = malloc(n3 * sizeof *ipiv);
  if (buf == NULL || ipiv == NULL) {
    free(buf);
    free(ipiv);
    return hf__fail(&st->err, HF_ENOMEM, "cannot allocate the %zu x %zu Jacobian work arrays", n3, n3);
  }
  st->jac = buf;
  st->wmat = buf + n3 * n3;
  st->lu = buf + 2 * n3 * n3;
  st->mob_mat = buf + 3 * n3 * n3;
  st->w_y = buf + 4 * n3 * n3;
  st->mob_y = st->w_y + n3;
  st->ipiv = ipiv;
  st->have_w = 0;
  st->have_mob = 0;
  return HF_OK;
}

/* The change of pair (i, j) (see hf__config_change); INFINITY when one of
 * its distances is 0 and the other is not, -1 when both are 0 (no change). */
static double pair_change(const double *y, const double *c, size_t i, size_t j, double a) {
  double r[3], rc[3];
  for (int k = 0; k < 3; k++) {
    r[k] = y[3 * i + k] - y[3 * j + k];
    rc[k] = c[3 * i + k] - c[3 * j + k];
  }
  const double d = sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
  const double dc = sqrt(rc[0] * rc[0] + rc[1] * rc[1] + rc[2] * rc[2]);
  if (!(d > 0.0 && dc > 0.0)) return d != dc ? INFINITY : -1.0;
  const double gap = dc - 2.0 * a;
  double s = gap > 0.0 ? fmin(dc, gap) : a; /* overlapping pairs (rp): scale a */
  s = fmax(s, 1e-12 * a);
  double dir = 0.0;
  for (int k = 0; k < 3; k++) {
    const double q = r[k] / d - rc[k] / dc;
    dir += q * q;
  }
  return fmax(fabs(d - dc) / s, sqrt(dir));
}

double hf__config_change_all(const hf_stepper *st, const double *y, const double *c) {
  const size_t n = st->n3 / 3;
  const double a = st->sys->radius;
  double worst = 0.0;
  for (size_t i = 0; i < n; i++)
    for (size_t j = i + 1; j < n; j++) {
      const double ch = pair_change(y, c, i, j, a);
      if (ch == INFINITY) return INFINITY;
      if (!(ch <= worst)) worst = ch; /* NaN propagates as "changed" */
    }
  return isnan(worst) ? INFINITY : worst;
}

/* Below this many beads the all-pairs loop is cheaper than the cell lists. */
#define HF__CHANGE_CELLS_MIN 64

/* The largest pair change by cell lists: only the pairs closer than R in the
 * cached configuration c are evaluated, and R is grown until the bound on all
 * farther pairs, ch <= 4 delta / (R - 2a) (delta the largest bead
 * displacement: |d - d_c| <= 2 delta, |r/d - r_c/d_c| <= 4 delta / d_c), is
 * below the largest change found (twice the bound, for rounding): the same
 * maximum as the all-pairs loop, bit for bit. */
double hf__config_change(const hf_stepper *st, const double *y, const double *c) {
  const size_t n = st->n3 / 3;
  const double a = st->sys->radius;
  if (n < HF__CHANGE_CELLS_MIN) return hf__config_change_all(st, y, c);
  double delta = 0.0, lo[3], hi[3];
  for (int k = 0; k < 3; k++) lo[k] = hi[k] = c[k];
  for (size_t b = 0; b < n; b++) {
    double q = 0.0;
    for (int k = 0; k < 3; k++) {
      const double e = y[3 * b + k] - c[3 * b + k];
      q += e * e;
      lo[k] = fmin(lo[k], c[3 * b + k]);
      hi[k] = fmax(hi[k], c[3 * b + k]);
    }
    q = sqrt(q);
    if (!(q <= delta)) delta = q;
  }
  if (!isfinite(delta) || !(a > 0.0)) return hf__config_change_all(st, y, c); /* NaN semantics of the loop */
  if (delta == 0.0) return hf__config_change_all(st, y, c);
  const double extent = sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                             (hi[2] - lo[2]) * (hi[2] - lo[2]));
  hf__pairs pairs = {0};
  double R = fmax(4.0 * a, 2.5 * delta), result = -1.0;
  for (int pass = 0; pass < 4 && R < extent && result < 0.0; pass++) {
    if (hf__cell_pairs(n, c, R, &pairs) != HF_OK) break;
    double worst = 0.0;
    for (size_t k = 0; k < pairs.n; k++) {
      const double ch = pair_change(y, c, pairs.i[k], pairs.j[k], a);
      if (ch == INFINITY) {
        worst = INFINITY;
        break;
      }
      if (!(ch <= worst)) worst = ch;
    }
    const double bound = 8.0 * delta / (R - 2.0 * a);
    if (bound <= worst) result = worst;
    else R = worst > 0.0 ? fmax(2.0 * R, 2.0 * a + 1.01 * 8.0 * delta / worst) : 4.0 * R;
  }
  hf__pairs_free(&pairs);
  return result >= 0.0 ? result : hf__config_change_all(st, y, c);
}

static int invariant(const hf_stepper *st) {
  return (st->mob->ops->flags & HF_MOBILITY_TRANSLATION_INVARIANT) != 0;
}

double hf__cache_change(const hf_stepper *st, const double *y) {
  if (st->mob->ops->flags & HF_MOBILITY_CONSTANT) return 0.0;
  double ch = hf__config_change(st, y, st->mob_y);
  if (!invariant(st)) { /* absolute motion too (mob_y follows the origin), in radii */
    const double a = st->sys->radius;
    for (size_t i = 0; i < st->n3; i++) {
      const double d = fabs(y[i] - st->mob_y[i]) / a;
      if (!(d <= ch)) ch = d;
    }
  }
  return isnan(ch) ? INFINITY : ch;
}

const double *hf__mobility_positions(hf_stepper *st, const double *y, double *xabs) {
  if (invariant(st)) return y;
  hf__stepper_absolute(st, y, xabs);
  return xabs;
}

/* Velocities come from the cached matrix only for evaluators that are
 * translation invariant (the pair test measures their change). */
double hf__reuse_tol_rhs(const hf_stepper *st) { return st->reuse && invariant(st) ? st->rtol : 0.0; }
double hf__reuse_tol_w(const hf_stepper *st) {
  return st->reuse ? fmax(st->rtol, HF__REUSE_W_FLOOR) : 0.0;
}

/* Round-off in a radius or viscosity computed another way (1/pi, 2a/2). */
#define HF__PARAM_RTOL 1e-13

static int same_value(double a, double b) { return fabs(a - b) <= HF__PARAM_RTOL * fmax(fabs(a), fabs(b)); }

int hf__check_parameters(const hf_system *sys, const hf_mobility *mob, hf__error *err) {
  if (!same_value(sys->radius, mob->radius))
    return hf__fail(err, HF_EINVAL,
                    "the %s evaluator's bead radius %.17g differs from the system's %.17g "
                    "(the system owns it: create the evaluator with hf_system_radius())",
                    mob->ops->name, mob->radius, sys->radius);
  if (!same_value(sys->viscosity, mob->viscosity))
    return hf__fail(err, HF_EINVAL,
                    "the %s evaluator's viscosity %.17g differs from the system's %.17g "
                    "(the system owns it: create the evaluator with hf_system_viscosity())",
                    mob->ops->name, mob->viscosity, sys->viscosity);
  return HF_OK;
}

int hf__mobility_cache_check(hf_stepper *st) {
  int rc = hf__check_parameters(st->sys, st->mob, &st->err);
  if (rc != HF_OK) return rc;
  const uint64_t g = hf_mobility_settings_generation(st->mob);
  if (g != st->mob_generation) {
    /* everything computed with the old settings is stale */
    st->have_mob = 0;
    st->have_w = 0;
    st->have_bw = 0;
    st->have_k0 = 0;
    st->mob_generation = g;
  }
  return HF_OK;
}

int hf__mobility_cache(hf_stepper *st, const double *y, double tol) {
  int rc = hf__stepper_alloc_implicit(st);
  if (rc != HF_OK) return rc;
  if (st->have_mob && (st->mob->ops->flags & HF_MOBILITY_CONSTANT)) return HF_OK; /* "free": nothing to recompute */
  if (st->have_mob && tol >= 0.0) {
    const double ch = hf__cache_change(st, y);
    if (ch == 0.0 || ch <= tol) return HF_OK;
  }
  st->nmobility++;
  st->nmatrix++;
  rc = hf_mobility_matrix(st->mob, st->n3 / 3, hf__mobility_positions(st, y, st->xscratch), st->mob_mat);
  if (rc != HF_OK) {
    st->have_mob = 0;
    hf__propagate(&st->err, &st->mob->err);
    return rc == HF_EINVAL ? hf__fail(&st->err, HF_EDOMAIN, "%s", st->mob->err.msg) : rc;
  }
  memcpy(st->mob_y, y, st->n3 * sizeof *y);
  st->have_mob = 1;
  st->have_w = 0;
  return HF_OK;
}

int hf__stepper_uses_blocks(const hf_stepper *st) {
  if (!st->ops->implicit || st->jac_override != NULL) return 0; /* the test hook writes a dense W */
  if (st->jac_mode == HF_JACOBIAN_FIBER_BLOCKS) return 1;
  if (st->jac_mode == HF_JACOBIAN_DENSE) return 0;
  /* one fiber: its block is the whole W, and the dense path has the reuse cache */
  if (st->sys->nfibers < 2) return 0;
  const size_t n = st->n3 / 3;
  return n > HF_JACOBIAN_AUTO_BEADS || strcmp(hf_mobility_solver(st->mob, n), "iterative") == 0;
}

int hf__stepper_alloc_blocks(hf_stepper *st) {
  if (st->boff != NULL) return HF_OK;
  const hf_system *sys = st->sys;
  size_t *boff = malloc((sys->nfibers + 1) * sizeof *boff);
  if (boff == NULL) return hf__fail(&st->err, HF_ENOMEM, "out of memory for the fiber blocks");
  boff[0] = 0;
  for (size_t f = 0; f < sys->nfibers; f++) {
    const size_t m3 = 3 * (sys->fiber_off[f + 1] - sys->fiber_off[f]);
    if (m3 > (size_t)INT_MAX || m3 > (SIZE_MAX / sizeof(double) / 4 - boff[f]) / m3) {
      free(boff);
      return hf__fail(&st->err, HF_ENOMEM, "fiber %zu too long for a dense fiber block (%zu beads)", f + 1, m3 / 3);
    }
    boff[f + 1] = boff[f] + m3 * m3;
  }
  const size_t nb = boff[sys->nfibers], nf = sys->nfibers, n = st->n3 / 3;
  double *buf = malloc((nb + 4 * st->n3) * sizeof *buf);
  lapack_int *ipiv = malloc(st->n3 * sizeof *ipiv);
  /* gfib, gfstart, gbstart, goff (nf + 1 each), gbead, gfib_of (n each), gscratch (3 nf) */
  size_t *idx = malloc((7 * nf + 2 * n + 3) * sizeof *idx);
  if (buf == NULL || ipiv == NULL || idx == NULL) {
    free(boff);
    free(buf);
    free(ipiv);
    free(idx);
    return hf__fail(&st->err, HF_ENOMEM, "cannot allocate the fiber blocks (%zu doubles)", nb);
  }
  st->boff = boff;
  st->bjac = buf;
  st->bw_y = buf + nb;
  st->gx = buf + nb + st->n3;
  st->gv = buf + nb + 2 * st->n3;
  st->gwv = buf + nb + 3 * st->n3;
  st->bipiv = ipiv;
  st->gfib = idx;
  st->gfstart = idx + nf;
  st->gbstart = idx + 2 * nf + 1;
  st->goff = idx + 3 * nf + 2;
  st->gbead = idx + 4 * nf + 3;
  st->gfib_of = st->gbead + n;
  st->gscratch = st->gfib_of + n;
  for (size_t f = 0; f < nf; f++)
    for (size_t b = sys->fiber_off[f]; b < sys->fiber_off[f + 1]; b++) st->gfib_of[b] = f;
  st->gmob = NULL;
  st->gcap = 0;
  st->ngroup = 0;
  st->have_bw = 0;
  return HF_OK;
}
