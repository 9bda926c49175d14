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
 *  - "multipole": the multipole expansion of the Stokes equations for equal
 *    spheres truncated at order L (3L(L+2) unknowns per sphere; Cichocki et
 *    al. 1994), with the two-body lubrication correction built from the exact
 *    Jeffrey–Onishi pair functions (on by default). Overlapping or touching
 *    spheres are outside the method (::HF_EDOMAIN). Defaults: L = 3,
 *    lubrication on, lubrication tolerance 1e-6.
 *
 * Own models plug in through the table of operations of evaluator.h.
 *
 * Radius and viscosity are owned by the system (hf_system_set_radius()); an
 * evaluator carries a copy for its own use, and hf_stepper_create() refuses an
 * evaluator whose values differ from the system's.
 *
 * Settings: every successful setter (order, lubrication, tolerance) bumps the
 * evaluator's settings generation (hf_mobility_settings_generation()), so that
 * a stepper never keeps a matrix computed with the old settings.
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

/** Largest multipole order L accepted by hf_mobility_set_order(). */
#define HF_MULTIPOLE_MAX_ORDER 16

/** Opaque mobility evaluator. */
typedef struct hf_mobility hf_mobility;

/**
 * @brief Create an evaluator by model name.
 * @param[out] out       the evaluator, NULL on failure
 * @param model          "rp", "rpy", "free" or "multipole"
 * @param radius         bead radius a > 0 (length)
 * @param viscosity      fluid viscosity eta > 0
 * @return ::HF_OK, ::HF_EINVAL (NULL, unknown model, bad radius or
 *         viscosity), ::HF_ENOMEM
 */
HF_API int hf_mobility_create(hf_mobility **out, const char *model, double radius,
                              double viscosity);

/**
 * @brief As hf_mobility_create(), and on failure a message saying why (the
 * unknown model name and the known ones, the bad radius, a multipole set-up
 * failure) in the caller's buffer: create-time failures have no handle whose
 * hf_mobility_last_error() could tell. Thread-safe (no shared state).
 * @param errbuf  buffer of errlen chars (may be NULL when errlen is 0); always
 *                NUL-terminated when errlen > 0, "" on success; a longer message
 *                is truncated
 * @param errlen  size of errbuf (512 holds every message)
 */
HF_API int hf_mobility_create_ex(hf_mobility **out, const char *model, double radius,
                                 double viscosity, char *errbuf, size_t errlen);

/** @brief Destroy an evaluator and set *m to NULL. Accepts NULL. */
HF_API void hf_mobility_destroy(hf_mobility **m);

/** @brief Canonical model name ("rp", "free", ...); "" for NULL. */
HF_API const char *hf_mobility_name(const hf_mobility *m);

/** @brief Bead radius the evaluator was created with (0 for NULL). */
HF_API double hf_mobility_radius(const hf_mobility *m);

/** @brief Fluid viscosity the evaluator was created with (0 for NULL). */
HF_API double hf_mobility_viscosity(const hf_mobility *m);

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

/**
 * @brief Dense 6n x 6n grand mobility (translation and rotation), row-major,
 * ordered bead by bead: rows U_0, Omega_0, U_1, ... against columns F_0, T_0,
 * F_1, ... (forces and torques exerted by the beads on the fluid).
 * Units: U/F 1/(eta a), U/T and Omega/F 1/(eta a^2), Omega/T 1/(eta a^3).
 * @param mat output `double[36 n^2]`
 * @return ::HF_OK, ::HF_ENOTSUP for "rp" (translational model only), and the
 *         statuses of hf_mobility_matrix()
 */
HF_API int hf_mobility_grand_matrix(hf_mobility *m, size_t n, const double *x, double *mat);

/**
 * @brief Multipole order L of a "multipole" evaluator (1..HF_MULTIPOLE_MAX_ORDER).
 * Rebuilds the evaluator's tables (a few ms at L = 3, longer at high L).
 * @return ::HF_OK, ::HF_EINVAL (out of range, or a user-set lubrication
 *         tolerance this order cannot meet), ::HF_ENUMERIC (the lubrication
 *         table did not converge), ::HF_ENOTSUP (other models); when refused,
 *         the previous settings stay
 */
HF_API int hf_mobility_set_order(hf_mobility *m, int order);

/** @brief Multipole order of the evaluator; 0 for models without one. */
HF_API int hf_mobility_order(const hf_mobility *m);

/**
 * @brief Switch the lubrication correction of a "multipole" evaluator on (1) or off (0).
 * @return ::HF_OK, ::HF_EINVAL, ::HF_ENOTSUP (other models)
 */
HF_API int hf_mobility_set_lubrication(hf_mobility *m, int on);

/** @brief 1 when the lubrication correction is on, else 0. */
HF_API int hf_mobility_lubrication(const hf_mobility *m);

/**
 * @brief Tolerance of the lubrication correction, 0 < tol < 1 (default 1e-6).
 *
 * Pairs whose correction (every scalar of Z2_exact - Z2_L, in Jeffrey–Onishi
 * units) stays below tol beyond a centre distance s_t skip the correction
 * there; it is tapered to zero by a C2 step over [s_t, s_t + 0.5 a], so that it
 * is continuous in distance. Smaller tolerances correct more pairs.
 * @return ::HF_OK, ::HF_ENOTSUP (other models), ::HF_EINVAL (tol outside
 *         (0, 1), or not met at this order: the correction still above it
 *         beyond s = 4000, or below the pair table's accuracy, ~1e-14; the
 *         message names it; the previous settings stay). The default is met at
 *         every order.
 */
