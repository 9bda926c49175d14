/**
 * @file stepper.h
 * @brief Time steppers and the integration driver for dx/dt = M(x) F(t, x).
 *
 * A stepper advances the bead centres of a system under the velocities given
 * by a mobility evaluator applied to the system's forces. Built-in steppers:
 *  - "euler": explicit Euler, fixed step, order 1;
 *  - "rk4": classical Runge–Kutta, fixed step, order 4;
 *  - "dopri5": Dormand–Prince 5(4) embedded pair, adaptive (rtol/atol, PI
 *    step-size control, FSAL), order 5.
 *  - "ros34pw2": linearly implicit Rosenbrock-W method of Rang & Angermann
 *    (2005), 4 stages, order 3 (embedded 2), L-stable and stiffly accurate,
 *    adaptive like dopri5. It uses W = M(x0) dF/dx(x0) (the analytic Jacobian
 *    of the potentials, hf_system_force_jacobian(); the mobility matrix frozen
 *    over the step; the user force callback explicit) and one LU factorisation
 *    of I - h gamma W (3M x 3M, LAPACK) per trial step, so that its step size is
 *    set by accuracy, not by the stiffness of the springs. Its mobility matrix
 *    is reused between steps while the configuration changes little
 *    (hf_stepper_set_mobility_reuse(), docs/steppers.md). It allocates four
 *    dense 3M x 3M matrices at creation (M beads): ::HF_ENOMEM if they do not fit.
 * A trial step whose force or mobility evaluation is refused (a bond leaves its
 * finite-extension window, overlapping beads for models that exclude them,
 * non-finite values, a callback returning > 0) is rejected: adaptive steppers
 * retry with a smaller step, fixed-step steppers stop with that status.
 *
 * The stepper keeps references (not copies) to the system and the mobility:
 * destroy the stepper before them, and call hf_stepper_reset() after changing
 * the system (positions, potentials, callback data) behind its back.
 */
#ifndef HYDROFIBER_STEPPER_H
#define HYDROFIBER_STEPPER_H

#include <stddef.h>
#include "hydrofiber/common.h"
#include "hydrofiber/mobility.h"
#include "hydrofiber/system.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Opaque stepper. */
typedef struct hf_stepper hf_stepper;

/**
 * @brief Observer called by hf_stepper_integrate() at output times.
 * @param sys  the system, positions at time t
 * @param t    the output time
 * @param k    index of the output: t = k * dt_out for regular outputs; the last
 *             call of a run that stopped between output times (event, t_end not
 *             a multiple of dt_out) has the next index and the stop time
 * @return 0 to go on, nonzero to stop (the driver returns ::HF_EUSER if < 0,
 *         ::HF_OK with stop reason ::HF_STOP_OBSERVER if > 0)
 */
typedef int (*hf_observer_fn)(const hf_system *sys, double t, size_t k, void *user_data);

/** Why hf_stepper_integrate() returned. */
typedef enum hf_stop_reason {
  HF_STOP_NONE = 0,     /**< not stopped yet / failure */
  HF_STOP_TEND = 1,     /**< reached t_end */
  HF_STOP_EVENT = 2,    /**< the closest end-bead distance reached its threshold */
  HF_STOP_OBSERVER = 3  /**< the observer returned > 0 */
} hf_stop_reason;

/**
 * @brief Create a stepper for @p sys moved by @p mob.
 * @param name "euler", "rk4", "dopri5" or "ros34pw2"
 * Defaults: dt = 0.01 (fixed step; the adaptive stepper's first trial step is
 * chosen automatically), rtol = 1e-6, atol = 1e-8, dt_min = 1e-12, no dt_max,
 * max_steps unlimited, no stopping event.
 * @return ::HF_OK, ::HF_EINVAL (NULL, unknown name, system without beads), ::HF_ENOMEM
 */
HF_API int hf_stepper_create(hf_stepper **out, const char *name, hf_system *sys,
                             hf_mobility *mob);

/** @brief Destroy a stepper and set *st to NULL. Accepts NULL. */
HF_API void hf_stepper_destroy(hf_stepper **st);

/** @brief Stepper name; "" for NULL. */
HF_API const char *hf_stepper_name(const hf_stepper *st);
/** @brief Order of accuracy of the propagated solution (0 for NULL). */
HF_API int hf_stepper_order(const hf_stepper *st);
/** @brief 1 when the stepper controls its step size, else 0. */
HF_API int hf_stepper_is_adaptive(const hf_stepper *st);
/** @brief Status and message of the last failure (see hf_system_last_error()). */
HF_API int hf_stepper_last_error(const hf_stepper *st, const char **msg);

/** @brief Fixed step size (fixed-step steppers) or first trial step (adaptive; 0 = automatic). */
HF_API int hf_stepper_set_dt(hf_stepper *st, double dt);
/** @brief Relative and absolute tolerances of adaptive steppers (rtol >= 0, atol >= 0, not both 0). */
HF_API int hf_stepper_set_tolerances(hf_stepper *st, double rtol, double atol);
/** @brief Smallest allowed step (below it: ::HF_ESTEP) and largest (0 = none). */
HF_API int hf_stepper_set_dt_limits(hf_stepper *st, double dt_min, double dt_max);
/** @brief Maximum number of trial steps per integrate/evolve call (0 = unlimited). */
HF_API int hf_stepper_set_max_steps(hf_stepper *st, size_t max_steps);
/**
 * @brief Stop integration when the closest end-bead distance between any two
 * fibers falls to @p dend (0 disables). The event time is located so that the
 * distance is within 1e-9 (length units) of dend.
 */
