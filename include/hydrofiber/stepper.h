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
 *
 * Positions: the system owns them (hf_system_positions()); inside
 * hf_stepper_step() and hf_stepper_integrate() the stepper is their only
 * writer. Between calls they hold the last accepted state (or the stop state);
 * during an observer call they hold the positions at the observer's time (an
 * interpolated state when that time is inside a step), and the accepted state
 * is put back after the call. Setting them between calls
 * (hf_system_set_positions()) is allowed: the next step starts from them.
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
  HF_STOP_OBSERVER = 3, /**< the observer returned > 0 */
  HF_STOP_GAP_FLOOR = 4, /**< a surface gap between non-bonded beads fell below the gap floor */
  HF_STOP_CALLBACK = 5   /**< the step callback returned > 0 (hf_stepper_set_step_callback()) */
} hf_stop_reason;

/**
 * @brief Step callback of hf_stepper_integrate(): called after every accepted
 * step (hf_stepper_set_step_callback()).
 * @param st         the stepper, its system at the step's end (the observer
 *                   calls for the output times up to it are done); the
 *                   callback may save a checkpoint (hf_stepper_save_checkpoint())
 *                   and read the statistics, but must not change the state
 * @param t          the time of the step's end
 * @param user_data  as given to hf_stepper_set_step_callback()
 * @return 0 to go on; > 0 to stop (hf_stepper_integrate() returns ::HF_OK with
 *         stop reason ::HF_STOP_CALLBACK at this state); < 0 to fail with ::HF_EUSER
 */
typedef int (*hf_step_fn)(hf_stepper *st, double t, void *user_data);

/**
 * Default gap floor of hf_stepper_set_gap_floor(), in bead diameters 2a: far
 * above the resolution of gaps (~1e-15 d: the state is kept relative to the
 * bead centroid) and far below any physical gap (roughness, the paper's stop
 * distance 1.005 d, the 0.01 d gaps of bonded beads, which the floor ignores).
 */
#define HF_GAP_FLOOR_DEFAULT 1e-10

/**
 * @brief Create a stepper for @p sys moved by @p mob.
 * @param name "euler", "rk4", "dopri5" or "ros34pw2"
 * Defaults: dt = 0.01 (the fixed step, or the adaptive steppers' first trial
 * step; hf_stepper_set_dt(st, 0) lets them choose it), rtol = 1e-6, atol = 1e-8, dt_min = 1e-12, no dt_max,
 * max_steps unlimited, no stopping event.
 * @return ::HF_OK, ::HF_EINVAL (NULL, unknown name, system without beads, an
 *         evaluator whose radius or viscosity differ from the system's), ::HF_ENOMEM
 */
HF_API int hf_stepper_create(hf_stepper **out, const char *name, hf_system *sys,
                             hf_mobility *mob);

/**
 * @brief As hf_stepper_create(), and on failure a message saying why in the
 * caller's buffer (see hf_mobility_create_ex()).
 *
 * Both create calls refuse (::HF_EINVAL) an evaluator whose radius or
 * viscosity (hf_mobility_radius(), hf_mobility_viscosity()) differ from the
 * system's by more than round-off (relative 1e-13): the system owns them. A
 * step refuses likewise when the system's values are changed afterwards.
 * @param errbuf  buffer of errlen chars (may be NULL when errlen is 0),
 *                NUL-terminated when errlen > 0, "" on success
 */
HF_API int hf_stepper_create_ex(hf_stepper **out, const char *name, hf_system *sys,
                                hf_mobility *mob, char *errbuf, size_t errlen);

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
/**
 * @brief Maximum number of trial steps spent on one accepted step (0 = unlimited).
 * Applies to every step of hf_stepper_step() and hf_stepper_integrate(); when
 * an adaptive stepper has rejected this many trials in a row it gives up with
 * ::HF_ESTEP (state unchanged), instead of shrinking the step further.
 */
HF_API int hf_stepper_set_max_steps(hf_stepper *st, size_t max_steps);
/**
 * @brief Stop integration when the closest end-bead distance between any two
 * fibers falls to @p dend (0 disables). The event is searched on each step's
 * whole interpolant (hf_stepper_set_dense_output()), not only at the step's
 * ends, so a dip below dend that recovers within one step stops the run too
 * (the first crossing, found from rigorous bounds, not by sampling). The stop
 * is located so that the distance is within 1e-10 max(1, dend) of dend: by
 * re-taking the step when the step's end is past dend, else on the interpolant
 * (that state becomes the accepted one).
 */
