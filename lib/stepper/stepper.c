/* The stepper handle: settings, right-hand side, one accepted step. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <cblas.h>

#include "internal/mobility_impl.h"
#include "internal/stepper_impl.h"
#include "internal/system_impl.h"

static const hf__stepper_ops *find_stepper(const char *name) {
  if (strcmp(name, "euler") == 0) return &hf__euler_ops;
  if (strcmp(name, "rk4") == 0) return &hf__rk4_ops;
  if (strcmp(name, "dopri5") == 0) return &hf__dopri5_ops;
  if (strcmp(name, "ros34pw2") == 0) return &hf__ros34pw2_ops;
  return NULL;
}

int hf_stepper_create_ex(hf_stepper **out, const char *name, hf_system *sys, hf_mobility *mob,
                         char *errbuf, size_t errlen) {
  hf__errbuf(errbuf, errlen, HF_OK, "%s", ""); /* "" on success */
  if (out == NULL) return hf__errbuf(errbuf, errlen, HF_EINVAL, "hf_stepper_create: out is NULL");
  *out = NULL;
  if (name == NULL || sys == NULL || mob == NULL)
    return hf__errbuf(errbuf, errlen, HF_EINVAL, "hf_stepper_create: name, system or mobility is NULL");
  const hf__stepper_ops *ops = find_stepper(name);
  if (ops == NULL)
    return hf__errbuf(errbuf, errlen, HF_EINVAL, "unknown stepper \"%s\" (known: euler, rk4, dopri5, ros34pw2)", name);
  if (sys->nbeads == 0) return hf__errbuf(errbuf, errlen, HF_EINVAL, "the system has no beads");
  hf__error perr = {HF_OK, ""};
  if (hf__system_check_params(sys, 1, &perr) != HF_OK || hf__check_parameters(sys, mob, &perr) != HF_OK) return hf__errbuf(errbuf, errlen, perr.status, "%s", perr.msg);
  hf_stepper *st = calloc(1, sizeof *st);
  if (st == NULL) return hf__errbuf(errbuf, errlen, HF_ENOMEM, "out of memory");
  st->ops = ops;
  st->sys = sys;
  st->mob = mob;
  st->n3 = 3 * sys->nbeads;
  /* one block: y, ynew, ytmp, force, k_last, k[0..6], ev_y0, ev_k0, xabs,
   * xscratch, the interpolant's y0, y1, f0, f1, r5 and p[0..3] */
  double *buf = calloc((18 + HF__MAX_STAGES) * st->n3, sizeof *buf);
  if (buf == NULL) {
    free(st);
    return hf__errbuf(errbuf, errlen, HF_ENOMEM, "out of memory");
  }
  st->y = buf;
  st->ynew = buf + st->n3;
  st->ytmp = buf + 2 * st->n3;
  st->force = buf + 3 * st->n3;
  st->k_last = buf + 4 * st->n3;
  for (int s = 0; s < HF__MAX_STAGES; s++) st->k[s] = buf + (5 + s) * st->n3;
  st->ev_y0 = buf + (5 + HF__MAX_STAGES) * st->n3;
  st->ev_k0 = st->ev_y0 + st->n3;
  st->xabs = st->ev_k0 + st->n3;
  st->xscratch = st->xabs + st->n3;
  double *ip = st->xscratch + st->n3;
  double **ipv[5] = {&st->interp.y0, &st->interp.y1, &st->interp.f0, &st->interp.f1, &st->interp.r5};
  for (int v = 0; v < 5; v++, ip += st->n3) *ipv[v] = ip;
  for (int v = 0; v < 4; v++, ip += st->n3) st->interp.p[v] = ip;
  st->dense = ops->adaptive; /* outputs interpolated, not landed on */
  st->dt = 0.01;
  st->rtol = 1e-6;
  st->atol = 1e-8;
  st->dt_min = 1e-12;
  st->dt_max = 0.0;
  st->gap_floor = -1.0; /* the default, relative to the bead diameter */
  st->reuse = ops->implicit;
  st->mob_generation = hf_mobility_settings_generation(mob);
  st->jac_mode = HF_JACOBIAN_AUTO;
  /* the work arrays now (a clear error for a system too large): dense, or
   * the fiber blocks */
  if (ops->implicit &&
      (hf__stepper_uses_blocks(st) ? hf__stepper_alloc_blocks(st) : hf__stepper_alloc_implicit(st)) != HF_OK) {
    const int rc = hf__errbuf(errbuf, errlen, st->err.status, "%s", st->err.msg);
    free(buf);
    free(st);
    return rc;
  }
  *out = st;
  return HF_OK;
}