HF_API int hf_stepper_set_stop_end_distance(hf_stepper *st, double dend);

/** @brief Forget the step-size history and cached stages (after outside changes). */
HF_API int hf_stepper_reset(hf_stepper *st);

/**
 * @brief Take one accepted step from *t, not beyond t_max; updates the
 * system's positions and *t. Adaptive steppers retry rejected trials.
 * @return ::HF_OK, ::HF_ESTEP (step underflow, or a fixed step refused by a
 *         force/mobility evaluation), ::HF_EUSER, ::HF_EDOMAIN, ...
 *         On failure the system and *t are unchanged.
 */
HF_API int hf_stepper_step(hf_stepper *st, double *t, double t_max);

/**
 * @brief Integrate from *t to t_end with observer calls at t = k * dt_out.
 *
 * Calls obs (if not NULL) at the starting time when it is a multiple of
 * dt_out (k = t/dt_out), then at every later k * dt_out <= t_end (computed as
 * k*dt_out, never accumulated), landing steps exactly on them; and once more at
 * the stop time when the run stops between output times. dt_out <= 0 means
 * only the start and the stop are observed.
 * @return ::HF_OK (see hf_stepper_stop_reason()), or the failure status; on
 *         failure the system holds the last accepted state and *t its time.
 */
HF_API int hf_stepper_integrate(hf_stepper *st, double *t, double t_end, double dt_out,
                                hf_observer_fn obs, void *user_data);

/** @brief Why the last hf_stepper_integrate() returned (::hf_stop_reason). */
HF_API int hf_stepper_stop_reason(const hf_stepper *st);

/** @brief Accepted steps since creation or reset. */
HF_API size_t hf_stepper_num_steps(const hf_stepper *st);
/** @brief Rejected trial steps since creation or reset. */
HF_API size_t hf_stepper_num_rejected(const hf_stepper *st);
/** @brief Force evaluations (right-hand sides) since creation or reset. */
HF_API size_t hf_stepper_num_force_evals(const hf_stepper *st);
/** @brief Mobility evaluations since creation or reset. */
HF_API size_t hf_stepper_num_mobility_evals(const hf_stepper *st);
/** @brief Size of the last accepted step (0 before the first). */
HF_API double hf_stepper_last_dt(const hf_stepper *st);

/**
 * @brief Mobility reuse policy of implicit steppers ("ros34pw2"; on by default).
 *
 * On: the stepper keeps the dense mobility matrix of the last configuration
 * where it evaluated it, and reuses it (a) for velocities, M F, at any
 * configuration whose relative change from it is at most rtol, and (b) inside
 * the approximate Jacobian W at any step start whose change is at most
 * max(rtol, 1e-2), which changes only the step's stability, not its order
 * (W-method). The relative change is the largest over bead pairs of the change
 * of the pair direction and of the centre distance relative to
 * min(distance, surface gap), so that near contact every gap must change
 * little relative to itself. Either way the matrix, when evaluated at a step
 * start, also gives the velocities there. Off: the matrix recomputed at every
 * step start, all other velocities by hf_mobility_apply() (the reference to
 * compare with).
 * Call hf_stepper_reset() after changing the mobility evaluator's settings.
 * @param st  the stepper
 * @param on  1 (reuse) or 0 (off)
 * @return ::HF_OK, ::HF_EINVAL (NULL, on not 0/1), ::HF_ENOTSUP (explicit steppers)
 */
HF_API int hf_stepper_set_mobility_reuse(hf_stepper *st, int on);

/** @brief 1 when the mobility reuse policy is on, else 0 (always 0 for explicit steppers and NULL). */
HF_API int hf_stepper_mobility_reuse(const hf_stepper *st);

/** @brief Force Jacobian evaluations (implicit steppers) since creation or reset; 0 for NULL. */
HF_API size_t hf_stepper_num_jacobian_evals(const hf_stepper *st);
/** @brief Linear solves with the factorised I - h gamma W (one per stage) since creation or reset; 0 for NULL. */
HF_API size_t hf_stepper_num_linear_solves(const hf_stepper *st);
/**
 * @brief Dense mobility matrix evaluations since creation or reset (included in
 * hf_stepper_num_mobility_evals(), which also counts hf_mobility_apply() calls).
 * @return the count; 0 for NULL
 */
HF_API size_t hf_stepper_num_mobility_matrices(const hf_stepper *st);
/** @brief Velocities computed from the reused mobility matrix (no mobility evaluation) since creation or reset; 0 for NULL. */
HF_API size_t hf_stepper_num_mobility_reuses(const hf_stepper *st);

#ifdef __cplusplus
}
#endif
#endif
