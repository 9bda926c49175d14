/* The integration driver: output times, the closest-end-bead stopping event,
 * the gap floor. */
#include <math.h>
#include <stdio.h>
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

/* Is a surface gap between beads that are not bonded neighbours below gfloor
 * at positions x (relative or absolute)? Then 1, with the pair of the smallest
 * such gap. Squared distances first: pairs clear of the floor need no sqrt. */
static int below_gap_floor(const hf_system *sys, const double *x, double gfloor, size_t *bi, size_t *bj,
                           double *gap) {
  const double dia = 2.0 * sys->radius, lim = (dia + gfloor) * (dia + gfloor);
  double best = INFINITY;
  for (size_t f = 0; f < sys->nfibers; f++)
    for (size_t i = sys->fiber_off[f]; i < sys->fiber_off[f + 1]; i++)
      for (size_t j = i + 1; j < sys->nbeads; j++) {
        if (j == i + 1 && j < sys->fiber_off[f + 1]) continue; /* bonded: its bond keeps it apart */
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
  return best < gfloor;
}

/* Fiber of bead b. */
static size_t fiber_of(const hf_system *sys, size_t b) {
  size_t f = 0;
  while (f + 1 < sys->nfibers && sys->fiber_off[f + 1] <= b) f++;
  return f;
}

/* Record a gap-floor stop at time t: pair, gap and message. */
static void record_gap_stop(hf_stepper *st, size_t i, size_t j, double gap, double gfloor, double t) {
  const size_t fi = fiber_of(st->sys, i), fj = fiber_of(st->sys, j);
  st->gap_i = i;
  st->gap_j = j;
  st->gap_value = gap;
  st->gap_t = t;
  snprintf(st->gap_msg, sizeof st->gap_msg,
           "surface gap %.4g between fiber %zu bead %zu and fiber %zu bead %zu (beads %zu and %zu from 0) "
           "fell below the gap floor %.3g at t = %.10g",
           gap, fi + 1, i - st->sys->fiber_off[fi] + 1, fj + 1, j - st->sys->fiber_off[fj] + 1, i, j, gfloor, t);
  st->stop_reason = HF_STOP_GAP_FLOOR;
}

/* The step from (t0, st->y) just taken to (t1, sys->x) crossed the stop
 * distance. Re-take it from the start with the step size that lands on the
 * distance (Illinois regula falsi on the step size) and accept that state. */
static int locate_event(hf_stepper *st, double t0, double t1, double g0, double g1, double *t,
                        const double *y0, const double *k0, const double *origin0) {
  const double D = st->stop_dend, tol = 1e-10 * fmax(1.0, D);
  /* y0 is relative to the origin at the step's start (accept() moved it) */
  memcpy(st->origin, origin0, sizeof st->origin);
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

/* Positions at time tq inside the step from (t0, ev_y0, ev_k0) (y0 relative to
 * origin0) to (t1, dense_y1, dense_f1) (relative to origin1) by the cubic
 * Hermite interpolant, relative to origin1, into y. */
static void interpolate(const hf_stepper *st, double t0, double t1, const double *origin0, const double *origin1,
                        double tq, double *y) {
  const double h = t1 - t0, th = (tq - t0) / h;
  const double h00 = (1.0 + 2.0 * th) * (1.0 - th) * (1.0 - th), h10 = th * (1.0 - th) * (1.0 - th);
  const double h01 = th * th * (3.0 - 2.0 * th), h11 = th * th * (th - 1.0);
  const double *y0 = st->ev_y0, *f0 = st->ev_k0, *y1 = st->dense_y1, *f1 = st->dense_f1;
  for (size_t i = 0; i < st->n3; i++) {
    const int a = (int)(i % 3);
    /* y0 in origin1's frame: the differences stay small */
    const double y0c = y0[i] + (origin0[a] - origin1[a]);
    y[i] = h00 * y0c + h01 * y1[i] + h * (h10 * f0[i] + h11 * f1[i]);
  }
}

/* The observer at an interpolated time tq: the positions written into the
 * system for the call, the stepper's published state restored after it. */
static int observe_interpolated(hf_stepper *st, double t0, double t1, const double *origin0, const double *origin1,
                                double tq, size_t k, hf_observer_fn obs, void *user_data) {
  double *y = st->xscratch;
  interpolate(st, t0, t1, origin0, origin1, tq, y);
  for (size_t i = 0; i < st->n3; i++) st->sys->x[i] = origin1[i % 3] + y[i];
  const int orc = obs(st->sys, tq, k, user_data);
  memcpy(st->sys->x, st->xabs, st->n3 * sizeof(double));
  return orc;
}

int hf_stepper_integrate(hf_stepper *st, double *t, double t_end, double dt_out,
                         hf_observer_fn obs, void *user_data) {
  if (st == NULL) return HF_EINVAL;
  hf__clear(&st->err);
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
  const double gfloor = hf_stepper_gap_floor(st);
  size_t gi = 0, gj = 0;
  double gap = INFINITY;
  if (gfloor > 0.0 && below_gap_floor(st->sys, st->sys->x, gfloor, &gi, &gj, &gap)) {
    record_gap_stop(st, gi, gj, gap, gfloor, *t);
    return HF_OK;
  }
  /* dense output: steps run free of the output times (adaptive steppers) */
  const int dense = st->dense && st->ops->adaptive && have_out;
  while (*t < t_end) {
    const double t_out = have_out ? (double)k * dt_out : t_end;
    double t_max = dense ? t_end : fmin(t_out, t_end);
    if (dense && st->land_at > *t && st->land_at < t_max) t_max = st->land_at;
    const double t0 = *t;
    double g0 = 1.0, origin0[3] = {st->origin[0], st->origin[1], st->origin[2]};
    if (event || dense) {
      int rc = hf__stepper_sync(st, t0);
      if (rc != HF_OK) return rc;
      memcpy(st->ev_y0, st->y, st->n3 * sizeof(double));
      memcpy(st->ev_k0, st->k[0], st->n3 * sizeof(double));
      memcpy(origin0, st->origin, sizeof origin0);
      if (event) g0 = min_end_distance(st->sys) - st->stop_dend;
    }
    int rc = hf_stepper_step(st, t, t_max);
    if (rc != HF_OK) return rc;
    const double t1 = *t;
    /* the interpolant needs y' at the step's end: the next step's first
     * derivative, computed now (FSAL steppers have it already) */
    const int inside = dense && obs && (double)k * dt_out <= t1;
    if (inside) {
      rc = hf__stepper_sync(st, t1);
      if (rc != HF_OK) return rc;
      memcpy(st->dense_y1, st->y, st->n3 * sizeof(double));
      memcpy(st->dense_f1, st->k[0], st->n3 * sizeof(double));
    }
    if (event) {
      const double g1 = min_end_distance(st->sys) - st->stop_dend;
      if (g1 <= 0.0) {
        const double o1[3] = {st->origin[0], st->origin[1], st->origin[2]};
        rc = locate_event(st, t0, t1, g0, g1, t, st->ev_y0, st->ev_k0, origin0);
        if (rc != HF_OK) return rc;
        /* outputs before the event: this step's interpolant (dense_y1 keeps its end) */
        for (; inside && (double)k * dt_out < *t; k++) {
          const int orc = observe_interpolated(st, t0, t1, origin0, o1, (double)k * dt_out, k, obs, user_data);
          if (orc < 0) return hf__fail(&st->err, HF_EUSER, "observer asked to stop (%d)", orc);
        }
        st->stop_reason = HF_STOP_EVENT;
        if (obs) {
          int orc = obs(st->sys, *t, k, user_data);
          if (orc < 0) return hf__fail(&st->err, HF_EUSER, "observer asked to stop (%d)", orc);
        }
        return HF_OK;
      }
    }
    /* gaps from the relative state: resolved to round-off of the configuration,
     * not of the distance fallen */
    const int floored = gfloor > 0.0 && below_gap_floor(st->sys, st->y, gfloor, &gi, &gj, &gap);
    int observed_t1 = 0;
    if (inside) {
      for (; (double)k * dt_out <= t1 && (double)k * dt_out <= t_end; k++) {
        const double tq = (double)k * dt_out;
        const int orc = tq == t1 ? obs(st->sys, tq, k, user_data)
                                 : observe_interpolated(st, t0, t1, origin0, st->origin, tq, k, obs, user_data);
        if (tq == t1) observed_t1 = 1;
        if (orc < 0) return hf__fail(&st->err, HF_EUSER, "observer asked to stop (%d)", orc);
        if (orc > 0 && !floored) {
          /* stopped at an interpolated time: that becomes the state */
          if (tq != t1) {
            interpolate(st, t0, t1, origin0, st->origin, tq, st->ytmp);
            hf__stepper_set_state(st, st->ytmp);
            *t = tq;
          }
          st->stop_reason = HF_STOP_OBSERVER;
          return HF_OK;
        }
      }
    }
    const int at_out = !dense && have_out && *t == t_out;
    if (!observed_t1 && (at_out || *t == t_end || floored)) {
      if (obs) {
        int orc = obs(st->sys, *t, k, user_data);
        if (orc < 0) return hf__fail(&st->err, HF_EUSER, "observer asked to stop (%d)", orc);
        if (orc > 0 && !floored) { st->stop_reason = HF_STOP_OBSERVER; return HF_OK; }
      }
      if (at_out) k++;
    }
    if (floored) {
      record_gap_stop(st, gi, gj, gap, gfloor, *t);
      return HF_OK;
    }
  }
  st->stop_reason = HF_STOP_TEND;
  return HF_OK;
}