int hf_stepper_create(hf_stepper **out, const char *name, hf_system *sys, hf_mobility *mob) {
  return hf_stepper_create_ex(out, name, sys, mob, NULL, 0);
}

void hf_stepper_destroy(hf_stepper **st) {
  if (st == NULL || *st == NULL) return;
  free((*st)->y);
  free((*st)->jac);
  free((*st)->ipiv);
  hf__pairs_free(&(*st)->pairs);
  free((*st)->boff);
  free((*st)->bjac);
  free((*st)->bipiv);
  free((*st)->gfib);
  free((*st)->gmob);
  hf__pairs_free(&(*st)->gpairs);
  free(*st);
  *st = NULL;
}

const char *hf_stepper_name(const hf_stepper *st) { return st ? st->ops->name : ""; }
int hf_stepper_order(const hf_stepper *st) { return st ? st->ops->order : 0; }
int hf_stepper_is_adaptive(const hf_stepper *st) { return st ? st->ops->adaptive : 0; }
int hf_stepper_last_error(const hf_stepper *st, const char **msg) {
  return hf__last(st ? &st->err : NULL, msg);
}

int hf_stepper_set_dt(hf_stepper *st, double dt) {
  if (st == NULL) return HF_EINVAL;
  hf__clear(&st->err);
  const int ok = st->ops->adaptive ? (isfinite(dt) && dt >= 0.0) : (isfinite(dt) && dt > 0.0);
  if (!ok) return hf__fail(&st->err, HF_EINVAL, "dt must be finite and > 0 (got %g)", dt);
  st->dt = dt;
  st->h_next = 0.0;
  return HF_OK;
}

int hf_stepper_set_tolerances(hf_stepper *st, double rtol, double atol) {
  if (st == NULL) return HF_EINVAL;
  hf__clear(&st->err);
  if (!(isfinite(rtol) && isfinite(atol) && rtol >= 0.0 && atol >= 0.0 && rtol + atol > 0.0))
    return hf__fail(&st->err, HF_EINVAL,
                    "tolerances must be finite, >= 0 and not both 0 (rtol %g, atol %g)", rtol, atol);
  st->rtol = rtol;
  st->atol = atol;
  return HF_OK;
}

int hf_stepper_set_dt_limits(hf_stepper *st, double dt_min, double dt_max) {
  if (st == NULL) return HF_EINVAL;
  hf__clear(&st->err);
  if (!(isfinite(dt_min) && dt_min > 0.0 && isfinite(dt_max) && dt_max >= 0.0 &&
        (dt_max == 0.0 || dt_max >= dt_min)))
    return hf__fail(&st->err, HF_EINVAL, "need 0 < dt_min <= dt_max or dt_max = 0 (got %g, %g)",
                    dt_min, dt_max);
  st->dt_min = dt_min;
  st->dt_max = dt_max;
  return HF_OK;
}

int hf_stepper_set_max_steps(hf_stepper *st, size_t max_steps) {
  if (st == NULL) return HF_EINVAL;
  hf__clear(&st->err);
  st->max_steps = max_steps;
  return HF_OK;
}

int hf_stepper_set_dense_output(hf_stepper *st, int on) {
  if (st == NULL) return HF_EINVAL;
  hf__clear(&st->err);
  if (on != 0 && on != 1) return hf__fail(&st->err, HF_EINVAL, "dense output must be 0 or 1 (got %d)", on);
  if (on && !st->ops->adaptive)
    return hf__fail(&st->err, HF_ENOTSUP, "the fixed-step %s stepper lands on its output times", st->ops->name);
  st->dense = on;
  return HF_OK;
}

int hf_stepper_dense_output(const hf_stepper *st) { return st ? st->dense : 0; }

