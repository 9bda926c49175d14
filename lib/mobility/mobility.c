/* The mobility handle: argument checks, the prepare hook, dispatch to the
 * model's ops table (built-in or plug-in, hydrofiber/evaluator.h). */
#include <math.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

#include "internal/mobility_impl.h"

static const hf_mobility_ops *find_model(const char *model) {
  if (strcmp(model, "rp") == 0 || strcmp(model, "rpy") == 0) return &hf__rpy_ops;
  if (strcmp(model, "free") == 0) return &hf__free_ops;
  if (strcmp(model, "multipole") == 0) return &hf__multipole_ops;
  return NULL;
}

static int check_parameters(double radius, double viscosity, char *errbuf, size_t errlen) {
  if (!(isfinite(radius) && radius > 0.0))
    return hf__errbuf(errbuf, errlen, HF_EINVAL, "radius must be finite and > 0 (got %g)", radius);
  if (!(isfinite(viscosity) && viscosity > 0.0))
    return hf__errbuf(errbuf, errlen, HF_EINVAL, "viscosity must be finite and > 0 (got %g)", viscosity);
  return HF_OK;
}

static hf_mobility *new_handle(const hf_mobility_ops *ops, double radius, double viscosity) {
  hf_mobility *m = calloc(1, sizeof *m);
  if (m == NULL) return NULL;
  m->ops = ops;
  m->radius = radius;
  m->viscosity = viscosity;
  m->generation = 1;
  m->threads = 1;
  return m;
}

int hf_mobility_create_ex(hf_mobility **out, const char *model, double radius, double viscosity,
                          char *errbuf, size_t errlen) {
  hf__errbuf(errbuf, errlen, HF_OK, "%s", ""); /* "" on success */
  if (out == NULL) return hf__errbuf(errbuf, errlen, HF_EINVAL, "hf_mobility_create: out is NULL");
  *out = NULL;
  if (model == NULL) return hf__errbuf(errbuf, errlen, HF_EINVAL, "hf_mobility_create: model is NULL");
  const hf_mobility_ops *ops = find_model(model);
  if (ops == NULL)
    return hf__errbuf(errbuf, errlen, HF_EINVAL,
                       "unknown mobility model \"%s\" (known: rp, rpy, free, multipole)", model);
  int rc = check_parameters(radius, viscosity, errbuf, errlen);
  if (rc != HF_OK) return rc;
  hf_mobility *m = new_handle(ops, radius, viscosity);
  if (m == NULL) return hf__errbuf(errbuf, errlen, HF_ENOMEM, "out of memory");
  if (ops == &hf__multipole_ops) {
    rc = hf__multipole_configure(m, 3, 1, 1e-6);
    if (rc != HF_OK) {
      hf__errbuf(errbuf, errlen, rc, "%s", m->err.msg);
      free(m);
      return rc;
    }
  }
  *out = m;
  return HF_OK;
}

int hf_mobility_create(hf_mobility **out, const char *model, double radius, double viscosity) {
  return hf_mobility_create_ex(out, model, radius, viscosity, NULL, 0);
}

/* Size of the version-1 table: the ABI may grow by appending fields. */
#define OPS_V1_SIZE (offsetof(hf_mobility_ops, destroy) + sizeof(void (*)(void *)))
#define KNOWN_FLAGS ((unsigned)(HF_MOBILITY_CONSTANT | HF_MOBILITY_TRANSLATION_INVARIANT))

