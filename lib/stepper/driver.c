/* The integration driver: output times, the closest-end-bead stopping event. */
#include <math.h>
#include <string.h>

#include "hydrofiber/observables.h"
#include "internal/stepper_impl.h"
#include "internal/system_impl.h"

/* Closest end-bead distance over all pairs of fibers at the system's positions. */
static double min_end_distance(const hf_system *sys) {
  double best = INFINITY;
  for (size_t i = 0; i < sys->nfibers; i++)
    for (size_t j = i + 1; j < sys->nfibers; j++) {
      double d;
      hf_pair_end_distance(sys, i, j, &d);
      if (d < best) best = d;
    }
  return best;
}

/* The step from (t0, st->y) just taken to (t1, sys->x) crossed the stop
 * distance. Re-take it from the start with the step size that lands on the
 * distance (Illinois regula falsi on the step size) and accept that state. */
static int locate_event(hf_stepper *st, double t0, double t1, double g0, double g1, double *t,
                        const double *y0, const double *k0) {
  const double D = st->stop_dend, tol = 1e-10 * fmax(1.0, D);
  double a = 0.0, b = t1 - t0, ga = g0, gb = g1;
  int side = 0;
  double h = b, g = gb;
  double *ynew_save = st->ynew;
  for (int it = 0; it < 200 && fabs(g) > tol; it++) {
    h = (ga * b - gb * a) / (ga - gb);
    if (!(h > a && h < b)) h = 0.5 * (a + b);
    /* the trial needs k[0] at the start: restore it (FSAL steppers swapped it) */
    memcpy(st->y, y0, st->n3 * sizeof(double));
    memcpy(st->k[0], k0, st->n3 * sizeof(double));
    double err;
    int rc = st->ops->trial(st, t0, st->y, h, ynew_save, &err);
    if (rc != HF_OK) return rc;
    hf__stepper_absolute(st, ynew_save, st->sys->x);
    g = min_end_distance(st->sys) - D;
    if (g > 0.0) {
      a = h;
      ga = g;
      if (side == 1) gb *= 0.5;
      side = 1;
    } else {
      b = h;
      gb = g;
      if (side == -1) ga *= 0.5;
      side = -1;
    }
    if (b - a <= 4e-16 * fmax(1.0, fabs(t0))) break;
  }
  if (fabs(g) > tol && fabs(g) > 1e-9)
    return hf__fail(&st->err, HF_ENOCONV, "could not locate the stop event (|dend - D| = %.3g)", fabs(g));
  hf__stepper_set_state(st, ynew_save);
  *t = t0 + h;
  return HF_OK;
}

int hf_stepper_integrate(hf_stepper *st, double *t, double t_end, double dt_out,
                         hf_observer_fn obs, void *user_data) {
  if (st == NULL) return HF_EINVAL;
  st->stop_reason = HF_STOP_NONE;
  if (t == NULL || !isfinite(*t) || !isfinite(t_end) || !isfinite(dt_out))
    return hf__fail(&st->err, HF_EINVAL, "times must be finite");
  if (t_end < *t) return hf__fail(&st->err, HF_EINVAL, "t_end (%.17g) before t (%.17g)", t_end, *t);
  const int event = st->stop_dend > 0.0;
  if (event && st->sys->nfibers < 2)
    return hf__fail(&st->err, HF_EINVAL, "a stop distance needs at least two fibers");
  /* Output index of the first output time after (or at) the start. */
  size_t k = 0;
  int have_out = dt_out > 0.0;
  if (have_out) {
    const double q = *t / dt_out;
    double kr = nearbyint(q);
    if (kr < 0.0) kr = 0.0;
    if (fabs(kr * dt_out - *t) <= 1e-12 * fmax(1.0, fabs(*t))) {
      k = (size_t)kr;
      if (obs) {
        int rc = obs(st->sys, *t, k, user_data);
        if (rc < 0) return hf__fail(&st->err, HF_EUSER, "observer asked to stop (%d)", rc);
        if (rc > 0) { st->stop_reason = HF_STOP_OBSERVER; return HF_OK; }
      }
      k++;
    } else {
      k = (size_t)ceil(q);
    }
  } else if (obs) {
    int rc = obs(st->sys, *t, 0, user_data);
    if (rc < 0) return hf__fail(&st->err, HF_EUSER, "observer asked to stop (%d)", rc);
    if (rc > 0) { st->stop_reason = HF_STOP_OBSERVER; return HF_OK; }
    k = 1;
  }
  if (event && min_end_distance(st->sys) <= st->stop_dend) {
    st->stop_reason = HF_STOP_EVENT;
    return HF_OK;
  }
  while (*t < t_end) {
    const double t_out = have_out ? (double)k * dt_out : t_end;
    const double t_max = fmin(t_out, t_end);
    const double t0 = *t;
    double g0 = 1.0;
    if (event) {
      int rc = hf__stepper_sync(st, t0);
      if (rc != HF_OK) return rc;
      memcpy(st->ev_y0, st->y, st->n3 * sizeof(double));
      memcpy(st->ev_k0, st->k[0], st->n3 * sizeof(double));
      g0 = min_end_distance(st->sys) - st->stop_dend;
    }
    int rc = hf_stepper_step(st, t, t_max);
    if (rc != HF_OK) return rc;
    if (event) {
      const double g1 = min_end_distance(st->sys) - st->stop_dend;
      if (g1 <= 0.0) {
        const double t1 = *t;
        rc = locate_event(st, t0, t1, g0, g1, t, st->ev_y0, st->ev_k0);
        if (rc != HF_OK) return rc;
        st->stop_reason = HF_STOP_EVENT;
        if (obs) {
          int orc = obs(st->sys, *t, k, user_data);
          if (orc < 0) return hf__fail(&st->err, HF_EUSER, "observer asked to stop (%d)", orc);
        }
        return HF_OK;
      }
    }
    const int at_out = have_out && *t == t_out;
    if (at_out || *t == t_end) {
      if (obs) {
        int orc = obs(st->sys, *t, k, user_data);
        if (orc < 0) return hf__fail(&st->err, HF_EUSER, "observer asked to stop (%d)", orc);
        if (orc > 0) { st->stop_reason = HF_STOP_OBSERVER; return HF_OK; }
      }
      if (at_out) k++;
    }
  }
  st->stop_reason = HF_STOP_TEND;
  return HF_OK;
}
