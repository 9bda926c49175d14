/* Elastic and external potentials: energies and forces (-dU/dx). */
#include <math.h>
#include <string.h>

#include "internal/system_impl.h"
#include "internal/vec3.h"

int hf__potential_is_inert(const hf__potential *p) {
  switch (p->kind) {
  case HF__POT_FENE:
  case HF__POT_HARMONIC:
  case HF__POT_BENDING:
    return p->p[0] == 0.0;
  case HF__POT_CONSTANT_FORCE:
    return p->p[0] == 0.0 && p->p[1] == 0.0 && p->p[2] == 0.0;
  case HF__POT_REPULSION:
    return p->p[0] == 0.0;
  case HF__POT_USER:
    return 0;
  }
  return 1;
}

void hf__potential_fibers(const hf__potential *p, const hf_system *sys, size_t *f0, size_t *f1) {
  if (p->fiber1 == 0 || p->fiber1 > sys->nfibers) {
    *f0 = p->fiber1 == 0 ? 0 : sys->nfibers; /* a fiber that is gone: none */
    *f1 = sys->nfibers;
  } else {
    *f0 = p->fiber1 - 1;
    *f1 = p->fiber1;
  }
}

int hf__bond_law(const hf__potential *p, double l, size_t fib, size_t n, double *U, double *dU,
                 double *d2U, hf__error *err) {
  const double k = p->p[0], l0 = p->p[1];
  if (p->kind != HF__POT_FENE) { /* harmonic */
    if (U) *U = 0.5 * k * (l - l0) * (l - l0);
    if (dU) *dU = k * (l - l0);
    if (d2U) *d2U = k;
    return HF_OK;
  }
  /* FENE: U = -(k delta^2/2) ln(1 - e^2), e = (l - l0)/delta */
  const double delta = p->p[2], e = (l - l0) / delta;
  if (!(fabs(e) < 1.0))
    return hf__fail(err, HF_EDOMAIN,
                    "bond %zu-%zu of fiber %zu (beads and fibers from 1) has length %.17g outside "
                    "the finite-extension window (%.17g, %.17g)",
                    n + 1, n + 2, fib + 1, l, l0 - delta, l0 + delta);
  const double one_m = (1.0 - e) * (1.0 + e); /* accurate near |e| = 1 */
  if (U) *U = -0.5 * k * delta * delta * log(one_m);
  if (dU) *dU = k * (l - l0) / one_m;
  if (d2U) *d2U = k * (1.0 + e * e) / (one_m * one_m);
  return HF_OK;
}

double hf__bond_margin_ratio(const hf_system *sys, const double *e, const double *y0, const double *y1, double frac) {
  double worst = 0.0;
  for (size_t k = 0; k < sys->npot; k++) {
    const hf__potential *p = &sys->pot[k];
    if (p->kind != HF__POT_FENE || hf__potential_is_inert(p)) continue;
    const double l0 = p->p[1], delta = p->p[2];
    size_t f0, f1;
    hf__potential_fibers(p, sys, &f0, &f1);
    for (size_t fib = f0; fib < f1; fib++)
      for (size_t n = sys->fiber_off[fib]; n + 1 < sys->fiber_off[fib + 1]; n++) {
        double b0[3], b1[3], de[3];
        sub3(y0 + 3 * (n + 1), y0 + 3 * n, b0);
        sub3(y1 + 3 * (n + 1), y1 + 3 * n, b1);
        sub3(e + 3 * (n + 1), e + 3 * n, de);
        const double l1 = sqrt(dot3(b1, b1));
        const double m = fmin(delta - fabs(sqrt(dot3(b0, b0)) - l0), delta - fabs(l1 - l0));
        if (!(m > 0.0 && l1 > 0.0)) continue; /* outside: the forces refuse the state */
        const double r = fabs(dot3(de, b1)) / (l1 * frac * m);
        if (r > worst) worst = r;
      }
  }
  return worst;
}

/* Stretching of every bond of the potential's fibers: FENE-like or harmonic. */
static int eval_bonds(const hf__potential *p, const hf_system *sys, const double *x, double *f,
                      double *U, hf__error *err) {
  double energy = 0.0;
  size_t f0, f1;
  hf__potential_fibers(p, sys, &f0, &f1);
  for (size_t fib = f0; fib < f1; fib++) {
    const size_t first = sys->fiber_off[fib];
    for (size_t n = first; n + 1 < sys->fiber_off[fib + 1]; n++) {
      double b[3];
      sub3(x + 3 * (n + 1), x + 3 * n, b);
      const double l = sqrt(dot3(b, b));
      double u = 0.0, dUdl = 0.0;
      int rc = hf__bond_law(p, l, fib, n - first, &u, &dUdl, NULL, err);
      if (rc != HF_OK) return rc;
      energy += u;
      if (f != NULL) {
        if (!(l > 0.0))
          return hf__fail(err, HF_EDOMAIN, "beads %zu and %zu of fiber %zu coincide (from 1)",
                          n - first + 1, n - first + 2, fib + 1);
        const double s = dUdl / l;
        for (int a = 0; a < 3; a++) {
          f[3 * n + a] += s * b[a];
          f[3 * (n + 1) + a] -= s * b[a];
        }
      }
    }
  }
  if (U != NULL) *U += energy;
  return HF_OK;
}

/* beta / sin(beta), smooth at beta = 0 (series below 1e-4: error < 1e-17). */
static double beta_over_sin(double beta, double sinb) {
  if (beta < 1e-4) return 1.0 + beta * beta / 6.0;
  return beta / sinb;
}