HF_API int hf_stepper_set_stop_end_distance(hf_stepper *st, double dend);

/**
 * @brief Dense output of hf_stepper_integrate() (adaptive steppers; on by default).
 *
 * On: steps are not shortened to land on the output times; the positions the
 * observer sees at an output time inside a step come from the step's
 * interpolant of the method's own order, while the stepper's state stays at
 * the step's end: for dopri5 its 4th-order continuous extension (Dormand &
 * Prince), for ros34pw2 the cubic Hermite interpolant of the step's end points
 * and velocities (error O(h^4), the order of its local error). Measured at step
 * midpoints, the interpolation error stays below the tolerance (tests). So the
 * output interval does not limit the step size (the paper's long runs take
 * steps of 10 tau and more).
 * Off: every output time is the end of a step (exact positions, more steps).
 * t_end and stops past which a step ended are ends of steps; a stop event or a
 * gap-floor crossing inside a step that recovers by its end stops at a point
 * of that step's interpolant (also with dense output off).
 * @param on 1 or 0
 * @return ::HF_OK, ::HF_EINVAL (NULL, on not 0/1), ::HF_ENOTSUP (on for a fixed-step stepper)
 */
HF_API int hf_stepper_set_dense_output(hf_stepper *st, int on);
/** @brief 1 when dense output is on, else 0 (0 for NULL and fixed-step steppers). */
HF_API int hf_stepper_dense_output(const hf_stepper *st);

/**
 * @brief Stop hf_stepper_integrate() when a surface gap |r_i - r_j| - 2a
 * between two beads that are not bonded neighbours (beads of different
 * fibers, and beads of one fiber that are not adjacent in it) falls below
 * @p gap_floor (length; 0 disables the check).
 *
 * In the paper's model nothing but lubrication keeps beads of different fibers
 * apart: a fiber resting on another squeezes the gap between two beads
 * exponentially in time, the steps shrink with it, and the gap eventually
 * passes the resolution of the positions. The floor turns that into a clean
 * stop: after an accepted step whose smallest such gap is below the floor,
 * the driver calls the observer at that time (if it was not an output time
 * already) and returns ::HF_OK with stop reason ::HF_STOP_GAP_FLOOR, the system
 * at that accepted state; hf_stepper_gap_stop() names the pair. A gap that
 * dips below the floor inside a step and recovers by its end is found on the
 * step's interpolant (its first crossing, from rigorous bounds): the run stops
 * there, at that interpolated state, with the gap at the floor. The check runs
 * on every accepted step of hf_stepper_integrate() (and on its starting
 * state), O(M^2) in the number of beads M (only pairs whose relative motion
 * over the step could reach the floor are searched) and skipped when the floor
 * is 0; it is not applied by hf_stepper_step(). Bonded neighbours (gaps ~ l0 - 2a) are
 * kept apart by their bond and are not checked.
 * Default: ::HF_GAP_FLOOR_DEFAULT x 2a (1e-10 d; a is the system's radius when the check runs).
 * @param st         the stepper
 * @param gap_floor  the floor, finite and >= 0 (length units)
 * @return ::HF_OK, ::HF_EINVAL (NULL, negative or non-finite floor)
 */
HF_API int hf_stepper_set_gap_floor(hf_stepper *st, double gap_floor);

/** @brief The gap floor in effect (length; the default is ::HF_GAP_FLOOR_DEFAULT x 2a); 0 for NULL. */
HF_API double hf_stepper_gap_floor(const hf_stepper *st);

/**
 * @brief The pair of beads that stopped the last hf_stepper_integrate() at the gap floor.
 * @param st      the stepper
 * @param bead_i  receives the smaller bead index (system-wide, from 0), may be NULL
 * @param bead_j  receives the larger bead index, may be NULL
 * @param gap     receives their surface gap |r_i - r_j| - 2a, may be NULL
 * @param t_stop  receives the time of the stop, may be NULL
 * @param msg     receives a one-line message naming the pair (fibers and beads
 *                counted from 1), its gap, the floor and the time; valid until
 *                the next integrate or reset of @p st; may be NULL
 * @return ::HF_OK when the last integrate stopped with ::HF_STOP_GAP_FLOOR,
 *         ::HF_EUNDEFINED otherwise (outputs untouched, nothing recorded),
 *         ::HF_EINVAL for NULL
 */
