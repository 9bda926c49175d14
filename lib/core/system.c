/* The system handle: beads, fibers, parameters, potential list, forces. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "hydrofiber/potential.h"
#include "internal/system_impl.h"

/* Kept for programs written against 0.1 (docs/ABI.md); reported by
 * hf_system_defaulted() so that callers can tell. */
#define HF_DEFAULT_RADIUS 0.5
#define HF_DEFAULT_VISCOSITY 0.31830988618379067 /* 1/pi */

static int create(hf_system **out, int with_defaults) {
  if (out == NULL) return HF_EINVAL;
  *out = NULL;
  hf_system *s = calloc(1, sizeof *s);
  if (s == NULL) return HF_ENOMEM;
  if (with_defaults) {
    s->radius = HF_DEFAULT_RADIUS;
    s->viscosity = HF_DEFAULT_VISCOSITY;
    s->defaulted = HF_SYSTEM_RADIUS | HF_SYSTEM_VISCOSITY;
  } else {
    s->unset = HF_SYSTEM_RADIUS | HF_SYSTEM_VISCOSITY;
  }
  s->fiber_off = calloc(1, sizeof *s->fiber_off);
  if (s->fiber_off == NULL) {
    free(s);
    return HF_ENOMEM;
  }
  s->fiber_cap = 0;
  *out = s;
  return HF_OK;
}

int hf_system_create(hf_system **out) { return create(out, 1); }
int hf_system_create_unset(hf_system **out) { return create(out, 0); }

int hf_system_create_ex(hf_system **out, char *errbuf, size_t errlen) {
  return hf__create_result(hf_system_create(out), out, "hf_system_create", errbuf, errlen);
}

int hf_system_defaulted(const hf_system *sys) { return sys ? (int)sys->defaulted : 0; }
int hf_system_unset(const hf_system *sys) { return sys ? (int)sys->unset : 0; }

int hf__system_check_params(const hf_system *sys, int need_viscosity, hf__error *err) {
  const unsigned miss = sys->unset & (need_viscosity ? (HF_SYSTEM_RADIUS | HF_SYSTEM_VISCOSITY) : HF_SYSTEM_RADIUS);
  if (miss == 0) return HF_OK;
  return hf__fail(err, HF_EINVAL, "the system has no %s%s%s: set %s%s%s",
                  miss & HF_SYSTEM_RADIUS ? "bead radius" : "", miss == 3 ? " and no " : "",
                  miss & HF_SYSTEM_VISCOSITY ? "viscosity" : "",
                  miss & HF_SYSTEM_RADIUS ? "it with hf_system_set_radius()" : "",
                  miss == 3 ? " and " : "", miss & HF_SYSTEM_VISCOSITY ? "hf_system_set_viscosity()" : "");
}

void hf_system_destroy(hf_system **sys) {
  if (sys == NULL || *sys == NULL) return;
  hf__system_release_user_potentials(*sys);
  free((*sys)->x);
  free((*sys)->fiber_off);
  free((*sys)->pot);
  free(*sys);
  *sys = NULL;
}

int hf_system_last_error(const hf_system *sys, const char **msg) {
  return hf__last(sys ? &sys->err : NULL, msg);
}

int hf_system_set_radius(hf_system *sys, double radius) {
  if (sys == NULL) return HF_EINVAL;
  hf__clear(&sys->err);
  if (!(isfinite(radius) && radius > 0.0))
    return hf__fail(&sys->err, HF_EINVAL, "radius must be finite and > 0 (got %g)", radius);
  sys->radius = radius;
  sys->defaulted &= ~(unsigned)HF_SYSTEM_RADIUS;
  sys->unset &= ~(unsigned)HF_SYSTEM_RADIUS;
  return HF_OK;
}

int hf_system_set_viscosity(hf_system *sys, double viscosity) {
  if (sys == NULL) return HF_EINVAL;
  hf__clear(&sys->err);
  if (!(isfinite(viscosity) && viscosity > 0.0))
    return hf__fail(&sys->err, HF_EINVAL, "viscosity must be finite and > 0 (got %g)",
                    viscosity);
  sys->viscosity = viscosity;
  sys->defaulted &= ~(unsigned)HF_SYSTEM_VISCOSITY;
  sys->unset &= ~(unsigned)HF_SYSTEM_VISCOSITY;
  return HF_OK;
}