int hf_mobility_create_custom_ex(hf_mobility **out, const hf_mobility_ops *ops, void *impl,
                                 double radius, double viscosity, char *errbuf, size_t errlen) {
  hf__errbuf(errbuf, errlen, HF_OK, "%s", ""); /* "" on success */
  if (out == NULL) return hf__errbuf(errbuf, errlen, HF_EINVAL, "hf_mobility_create_custom: out is NULL");
  *out = NULL;
  if (ops == NULL) return hf__errbuf(errbuf, errlen, HF_EINVAL, "hf_mobility_create_custom: ops is NULL");
  if (ops->version < 1 || ops->version > HF_MOBILITY_OPS_VERSION)
    return hf__errbuf(errbuf, errlen, HF_EVERSION,
                       "mobility ops version %d is not known to this library (it knows 1..%d)",
                       ops->version, HF_MOBILITY_OPS_VERSION);
  if (ops->struct_size < OPS_V1_SIZE)
    return hf__errbuf(errbuf, errlen, HF_EVERSION,
                       "mobility ops struct_size %zu is below the %zu bytes of version %d", ops->struct_size,
                       (size_t)OPS_V1_SIZE, ops->version);
  if (ops->flags & ~KNOWN_FLAGS)
    return hf__errbuf(errbuf, errlen, HF_EVERSION, "mobility ops flags 0x%x are not known to this library",
                       ops->flags & ~KNOWN_FLAGS);
  if (ops->name == NULL || ops->name[0] == '\0' || strlen(ops->name) >= sizeof((hf_mobility *)0)->name)
    return hf__errbuf(errbuf, errlen, HF_EINVAL, "mobility ops name must be 1..%zu characters",
                       sizeof((hf_mobility *)0)->name - 1);
  if (ops->apply == NULL)
    return hf__errbuf(errbuf, errlen, HF_EINVAL, "mobility ops \"%s\" has no apply (required)", ops->name);
  int rc = check_parameters(radius, viscosity, errbuf, errlen);
  if (rc != HF_OK) return rc;
  hf_mobility *m = new_handle(NULL, radius, viscosity);
  if (m == NULL) return hf__errbuf(errbuf, errlen, HF_ENOMEM, "out of memory");
  /* a version-1 table: the fields this library knows */
  memcpy(&m->own, ops, OPS_V1_SIZE);
  m->own.struct_size = sizeof m->own;
  memcpy(m->name, ops->name, strlen(ops->name) + 1);
  m->own.name = m->name;
  m->ops = &m->own;
  m->impl = impl;
  *out = m;
  return HF_OK;
}

int hf_mobility_create_custom(hf_mobility **out, const hf_mobility_ops *ops, void *impl, double radius,
                              double viscosity) {
  return hf_mobility_create_custom_ex(out, ops, impl, radius, viscosity, NULL, 0);
}

void hf_mobility_destroy(hf_mobility **m) {
  if (m == NULL || *m == NULL) return;
  if ((*m)->ops->destroy) (*m)->ops->destroy((*m)->impl);
  free((*m)->prep_x);
  free(*m);
  *m = NULL;
}

const char *hf_mobility_name(const hf_mobility *m) { return m ? m->ops->name : ""; }
double hf_mobility_radius(const hf_mobility *m) { return m ? m->radius : 0.0; }
double hf_mobility_viscosity(const hf_mobility *m) { return m ? m->viscosity : 0.0; }
void *hf_mobility_impl(const hf_mobility *m) { return (m && m->ops == &m->own) ? m->impl : NULL; }
unsigned hf_mobility_flags(const hf_mobility *m) { return m ? m->ops->flags : 0u; }
uint64_t hf_mobility_settings_generation(const hf_mobility *m) { return m ? m->generation : 0; }

int hf_mobility_settings_changed(hf_mobility *m) {
  if (m == NULL) return HF_EINVAL;
  m->generation++;
  return HF_OK;
}

int hf_mobility_set_error(hf_mobility *m, int status, const char *msg) {
  if (m == NULL || status >= 0) return HF_EINVAL;
  return hf__fail(&m->err, status, "%s", msg ? msg : hf_strerror(status));
}

int hf_mobility_last_error(const hf_mobility *m, const char **msg) {
  return hf__last(m ? &m->err : NULL, msg);
}

size_t hf_mobility_num_evaluations(const hf_mobility *m) { return m ? m->nevals : 0; }

