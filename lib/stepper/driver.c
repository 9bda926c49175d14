/* The integration driver: output times, the closest-end-bead stopping event,
 * the gap floor. Both events are searched on each step's whole interpolant
 * (lib/stepper/interpolant.c), not only at the step's ends: steps run free of
 * the output times and can be much longer than a brief dip.
 *
 * The positions belong to the system; during an integration the stepper is
 * their one writer (hf__system_publish_positions): the accepted state after a
 * step, the interpolated state during an observer call (restored after), the
 * state at a stop. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "hydrofiber/observables.h"
#include "internal/stepper_impl.h"
#include "internal/system_impl.h"

/* Call visit for every pair of end beads of two different fibers (a
 * single-bead fiber's one bead is both its ends). */
static void each_end_pair(const hf_system *sys, void (*visit)(size_t bi, size_t bj, void *ctx), void *ctx) {
  for (size_t i = 0; i < sys->nfibers; i++)
    for (size_t j = i + 1; j < sys->nfibers; j++) {
      const size_t ei[2] = {sys->fiber_off[i], sys->fiber_off[i + 1] - 1};
      const size_t ej[2] = {sys->fiber_off[j], sys->fiber_off[j + 1] - 1};
      for (int a = 0; a < 2; a++)
        for (int b = 0; b < 2; b++) visit(ei[a], ej[b], ctx);
    }
}

typedef struct closest {
  const double *x;
  double best;
} closest;

static void closer(size_t bi, size_t bj, void *ctx) {
  closest *c = ctx;
  const double d = hf__bead_distance(c->x, bi, bj);
  if (d < c->best) c->best = d;
}

/* Closest end-bead distance over all pairs of fibers at positions x (relative
 * or absolute: differences only), as hf_pair_end_distance(): by cell lists for
 * many fibers (lib/stepper/pair_search.c), else (or if that cannot run: out
 * of memory, non-finite positions) by the all-pairs loop; the same value. */
static double min_end_distance(hf_stepper *st, const double *x) {
  double d;
  if (hf__end_distance_search(st->sys, x, &st->pairs, &d) == HF_OK) return d;
  closest c = {x, INFINITY};
  each_end_pair(st->sys, closer, &c);
  return c.best;
}

typedef struct first_dip {
  const hf_stepper *st;
  double D, theta;
  int found;
} first_dip;

static void earlier_dip(size_t bi, size_t bj, void *ctx) {
  first_dip *f = ctx;
  double th;
  if (hf__interp_first_below(f->st, bi, bj, f->D, &th) && (!f->found || th < f->theta)) {
    f->theta = th;
    f->found = 1;
  }
}

/* The first time in the last step (st->interp) at which two end beads of
 * different fibers come closer than D: 1 and the step fraction *theta, else 0. */
static int dend_inside(hf_stepper *st, double D, double *theta) {
  int found;
  if (hf__end_dip_search(st, D, &st->pairs, theta, &found) == HF_OK) return found;
  first_dip f = {st, D, 2.0, 0};
  each_end_pair(st->sys, earlier_dip, &f);
  *theta = f.theta;
  return f.found;
}

/* The first time in the last step at which a surface gap between beads that
 * are not bonded neighbours falls below gfloor: *found, the step fraction and
 * the pair. Only the pairs whose relative motion over the step could bring
 * them that close are examined (cell lists: lib/stepper/pair_search.c). */
static int gap_inside(hf_stepper *st, double gfloor, double *theta, size_t *bi, size_t *bj, int *found) {
  const int rc = hf__gap_inside_search(st, gfloor, &st->pairs, theta, bi, bj, found);
  return rc == HF_OK ? rc : hf__fail(&st->err, rc, "gap floor: the pair search inside the step failed");
}

/* Is a surface gap between beads that are not bonded neighbours below gfloor
 * at positions x (relative or absolute)? *below, with the pair of the
 * smallest such gap (cell lists: lib/stepper/pair_search.c). */
