/**
 * @file observables.h
 * @brief Observables of fibers and fiber pairs (docs/model.md §6).
 *
 * Fibers are numbered from 0. Angles are in radians. All functions read the
 * system's current positions and never return a non-finite number: where a
 * quantity is undefined they return ::HF_EUNDEFINED, where it overflows (beads
 * near +-DBL_MAX) ::HF_EDOMAIN, and leave the output alone.
 */
#ifndef HYDROFIBER_OBSERVABLES_H
#define HYDROFIBER_OBSERVABLES_H

#include <stddef.h>
#include "hydrofiber/common.h"
#include "hydrofiber/system.h"

#ifdef __cplusplus
extern "C" {
#endif

/** @brief Centre r_c (mean of the bead centres) of fiber k, `double[3]`. */
HF_API int hf_fiber_centre(const hf_system *sys, size_t k, double *centre);

/** @brief End-to-end vector v = r_N - r_1 of fiber k, `double[3]`. */
HF_API int hf_fiber_end_to_end(const hf_system *sys, size_t k, double *v);

/**
 * @brief Orientation of fiber k: theta in [0, pi] from +z to v, phi in (-pi, pi]
 * from +x to v's projection on the xy plane.
 * @return ::HF_EUNDEFINED for a one-bead fiber or v = 0; phi is set to 0 when v
 *         is along z (theta still defined).
 */
HF_API int hf_fiber_angles(const hf_system *sys, size_t k, double *theta, double *phi);

/**
 * @brief Projected angle theta~ of fiber k in the xz plane (camera view):
 * atan2(v_x, v_z) modulo pi, in [0, pi).
 * @return ::HF_EUNDEFINED when v_x = v_z = 0 (v along y), *tt untouched.
 */
HF_API int hf_fiber_theta_tilde(const hf_system *sys, size_t k, double *tt);

/**
 * @brief Pair observables of fibers i and j:
 * dH = horizontal centre distance sqrt((x_ci-x_cj)^2 + (y_ci-y_cj)^2),
 * dZ = z_ci - z_cj, dtheta = theta_i - theta_j. Any output may be NULL.
 * @return ::HF_EUNDEFINED if dtheta is asked for and a theta is undefined.
 */
HF_API int hf_pair_separation(const hf_system *sys, size_t i, size_t j, double *dH, double *dZ,
                              double *dtheta);

/** @brief Closest distance between the end beads (first, last) of fibers i and j. */
HF_API int hf_pair_end_distance(const hf_system *sys, size_t i, size_t j, double *dend);

/**
 * @brief Residuals of the paper's "aligned" configuration of fibers i, j,
 * `double[4]`, each 0 when its condition holds and at most 1:
 *  r[0] = |v_i x v_j| / (|v_i||v_j|)       (v_i parallel to v_j),
 *  r[1] = max(|v_i.e_z|/|v_i|, |v_j.e_z|/|v_j|)    (both horizontal),
 *  r[2] = max(|v_i.d|/(|v_i||d|), |v_j.d|/(|v_j||d|))  (both perpendicular to d),
 *  r[3] = |d.e_z|/|d|                      (centres at equal height),
 * with d = r_ci - r_cj. ::HF_EUNDEFINED if a vector vanishes.
 */
HF_API int hf_pair_aligned_residuals(const hf_system *sys, size_t i, size_t j, double *r);

#ifdef __cplusplus
}
#endif
#endif
