/* The mobility handle: argument checks, dispatch to the model's ops. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "internal/mobility_impl.h"

static const hf__mobility_ops *find_model(const char *model) {
  if (strcmp(model, "rp") == 0 || strcmp(model, "rpy") == 0) return &hf__rpy_ops;
  if (strcmp(model, "free") == 0) return &hf__free_ops;
  if (strcmp(model, "multipole") == 0) return &hf__multipole_ops;
  return NULL;
}

int hf_mobility_create(hf_mobility **out, const char *model, double radius, double viscosity) {
  if (out == NULL) return HF_EINVAL;
  *out = NULL;
  if (model == NULL) return HF_EINVAL;
  const hf__mobility_ops *ops = find_model(model);
  if (ops == NULL) return HF_EINVAL;
  if (!(isfinite(radius) && radius > 0.0) || !(isfinite(viscosity) && viscosity > 0.0))
    return HF_EINVAL;
  hf_mobility *m = calloc(1, sizeof *m);
  if (m == NULL) return HF_ENOMEM;
  m->ops = ops;
  m->radius = radius;
  m->viscosity = viscosity;
  if (ops == &hf__multipole_ops) {
    int rc = hf__multipole_configure(m, 3, 1, 1e-6);
    if (rc != HF_OK) {
      free(m);
      return rc;
    }
  }
  *out = m;
  return HF_OK;
}

void hf_mobility_destroy(hf_mobility **m) {
  if (m == NULL || *m == NULL) return;
  if ((*m)->ops->destroy) (*m)->ops->destroy((*m)->impl);
  free(*m);
  *m = NULL;
}

const char *hf_mobility_name(const hf_mobility *m) { return m ? m->ops->name : ""; }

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

int hf_mobility_apply(hf_mobility *m, size_t n, const double *x, const double *f, double *u) {
  if (m == NULL) return HF_EINVAL;
  int rc = check_positions(m, n, x);
  if (rc != HF_OK) return rc;
  if (n == 0) return HF_OK;
  if (f == NULL || u == NULL) return hf__fail(&m->err, HF_EINVAL, "force or velocity array is NULL");
  if (f == u) return hf__fail(&m->err, HF_EINVAL, "velocity array must not alias the forces");
  if (!hf__all_finite(f, 3 * n)) return hf__fail(&m->err, HF_EINVAL, "forces must be finite");
  rc = m->ops->apply(m, n, x, f, u);
  if (rc != HF_OK) return rc;
  m->nevals++;
  return check_output(m, u, 3 * n);
}

int hf_mobility_matrix(hf_mobility *m, size_t n, const double *x, double *mat) {
  if (m == NULL) return HF_EINVAL;
  int rc = check_positions(m, n, x);
  if (rc != HF_OK) return rc;
  if (n == 0) return HF_OK;
  if (mat == NULL) return hf__fail(&m->err, HF_EINVAL, "matrix array is NULL");
  rc = m->ops->matrix(m, n, x, mat);
  if (rc != HF_OK) return rc;
  m->nevals++;
  return check_output(m, mat, 9 * n * n);
}

int hf_mobility_grand_matrix(hf_mobility *m, size_t n, const double *x, double *mat) {
  if (m == NULL) return HF_EINVAL;
  if (m->ops->grand == NULL)
    return hf__fail(&m->err, HF_ENOTSUP, "the %s model has no rotational mobility", m->ops->name);
  int rc = check_positions(m, n, x);
  if (rc != HF_OK) return rc;
  if (n == 0) return HF_OK;
  if (mat == NULL) return hf__fail(&m->err, HF_EINVAL, "matrix array is NULL");
  rc = m->ops->grand(m, n, x, mat);
  if (rc != HF_OK) return rc;
  m->nevals++;
  return check_output(m, mat, 36 * n * n);
}

static int is_multipole(hf_mobility *m, const char *what) {
  if (m->ops == &hf__multipole_ops) return 1;
  hf__fail(&m->err, HF_ENOTSUP, "the %s model has no %s", m->ops->name, what);
  return 0;
}

int hf_mobility_set_order(hf_mobility *m, int order) {
  if (m == NULL) return HF_EINVAL;
  if (!is_multipole(m, "multipole order")) return HF_ENOTSUP;
  if (order == hf__multipole_order(m)) return HF_OK;
  return hf__multipole_configure(m, order, hf__multipole_lubrication(m), hf__multipole_tolerance(m));
}

int hf_mobility_order(const hf_mobility *m) {
  return (m && m->ops == &hf__multipole_ops) ? hf__multipole_order(m) : 0;
}

int hf_mobility_set_lubrication(hf_mobility *m, int on) {
  if (m == NULL) return HF_EINVAL;
  if (on != 0 && on != 1) return hf__fail(&m->err, HF_EINVAL, "lubrication must be 0 or 1 (got %d)", on);
  if (!is_multipole(m, "lubrication correction")) return HF_ENOTSUP;
  if (on == hf__multipole_lubrication(m)) return HF_OK;
  return hf__multipole_configure(m, hf__multipole_order(m), on, hf__multipole_tolerance(m));
}

int hf_mobility_lubrication(const hf_mobility *m) {
  return (m && m->ops == &hf__multipole_ops) ? hf__multipole_lubrication(m) : 0;
}

int hf_mobility_set_lubrication_tolerance(hf_mobility *m, double tol) {
  if (m == NULL) return HF_EINVAL;
  if (!is_multipole(m, "lubrication correction")) return HF_ENOTSUP;
  return hf__multipole_configure(m, hf__multipole_order(m), hf__multipole_lubrication(m), tol);
}

double hf_mobility_lubrication_cutoff(const hf_mobility *m) {
  return (m && m->ops == &hf__multipole_ops) ? hf__multipole_cutoff(m) : 0.0;
}

double hf_mobility_lubrication_achieved_tolerance(const hf_mobility *m) {
  return (m && m->ops == &hf__multipole_ops) ? hf__multipole_achieved_tolerance(m) : 0.0;
}
