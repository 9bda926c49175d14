/* The stepper's pair searches over all beads, by cell lists
 * (lib/multipole/cells.c): the gap floor at a configuration and inside a step.
 * Candidates come from a slightly enlarged cut-off; each is then tested
 * exactly as the all-pairs loops test every pair, in the same (i, j) order,
 * so the results are identical to theirs (tests/test_pair_search.c). */
#include <math.h>
#include <stdlib.h>

#include "internal/cells.h"
#include "internal/stepper_impl.h"
#include "internal/system_impl.h"
#include "internal/vec3.h"

/* Widening of a cut-off, against rounding in the cell search's distances. */
#define CUTOFF_MARGIN (1.0 + 1e-9)

/* Are beads i < j bonded neighbours (consecutive in one fiber)? */
static int bonded(const hf_system *sys, size_t i, size_t j) {
  if (j != i + 1) return 0;
  size_t lo = 0, hi = sys->nfibers; /* is j the first bead of a fiber? */
  while (lo < hi) {
    const size_t mid = (lo + hi) / 2;
    if (sys->fiber_off[mid] < j) lo = mid + 1;
    else hi = mid;
  }
  return !(lo <= sys->nfibers && sys->fiber_off[lo] == j);
}

int hf__gap_floor_search(const hf_system *sys, const double *x, double gfloor, hf__pairs *pairs, size_t *bi,
                         size_t *bj, double *gap) {
  const double dia = 2.0 * sys->radius, lim = (dia + gfloor) * (dia + gfloor);
  double best = INFINITY;
  *gap = best;
  const int rc = hf__cell_pairs(sys->nbeads, x, (dia + gfloor) * CUTOFF_MARGIN, pairs);
  if (rc != HF_OK) return rc == HF_EINVAL ? HF_EDOMAIN : rc;
  for (size_t k = 0; k < pairs->n; k++) {
    const size_t i = pairs->i[k], j = pairs->j[k];
    if (bonded(sys, i, j)) continue; /* its bond keeps it apart */
    const double dx = x[3 * i] - x[3 * j], dy = x[3 * i + 1] - x[3 * j + 1], dz = x[3 * i + 2] - x[3 * j + 2];
    const double d2 = dx * dx + dy * dy + dz * dz;
    if (!(d2 < lim)) continue;
    const double g = sqrt(d2) - dia;
    if (g < best) {
      best = g;
      *bi = i;
      *bj = j;
    }
  }
  *gap = best;
  return HF_OK;
}

/* How far bead b can move along the step's interpolant: the sum over its
 * powers of |p_k| (a pair can pass hf__interp_may_come_within only within the
 * sum of its two beads' reaches). */
static double bead_reach(const hf__interp *ip, size_t b) {
  double dev = 0.0;
  for (int k = 0; k < 4; k++)
    for (int a = 0; a < 3; a++) dev += fabs(ip->p[k][3 * b + a]);
  return dev;
}

int hf__gap_inside_search(hf_stepper *st, double gfloor, hf__pairs *pairs, double *theta, size_t *bi, size_t *bj,
                          int *found) {
  const hf_system *sys = st->sys;
  const hf__interp *ip = &st->interp;
  const double L = 2.0 * sys->radius + gfloor;
  /* a pair passes hf__interp_may_come_within only if its end distance is
   * below L + dev_i + dev_j, dev_b = sum over the powers of |p_k| of bead b */
  double maxdev = 0.0;
  for (size_t b = 0; b < sys->nbeads; b++) {
    const double dev = bead_reach(ip, b);
    if (!(dev <= maxdev)) maxdev = dev;
  }
  *found = 0;
  if (!isfinite(maxdev)) return HF_EDOMAIN;
  const int rc = hf__cell_pairs(sys->nbeads, ip->y1, (L + 2.0 * maxdev) * CUTOFF_MARGIN, pairs);
  if (rc != HF_OK) return rc == HF_EINVAL ? HF_EDOMAIN : rc;
  for (size_t k = 0; k < pairs->n; k++) {
    const size_t i = pairs->i[k], j = pairs->j[k];
    if (bonded(sys, i, j) || !hf__interp_may_come_within(st, i, j, L)) continue;
    double th;
    if (hf__interp_first_below(st, i, j, L, &th) && (!*found || th < *theta)) {
      *theta = th;
      *bi = i;
      *bj = j;
      *found = 1;
    }
  }
  return HF_OK;
}

/* ---- end beads (the stop distance) ---- */

/* Below this many fibers the all-pairs loops over end beads are cheaper. */
#define END_CELLS_MIN_FIBERS 32

/* The end beads of the fibers (a one-bead fiber's bead once) at positions x:
 * packed positions xe, their beads and fibers, and their count m. */
typedef struct ends {
  double *xe;
  size_t *bead, *fib, m;
} ends;

static int ends_make(const hf_system *sys, const double *x, ends *E) {
  const size_t cap = 2 * sys->nfibers;
  E->xe = malloc(3 * cap * sizeof *E->xe);
  E->bead = malloc(2 * cap * sizeof *E->bead);
  if (E->xe == NULL || E->bead == NULL) {
    free(E->xe);
    free(E->bead);
    return HF_ENOMEM;
  }
  E->fib = E->bead + cap;
  E->m = 0;
  for (size_t f = 0; f < sys->nfibers; f++) {
    const size_t e[2] = {sys->fiber_off[f], sys->fiber_off[f + 1] - 1};
    for (int a = 0; a < (e[0] == e[1] ? 1 : 2); a++, E->m++) {
      for (int k = 0; k < 3; k++) E->xe[3 * E->m + k] = x[3 * e[a] + k];
      E->bead[E->m] = e[a];
      E->fib[E->m] = f;
    }
  }
  return HF_OK;
}

