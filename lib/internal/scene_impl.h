/* Internals of scenes: parameters, fibers, and the key table. */
#ifndef HF_SCENE_IMPL_H
#define HF_SCENE_IMPL_H

#include <stdint.h>

#include "hydrofiber/scene.h"
#include "internal/hf_internal.h"

#define HF__NAME_LEN 32
#define HF__PAIRS_LEN 256

typedef struct hf__scene_params {
  double radius, viscosity, bead_weight;
  double k, l0, A, delta; /* delta <= 0: l0 - 2 radius */
  char stretching[HF__NAME_LEN];
  double t_start, t_end, dt_out, stop_dend;
  char mobility[HF__NAME_LEN], stepper[HF__NAME_LEN], solver[HF__NAME_LEN];
  int order, lubrication;
  int threads; /* hf_mobility_set_threads() of the built mobility */
  double solver_tolerance; /* hf_mobility_set_solver_tolerance() of the built mobility */
  double rtol, atol, dt;
  int trajectory;
  double repulsion_force, repulsion_range;
  double gap_floor; /* stop when a non-bonded surface gap falls below this (0: off) */
  double checkpoint_every; /* checkpoint interval T of hf_scene_run() (0: none) */
  char pairs[HF__PAIRS_LEN]; /* pairs of pairs.csv: auto, all, none or "i-j,..." (from 1) */
} hf__scene_params;

/* The material keys a fiber line may give for that fiber alone. */
typedef struct hf__fiber_material {
  double k, A, l0, delta, bead_weight;
  char stretching[HF__NAME_LEN];
} hf__fiber_material;

typedef struct hf__fiber_spec {
  size_t nbeads;
  int explicit_beads;   /* 1: x holds the centres; 0: straight fiber from c, theta, phi */
  double c[3], theta_deg, phi_deg;
  double *x;
  /* the fiber's own material: key=value fields of its line (bits by key-table
   * index of the keys given; the others are the scene's) */
  unsigned mat_set;
  hf__fiber_material mat;
} hf__fiber_spec;

struct hf_scene {
  hf__error err;
  hf__scene_params p;
  unsigned set; /* keys given (file, hf_scene_set), bits by key-table index */
  size_t stop_pair[2]; /* fibers (from 0) that ended the last run at stop_dend; SIZE_MAX: none */
  hf__fiber_spec *fib;
  size_t nfib, fib_cap;
};

/* The resolved half-width of the finite-extension window. */
double hf__scene_delta(const hf_scene *sc);

/* The bonds fiber k (from 0) runs with: FENE (1) or harmonic (0), rest length
 * l0 and the FENE window half-width delta (its own material, else the scene's). */
void hf__scene_fiber_bonds(const hf_scene *sc, size_t k, int *fene, double *l0, double *delta);

/* The fiber's own material as " key=value" fields into buf (empty if none). */
void hf__scene_fiber_fields(const hf__fiber_spec *f, char *buf, size_t len);

/* The pairs of pairs.csv for nf fibers: *np pairs into a new array (2 fibers
 * from 0 a pair) or NULL for none; HF_EINVAL with a message for a pair naming
 * a fiber the scene does not have. */
int hf__scene_pairs(hf_scene *sc, size_t nf, size_t **pairs, size_t *np);

/* How many pairs pairs.csv will have (as hf__scene_pairs, without checking
 * the list against the fibers): for the planned output size. */
size_t hf__scene_num_pairs(const hf_scene *sc);

/* Write all keys "key = value" lines to f (a FILE *), for run.txt and final.scene. */
int hf__scene_write_keys(const hf_scene *sc, void *file);

/* FNV-1a 64 of everything that decides a run's trajectory and outputs: every
 * key but t_end and checkpoint_every, and the fibers. A checkpoint records it,
 * so that --resume refuses another scene. */
uint64_t hf__scene_fingerprint(const hf_scene *sc);

#endif
