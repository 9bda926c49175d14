/* Internals of scenes: parameters, fibers, and the key table. */
#ifndef HF_SCENE_IMPL_H
#define HF_SCENE_IMPL_H

#include <stdint.h>

#include "hydrofiber/scene.h"
#include "internal/hf_internal.h"

#define HF__NAME_LEN 32

typedef struct hf__fiber_spec {
  size_t nbeads;
  int explicit_beads;   /* 1: x holds the centres; 0: straight fiber from c, theta, phi */
  double c[3], theta_deg, phi_deg;
  double *x;
} hf__fiber_spec;

typedef struct hf__scene_params {
  double radius, viscosity, bead_weight;
  double k, l0, A, delta; /* delta <= 0: l0 - 2 radius */
  char stretching[HF__NAME_LEN];
  double t_start, t_end, dt_out, stop_dend;
  char mobility[HF__NAME_LEN], stepper[HF__NAME_LEN], solver[HF__NAME_LEN];
  int order, lubrication;
  int threads; /* hf_mobility_set_threads() of the built mobility */
  double rtol, atol, dt;
  int trajectory;
  double repulsion_force, repulsion_range;
  double gap_floor; /* stop when a non-bonded surface gap falls below this (0: off) */
  double checkpoint_every; /* checkpoint interval T of hf_scene_run() (0: none) */
} hf__scene_params;

struct hf_scene {
  hf__error err;
  hf__scene_params p;
  hf__fiber_spec *fib;
  size_t nfib, fib_cap;
};

/* The resolved half-width of the finite-extension window. */
double hf__scene_delta(const hf_scene *sc);

/* Write all keys "key = value" lines to f (a FILE *), for run.txt and final.scene. */
int hf__scene_write_keys(const hf_scene *sc, void *file);

/* FNV-1a 64 of everything that decides a run's trajectory and outputs: every
 * key but t_end and checkpoint_every, and the fibers. A checkpoint records it,
 * so that --resume refuses another scene. */
uint64_t hf__scene_fingerprint(const hf_scene *sc);

#endif