int hf_stepper_set_step_callback(hf_stepper *st, hf_step_fn fn, void *user_data) {
  if (st == NULL) return HF_EINVAL;
  st->step_fn = fn;
  st->step_ud = user_data;
  return HF_OK;
}

int hf_stepper_set_stop_end_distance(hf_stepper *st, double dend) {
  if (st == NULL) return HF_EINVAL;
  hf__clear(&st->err);
  if (!(isfinite(dend) && dend >= 0.0))
    return hf__fail(&st->err, HF_EINVAL, "stop distance must be finite and >= 0 (got %g)", dend);
  st->stop_dend = dend;
  return HF_OK;
}

int hf_stepper_set_gap_floor(hf_stepper *st, double gap_floor) {
  if (st == NULL) return HF_EINVAL;
  hf__clear(&st->err);
  if (!(isfinite(gap_floor) && gap_floor >= 0.0))
    return hf__fail(&st->err, HF_EINVAL, "gap floor must be finite and >= 0 (got %g)", gap_floor);
  st->gap_floor = gap_floor;
  return HF_OK;
}

double hf_stepper_gap_floor(const hf_stepper *st) {
  if (st == NULL) return 0.0;
  return st->gap_floor < 0.0 ? HF_GAP_FLOOR_DEFAULT * 2.0 * st->sys->radius : st->gap_floor;
}

int hf_stepper_gap_stop(const hf_stepper *st, size_t *bead_i, size_t *bead_j, double *gap,
                        double *t_stop, const char **msg) {
  if (st == NULL) return HF_EINVAL;
  if (st->stop_reason != HF_STOP_GAP_FLOOR) return HF_EUNDEFINED;
  if (bead_i) *bead_i = st->gap_i;
  if (bead_j) *bead_j = st->gap_j;
  if (gap) *gap = st->gap_value;
  if (t_stop) *t_stop = st->gap_t;
  if (msg) *msg = st->gap_msg;
  return HF_OK;
}

int hf_stepper_reset(hf_stepper *st) {
  if (st == NULL) return HF_EINVAL;
  hf__clear(&st->err);
  st->have_k0 = 0;
  st->have_state = 0;
  st->h_next = 0.0;
  st->err_prev = 0.0;
  st->nsteps = st->nrejected = st->nforce = st->nmobility = 0;
  st->njac = st->nlinsolve = st->nmatrix = st->nreuse = 0;
  st->have_w = 0;
  st->have_bw = 0;
  st->have_mob = 0;
  st->last_dt = 0.0;
  st->stop_reason = HF_STOP_NONE;
  return HF_OK;
}

int hf_stepper_stop_reason(const hf_stepper *st) { return st ? st->stop_reason : HF_STOP_NONE; }
size_t hf_stepper_num_steps(const hf_stepper *st) { return st ? st->nsteps : 0; }
size_t hf_stepper_num_rejected(const hf_stepper *st) { return st ? st->nrejected : 0; }
size_t hf_stepper_num_force_evals(const hf_stepper *st) { return st ? st->nforce : 0; }
size_t hf_stepper_num_mobility_evals(const hf_stepper *st) { return st ? st->nmobility : 0; }
double hf_stepper_last_dt(const hf_stepper *st) { return st ? st->last_dt : 0.0; }
size_t hf_stepper_num_jacobian_evals(const hf_stepper *st) { return st ? st->njac : 0; }
size_t hf_stepper_num_linear_solves(const hf_stepper *st) { return st ? st->nlinsolve : 0; }
size_t hf_stepper_num_mobility_matrices(const hf_stepper *st) { return st ? st->nmatrix : 0; }
size_t hf_stepper_num_mobility_reuses(const hf_stepper *st) { return st ? st->nreuse : 0; }

int hf_stepper_set_mobility_reuse(hf_stepper *st, int on) {
  if (st == NULL) return HF_EINVAL;
  hf__clear(&st->err);
  if (on != 0 && on != 1) return hf__fail(&st->err, HF_EINVAL, "reuse must be 0 or 1 (got %d)", on);
  if (!st->ops->implicit)
    return hf__fail(&st->err, HF_ENOTSUP, "the %s stepper uses no mobility matrix", st->ops->name);
  st->reuse = on;
  st->have_mob = 0; /* start afresh either way */
  st->have_w = 0;
  return HF_OK;
}