static int check_positions(hf_mobility *m, size_t n, const double *x) {
  if (n > ((size_t)1 << 26)) return hf__fail(&m->err, HF_EINVAL, "too many beads (%zu)", n);
  if (n > 0 && x == NULL) return hf__fail(&m->err, HF_EINVAL, "positions array is NULL");
  if (!hf__all_finite(x, 3 * n))
    return hf__fail(&m->err, HF_EINVAL, "positions must be finite");
  return HF_OK;
}

static int check_output(hf_mobility *m, const double *out, size_t count) {
  if (!hf__all_finite(out, count))
    return hf__fail(&m->err, HF_ENUMERIC, "%s mobility produced a non-finite value",
                    m->ops->name);
  return HF_OK;
}

/* A callback's status: its own message if it set one, else a generic one. */
static int callback_status(hf_mobility *m, int rc, const char *what) {
  if (rc == HF_OK) return HF_OK;
  if (rc > 0) rc = HF_EUSER;
  if (m->err.status == HF_OK)
    hf__fail(&m->err, rc, "%s mobility: %s failed (%s)", m->ops->name, what, hf_strerror(rc));
  return rc;
}

/* Run the prepare hook unless it already ran for (n, x) and these settings. */
static int ensure_prepared(hf_mobility *m, size_t n, const double *x) {
  if (m->ops->prepare == NULL) return HF_OK;
  const size_t n3 = 3 * n;
  if (m->prep_generation == m->generation && m->prep_n == n &&
      (n3 == 0 || memcmp(m->prep_x, x, n3 * sizeof *x) == 0))
    return HF_OK;
  if (n3 > m->prep_cap) {
    double *nx = realloc(m->prep_x, n3 * sizeof *nx);
    if (nx == NULL) return hf__fail(&m->err, HF_ENOMEM, "cannot store the prepared configuration");
    m->prep_x = nx;
    m->prep_cap = n3;
  }
  m->prep_generation = 0;
  int rc = callback_status(m, m->ops->prepare(m, m->impl, n, x), "prepare");
  if (rc != HF_OK) return rc;
  if (n3) memcpy(m->prep_x, x, n3 * sizeof *x);
  m->prep_n = n;
  m->prep_generation = m->generation;
  return HF_OK;
}

int hf_mobility_prepare(hf_mobility *m, size_t n, const double *x) {
  if (m == NULL) return HF_EINVAL;
  hf__clear(&m->err);
  int rc = check_positions(m, n, x);
  if (rc != HF_OK) return rc;
  return ensure_prepared(m, n, x);
}

int hf_mobility_apply(hf_mobility *m, size_t n, const double *x, const double *f, double *u) {
  if (m == NULL) return HF_EINVAL;
  hf__clear(&m->err);
  int rc = check_positions(m, n, x);
  if (rc != HF_OK) return rc;
  if (n == 0) return HF_OK;
  if (f == NULL || u == NULL) return hf__fail(&m->err, HF_EINVAL, "force or velocity array is NULL");
  if (f == u) return hf__fail(&m->err, HF_EINVAL, "velocity array must not alias the forces");
  if (!hf__all_finite(f, 3 * n)) return hf__fail(&m->err, HF_EINVAL, "forces must be finite");
  if ((rc = ensure_prepared(m, n, x)) != HF_OK) return rc;
  rc = callback_status(m, m->ops->apply(m, m->impl, n, x, f, u), "apply");
  if (rc != HF_OK) return rc;
  m->nevals++;
  return check_output(m, u, 3 * n);
}