HF_API int hf_mobility_set_lubrication_tolerance(hf_mobility *m, double tol);

/**
 * @brief Centre distance (in units of the radius a) beyond which no
 * lubrication correction is applied; 0 when the correction is off.
 *
 * It is as far out as the tolerance needs: the correction decays
 * algebraically (about s^-4 at L = 1), so at L = 1 and the default 1e-6 it
 * lies beyond s = 40. A tolerance that cannot be met within s = 4000 is
 * refused (HF_EINVAL) by the setter that asked for it.
 */
HF_API double hf_mobility_lubrication_cutoff(const hf_mobility *m);

/**
 * @brief Choose how a "multipole" evaluator solves its multipole system:
 * "dense" (Cholesky of the whole Galerkin matrix, LU of the 6n lubrication
 * system), "iterative" (matrix-free: pair interactions applied on the fly,
 * preconditioned Krylov solve, memory O(n) beyond the per-pair data; see
 * docs/matrix-free.md) or "auto" (the default: an apply is dense up to 256
 * beads and iterative above; the matrices stay dense while the dense system
 * fits, about 1 000 beads at L = 3). Both give the same mobility to the solver tolerance
 * (hf_mobility_set_solver_tolerance(), velocities within ~1e-6 relative by
 * default). On the iterative path
 * hf_mobility_matrix() and hf_mobility_grand_matrix() are built column by
 * column from unit forces (and torques). Accepted and ignored by the other
 * models.
 * @return ::HF_OK, ::HF_EINVAL (NULL or unknown name)
 */
HF_API int hf_mobility_set_solver(hf_mobility *m, const char *solver);

/** Default of hf_mobility_set_solver_tolerance(). */
#define HF_MOBILITY_SOLVER_TOLERANCE 1e-6

/**
 * @brief The one accuracy setting of the iterative (matrix-free) path of a
 * "multipole" evaluator: its velocities agree with the dense path's to
 * within about tol relative (measured: docs/matrix-free.md "Far field"). The
 * Krylov solve stops at relative residual tol/10; from 600 beads on the far
 * field is summed by a fast multipole method whose expansion order is chosen
 * for an error of 5 tol on the Galerkin product (the velocities' share of it
 * is about a tenth or less), lowered in the later Krylov iterations as the
 * residual falls, with the final residual checked at that full order.
 * Default ::HF_MOBILITY_SOLVER_TOLERANCE. The dense path
 * does not depend on it. Accepted and ignored by the other models.
 * @return ::HF_OK, ::HF_EINVAL (NULL, or tol outside [1e-14, 1e-2])
 */
HF_API int hf_mobility_set_solver_tolerance(hf_mobility *m, double tol);

/** @brief The tolerance set by hf_mobility_set_solver_tolerance() (0 for NULL or other models). */
HF_API double hf_mobility_solver_tolerance(const hf_mobility *m);

/**
 * @brief Expansion order of the fast multipole far field of the last
 * iterative prepare of a "multipole" evaluator; 0 if every pair was applied
 * exactly (fewer than 600 beads, or no iterative call yet) or another model.
 */
HF_API int hf_mobility_far_field_order(const hf_mobility *m);

/** Largest thread count accepted by hf_mobility_set_threads(). */
#define HF_MOBILITY_MAX_THREADS 256

/**
 * @brief Threads for this handle's pair loops: the matrix-free path of the
 * "multipole" evaluator (hf_mobility_set_solver() "iterative", or "auto" above
 * 256 beads) runs its pair data set-up and every pair product on this many
 * threads (OpenMP), its own team per call, no process-wide setting touched.
 * Default 1. The results are bit for bit the same for every thread count (a
 * fixed partition of the pairs, summed in a fixed order). BLAS threads are
 * not affected (docs/THREADS.md). Accepted and ignored by the dense path and
 * the other models (a plug-in's callbacks may read it with
 * hf_mobility_threads()), and by a library built without OpenMP
 * (hf_mobility_threads_available()).
 * @return ::HF_OK, ::HF_EINVAL (NULL, or threads outside 1..::HF_MOBILITY_MAX_THREADS)
 */
HF_API int hf_mobility_set_threads(hf_mobility *m, int threads);

/** @brief The thread count set by hf_mobility_set_threads() (1 by default; 0 for NULL). */
HF_API int hf_mobility_threads(const hf_mobility *m);

/** @brief 1 if the library was built with OpenMP (hf_mobility_set_threads() takes effect), else 0. */
HF_API int hf_mobility_threads_available(void);

/**
 * @brief The path ("dense" or "iterative") a "multipole" evaluator's
 * hf_mobility_apply() takes for n beads with its solver setting; "" for the
 * other models.
 */
HF_API const char *hf_mobility_solver(const hf_mobility *m, size_t n);

/**
 * @brief Krylov iterations of the last iterative solve of a "multipole"
 * evaluator (warm-started from the previous solution); 0 if none.
 */
HF_API int hf_mobility_solver_iterations(const hf_mobility *m);

/**
 * @brief The tolerance the lubrication correction achieves: the largest
 * correction scalar (Jeffrey–Onishi units) left out beyond the cut-off, or the
 * accuracy of the tabulated multipole pair functions if larger. Never above
 * the set tolerance; 0 when the correction is off or the evaluator is not
 * "multipole".
 */
HF_API double hf_mobility_lubrication_achieved_tolerance(const hf_mobility *m);

/** @brief Number of evaluations (apply or matrix) since creation. */
HF_API size_t hf_mobility_num_evaluations(const hf_mobility *m);

#ifdef __cplusplus
}
#endif
#endif