static int below_gap_floor(hf_stepper *st, const double *x, double gfloor, size_t *bi, size_t *bj, double *gap,
                           int *below) {
  const int rc = hf__gap_floor_search(st->sys, x, gfloor, &st->pairs, bi, bj, gap);
  if (rc != HF_OK) return hf__fail(&st->err, rc, "gap floor: the pair search failed");
  *below = *gap < gfloor;
  return HF_OK;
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
    g = min_end_distance(st, ynew_save) - D;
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
  *t = t0 + h;
  return hf__stepper_set_state(st, ynew_save);
}

/* The observer at an interpolated time tq of the last step: the interpolated
 * positions published for the call, the stepper's accepted state after it. */
static int observe_interpolated(hf_stepper *st, double tq, size_t k, hf_observer_fn obs, void *user_data) {
  double *x = st->xscratch;
  hf__interp_eval(st, tq, x);
  for (size_t i = 0; i < st->n3; i++) x[i] += st->interp.origin[i % 3];
  int rc = hf__system_publish_positions(st->sys, x, st->n3);
  if (rc != HF_OK) return hf__propagate(&st->err, &st->sys->err);
  const int orc = obs(st->sys, tq, k, user_data);
  rc = hf__system_publish_positions(st->sys, st->xabs, st->n3);
  if (rc != HF_OK) return hf__propagate(&st->err, &st->sys->err);
  return orc < 0 ? hf__fail(&st->err, HF_EUSER, "observer asked to stop (%d)", orc) : orc;
}

/* Stop at time tq inside the last step: the interpolated state there becomes
 * the accepted one. */