double hf_system_radius(const hf_system *sys) { return sys ? sys->radius : 0.0; }
double hf_system_viscosity(const hf_system *sys) { return sys ? sys->viscosity : 0.0; }

/* Grow the bead and fiber arrays so that nbeads more beads and one fiber fit. */
static int reserve(hf_system *s, size_t more) {
  if (more > (SIZE_MAX / 24) - s->nbeads)
    return hf__fail(&s->err, HF_EINVAL, "too many beads (%zu)", more);
  size_t need = s->nbeads + more;
  if (need > s->bead_cap) {
    size_t cap = s->bead_cap ? s->bead_cap : 16;
    while (cap < need) cap = cap > SIZE_MAX / 48 ? need : 2 * cap;
    double *nx = realloc(s->x, 3 * cap * sizeof *nx);
    if (nx == NULL) return hf__fail(&s->err, HF_ENOMEM, "cannot allocate %zu beads", cap);
    s->x = nx;
    s->bead_cap = cap;
  }
  if (s->nfibers + 1 > s->fiber_cap) {
    size_t cap = s->fiber_cap ? 2 * s->fiber_cap : 4;
    size_t *no = realloc(s->fiber_off, (cap + 1) * sizeof *no);
    if (no == NULL) return hf__fail(&s->err, HF_ENOMEM, "cannot allocate %zu fibers", cap);
    s->fiber_off = no;
    s->fiber_cap = cap;
  }
  return HF_OK;
}

int hf_system_add_fiber(hf_system *sys, size_t nbeads, const double *x) {
  if (sys == NULL) return HF_EINVAL;
  hf__clear(&sys->err);
  if (nbeads == 0) return hf__fail(&sys->err, HF_EINVAL, "a fiber needs at least one bead");
  if (x == NULL) return hf__fail(&sys->err, HF_EINVAL, "bead array is NULL");
  if (nbeads > SIZE_MAX / 24) return hf__fail(&sys->err, HF_EINVAL, "too many beads (%zu)", nbeads);
  if (!hf__all_finite(x, 3 * nbeads))
    return hf__fail(&sys->err, HF_EINVAL, "bead centres must be finite");
  int rc = reserve(sys, nbeads);
  if (rc != HF_OK) return rc;
  memcpy(sys->x + 3 * sys->nbeads, x, 3 * nbeads * sizeof *x);
  sys->nbeads += nbeads;
  sys->nfibers++;
  sys->fiber_off[sys->nfibers] = sys->nbeads;
  return HF_OK;
}

int hf_system_add_straight_fiber(hf_system *sys, const double *centre, double theta, double phi,
                                 size_t nbeads, double bond_length) {
  if (sys == NULL) return HF_EINVAL;
  hf__clear(&sys->err);
  if (centre == NULL) return hf__fail(&sys->err, HF_EINVAL, "centre is NULL");
  if (!hf__all_finite(centre, 3) || !isfinite(theta) || !isfinite(phi))
    return hf__fail(&sys->err, HF_EINVAL, "centre and angles must be finite");
  if (!(isfinite(bond_length) && bond_length > 0.0))
    return hf__fail(&sys->err, HF_EINVAL, "bond length must be finite and > 0 (got %g)",
                    bond_length);
  if (nbeads == 0) return hf__fail(&sys->err, HF_EINVAL, "a fiber needs at least one bead");
  if (nbeads > SIZE_MAX / 24) return hf__fail(&sys->err, HF_EINVAL, "too many beads (%zu)", nbeads);
  int rc = reserve(sys, nbeads);
  if (rc != HF_OK) return rc;
  const double u[3] = {sin(theta) * cos(phi), sin(theta) * sin(phi), cos(theta)};
  double *x = sys->x + 3 * sys->nbeads;
  for (size_t n = 1; n <= nbeads; n++) {
    const double off = ((double)n - 0.5 * ((double)nbeads + 1.0)) * bond_length;
    for (int a = 0; a < 3; a++) x[3 * (n - 1) + a] = centre[a] + off * u[a];
  }
  /* huge centres or lengths overflow: nothing is added then */
  if (!hf__all_finite(x, 3 * nbeads))
    return hf__fail(&sys->err, HF_EINVAL, "the fiber's beads would not be finite (centre or bond length too large)");
  sys->nbeads += nbeads;
  sys->nfibers++;
  sys->fiber_off[sys->nfibers] = sys->nbeads;
  return HF_OK;
}