/* Bending U = C sum beta^2 with C = A/(2 l0), beta = atan2(|a x b|, a.b). */
static int eval_bending(const hf__potential *p, const hf_system *sys, const double *x, double *f,
                        double *U, hf__error *err) {
  const double C = p->p[0] / (2.0 * p->p[1]);
  double energy = 0.0;
  size_t f0, f1;
  hf__potential_fibers(p, sys, &f0, &f1);
  for (size_t fib = f0; fib < f1; fib++) {
    const size_t first = sys->fiber_off[fib], last = sys->fiber_off[fib + 1];
    for (size_t n = first + 1; n + 1 < last; n++) {
      double a[3], b[3], w[3];
      sub3(x + 3 * n, x + 3 * (n - 1), a);
      sub3(x + 3 * (n + 1), x + 3 * n, b);
      cross3(a, b, w);
      const double c = dot3(a, b), s = sqrt(dot3(w, w));
      const double la = sqrt(dot3(a, a)), lb = sqrt(dot3(b, b));
      if (!(la > 0.0 && lb > 0.0))
        return hf__fail(err, HF_EDOMAIN, "bead %zu of fiber %zu coincides with a neighbour (from 1)",
                        n - first + 1, fib + 1);
      const double beta = atan2(s, c);
      energy += C * beta * beta;
      if (f == NULL) continue;
      /* dbeta = (c ds - s dc) / (la lb)^2 with ds/da = (b x w)/s, ds/db = (w x a)/s.
       * beta/s = g/(la lb) stays finite as the chain straightens. */
      const double lalb = la * lb, den = lalb * lalb;
      const double beta_over_s = s > 0.0 ? beta_over_sin(beta, s / lalb) / lalb : 1.0 / lalb;
      double bw[3], wa[3];
      cross3(b, w, bw);
      cross3(w, a, wa);
      double dUda[3], dUdb[3];
      for (int k = 0; k < 3; k++) {
        dUda[k] = 2.0 * C * (c * beta_over_s * bw[k] - beta * s * b[k]) / den;
        dUdb[k] = 2.0 * C * (c * beta_over_s * wa[k] - beta * s * a[k]) / den;
      }
      for (int k = 0; k < 3; k++) {
        f[3 * (n - 1) + k] += dUda[k];
        f[3 * n + k] -= dUda[k] - dUdb[k];
        f[3 * (n + 1) + k] -= dUdb[k];
      }
    }
  }
  if (U != NULL) *U += energy;
  return HF_OK;
}

static int eval_constant(const hf__potential *p, const hf_system *sys, const double *x,
                         double *f, double *U) {
  double energy = 0.0;
  size_t f0, f1;
  hf__potential_fibers(p, sys, &f0, &f1);
  for (size_t n = sys->fiber_off[f0]; n < sys->fiber_off[f1]; n++) {
    if (f != NULL)
      for (int a = 0; a < 3; a++) f[3 * n + a] += p->p[a];
    energy -= dot3(p->p, x + 3 * n);
  }
  if (U != NULL) *U += energy;
  return HF_OK;
}

/* Short-range repulsion between beads of different fibers:
 * U = F0 lambda sum exp(-(r - 2a)/lambda) over pairs in different fibers, so
 * the force at contact is F0 and it decays over lambda. */
static int eval_repulsion(const hf__potential *p, const hf_system *sys, const double *x, double *f,
                          double *U) {
  const double F0 = p->p[0], lam = p->p[1], dia = 2.0 * sys->radius;
  const double reach = dia + HF__REPULSION_REACH * lam;
  double energy = 0.0;
  for (size_t fa = 0; fa < sys->nfibers; fa++)
    for (size_t fb = fa + 1; fb < sys->nfibers; fb++)
      for (size_t i = sys->fiber_off[fa]; i < sys->fiber_off[fa + 1]; i++)
        for (size_t j = sys->fiber_off[fb]; j < sys->fiber_off[fb + 1]; j++) {
          double d[3];
          sub3(x + 3 * i, x + 3 * j, d);
          const double r2 = dot3(d, d);
          if (r2 >= reach * reach) continue;
          const double r = sqrt(r2), e = exp(-(r - dia) / lam);
          energy += F0 * lam * e;
          if (f != NULL && r > 0.0)
            for (int a = 0; a < 3; a++) {
              f[3 * i + a] += F0 * e * d[a] / r;
              f[3 * j + a] -= F0 * e * d[a] / r;
            }
        }
  if (U != NULL) *U += energy;
  return HF_OK;
}

int hf__potential_eval(const hf__potential *p, const hf_system *sys, const double *x,
                       double *f, double *U, hf__error *err) {
  if (hf__potential_is_inert(p)) return HF_OK;
  switch (p->kind) {
  case HF__POT_FENE:
  case HF__POT_HARMONIC:
    return eval_bonds(p, sys, x, f, U, err);
  case HF__POT_BENDING:
    return eval_bending(p, sys, x, f, U, err);
  case HF__POT_CONSTANT_FORCE:
    return eval_constant(p, sys, x, f, U);
  case HF__POT_REPULSION:
    return eval_repulsion(p, sys, x, f, U);
  case HF__POT_USER: /* needs absolute positions: hf__user_potential_eval */
    break;
  }
  return hf__fail(err, HF_EINVAL, "unknown potential kind %d", (int)p->kind);
}