HF_API int hf_stepper_gap_stop(const hf_stepper *st, size_t *bead_i, size_t *bead_j, double *gap,
                               double *t_stop, const char **msg);

/**
 * @brief Call @p fn after every accepted step of hf_stepper_integrate() (NULL: none, the default).
 *
 * Unlike the observer, which sees output times (possibly interpolated), the
 * step callback sees every step's end, the stepper's own state: the place to
 * ask a long run to stop between steps (e.g. from a flag set by a signal
 * handler: the library itself installs no handler and keeps no global state),
 * to save checkpoints that do not change the steps, or to report progress.
 * hf_stepper_step() does not call it. Not saved in checkpoints.
 * @param st         the stepper
 * @param fn         the callback, or NULL
 * @param user_data  passed to fn
 * @return ::HF_OK, ::HF_EINVAL (NULL stepper)
 */
HF_API int hf_stepper_set_step_callback(hf_stepper *st, hf_step_fn fn, void *user_data);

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
 * k*dt_out, never accumulated) — interpolated within the steps when dense
 * output is on (adaptive steppers, hf_stepper_set_dense_output()), else with
 * steps landing exactly on them; and once more at
 * the stop time when the run stops between output times. dt_out <= 0 means
 * only the start and the stop are observed. Stops early at the stop distance
 * (hf_stepper_set_stop_end_distance()) and at the gap floor
 * (hf_stepper_set_gap_floor(), on by default).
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

/* ---- the approximate Jacobian W of implicit steppers ---- */

/** @brief Jacobian mode: fiber blocks when the evaluator is matrix-free or the system is large (the default). */
#define HF_JACOBIAN_AUTO 0
/** @brief Jacobian mode: W = M(x) dF/dx dense (3M x 3M), one LU a trial step. */
#define HF_JACOBIAN_DENSE 1
/** @brief Jacobian mode: W block-diagonal by fiber, each block the fiber's own mobility times its own force Jacobian. */
#define HF_JACOBIAN_FIBER_BLOCKS 2
/** @brief Above this many beads ::HF_JACOBIAN_AUTO takes fiber blocks whatever the evaluator. */
#define HF_JACOBIAN_AUTO_BEADS 512

/**
 * @brief How the linearly implicit stepper ("ros34pw2") approximates the
 * Jacobian W of dx/dt = M(x) F(x).
 *
 * ::HF_JACOBIAN_DENSE: W = M dF/dx with the whole mobility matrix (cached and
 * reused, hf_stepper_set_mobility_reuse()) and one LU of the 3M x 3M
 * I - h gamma W a trial step: four 3M x 3M arrays.
 * ::HF_JACOBIAN_FIBER_BLOCKS: W block-diagonal, fiber f's block
 * M_f J_ff, with M_f = hf_mobility_matrix() of the evaluator on that fiber's
 * beads alone and J_ff the fiber's diagonal block of the analytic force
 * Jacobian (hf_system_force_jacobian()); one small LU a fiber. The
 * hydrodynamic coupling between fibers and the off-fiber force couplings
 * (contact repulsion) leave W; ros34pw2 is a W-method, so the order (3) is
 * kept, and the stiff bonds and bending, which live inside the fibers, stay
 * implicit. Velocities all come from hf_mobility_apply() (no mobility matrix
 * of the whole system is formed or reused; the reuse policy does not apply).
 * Work and memory beyond the applies grow like M for fibers of bounded length
 * (a user potential with a Jacobian is still evaluated dense).
 * ::HF_JACOBIAN_AUTO (the default): for two fibers or more, fiber blocks when
 * the evaluator's apply is matrix-free (hf_mobility_solver() reports
 * "iterative" for the system's size) or the system has more than
 * ::HF_JACOBIAN_AUTO_BEADS beads; else dense (one fiber's block is the whole W).
 * Changing the mode drops the current W and cached matrix (the steps from
 * then on change, not the state).
 * @param st    the stepper
 * @param mode  ::HF_JACOBIAN_AUTO, ::HF_JACOBIAN_DENSE or ::HF_JACOBIAN_FIBER_BLOCKS
 * @return ::HF_OK, ::HF_EINVAL (NULL, unknown mode), ::HF_ENOTSUP (explicit
 *         steppers), ::HF_ENOMEM (dense arrays of a system too large)
 */
HF_API int hf_stepper_set_jacobian_mode(hf_stepper *st, int mode);