int hf_stepper_mobility_reuse(const hf_stepper *st) { return st ? st->reuse : 0; }

int hf_stepper_set_jacobian_mode(hf_stepper *st, int mode) {
  if (st == NULL) return HF_EINVAL;
  hf__clear(&st->err);
  if (mode != HF_JACOBIAN_AUTO && mode != HF_JACOBIAN_DENSE && mode != HF_JACOBIAN_FIBER_BLOCKS)
    return hf__fail(&st->err, HF_EINVAL, "unknown Jacobian mode %d (HF_JACOBIAN_AUTO, _DENSE or _FIBER_BLOCKS)", mode);
  if (!st->ops->implicit)
    return hf__fail(&st->err, HF_ENOTSUP, "the %s stepper uses no Jacobian", st->ops->name);
  const int old = st->jac_mode;
  st->jac_mode = mode;
  const int rc = hf__stepper_uses_blocks(st) ? hf__stepper_alloc_blocks(st) : hf__stepper_alloc_implicit(st);
  if (rc != HF_OK) {
    st->jac_mode = old;
    return rc;
  }
  if (hf__stepper_uses_blocks(st) && st->jac != NULL) { /* block mode keeps no 3M x 3M array */
    free(st->jac);
    free(st->ipiv);
    st->jac = st->wmat = st->lu = st->mob_mat = st->w_y = st->mob_y = NULL;
    st->ipiv = NULL;
  }
  /* W and the velocities from the cached matrix belong to the old mode */
  st->have_mob = 0;
  st->have_w = 0;
  st->have_bw = 0;
  st->have_k0 = 0;
  return HF_OK;
}

int hf_stepper_jacobian_mode(const hf_stepper *st) {
  if (st == NULL || !st->ops->implicit) return 0;
  return hf__stepper_uses_blocks(st) ? HF_JACOBIAN_FIBER_BLOCKS : HF_JACOBIAN_DENSE;
}

int hf__is_recoverable(int status) {
  return status == HF_EDOMAIN || status == HF_ESTEP || status == HF_ENUMERIC;
}

int hf__stepper_rhs(hf_stepper *st, double t, const double *y, double *dydt) {
  st->nforce++;
  int rc = hf__system_forces_at(st->sys, t, y, st->origin, st->xscratch, st->force);
  if (rc != HF_OK) return hf__propagate(&st->err, &st->sys->err);
  if (st->ops->implicit && st->have_mob && !hf__stepper_uses_blocks(st)) {
    /* velocities from the cached matrix: exact at its own configuration, and
     * within the reuse tolerance when reuse is on */
    const double ch = hf__cache_change(st, y);
    if (ch == 0.0 || ch <= hf__reuse_tol_rhs(st)) {
      st->nreuse++;
      cblas_dgemv(CblasRowMajor, CblasNoTrans, (int)st->n3, (int)st->n3, 1.0, st->mob_mat,
                  (int)st->n3, st->force, 1, 0.0, dydt, 1);
      if (!hf__all_finite(dydt, st->n3))
        return hf__fail(&st->err, HF_ENUMERIC, "velocities from the cached mobility are not finite");
      return HF_OK;
    }
  }
  st->nmobility++;
  rc = hf_mobility_apply(st->mob, st->sys->nbeads, hf__mobility_positions(st, y, st->xscratch), st->force, dydt);
  if (rc != HF_OK) {
    hf__propagate(&st->err, &st->mob->err);
    return rc == HF_EINVAL ? hf__fail(&st->err, HF_EDOMAIN, "%s", st->mob->err.msg) : rc;
  }
  return HF_OK;
}

