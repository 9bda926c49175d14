/* Internals of mobility evaluators: the public ops table behind the opaque handle. */
#ifndef HF_MOBILITY_IMPL_H
#define HF_MOBILITY_IMPL_H

#include <stdint.h>

#include "hydrofiber/evaluator.h"
#include "hydrofiber/mobility.h"
#include "internal/hf_internal.h"

/* The built-in models are tables of the public plug-in interface
 * (hydrofiber/evaluator.h), like any user's evaluator. */
struct hf_mobility {
  const hf_mobility_ops *ops; /* a built-in table, or &own for plug-ins */
  hf_mobility_ops own;        /* plug-ins: the caller's table, copied */
  char name[64];              /* plug-ins: the copied name (own.name points here) */
  void *impl;
  double radius, viscosity;
  size_t nevals;
  uint64_t generation; /* settings generation, >= 1 */
  int threads;         /* hf_mobility_set_threads(), >= 1 */
  /* the configuration of the last successful prepare (ops->prepare only) */
  double *prep_x;
  size_t prep_n, prep_cap;
  uint64_t prep_generation; /* 0: not prepared */
  hf__error err;
};

extern const hf_mobility_ops hf__rpy_ops;
extern const hf_mobility_ops hf__free_ops;
extern const hf_mobility_ops hf__multipole_ops;

/* The multipole evaluator's configuration (lib/mobility/multipole.c). */
int hf__multipole_configure(hf_mobility *m, int L, int lubrication, double tol);
/* Same, with the lubrication table limited to cheb_max Chebyshev nodes (<= 256; tests
 * of the table's non-convergence, HF_ENUMERIC). */
int hf__multipole_configure_nodes(hf_mobility *m, int L, int lubrication, double tol, int cheb_max);
int hf__multipole_order(const hf_mobility *m);
int hf__multipole_lubrication(const hf_mobility *m);
double hf__multipole_tolerance(const hf_mobility *m);
double hf__multipole_cutoff(const hf_mobility *m);
/* Solver of the multipole evaluator: dense Cholesky/LU or the matrix-free
 * engine (internal/matfree.h); auto = dense up to 256 beads. */
enum { HF__SOLVER_AUTO = 0, HF__SOLVER_DENSE = 1, HF__SOLVER_ITERATIVE = 2 };
void hf__multipole_set_solver(hf_mobility *m, int solver);
int hf__multipole_solver(const hf_mobility *m);
int hf__multipole_uses_iterative(const hf_mobility *m, size_t n);
int hf__multipole_iterations(const hf_mobility *m);
void hf__multipole_set_solver_tolerance(hf_mobility *m, double tol);
double hf__multipole_solver_tolerance(const hf_mobility *m);
int hf__multipole_far_order(const hf_mobility *m); /* FMM order of the last iterative prepare, 0 if none */
double hf__multipole_achieved_tolerance(const hf_mobility *m);

/* 3x3 RPY pair block for centre difference r (length units), written with
 * the given row stride into out; mu0 = 1/(6 pi eta a). */
void hf__rpy_block(const double *r, double a, double mu0, double *out, size_t stride);

#endif
