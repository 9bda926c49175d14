/* User potentials: a public table of operations (hydrofiber/potential.h) in
 * the system's potential list, with an optional Jacobian that the linearly
 * implicit stepper uses like the built-in potentials' (lib/core/jacobian.c). */
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

#include "hydrofiber/potential.h"
#include "internal/system_impl.h"

struct hf__user_potential {
  hf_potential_ops ops; /* the caller's table, copied; ops.name points to name */
  char name[64];
  void *impl;
};

/* Size of the version-1 table: the ABI may grow by appending fields. */
#define POT_OPS_V1_SIZE (offsetof(hf_potential_ops, destroy) + sizeof(void (*)(void *)))

int hf_system_set_error(hf_system *sys, int status, const char *msg) {
  if (sys == NULL || status >= 0) return HF_EINVAL;
  return hf__fail(&sys->err, status, "%s", msg ? msg : hf_strerror(status));
}

int hf_system_add_potential(hf_system *sys, const hf_potential_ops *ops, void *impl) {
  if (sys == NULL) return HF_EINVAL;
  hf__clear(&sys->err);
  if (ops == NULL) return hf__fail(&sys->err, HF_EINVAL, "hf_system_add_potential: ops is NULL");
  if (ops->version < 1 || ops->version > HF_POTENTIAL_OPS_VERSION)
    return hf__fail(&sys->err, HF_EVERSION, "potential ops version %d is not known to this library (it knows 1..%d)",
                    ops->version, HF_POTENTIAL_OPS_VERSION);
  if (ops->struct_size < POT_OPS_V1_SIZE)
    return hf__fail(&sys->err, HF_EVERSION, "potential ops struct_size %zu is below the %zu bytes of version %d",
                    ops->struct_size, (size_t)POT_OPS_V1_SIZE, ops->version);
  if (ops->flags != 0)
    return hf__fail(&sys->err, HF_EVERSION, "potential ops flags 0x%x are not known to this library", ops->flags);
  if (ops->name == NULL || ops->name[0] == '\0' || strlen(ops->name) >= sizeof((struct hf__user_potential *)0)->name)
    return hf__fail(&sys->err, HF_EINVAL, "potential ops name must be 1..63 characters");
  if (ops->forces == NULL)
    return hf__fail(&sys->err, HF_EINVAL, "potential ops \"%s\" has no forces (required)", ops->name);
  struct hf__user_potential *u = calloc(1, sizeof *u);
  if (u == NULL) return hf__fail(&sys->err, HF_ENOMEM, "out of memory");
  memcpy(&u->ops, ops, POT_OPS_V1_SIZE);
  u->ops.struct_size = sizeof u->ops;
  memcpy(u->name, ops->name, strlen(ops->name) + 1);
  u->ops.name = u->name;
  u->impl = impl;
  if (sys->nupot == sys->upot_cap) {
    const size_t cap = sys->upot_cap ? 2 * sys->upot_cap : 4;
    struct hf__user_potential **np = realloc(sys->upot, cap * sizeof *np);
    if (np == NULL) {
      free(u);
      return hf__fail(&sys->err, HF_ENOMEM, "out of memory");
    }
    sys->upot = np;
    sys->upot_cap = cap;
  }
  int rc = hf__system_push_potential(sys, (hf__potential){HF__POT_USER, {(double)sys->nupot, 0.0, 0.0}, 0});
  if (rc != HF_OK) {
    free(u); /* impl stays the caller's */
    return rc;
  }
  sys->upot[sys->nupot++] = u;
  return HF_OK;
}

void hf__system_release_user_potentials(hf_system *sys) {
  for (size_t i = 0; i < sys->nupot; i++) {
    if (sys->upot[i]->ops.destroy) sys->upot[i]->ops.destroy(sys->upot[i]->impl);
    free(sys->upot[i]);
  }
  free(sys->upot);
  sys->upot = NULL;
  sys->nupot = sys->upot_cap = 0;
}

static const struct hf__user_potential *user_of(const hf__potential *p, const hf_system *sys) {
  return sys->upot[(size_t)p->p[0]];
}

/* A callback's status: its own message if it set one, else a generic one. */
static int callback_status(const struct hf__user_potential *u, int rc, const char *what, hf__error *err) {
  if (rc == HF_OK) return HF_OK;
  if (rc > 0) rc = HF_EUSER;
  if (err->status == HF_OK)
    hf__fail(err, rc, "user potential \"%s\": %s failed (%s)", u->name, what, hf_strerror(rc));
  return rc;
}

int hf__user_potential_eval(const hf__potential *p, hf_system *sys, const double *x, double *f,
                            double *U, hf__error *err) {
  const struct hf__user_potential *u = user_of(p, sys);
  hf__clear(err);
  double e = 0.0;
  int rc = u->ops.forces(sys, u->impl, sys->nbeads, x, f, U ? &e : NULL);
  if ((rc = callback_status(u, rc, "forces", err)) != HF_OK) return rc;
  if (U != NULL) *U += e;
  return HF_OK;
}

int hf__user_potential_jacobian(const hf__potential *p, hf_system *sys, const double *x,
                                const double *v, double *J, double *Jv, hf__error *err) {
  const struct hf__user_potential *u = user_of(p, sys);
  const size_t n = sys->nbeads, n3 = 3 * n;
  if (u->ops.jacobian == NULL && u->ops.jvp == NULL) return HF_OK; /* explicit */
  hf__clear(err);
  int rc = HF_OK;
  if (J != NULL) {
    if (u->ops.jacobian != NULL) {
      rc = callback_status(u, u->ops.jacobian(sys, u->impl, n, x, J), "jacobian", err);
    } else { /* column k of J is J e_k */
      double *e = calloc(2 * n3, sizeof *e);
      if (e == NULL) return hf__fail(err, HF_ENOMEM, "out of memory");
      double *col = e + n3;
      for (size_t k = 0; k < n3 && rc == HF_OK; k++) {
        memset(col, 0, n3 * sizeof *col);
        e[k] = 1.0;
        rc = callback_status(u, u->ops.jvp(sys, u->impl, n, x, e, col), "jvp", err);
        e[k] = 0.0;
        for (size_t r = 0; r < n3 && rc == HF_OK; r++) J[r * n3 + k] += col[r];
      }
      free(e);
    }
  }
  if (rc != HF_OK || Jv == NULL) return rc;
  if (u->ops.jvp != NULL) return callback_status(u, u->ops.jvp(sys, u->impl, n, x, v, Jv), "jvp", err);
  double *D = calloc(n3 * n3, sizeof *D); /* the product from the dense Jacobian */
  if (D == NULL) return hf__fail(err, HF_ENOMEM, "out of memory for the %zu x %zu Jacobian", n3, n3);
  rc = callback_status(u, u->ops.jacobian(sys, u->impl, n, x, D), "jacobian", err);
  for (size_t r = 0; r < n3 && rc == HF_OK; r++) {
    double s = 0.0;
    for (size_t c = 0; c < n3; c++) s += D[r * n3 + c] * v[c];
    Jv[r] += s;
  }
  free(D);
  return rc;
}