int hf__step_error(hf_stepper *st, const double *e, const double *y0, const double *y1, double *err) {
  double s = 0.0;
  for (size_t i = 0; i < st->n3; i++) {
    const double sc = st->atol + st->rtol * fmax(fabs(y0[i]), fabs(y1[i]));
    const double q = e[i] / sc;
    s += q * q;
  }
  const double r = sqrt(s / (double)st->n3);
  *err = INFINITY;
  if (!isfinite(r)) return HF_OK;
  double gap = 0.0;
  const int rc = hf__gap_margin_ratio(st, e, y1, HF__DOMAIN_FRAC, &gap);
  if (rc != HF_OK) return hf__fail(&st->err, rc, "the domain margin's pair search failed");
  *err = fmax(r, fmax(gap, hf__bond_margin_ratio(st->sys, e, y0, y1, HF__DOMAIN_FRAC)));
  return HF_OK;
}

/* Publish origin + y as the system's positions (and remember what was
 * written: hf__stepper_sync() restarts from the positions when someone else
 * changed them since). */
static int publish(hf_stepper *st) {
  for (size_t i = 0; i < st->n3; i++) st->xabs[i] = st->origin[i % 3] + st->y[i];
  if (hf__system_publish_positions(st->sys, st->xabs, st->n3) != HF_OK) {
    st->have_state = 0;
    return hf__propagate(&st->err, &st->sys->err);
  }
  return HF_OK;
}

/* Move the origin to the centroid of y (differences in y are unchanged up to
 * rounding at the scale of the configuration, not of the distance fallen). */
static void rebase(hf_stepper *st) {
  const size_t n = st->n3 / 3;
  double c[3] = {0, 0, 0};
  for (size_t b = 0; b < n; b++)
    for (int a = 0; a < 3; a++) c[a] += st->y[3 * b + a];
  for (int a = 0; a < 3; a++) c[a] /= (double)n;
  for (size_t b = 0; b < n; b++)
    for (int a = 0; a < 3; a++) st->y[3 * b + a] -= c[a];
  if (st->mob_y != NULL) /* the cached configuration follows the origin (absolute tests) */
    for (size_t b = 0; b < n; b++)
      for (int a = 0; a < 3; a++) st->mob_y[3 * b + a] -= c[a];
  for (int a = 0; a < 3; a++) st->origin[a] += c[a];
}

int hf__stepper_sync(hf_stepper *st, double t) {
  if (st->sys->nbeads * 3 != st->n3)
    return hf__fail(&st->err, HF_EDIM, "the system's bead count changed after the stepper was made");
  int rc0 = hf__mobility_cache_check(st);
  if (rc0 != HF_OK) return rc0;
  if (!st->have_state || memcmp(st->xabs, st->sys->x, st->n3 * sizeof(double)) != 0) {
    /* first use, or the positions were changed from outside: start afresh */
    if (st->mob_y != NULL) /* keep the cached configuration's absolute position */
      for (size_t i = 0; i < st->n3; i++) st->mob_y[i] += st->origin[i % 3];
    st->origin[0] = st->origin[1] = st->origin[2] = 0.0;
    memcpy(st->y, st->sys->x, st->n3 * sizeof(double));
    rebase(st);
    memcpy(st->xabs, st->sys->x, st->n3 * sizeof(double));
    st->have_state = 1;
    st->have_k0 = 0;
  }
  if (!st->have_k0 || st->t_k0 != t) {
    if (st->ops->implicit && !hf__stepper_uses_blocks(st)) {
      /* the step needs the mobility matrix here (unless a nearby one is
       * reused): evaluate it first, so that y' comes from it */
      int rc = hf__mobility_cache(st, st->y, hf__reuse_tol_w(st));
      if (rc != HF_OK) return rc;
    }
    int rc = hf__stepper_rhs(st, t, st->y, st->k[0]);
    if (rc != HF_OK) return rc;
    st->have_k0 = 1;
    st->t_k0 = t;
  }
  return HF_OK;
}

/* Accept ynew at t_new: it becomes the system's state. */
static int accept(hf_stepper *st, double t_new, double h) {
  memcpy(st->y, st->ynew, st->n3 * sizeof(double));
  rebase(st); /* the derivatives are translation invariant: k_last stays valid */
  const int rc = publish(st);
  if (rc != HF_OK) return rc;
  if (st->ops->fsal) {
    double *tmp = st->k[0];
    st->k[0] = st->k_last;
    st->k_last = tmp;
    st->have_k0 = 1;
    st->t_k0 = t_new;
  } else {
    st->have_k0 = 0;
  }
  st->nsteps++;
  st->last_dt = h;
  return HF_OK;
}