size_t hf_system_num_beads(const hf_system *sys) { return sys ? sys->nbeads : 0; }
size_t hf_system_num_fibers(const hf_system *sys) { return sys ? sys->nfibers : 0; }

int hf_system_fiber_range(const hf_system *sys, size_t k, size_t *first, size_t *count) {
  if (sys == NULL) return HF_EINVAL;
  if (k >= sys->nfibers) return HF_EDIM;
  if (first) *first = sys->fiber_off[k];
  if (count) *count = sys->fiber_off[k + 1] - sys->fiber_off[k];
  return HF_OK;
}

const double *hf_system_positions(const hf_system *sys) {
  return (sys && sys->nbeads) ? sys->x : NULL;
}

int hf_system_set_positions(hf_system *sys, const double *x) {
  if (sys == NULL) return HF_EINVAL;
  hf__clear(&sys->err);
  if (x == NULL) return hf__fail(&sys->err, HF_EINVAL, "positions array is NULL");
  if (!hf__all_finite(x, 3 * sys->nbeads))
    return hf__fail(&sys->err, HF_EINVAL, "positions must be finite");
  if (sys->nbeads) memmove(sys->x, x, 3 * sys->nbeads * sizeof *x);
  return HF_OK;
}

int hf__system_publish_positions(hf_system *sys, const double *x, size_t n3) {
  if (n3 != 3 * sys->nbeads)
    return hf__fail(&sys->err, HF_EDIM, "%zu coordinates published for a system of %zu beads", n3, sys->nbeads);
  if (!hf__all_finite(x, n3)) return hf__fail(&sys->err, HF_EDOMAIN, "published positions are not finite");
  if (n3) memcpy(sys->x, x, n3 * sizeof *x);
  return HF_OK;
}

int hf_system_set_force_fn(hf_system *sys, hf_force_fn fn, void *user_data) {
  if (sys == NULL) return HF_EINVAL;
  hf__clear(&sys->err);
  sys->user_fn = fn;
  sys->user_data = fn ? user_data : NULL;
  return HF_OK;
}

const double *hf__system_absolute(const hf_system *sys, const double *y, const double *origin, double *xabs) {
  if (origin == NULL || (sys->nupot == 0 && sys->user_fn == NULL)) return y;
  for (size_t i = 0; i < 3 * sys->nbeads; i++) xabs[i] = y[i] + origin[i % 3];
  return xabs;
}

int hf__system_forces_at(hf_system *sys, double t, const double *y, const double *origin,
                         double *xabs, double *f) {
  const size_t n3 = 3 * sys->nbeads;
  hf__clear(&sys->err); /* the record is that of the latest evaluation */
  if (n3 == 0) return HF_OK;
  if (!hf__all_finite(y, n3)) return hf__fail(&sys->err, HF_EDOMAIN, "positions are not finite");
  memset(f, 0, n3 * sizeof *f);
  const double *x = hf__system_absolute(sys, y, origin, xabs);
  if (sys->unset && hf__system_uses_radius(sys) && hf__system_check_params(sys, 0, &sys->err) != HF_OK)
    return HF_EINVAL;
  /* built-in potentials depend on differences only: evaluate them on y */
  for (size_t i = 0; i < sys->npot; i++) {
    int rc = sys->pot[i].kind == HF__POT_USER ? hf__user_potential_eval(&sys->pot[i], sys, x, f, NULL, &sys->err)
                                              : hf__potential_eval(&sys->pot[i], sys, y, f, NULL, &sys->err);
    if (rc != HF_OK) return rc;
  }
  if (sys->user_fn != NULL) {
    int rc = sys->user_fn(t, sys->nbeads, x, f, sys->user_data);
    if (rc > 0)
      return hf__fail(&sys->err, HF_ESTEP, "user force callback asked for a smaller step (%d)", rc);
    if (rc < 0) return hf__fail(&sys->err, HF_EUSER, "user force callback asked to stop (%d)", rc);
  }
  for (size_t i = 0; i < n3; i++)
    if (!isfinite(f[i]))
      return hf__fail(&sys->err, HF_EDOMAIN, "force component %zu of bead %zu is not finite%s",
                      i % 3, i / 3, sys->user_fn ? " (check the user force callback)" : "");
  return HF_OK;
}

