/**
 * @file system.h
 * @brief Fiber systems: beads, fibers, bead radius, viscosity, forces.
 *
 * A system holds M beads (centres as xyz-interleaved `double[3M]`), grouped
 * into fibers that are contiguous bead ranges, the bead radius a and the fluid
 * viscosity eta, a list of potentials (potential.h) and an optional user force
 * callback. Units are any consistent set; the paper's scenes use d = 2a = 1,
 * N m g = 1 and pi eta = 1 (docs/model.md §4).
 *
 * Thread safety: a system must not be used by two threads at once; separate
 * systems are independent.
 */
#ifndef HYDROFIBER_SYSTEM_H
#define HYDROFIBER_SYSTEM_H

#include <stddef.h>
#include "hydrofiber/common.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Opaque fiber system. */
typedef struct hf_system hf_system;

/**
 * @brief User force callback: adds forces into @p f_accum.
 * @param t         time
 * @param nbeads    number of beads M
 * @param x         bead centres, `double[3M]`, xyz-interleaved
 * @param f_accum   forces `double[3M]`; add to it, do not overwrite
 * @param user_data the pointer given to hf_system_set_force_fn()
 * @return 0 to go on, > 0 to ask for a smaller step (the trial step is
 *         rejected; fixed-step steppers stop with ::HF_ESTEP), < 0 to stop
 *         (the call returns ::HF_EUSER).
 */
typedef int (*hf_force_fn)(double t, size_t nbeads, const double *x, double *f_accum,
                           void *user_data);

/** Bit of hf_system_defaulted() and hf_system_unset(): the bead radius. */
#define HF_SYSTEM_RADIUS 1
/** Bit of hf_system_defaulted() and hf_system_unset(): the viscosity. */
#define HF_SYSTEM_VISCOSITY 2

/**
 * @brief Create an empty system (no beads, no potentials).
 *
 * Kept for programs written against 0.1: radius and viscosity start at the
 * paper's values 0.5 and 1/pi, reported as defaulted by hf_system_defaulted()
 * until set. New programs should use hf_system_create_unset() and set both.
 * @param[out] out  the new system, or NULL on failure
 * @return ::HF_OK, ::HF_EINVAL (out NULL), ::HF_ENOMEM
 */
HF_API int hf_system_create(hf_system **out);

/**
 * @brief As hf_system_create(), and on failure a message saying why in the
 * caller's buffer (see hf_mobility_create_ex()).
 * @param errbuf  buffer of errlen chars (may be NULL when errlen is 0),
 *                NUL-terminated when errlen > 0, "" on success
 */
HF_API int hf_system_create_ex(hf_system **out, char *errbuf, size_t errlen);

/**
 * @brief Create an empty system with no radius and no viscosity: nothing of
 * the paper is assumed. Until hf_system_set_radius() and
 * hf_system_set_viscosity() are called, hf_system_radius() and
 * hf_system_viscosity() return 0, hf_stepper_create() fails with ::HF_EINVAL
 * (hf_stepper_create_ex() says which parameter is missing), and so does a
 * force or Jacobian evaluation that needs the radius (contact repulsion; its
 * message, hf_system_last_error(), names it).
 * @param[out] out  the new system, or NULL on failure
 * @return ::HF_OK, ::HF_EINVAL (out NULL), ::HF_ENOMEM
 */
HF_API int hf_system_create_unset(hf_system **out);

/**
 * @brief Which parameters still hold hf_system_create()'s defaults:
 * a combination of ::HF_SYSTEM_RADIUS and ::HF_SYSTEM_VISCOSITY (0 for NULL,
 * and once both were set).
 */
HF_API int hf_system_defaulted(const hf_system *sys);

/**
 * @brief Which parameters are not set at all (a system of
 * hf_system_create_unset()): a combination of ::HF_SYSTEM_RADIUS and
 * ::HF_SYSTEM_VISCOSITY (0 for NULL).
 */
HF_API int hf_system_unset(const hf_system *sys);

/** @brief Destroy a system and set *sys to NULL. Accepts NULL and *sys == NULL. */
HF_API void hf_system_destroy(hf_system **sys);

/**
 * @brief Status and message of the most recent fallible call on this system.
 * @param[in]  sys  the system (NULL gives ::HF_EINVAL and "NULL handle")
 * @param[out] msg  if not NULL, a view of the message, valid until the next call on sys
 * @return the status that call returned: its failure, or ::HF_OK after a
 *         success (common.h)
 */
HF_API int hf_system_last_error(const hf_system *sys, const char **msg);

/** @brief Set the bead radius a (> 0, finite; length). */
HF_API int hf_system_set_radius(hf_system *sys, double radius);
/** @brief Set the fluid viscosity eta (> 0, finite; force·time/length²). */
HF_API int hf_system_set_viscosity(hf_system *sys, double viscosity);
/** @brief Bead radius a. Returns 0 for a NULL system or an unset radius. */
HF_API double hf_system_radius(const hf_system *sys);
/** @brief Fluid viscosity eta. Returns 0 for a NULL system or an unset viscosity. */
HF_API double hf_system_viscosity(const hf_system *sys);

