/* The stepper's pair searches over all beads, by cell lists
 * (lib/multipole/cells.c): the gap floor at a configuration and inside a step.
 * Candidates come from a slightly enlarged cut-off; each is then tested
 * exactly as the all-pairs loops test every pair, in the same (i, j) order,
 * so the results are identical to theirs (tests/test_pair_search.c). */
#include <math.h>

#include "internal/cells.h"
#include "internal/stepper_impl.h"
#include "internal/system_impl.h"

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

int hf__gap_inside_search(hf_stepper *st, double gfloor, hf__pairs *pairs, double *theta, size_t *bi, size_t *bj,
                          int *found) {
  const hf_system *sys = st->sys;
  const hf__interp *ip = &st->interp;
  const double L = 2.0 * sys->radius + gfloor;
  /* a pair passes hf__interp_may_come_within only if its end distance is
   * below L + dev_i + dev_j, dev_b = sum over the powers of |p_k| of bead b */
  double maxdev = 0.0;
  for (size_t b = 0; b < sys->nbeads; b++) {
    double dev = 0.0;
    for (int k = 0; k < 4; k++)
      for (int a = 0; a < 3; a++) dev += fabs(ip->p[k][3 * b + a]);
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