int hf_system_forces(hf_system *sys, double t, const double *x, double *f) {
  if (sys == NULL) return HF_EINVAL;
  hf__clear(&sys->err);
  if (f == NULL) return hf__fail(&sys->err, HF_EINVAL, "force array is NULL");
  return hf__system_forces_at(sys, t, x ? x : sys->x, NULL, NULL, f);
}

int hf_system_energy(hf_system *sys, const double *x, double *energy) {
  if (sys == NULL) return HF_EINVAL;
  hf__clear(&sys->err);
  if (energy == NULL) return hf__fail(&sys->err, HF_EINVAL, "energy pointer is NULL");
  if (x == NULL) x = sys->x;
  if (sys->nbeads && !hf__all_finite(x, 3 * sys->nbeads))
    return hf__fail(&sys->err, HF_EDOMAIN, "positions are not finite");
  double U = 0.0;
  for (size_t i = 0; i < sys->npot; i++) {
    int rc = sys->pot[i].kind == HF__POT_USER ? hf__user_potential_eval(&sys->pot[i], sys, x, NULL, &U, &sys->err)
                                              : hf__potential_eval(&sys->pot[i], sys, x, NULL, &U, &sys->err);
    if (rc != HF_OK) return rc;
  }
  if (!isfinite(U)) return hf__fail(&sys->err, HF_EDOMAIN, "energy is not finite");
  *energy = U;
  return HF_OK;
}

/* ---- the potential list ---- */

int hf__system_uses_radius(const hf_system *sys) {
  for (size_t i = 0; i < sys->npot; i++)
    if (sys->pot[i].kind == HF__POT_REPULSION) return 1;
  return 0;
}

static int push_potential(hf_system *sys, hf__potential p) {
  if (sys->npot == sys->pot_cap) {
    size_t cap = sys->pot_cap ? 2 * sys->pot_cap : 4;
    hf__potential *np = realloc(sys->pot, cap * sizeof *np);
    if (np == NULL) return hf__fail(&sys->err, HF_ENOMEM, "cannot grow the potential list");
    sys->pot = np;
    sys->pot_cap = cap;
  }
  sys->pot[sys->npot++] = p;
  return HF_OK;
}

int hf__system_push_potential(hf_system *sys, hf__potential p) { return push_potential(sys, p); }

static int check_stiffness(hf_system *sys, const char *what, double k) {
  if (!(isfinite(k) && k >= 0.0))
    return hf__fail(&sys->err, HF_EINVAL, "%s must be finite and >= 0 (got %g)", what, k);
  return HF_OK;
}
static int check_length(hf_system *sys, const char *what, double l) {
  if (!(isfinite(l) && l > 0.0))
    return hf__fail(&sys->err, HF_EINVAL, "%s must be finite and > 0 (got %g)", what, l);
  return HF_OK;
}

/* Fiber k (0-based) must exist when a potential is given to it; stored 1-based, 0 = every fiber. */
static int fiber_target(hf_system *sys, size_t fiber, size_t *fiber1) {
  if (fiber == HF_ALL_FIBERS) {
    *fiber1 = 0;
    return HF_OK;
  }
  if (fiber >= sys->nfibers)
    return hf__fail(&sys->err, HF_EDIM, "fiber %zu (from 0) does not exist: the system has %zu fiber(s)",
                    fiber, sys->nfibers);
  *fiber1 = fiber + 1;
  return HF_OK;
}

