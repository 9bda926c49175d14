/* Observables of docs/model.md §6, read from the system's current positions. */
#include <math.h>

#include "hydrofiber/observables.h"
#include "internal/system_impl.h"

static int fiber_ok(const hf_system *sys, size_t k) {
  return sys != NULL && k < sys->nfibers;
}

int hf_fiber_centre(const hf_system *sys, size_t k, double *centre) {
  if (sys == NULL || centre == NULL) return HF_EINVAL;
  if (!fiber_ok(sys, k)) return HF_EDIM;
  const size_t a = sys->fiber_off[k], b = sys->fiber_off[k + 1];
  double c[3] = {0, 0, 0};
  for (size_t n = a; n < b; n++)
    for (int d = 0; d < 3; d++) c[d] += sys->x[3 * n + d];
  double r[3];
  for (int d = 0; d < 3; d++) r[d] = c[d] / (double)(b - a);
  if (!hf__all_finite(r, 3)) return HF_EDOMAIN; /* coordinates near +-DBL_MAX overflow */
  for (int d = 0; d < 3; d++) centre[d] = r[d];
  return HF_OK;
}

int hf_fiber_end_to_end(const hf_system *sys, size_t k, double *v) {
  if (sys == NULL || v == NULL) return HF_EINVAL;
  if (!fiber_ok(sys, k)) return HF_EDIM;
  const size_t a = sys->fiber_off[k], b = sys->fiber_off[k + 1] - 1;
  double r[3];
  for (int d = 0; d < 3; d++) r[d] = sys->x[3 * b + d] - sys->x[3 * a + d];
  if (!hf__all_finite(r, 3)) return HF_EDOMAIN;
  for (int d = 0; d < 3; d++) v[d] = r[d];
  return HF_OK;
}

int hf_fiber_angles(const hf_system *sys, size_t k, double *theta, double *phi) {
  double v[3];
  int rc = hf_fiber_end_to_end(sys, k, v);
  if (rc != HF_OK) return rc;
  const double h = hypot(v[0], v[1]);
  if (h == 0.0 && v[2] == 0.0) return HF_EUNDEFINED;
  if (theta) *theta = atan2(h, v[2]);
  if (phi) {
    double p = h == 0.0 ? 0.0 : atan2(v[1], v[0]);
    if (p <= -HF_PI) p = HF_PI; /* (-pi, pi] */
    *phi = p;
  }
  return HF_OK;
}

int hf_fiber_theta_tilde(const hf_system *sys, size_t k, double *tt) {
  if (tt == NULL) return HF_EINVAL;
  double v[3];
  int rc = hf_fiber_end_to_end(sys, k, v);
  if (rc != HF_OK) return rc;
  if (v[0] == 0.0 && v[2] == 0.0) return HF_EUNDEFINED;
  double a = atan2(v[0], v[2]); /* (-pi, pi] */
  if (a < 0.0) a += HF_PI;
  if (a >= HF_PI) a -= HF_PI;
  *tt = a;
  return HF_OK;
}

int hf_pair_separation(const hf_system *sys, size_t i, size_t j, double *dH, double *dZ,
                       double *dtheta) {
  if (sys == NULL) return HF_EINVAL;
  if (!fiber_ok(sys, i) || !fiber_ok(sys, j)) return HF_EDIM;
  double ci[3], cj[3];
  if (hf_fiber_centre(sys, i, ci) != HF_OK || hf_fiber_centre(sys, j, cj) != HF_OK) return HF_EDOMAIN;
  const double h = hypot(ci[0] - cj[0], ci[1] - cj[1]), z = ci[2] - cj[2];
  if (!isfinite(h) || !isfinite(z)) return HF_EDOMAIN;
  if (dtheta) {
    double ti, tj;
    if (hf_fiber_angles(sys, i, &ti, NULL) != HF_OK || hf_fiber_angles(sys, j, &tj, NULL) != HF_OK)
      return HF_EUNDEFINED;
    *dtheta = ti - tj;
  }
  if (dH) *dH = h;
  if (dZ) *dZ = z;
  return HF_OK;
}

int hf_pair_end_distance(const hf_system *sys, size_t i, size_t j, double *dend) {
  if (sys == NULL || dend == NULL) return HF_EINVAL;
  if (!fiber_ok(sys, i) || !fiber_ok(sys, j)) return HF_EDIM;
  const size_t ei[2] = {sys->fiber_off[i], sys->fiber_off[i + 1] - 1};
  const size_t ej[2] = {sys->fiber_off[j], sys->fiber_off[j + 1] - 1};
  double best = INFINITY;
  for (int a = 0; a < 2; a++)
    for (int b = 0; b < 2; b++) {
      const double *p = sys->x + 3 * ei[a], *q = sys->x + 3 * ej[b];
      const double d = sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) +
                            (p[2] - q[2]) * (p[2] - q[2]));
      if (d < best) best = d;
    }
  if (!isfinite(best)) return HF_EDOMAIN;
  *dend = best;
  return HF_OK;
}

static double norm3(const double *a) { return sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]); }

int hf_pair_aligned_residuals(const hf_system *sys, size_t i, size_t j, double *r) {
  if (sys == NULL || r == NULL) return HF_EINVAL;
  if (!fiber_ok(sys, i) || !fiber_ok(sys, j)) return HF_EDIM;
  double vi[3], vj[3], ci[3], cj[3], d[3];
  if (hf_fiber_end_to_end(sys, i, vi) != HF_OK || hf_fiber_end_to_end(sys, j, vj) != HF_OK ||
      hf_fiber_centre(sys, i, ci) != HF_OK || hf_fiber_centre(sys, j, cj) != HF_OK)
    return HF_EDOMAIN;
  for (int a = 0; a < 3; a++) d[a] = ci[a] - cj[a];
  const double ni = norm3(vi), nj = norm3(vj), nd = norm3(d);
  if (!isfinite(ni) || !isfinite(nj) || !isfinite(nd)) return HF_EDOMAIN;
  if (ni == 0.0 || nj == 0.0 || nd == 0.0) return HF_EUNDEFINED;
  const double x[3] = {vi[1] * vj[2] - vi[2] * vj[1], vi[2] * vj[0] - vi[0] * vj[2],
                       vi[0] * vj[1] - vi[1] * vj[0]};
  r[0] = fmin(1.0, norm3(x) / (ni * nj));
  r[1] = fmax(fabs(vi[2]) / ni, fabs(vj[2]) / nj);
  const double pi = fabs(vi[0] * d[0] + vi[1] * d[1] + vi[2] * d[2]) / (ni * nd);
  const double pj = fabs(vj[0] * d[0] + vj[1] * d[1] + vj[2] * d[2]) / (nj * nd);
  r[2] = fmin(1.0, fmax(pi, pj));
  r[3] = fabs(d[2]) / nd;
  return HF_OK;
}