int hf__stepper_set_state(hf_stepper *st, const double *y) {
  memcpy(st->y, y, st->n3 * sizeof(double));
  st->have_k0 = 0;
  return publish(st);
}

void hf__stepper_absolute(const hf_stepper *st, const double *y, double *x) {
  for (size_t i = 0; i < st->n3; i++) x[i] = st->origin[i % 3] + y[i];
}

/* The step-size controller's constants. */
/* Step factor after a refused evaluation (a bond out of its window, a singular
 * W): no error estimate says by how much, so shrink hard but not to nothing. */
#define CTRL_SHRINK_REFUSED 0.25
/* Smallest step factor: one bad estimate may not collapse the step. */
#define CTRL_FAC_MIN 0.2
/* Aim at 90 % of the tolerance, so the next step is rarely rejected. */
#define CTRL_SAFETY 0.9
/* Weight of the previous error in the PI controller (Gustafsson's beta): damps
 * the step-size oscillation of a pure I controller on stiff problems. */
#define CTRL_BETA 0.04
/* Largest step factor after an accepted step: the error model is local. */
#define CTRL_FAC_MAX 10.0
/* An error estimate below this is treated as this: no infinite growth on an
 * exact step (the factor is capped anyway). */
#define CTRL_ERR_FLOOR 1e-10
/* The previous error assumed for the first step, and its floor: keeps the PI
 * term from boosting the step after a lucky tiny estimate. */
#define CTRL_ERR_PREV_MIN 1e-4

/* Hairer's starting step for an adaptive method of order p. */
static double initial_step(hf_stepper *st, double t, double t_max) {
  const size_t n = st->n3;
  double d0 = 0.0, d1 = 0.0;
  for (size_t i = 0; i < n; i++) {
    const double sc = st->atol + st->rtol * fabs(st->y[i]);
    d0 += (st->y[i] / sc) * (st->y[i] / sc);
    d1 += (st->k[0][i] / sc) * (st->k[0][i] / sc);
  }
  d0 = sqrt(d0 / (double)n);
  d1 = sqrt(d1 / (double)n);
  double h0 = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1;
  h0 = fmin(h0, t_max - t);
  for (size_t i = 0; i < n; i++) st->ytmp[i] = st->y[i] + h0 * st->k[0][i];
  if (hf__stepper_rhs(st, t + h0, st->ytmp, st->ynew) != HF_OK) return h0 * 1e-3;
  double d2 = 0.0;
  for (size_t i = 0; i < n; i++) {
    const double sc = st->atol + st->rtol * fabs(st->y[i]);
    const double q = (st->ynew[i] - st->k[0][i]) / sc;
    d2 += q * q;
  }
  d2 = sqrt(d2 / (double)n) / h0;
  const double dm = fmax(d1, d2);
  const double h1 = dm <= 1e-15 ? fmax(1e-6, h0 * 1e-3)
                                : pow(0.01 / dm, 1.0 / (st->ops->order + 1.0));
  return fmin(100.0 * h0, h1);
}