int hf_system_add_fiber_fene(hf_system *sys, size_t fiber, double k, double l0, double delta) {
  if (sys == NULL) return HF_EINVAL;
  size_t f1 = 0;
  hf__clear(&sys->err);
  int rc;
  if ((rc = fiber_target(sys, fiber, &f1)) || (rc = check_stiffness(sys, "spring constant k", k)) ||
      (rc = check_length(sys, "l0", l0)) || (rc = check_length(sys, "delta", delta)))
    return rc;
  if (delta > l0) return hf__fail(&sys->err, HF_EINVAL, "delta (%g) must not exceed l0 (%g)", delta, l0);
  return push_potential(sys, (hf__potential){HF__POT_FENE, {k, l0, delta}, f1});
}

int hf_system_add_fiber_harmonic(hf_system *sys, size_t fiber, double k, double l0) {
  if (sys == NULL) return HF_EINVAL;
  hf__clear(&sys->err);
  size_t f1 = 0;
  int rc;
  if ((rc = fiber_target(sys, fiber, &f1)) || (rc = check_stiffness(sys, "spring constant k", k)) ||
      (rc = check_length(sys, "l0", l0)))
    return rc;
  return push_potential(sys, (hf__potential){HF__POT_HARMONIC, {k, l0, 0.0}, f1});
}

int hf_system_add_fiber_bending(hf_system *sys, size_t fiber, double A, double l0) {
  if (sys == NULL) return HF_EINVAL;
  hf__clear(&sys->err);
  size_t f1 = 0;
  int rc;
  if ((rc = fiber_target(sys, fiber, &f1)) || (rc = check_stiffness(sys, "bending stiffness A", A)) ||
      (rc = check_length(sys, "l0", l0)))
    return rc;
  return push_potential(sys, (hf__potential){HF__POT_BENDING, {A, l0, 0.0}, f1});
}

int hf_system_add_fiber_constant_force(hf_system *sys, size_t fiber, const double *force) {
  if (sys == NULL) return HF_EINVAL;
  hf__clear(&sys->err);
  size_t f1 = 0;
  int rc = fiber_target(sys, fiber, &f1);
  if (rc != HF_OK) return rc;
  if (force == NULL) return hf__fail(&sys->err, HF_EINVAL, "force is NULL");
  if (!hf__all_finite(force, 3)) return hf__fail(&sys->err, HF_EINVAL, "force must be finite");
  return push_potential(sys, (hf__potential){HF__POT_CONSTANT_FORCE, {force[0], force[1], force[2]}, f1});
}

int hf_system_add_fene(hf_system *sys, double k, double l0, double delta) {
  return hf_system_add_fiber_fene(sys, HF_ALL_FIBERS, k, l0, delta);
}

int hf_system_add_harmonic(hf_system *sys, double k, double l0) {
  return hf_system_add_fiber_harmonic(sys, HF_ALL_FIBERS, k, l0);
}

int hf_system_add_bending(hf_system *sys, double A, double l0) {
  return hf_system_add_fiber_bending(sys, HF_ALL_FIBERS, A, l0);
}

int hf_system_add_constant_force(hf_system *sys, const double *force) {
  return hf_system_add_fiber_constant_force(sys, HF_ALL_FIBERS, force);
}

int hf_system_add_contact_repulsion(hf_system *sys, double force, double range) {
  if (sys == NULL) return HF_EINVAL;
  hf__clear(&sys->err);
  int rc;
  if ((rc = check_stiffness(sys, "repulsion force", force)) || (rc = check_length(sys, "repulsion range", range)))
    return rc;
  return push_potential(sys, (hf__potential){HF__POT_REPULSION, {force, range, 0.0}, 0});
}

size_t hf_system_num_potentials(const hf_system *sys) { return sys ? sys->npot : 0; }

int hf_system_clear_potentials(hf_system *sys) {
  if (sys == NULL) return HF_EINVAL;
  hf__clear(&sys->err);
  hf__system_release_user_potentials(sys);
  sys->npot = 0;
  return HF_OK;
}
