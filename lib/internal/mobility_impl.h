/* Internals of mobility evaluators: a small vtable behind the opaque handle. */
#ifndef HF_MOBILITY_IMPL_H
#define HF_MOBILITY_IMPL_H

#include "hydrofiber/mobility.h"
#include "internal/hf_internal.h"

typedef struct hf__mobility_ops {
  const char *name;
  /* Required: u = M(x) f for torque-free beads. Inputs are checked finite. */
  int (*apply)(hf_mobility *m, size_t n, const double *x, const double *f, double *u);
  /* Required: dense 3n x 3n translational mobility, row-major. */
  int (*matrix)(hf_mobility *m, size_t n, const double *x, double *mat);
  /* Optional: dense 6n x 6n grand mobility, bead by bead (U, Omega) vs (F, T). */
  int (*grand)(hf_mobility *m, size_t n, const double *x, double *mat);
  /* Optional: release impl. */
  void (*destroy)(void *impl);
  /* 1 when M does not depend on the configuration ("free"): steppers that keep
   * the matrix never recompute it. */
  int constant;
} hf__mobility_ops;

struct hf_mobility {
  const hf__mobility_ops *ops;
  void *impl;
  double radius, viscosity;
  size_t nevals;
  hf__error err;
};

extern const hf__mobility_ops hf__rpy_ops;
extern const hf__mobility_ops hf__free_ops;
extern const hf__mobility_ops hf__multipole_ops;

/* The multipole evaluator's configuration (lib/mobility/multipole.c). */
int hf__multipole_configure(hf_mobility *m, int L, int lubrication, double tol);
/* Same, with the lubrication table limited to cheb_max Chebyshev nodes (<= 256; tests
 * of the table's non-convergence, HF_ENUMERIC). */
int hf__multipole_configure_nodes(hf_mobility *m, int L, int lubrication, double tol, int cheb_max);
int hf__multipole_order(const hf_mobility *m);
int hf__multipole_lubrication(const hf_mobility *m);
double hf__multipole_tolerance(const hf_mobility *m);
double hf__multipole_cutoff(const hf_mobility *m);
double hf__multipole_achieved_tolerance(const hf_mobility *m);

/* 3x3 RPY pair block for centre difference r (length units), written with
 * the given row stride into out; mu0 = 1/(6 pi eta a). */
void hf__rpy_block(const double *r, double a, double mu0, double *out, size_t stride);

#endif