/* The generic dense matrix: column k is the velocity of the unit force e_k. */
static int matrix_by_apply(hf_mobility *m, size_t n, const double *x, double *mat) {
  const size_t n3 = 3 * n;
  double *e = calloc(2 * n3, sizeof *e);
  if (e == NULL) return hf__fail(&m->err, HF_ENOMEM, "cannot allocate the unit forces");
  double *u = e + n3;
  int rc = HF_OK;
  for (size_t k = 0; k < n3 && rc == HF_OK; k++) {
    e[k] = 1.0;
    rc = callback_status(m, m->ops->apply(m, m->impl, n, x, e, u), "apply");
    e[k] = 0.0;
    for (size_t r = 0; r < n3 && rc == HF_OK; r++) mat[r * n3 + k] = u[r];
  }
  free(e);
  return rc;
}

int hf_mobility_matrix(hf_mobility *m, size_t n, const double *x, double *mat) {
  if (m == NULL) return HF_EINVAL;
  hf__clear(&m->err);
  int rc = check_positions(m, n, x);
  if (rc != HF_OK) return rc;
  if (n == 0) return HF_OK;
  if (mat == NULL) return hf__fail(&m->err, HF_EINVAL, "matrix array is NULL");
  if ((rc = ensure_prepared(m, n, x)) != HF_OK) return rc;
  rc = m->ops->matrix ? callback_status(m, m->ops->matrix(m, m->impl, n, x, mat), "matrix")
                      : matrix_by_apply(m, n, x, mat);
  if (rc != HF_OK) return rc;
  m->nevals++;
  return check_output(m, mat, 9 * n * n);
}

int hf_mobility_grand_matrix(hf_mobility *m, size_t n, const double *x, double *mat) {
  if (m == NULL) return HF_EINVAL;
  hf__clear(&m->err);
  if (m->ops->grand == NULL)
    return hf__fail(&m->err, HF_ENOTSUP, "the %s model has no rotational mobility", m->ops->name);
  int rc = check_positions(m, n, x);
  if (rc != HF_OK) return rc;
  if (n == 0) return HF_OK;
  if (mat == NULL) return hf__fail(&m->err, HF_EINVAL, "matrix array is NULL");
  if ((rc = ensure_prepared(m, n, x)) != HF_OK) return rc;
  rc = callback_status(m, m->ops->grand(m, m->impl, n, x, mat), "grand");
  if (rc != HF_OK) return rc;
  m->nevals++;
  return check_output(m, mat, 36 * n * n);
}

static int is_multipole(hf_mobility *m, const char *what) {
  if (m->ops == &hf__multipole_ops) return 1;
  hf__fail(&m->err, HF_ENOTSUP, "the %s model has no %s", m->ops->name, what);
  return 0;
}

/* A successful setter changes the settings generation (caches drop their matrices). */
static int settings_set(hf_mobility *m, int rc) {
  if (rc == HF_OK) m->generation++;
  return rc;
}

int hf_mobility_set_order(hf_mobility *m, int order) {
  if (m == NULL) return HF_EINVAL;
  hf__clear(&m->err);
  if (!is_multipole(m, "multipole order")) return HF_ENOTSUP;
  if (order == hf__multipole_order(m)) return HF_OK;
  return settings_set(m, hf__multipole_configure(m, order, hf__multipole_lubrication(m),
                                                 hf__multipole_tolerance(m)));
}

int hf_mobility_order(const hf_mobility *m) {
  return (m && m->ops == &hf__multipole_ops) ? hf__multipole_order(m) : 0;
}

int hf_mobility_set_lubrication(hf_mobility *m, int on) {
  if (m == NULL) return HF_EINVAL;
  hf__clear(&m->err);
  if (on != 0 && on != 1) return hf__fail(&m->err, HF_EINVAL, "lubrication must be 0 or 1 (got %d)", on);
  if (!is_multipole(m, "lubrication correction")) return HF_ENOTSUP;
  if (on == hf__multipole_lubrication(m)) return HF_OK;
  return settings_set(m, hf__multipole_configure(m, hf__multipole_order(m), on, hf__multipole_tolerance(m)));
}

int hf_mobility_lubrication(const hf_mobility *m) {
  return (m && m->ops == &hf__multipole_ops) ? hf__multipole_lubrication(m) : 0;
}