static int stop_inside(hf_stepper *st, double tq, double *t) {
  hf__interp_eval(st, tq, st->ytmp);
  *t = tq;
  return hf__stepper_set_state(st, st->ytmp);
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
  if (event && min_end_distance(st, st->sys->x) <= st->stop_dend) {
    st->stop_reason = HF_STOP_EVENT;
    return HF_OK;
  }
  const double gfloor = hf_stepper_gap_floor(st);
  size_t gi = 0, gj = 0;
  double gap = INFINITY;
  int below0 = 0;
  if (gfloor > 0.0) {
    int rc = below_gap_floor(st, st->sys->x, gfloor, &gi, &gj, &gap, &below0);
    if (rc != HF_OK) return rc;
  }
  if (below0) {
    record_gap_stop(st, gi, gj, gap, gfloor, *t);
    return HF_OK;
  }
  /* dense output: steps run free of the output times (adaptive steppers) */
  const int dense = st->dense && st->ops->adaptive && have_out;
  /* the step's interpolant is needed for outputs inside it and for the events */
  const int need_interp = dense || event || gfloor > 0.0;
  while (*t < t_end) {
    const double t_out = have_out ? (double)k * dt_out : t_end;
    double t_max = dense ? t_end : fmin(t_out, t_end);
    const double t0 = *t;
    double g0 = 1.0, origin0[3] = {st->origin[0], st->origin[1], st->origin[2]};
    if (need_interp) {
      int rc = hf__stepper_sync(st, t0);
      if (rc != HF_OK) return rc;
      memcpy(st->ev_y0, st->y, st->n3 * sizeof(double));
      memcpy(st->ev_k0, st->k[0], st->n3 * sizeof(double));
      memcpy(origin0, st->origin, sizeof origin0);
      if (event) g0 = min_end_distance(st, st->y) - st->stop_dend;
    }
    int rc = hf_stepper_step(st, t, t_max);
    if (rc != HF_OK) return rc;
    const double t1 = *t;
    const int inside = dense && obs && (double)k * dt_out <= t1;
    if (need_interp) {
      /* the interpolant needs y' at the step's end: the next step's first
       * derivative, computed now (FSAL steppers have it already) */
      rc = hf__stepper_sync(st, t1);
      if (rc != HF_OK) return rc;
      hf__interp_build(st, t0, t1, origin0);
    }
    const double g1 = event ? min_end_distance(st, st->y) - st->stop_dend : 1.0;
    if (g1 <= 0.0) {
      /* the step ends past the distance: land a re-taken step on it */
      rc = locate_event(st, t0, t1, g0, g1, t, st->ev_y0, st->ev_k0, origin0);
      if (rc != HF_OK) return rc;
      /* outputs before the event: this step's interpolant (st->interp keeps it) */
      for (; inside && (double)k * dt_out < *t; k++)
        if ((rc = observe_interpolated(st, (double)k * dt_out, k, obs, user_data)) < 0) return rc;
      st->stop_reason = HF_STOP_EVENT;
      if (obs) {
        int orc = obs(st->sys, *t, k, user_data);
        if (orc < 0) return hf__fail(&st->err, HF_EUSER, "observer asked to stop (%d)", orc);
      }
      return HF_OK;
    }
    /* gaps from the relative state: resolved to round-off of the configuration,
     * not of the distance fallen */
    int floored = 0;
    if (gfloor > 0.0 && (rc = below_gap_floor(st, st->y, gfloor, &gi, &gj, &gap, &floored)) != HF_OK) return rc;
    /* a dip below the stop distance or the gap floor that recovers within the
     * step: the first one on the interpolant */
    double th_d = 2.0, th_g = 2.0;
    size_t pi = 0, pj = 0;
    if (event && !dend_inside(st, st->stop_dend, &th_d)) th_d = 2.0;
    int gfound = 0;
    if (gfloor > 0.0 && !floored && (rc = gap_inside(st, gfloor, &th_g, &pi, &pj, &gfound)) != HF_OK) return rc;
    if (!gfound) th_g = 2.0;
    const int dip = th_d <= 1.0 || th_g <= 1.0;
    const double t_dip = t0 + fmin(th_d, th_g) * (t1 - t0);
    int observed_t1 = 0;
    if (inside) {
      for (; (double)k * dt_out <= t1 && (double)k * dt_out <= t_end && !(dip && (double)k * dt_out >= t_dip); k++) {
        const double tq = (double)k * dt_out;
        const int orc = tq == t1 ? obs(st->sys, tq, k, user_data) : observe_interpolated(st, tq, k, obs, user_data);
        if (tq == t1) observed_t1 = 1;
        if (orc < 0) return tq == t1 ? hf__fail(&st->err, HF_EUSER, "observer asked to stop (%d)", orc) : orc;
        if (orc > 0 && !floored) {
          /* stopped at an interpolated time: that becomes the state */
          if (tq != t1 && (rc = stop_inside(st, tq, t)) != HF_OK) return rc;
          st->stop_reason = HF_STOP_OBSERVER;
          return HF_OK;
        }
      }
    }
    if (dip) {
      if ((rc = stop_inside(st, t_dip, t)) != HF_OK) return rc;
      const double D = st->stop_dend, miss = th_d <= th_g ? fabs(min_end_distance(st, st->y) - D) : 0.0;
      if (miss > 1e-10 * fmax(1.0, D))
        return hf__fail(&st->err, HF_ENOCONV, "could not locate the stop event inside the step (|dend - D| = %.3g)",
                        miss);
      if (th_g < th_d) {
        gap = hf__bead_distance(st->y, pi, pj) - 2.0 * st->sys->radius;
        record_gap_stop(st, pi, pj, gap, gfloor, *t);
      } else {
        st->stop_reason = HF_STOP_EVENT;
      }
      if (obs) {
        int orc = obs(st->sys, *t, k, user_data);
        if (orc < 0) return hf__fail(&st->err, HF_EUSER, "observer asked to stop (%d)", orc);
      }
      return HF_OK;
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
    if (st->step_fn) {
      const int src = st->step_fn(st, *t, st->step_ud);
      if (src < 0) return hf__fail(&st->err, HF_EUSER, "step callback asked to stop (%d)", src);
      if (src > 0) {
        st->stop_reason = HF_STOP_CALLBACK;
        return HF_OK;
      }
    }
  }
  st->stop_reason = HF_STOP_TEND;
  return HF_OK;
}
