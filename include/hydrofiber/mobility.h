/**
 * @file mobility.h
 * @brief Mobility evaluators: bead velocities from bead forces.
 *
 * An evaluator computes the translational velocities of torque-free spheres
 * of radius a in a fluid of viscosity eta, U = M(x) F, for M bead centres x.
 * Models:
 *  - "rp" (alias "rpy"): Rotne–Prager–Yamakawa for equal spheres, with its
 *    overlap form for r < 2a. Never touches LAPACK.
 *  - "free": free draining, M = I/(6 pi eta a) (no interactions).
 * Further models (the multipole evaluator) plug in behind the same handle.
 *
 * Thread safety: one evaluator must not be used by two threads at once
 * (it owns work buffers); separate evaluators are independent.
 */
#ifndef HYDROFIBER_MOBILITY_H
#define HYDROFIBER_MOBILITY_H

#include <stddef.h>
#include "hydrofiber/common.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Opaque mobility evaluator. */
typedef struct hf_mobility hf_mobility;

/**
 * @brief Create an evaluator by model name.
 * @param[out] out       the evaluator, NULL on failure
 * @param model          "rp", "rpy" or "free"
 * @param radius         bead radius a > 0 (length)
 * @param viscosity      fluid viscosity eta > 0
 * @return ::HF_OK, ::HF_EINVAL (NULL, unknown model, bad radius or
 *         viscosity), ::HF_ENOMEM
 */
HF_API int hf_mobility_create(hf_mobility **out, const char *model, double radius,
                              double viscosity);

/** @brief Destroy an evaluator and set *m to NULL. Accepts NULL. */
HF_API void hf_mobility_destroy(hf_mobility **m);

/** @brief Canonical model name ("rp", "free", ...); "" for NULL. */
HF_API const char *hf_mobility_name(const hf_mobility *m);

/** @brief Status and message of the last failure (see hf_system_last_error()). */
HF_API int hf_mobility_last_error(const hf_mobility *m, const char **msg);

/**
 * @brief Velocities of torque-free beads: u = M(x) f.
 * @param n  number of beads
 * @param x  centres `double[3n]`
 * @param f  forces `double[3n]`
 * @param u  output velocities `double[3n]` (must not alias f)
 * @return ::HF_OK, ::HF_EINVAL (NULL arrays, non-finite input), ::HF_EDOMAIN
 *         (a model that cannot handle the configuration, e.g. overlaps for
 *         models that exclude them), ::HF_ENOMEM
 */
HF_API int hf_mobility_apply(hf_mobility *m, size_t n, const double *x, const double *f,
                             double *u);

/**
 * @brief Dense 3n x 3n translational mobility of torque-free beads.
 * Row-major: entry (3i+alpha, 3j+beta) at mat[(3i+alpha)*3n + 3j+beta] is the
 * velocity component alpha of bead i per unit force component beta on bead j.
 * @param mat output `double[9 n^2]`
 */
HF_API int hf_mobility_matrix(hf_mobility *m, size_t n, const double *x, double *mat);

/** @brief Number of evaluations (apply or matrix) since creation. */
HF_API size_t hf_mobility_num_evaluations(const hf_mobility *m);

#ifdef __cplusplus
}
#endif
#endif