/* One accepted step; the public call scopes the error record to itself. */
static int step_once(hf_stepper *st, double *t, double t_max) {
  if (t == NULL || !isfinite(*t) || !isfinite(t_max))
    return hf__fail(&st->err, HF_EINVAL, "time and t_max must be finite");
  if (!(t_max > *t)) return hf__fail(&st->err, HF_EINVAL, "t_max (%.17g) must exceed t (%.17g)", t_max, *t);
  /* messages that quote the previous one format from a copy (no aliasing) */
  char prev[HF_ERRMSG_LEN];
  int rc = hf__stepper_sync(st, *t);
  if (rc != HF_OK) {
    /* a refused start state cannot be stepped from */
    if (!hf__is_recoverable(rc)) return rc;
    memcpy(prev, st->err.msg, sizeof prev);
    return hf__fail(&st->err, rc, "cannot step from time %.17g: %s", *t, prev);
  }
  const double t0 = *t, span = t_max - t0;
  /* Land exactly on t_max when the step would reach it (or nearly). */
  if (!st->ops->adaptive) {
    double h = st->dt;
    int last = 0;
    if (h >= span * (1.0 - 1e-12)) {
      h = span;
      last = 1;
    }
    double err;
    rc = st->ops->trial(st, t0, st->y, h, st->ynew, &err);
    if (rc != HF_OK) {
      if (hf__is_recoverable(rc)) {
        memcpy(prev, st->err.msg, sizeof prev);
        return hf__fail(&st->err, HF_ESTEP, "fixed step %.6g at t = %.17g refused: %s", h, t0, prev);
      }
      return rc;
    }
    if (!hf__all_finite(st->ynew, st->n3))
      return hf__fail(&st->err, HF_ESTEP, "fixed step %.6g at t = %.17g gave non-finite positions", h, t0);
    if ((rc = accept(st, last ? t_max : t0 + h, h)) != HF_OK) return rc;
    *t = last ? t_max : t0 + h;
    return HF_OK;
  }
  double h = st->h_next > 0.0 ? st->h_next : (st->dt > 0.0 ? st->dt : initial_step(st, t0, t_max));
  if (st->dt_max > 0.0) h = fmin(h, st->dt_max);
  int rejected_before = 0, refused = 0;
  for (size_t tries = 0;; tries++) {
    if (st->max_steps && tries >= st->max_steps)
      return hf__fail(&st->err, HF_ESTEP, "no acceptable step after %zu trials at t = %.17g", tries, t0);
    int last = 0;
    double hh = h;
    if (hh >= span * (1.0 - 1e-12)) {
      hh = span;
      last = 1;
    }
    if (hh < st->dt_min && !last) {
      memcpy(prev, st->err.msg, sizeof prev);
      return hf__fail(&st->err, HF_ESTEP, "step size %.3g fell below dt_min %.3g at t = %.17g%s%s",
                      hh, st->dt_min, t0, refused ? "; last refusal: " : "", refused ? prev : "");
    }
    double err = INFINITY;
    rc = st->ops->trial(st, t0, st->y, hh, st->ynew, &err);
    if (rc != HF_OK && !hf__is_recoverable(rc)) return rc;
    if (rc == HF_OK && !hf__all_finite(st->ynew, st->n3)) err = INFINITY;
    if (rc != HF_OK) refused = 1;
    if (rc != HF_OK || !(err <= 1.0)) {
      st->nrejected++;
      rejected_before = 1;
      /* refused evaluation: shrink hard; too large an error: controller */
      const double fac = (rc != HF_OK || !isfinite(err))
                             ? CTRL_SHRINK_REFUSED
                             : fmax(CTRL_FAC_MIN, CTRL_SAFETY * pow(err, -1.0 / st->ops->order));
      h = hh * fac;
      continue;
    }
    /* PI controller (Hairer, Norsett & Wanner II.4): alpha = 1/p - 0.75 beta */
    const double p = st->ops->order;
    const double e = fmax(err, CTRL_ERR_FLOOR);
    const double eprev = st->err_prev > 0.0 ? st->err_prev : CTRL_ERR_PREV_MIN;
    double fac = CTRL_SAFETY * pow(e, -(1.0 / p - 0.75 * CTRL_BETA)) * pow(eprev, CTRL_BETA);
    fac = fmin(fac, rejected_before ? 1.0 : CTRL_FAC_MAX);
    fac = fmax(fac, CTRL_FAC_MIN);
    st->err_prev = fmax(err, CTRL_ERR_PREV_MIN);
    double hn = hh * fac;
    if (last && hn < h) hn = fmax(hn, h); /* a step shortened to land on t_max says little */
    if (st->dt_max > 0.0) hn = fmin(hn, st->dt_max);
    st->h_next = hn;
    const double t_new = last ? t_max : t0 + hh;
    if ((rc = accept(st, t_new, hh)) != HF_OK) return rc;
    *t = t_new;
    return HF_OK;
  }
}

int hf_stepper_step(hf_stepper *st, double *t, double t_max) {
  if (st == NULL) return HF_EINVAL;
  hf__clear(&st->err);
  const int rc = step_once(st, t, t_max);
  /* trials refused on the way (and retried) are no failure of this call */
  if (rc == HF_OK) hf__clear(&st->err);
  return rc;
}