/**
 * @brief The Jacobian mode in effect for the next step: ::HF_JACOBIAN_DENSE or
 * ::HF_JACOBIAN_FIBER_BLOCKS (::HF_JACOBIAN_AUTO resolved); 0 for explicit
 * steppers and NULL.
 */
HF_API int hf_stepper_jacobian_mode(const hf_stepper *st);

/* ---- checkpoints ---- */

/**
 * @brief Save the whole state of the stepper at time @p t to the file @p path.
 *
 * The checkpoint holds the system's positions, the stepper's state (origin,
 * stages, FSAL derivative, step-size controller history), its statistics, its
 * settings, and for implicit steppers the cached mobility matrix and W with
 * the configurations they belong to, so that a stepper loaded from it
 * continues bit-identically to one that was never interrupted (same library
 * build, same system and mobility settings). Written atomically: to
 * "PATH.tmp", flushed to disk (fsync), renamed to @p path, and the directory
 * synced; @p path always holds a complete checkpoint. Binary, in the byte order
 * of the machine (format in docs/steppers.md), with a checksum.
 * @param st   the stepper (its failure is recorded here)
 * @param t    the time of the state (normally the time hf_stepper_step() or
 *             hf_stepper_integrate() reached; returned by the load)
 * @param path file to write
 * @return ::HF_OK, ::HF_EINVAL (NULL, empty path, non-finite t), ::HF_EDIM (the
 *         system's bead count changed), ::HF_EIO (with the reason), ::HF_ENOMEM
 */
HF_API int hf_stepper_save_checkpoint(hf_stepper *st, double t, const char *path);

/**
 * @brief hf_stepper_save_checkpoint() with @p nextra bytes of the caller stored
 * after the stepper state (covered by the checksum; read back by
 * hf_stepper_load_checkpoint_extra()), e.g. what an application needs to
 * continue its own output files.
 * @param st      the stepper
 * @param t       the time of the state
 * @param path    file to write
 * @param extra   the caller's bytes (may be NULL when nextra = 0)
 * @param nextra  their count
 * @return as hf_stepper_save_checkpoint()
 */
HF_API int hf_stepper_save_checkpoint_extra(hf_stepper *st, double t, const char *path, const void *extra,
                                            size_t nextra);

/**
 * @brief hf_stepper_load_checkpoint() that also reads the caller's bytes
 * saved by hf_stepper_save_checkpoint_extra().
 * @param st        the stepper
 * @param t         receives the saved time
 * @param path      file to read
 * @param extra     receives the caller's bytes (may be NULL when capacity = 0)
 * @param capacity  size of the extra buffer
 * @param nextra    receives the count of the caller's bytes in the file (0
 *                  for a checkpoint of hf_stepper_save_checkpoint()); may be NULL
 * @return as hf_stepper_load_checkpoint(), and ::HF_EDIM when the file holds
 *         more than @p capacity bytes of the caller's (*nextra says how many;
 *         the stepper is unchanged)
 */
HF_API int hf_stepper_load_checkpoint_extra(hf_stepper *st, double *t, const char *path, void *extra,
                                            size_t capacity, size_t *nextra);

/**
 * @brief Load a checkpoint written by hf_stepper_save_checkpoint() into @p st
 * and set the positions of its system and *t to the saved ones.
 *
 * @p st must be a stepper of the same name for a system with the same fibers,
 * radius, viscosity and potentials (the positions come from the file), moved
 * by a mobility of the same model and settings. The stepper's state,
 * statistics and settings (dt, tolerances, dt limits, maximum steps, stop
 * distance, gap floor, mobility reuse) become the saved ones; settings changed after the
 * load take effect as usual (hf_stepper_set_dt() forgets the next step size).
 * On failure the stepper, its system and *t are unchanged.
 * @param st   the stepper
 * @param t    receives the saved time
 * @param path file to read
 * @return ::HF_OK; ::HF_EINVAL (NULL, another stepper name, another mobility or
 *         system); ::HF_EDIM (another bead count); ::HF_EIO (cannot open,
 *         truncated); ::HF_EPARSE (not a checkpoint, unknown format version,
 *         other byte order, checksum mismatch, invalid values); ::HF_ENOMEM
 */
HF_API int hf_stepper_load_checkpoint(hf_stepper *st, double *t, const char *path);

#ifdef __cplusplus
}
#endif
#endif