/**
 * @brief Append a fiber of @p nbeads beads with the given centres.
 * @param sys     the system
 * @param nbeads  number of beads (>= 1)
 * @param x       centres `double[3*nbeads]`, copied; must be finite
 * @return ::HF_OK, ::HF_EINVAL, ::HF_ENOMEM
 */
HF_API int hf_system_add_fiber(hf_system *sys, size_t nbeads, const double *x);

/**
 * @brief Append a straight fiber (docs/model.md §5).
 *
 * Beads r_n = c + (n - (N+1)/2) l u, n = 1..N, with
 * u = (sin theta cos phi, sin theta sin phi, cos theta): theta from +z to the
 * end-to-end vector, phi from +x to its projection on the xy plane.
 * @param centre      centre of mass c, `double[3]`
 * @param theta, phi  orientation angles in radians
 * @param nbeads      N >= 1
 * @param bond_length l > 0
 */
HF_API int hf_system_add_straight_fiber(hf_system *sys, const double *centre, double theta,
                                        double phi, size_t nbeads, double bond_length);

/** @brief Number of beads M (0 for NULL). */
HF_API size_t hf_system_num_beads(const hf_system *sys);
/** @brief Number of fibers (0 for NULL). */
HF_API size_t hf_system_num_fibers(const hf_system *sys);

/**
 * @brief Bead range of fiber @p k: beads [*first, *first + *count).
 * @return ::HF_OK, ::HF_EINVAL, ::HF_EDIM (k out of range)
 */
HF_API int hf_system_fiber_range(const hf_system *sys, size_t k, size_t *first, size_t *count);

/**
 * @brief View of the bead centres `double[3M]`; valid until the system's
 * beads are changed (add_fiber, set_positions, a stepper step). NULL if empty.
 *
 * The system owns the positions. While a stepper integrates it (inside
 * hf_stepper_step() and hf_stepper_integrate()) the stepper is their only
 * writer: they hold its last accepted state, and during an observer call the
 * positions at the observer's time (see stepper.h). Between those calls the
 * caller may change them with hf_system_set_positions().
 */
HF_API const double *hf_system_positions(const hf_system *sys);

/**
 * @brief Overwrite all bead centres.
 * @param x `double[3M]`, copied; must be finite (else ::HF_EINVAL, nothing changed)
 */
HF_API int hf_system_set_positions(hf_system *sys, const double *x);

/**
 * @brief Install (or, with fn NULL, remove) the user force callback.
 * It is called after the potentials at every force evaluation.
 */
HF_API int hf_system_set_force_fn(hf_system *sys, hf_force_fn fn, void *user_data);

/**
 * @brief Total forces on all beads at positions @p x and time @p t.
 *
 * Sum of all potentials' forces (-dU/dx) plus the user callback.
 * @param x  centres `double[3M]` (NULL: the system's own positions)
 * @param f  output `double[3M]`
 * @return ::HF_OK; ::HF_EDOMAIN when a bond is outside its window
 *         (docs/model.md §2) or a force is not finite; ::HF_ESTEP when the callback asked for a
 *         smaller step; ::HF_EUSER when it asked to stop. On failure f is
 *         unspecified; the message names the bead or bond.
 */
HF_API int hf_system_forces(hf_system *sys, double t, const double *x, double *f);

/**
 * @brief Total elastic and external potential energy at @p x (NULL: own positions).
 * The user callback contributes no energy.
 * @return ::HF_OK or ::HF_EDOMAIN (bond outside its window)
 */
HF_API int hf_system_energy(hf_system *sys, const double *x, double *energy);

/**
 * @brief Analytic Jacobian of the potentials' forces, J = dF/dx = -d2U/dx2, dense.
 *
 * Covers every potential of potential.h: FENE-like and harmonic stretching,
 * bending (exact and finite at beta = 0, where straight fibers start; beta^2 is
 * not smooth at beta = pi, a fold-back outside any physical configuration) and
 * constant forces (which contribute nothing). The user force callback has no
 * Jacobian and is not included: implicit steppers treat it explicitly. J is
 * symmetric (minus a Hessian); rigid translations are in its null space.
 * @param sys  the system
 * @param x    centres `double[3M]` (NULL: the system's own positions)
 * @param J    output `double[9 M^2]`, row-major: J[(3i+a)*3M + 3j+b] = dF_{i,a}/dx_{j,b}
 * @return ::HF_OK, ::HF_EINVAL (NULL arrays), ::HF_EDOMAIN (a bond outside its
 *         window, coincident beads, non-finite positions); on failure J is unspecified
 */
HF_API int hf_system_force_jacobian(hf_system *sys, const double *x, double *J);

/**
 * @brief Jacobian-vector product of the potentials' forces, Jv = (dF/dx) v,
 * without forming J (O(M) work). Same coverage as hf_system_force_jacobian().
 * @param sys  the system
 * @param x    centres `double[3M]` (NULL: the system's own positions)
 * @param v    direction `double[3M]`, finite
 * @param Jv   output `double[3M]` (must not alias v)
 * @return ::HF_OK, ::HF_EINVAL (NULL or aliased arrays, non-finite v), ::HF_EDOMAIN
 */
HF_API int hf_system_force_jvp(hf_system *sys, const double *x, const double *v, double *Jv);

#ifdef __cplusplus
}
#endif
#endif