static void ends_free(ends *E) {
  free(E->xe);
  free(E->bead);
}


int hf__end_distance_search(const hf_system *sys, const double *x, hf__pairs *pairs, double *dmin) {
  *dmin = INFINITY;
  if (sys->nfibers < END_CELLS_MIN_FIBERS) return HF_ENOTSUP;
  ends E;
  int rc = ends_make(sys, x, &E);
  if (rc != HF_OK) return rc;
  double lo[3], hi[3];
  for (int k = 0; k < 3; k++) lo[k] = hi[k] = E.xe[k];
  for (size_t i = 0; i < 3 * E.m; i++) {
    lo[i % 3] = fmin(lo[i % 3], E.xe[i]);
    hi[i % 3] = fmax(hi[i % 3], E.xe[i]);
  }
  const double extent = sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                             (hi[2] - lo[2]) * (hi[2] - lo[2]));
  /* grow the cut-off until a pair of different fibers falls inside it: every
   * pair outside is farther than the closest one inside */
  rc = HF_ENOTSUP;
  for (double R = 4.0 * sys->radius; rc == HF_ENOTSUP && R <= 4.0 * extent + 4.0 * sys->radius; R *= 4.0) {
    const int crc = hf__cell_pairs(E.m, E.xe, R, pairs);
    if (crc != HF_OK) {
      rc = crc == HF_EINVAL ? HF_ENOTSUP : crc;
      break;
    }
    double best = INFINITY;
    for (size_t k = 0; k < pairs->n; k++)
      if (E.fib[pairs->i[k]] != E.fib[pairs->j[k]])
        best = fmin(best, hf__bead_distance(x, E.bead[pairs->i[k]], E.bead[pairs->j[k]]));
    if (best * CUTOFF_MARGIN < R) {
      *dmin = best;
      rc = HF_OK;
    }
  }
  ends_free(&E);
  return rc; /* HF_ENOTSUP: the caller's all-pairs loop */
}

int hf__end_dip_search(hf_stepper *st, double D, hf__pairs *pairs, double *theta, int *found) {
  const hf_system *sys = st->sys;
  *found = 0;
  if (sys->nfibers < END_CELLS_MIN_FIBERS) return HF_ENOTSUP;
  const hf__interp *ip = &st->interp;
  ends E;
  int rc = ends_make(sys, ip->y1, &E);
  if (rc != HF_OK) return rc;
  /* as for the gap floor: a dip needs an end distance below D + dev_i + dev_j */
  double maxdev = 0.0;
  for (size_t m = 0; m < E.m; m++) {
    const double dev = bead_reach(ip, E.bead[m]);
    if (!(dev <= maxdev)) maxdev = dev;
  }
  rc = isfinite(maxdev) ? hf__cell_pairs(E.m, E.xe, (D + 2.0 * maxdev) * CUTOFF_MARGIN, pairs) : HF_EINVAL;
  if (rc == HF_OK) {
    double th_min = 2.0;
    for (size_t k = 0; k < pairs->n; k++) {
      if (E.fib[pairs->i[k]] == E.fib[pairs->j[k]]) continue;
      double th;
      if (hf__interp_first_below(st, E.bead[pairs->i[k]], E.bead[pairs->j[k]], D, &th) && (!*found || th < th_min)) {
        th_min = th;
        *found = 1;
      }
    }
    if (*found) *theta = th_min;
  } else if (rc == HF_EINVAL) {
    rc = HF_ENOTSUP;
  }
  ends_free(&E);
  return rc;
}

int hf__gap_margin_ratio(hf_stepper *st, const double *e, const double *y1, double frac, double *ratio) {
  const hf_system *sys = st->sys;
  const double dia = 2.0 * sys->radius, lim = (dia + HF__DOMAIN_WATCH * dia) * CUTOFF_MARGIN;
  *ratio = 0.0;
  if (sys->nbeads < 2 || !(dia > 0.0)) return HF_OK;
  const int rc = hf__cell_pairs(sys->nbeads, y1, lim, &st->pairs);
  if (rc != HF_OK) return rc == HF_EINVAL ? HF_EDOMAIN : rc;
  double worst = 0.0;
  for (size_t k = 0; k < st->pairs.n; k++) {
    const size_t i = st->pairs.i[k], j = st->pairs.j[k];
    if (bonded(sys, i, j)) continue; /* the bond's window is the bond margin's */
    double r[3], de[3];
    sub3(y1 + 3 * i, y1 + 3 * j, r);
    sub3(e + 3 * i, e + 3 * j, de);
    const double d = sqrt(dot3(r, r)), gap = d - dia;
    if (!(gap > 0.0)) continue; /* touching or overlapping: the evaluator's domain, not a margin */
    const double q = fabs(dot3(r, de)) / (d * frac * gap);
    if (q > worst) worst = q;
  }
  *ratio = worst;
  return HF_OK;
}