int hf_mobility_set_lubrication_tolerance(hf_mobility *m, double tol) {
  if (m == NULL) return HF_EINVAL;
  hf__clear(&m->err);
  if (!is_multipole(m, "lubrication correction")) return HF_ENOTSUP;
  return settings_set(m, hf__multipole_configure(m, hf__multipole_order(m), hf__multipole_lubrication(m), tol));
}

double hf_mobility_lubrication_cutoff(const hf_mobility *m) {
  return (m && m->ops == &hf__multipole_ops) ? hf__multipole_cutoff(m) : 0.0;
}

int hf_mobility_set_solver(hf_mobility *m, const char *solver) {
  if (m == NULL) return HF_EINVAL;
  hf__clear(&m->err);
  int which;
  if (solver != NULL && strcmp(solver, "auto") == 0) which = HF__SOLVER_AUTO;
  else if (solver != NULL && strcmp(solver, "dense") == 0) which = HF__SOLVER_DENSE;
  else if (solver != NULL && strcmp(solver, "iterative") == 0) which = HF__SOLVER_ITERATIVE;
  else return hf__fail(&m->err, HF_EINVAL, "solver must be dense, iterative or auto (got '%s')", solver ? solver : "(null)");
  if (m->ops != &hf__multipole_ops) return HF_OK; /* the other models have one path: accepted and ignored */
  if (which == hf__multipole_solver(m)) return HF_OK;
  hf__multipole_set_solver(m, which);
  return settings_set(m, HF_OK); /* other round-off: caches drop their matrices */
}

int hf_mobility_set_solver_tolerance(hf_mobility *m, double tol) {
  if (m == NULL) return HF_EINVAL;
  hf__clear(&m->err);
  if (!(isfinite(tol) && tol >= 1e-14 && tol <= 1e-2))
    return hf__fail(&m->err, HF_EINVAL, "solver tolerance must be in [1e-14, 1e-2] (got %g)", tol);
  if (m->ops != &hf__multipole_ops) return HF_OK; /* accepted and ignored */
  if (tol == hf__multipole_solver_tolerance(m)) return HF_OK;
  hf__multipole_set_solver_tolerance(m, tol);
  return settings_set(m, HF_OK);
}

double hf_mobility_solver_tolerance(const hf_mobility *m) {
  return (m && m->ops == &hf__multipole_ops) ? hf__multipole_solver_tolerance(m) : 0.0;
}

int hf_mobility_far_field_order(const hf_mobility *m) {
  return (m && m->ops == &hf__multipole_ops) ? hf__multipole_far_order(m) : 0;
}

const char *hf_mobility_solver(const hf_mobility *m, size_t n) {
  if (m == NULL || m->ops != &hf__multipole_ops) return "";
  return hf__multipole_uses_iterative(m, n) ? "iterative" : "dense";
}

int hf_mobility_solver_iterations(const hf_mobility *m) {
  return (m && m->ops == &hf__multipole_ops) ? hf__multipole_iterations(m) : 0;
}

double hf_mobility_lubrication_achieved_tolerance(const hf_mobility *m) {
  return (m && m->ops == &hf__multipole_ops) ? hf__multipole_achieved_tolerance(m) : 0.0;
}

int hf_mobility_set_threads(hf_mobility *m, int threads) {
  if (m == NULL) return HF_EINVAL;
  hf__clear(&m->err);
  if (threads < 1 || threads > HF_MOBILITY_MAX_THREADS)
    return hf__fail(&m->err, HF_EINVAL, "thread count must be in 1..%d (got %d)", HF_MOBILITY_MAX_THREADS, threads);
  m->threads = threads; /* no settings bump: the results do not depend on it */
  return HF_OK;
}

int hf_mobility_threads(const hf_mobility *m) { return m ? m->threads : 0; }

int hf_mobility_threads_available(void) {
#ifdef _OPENMP
  return 1;
#else
  return 0;
#endif
}
