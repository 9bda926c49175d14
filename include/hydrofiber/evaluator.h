/**
 * @file evaluator.h
 * @brief Plug-in mobility evaluators: a public, versioned table of operations.
 *
 * A user (or another part of the library) supplies the mobility of its own
 * model — a wall, a periodic box, a fast summation — as a table of callbacks
 * and gets an ordinary ::hf_mobility handle that steppers, scenes and every
 * hf_mobility_* call accept. The built-in models "rp", "free" and "multipole"
 * are registered through this same table.
 *
 * Fill an ::hf_mobility_ops (version ::HF_MOBILITY_OPS_VERSION, struct_size
 * `sizeof(hf_mobility_ops)`) and call hf_mobility_create_custom(). The table is
 * copied (it may live on the stack); the name is copied too.
 *
 * What the library does around the callbacks (so the callbacks need not):
 *  - checks every argument (non-NULL arrays, finite positions and forces,
 *    n below the size limit) and every output (finite) of the public calls;
 *  - calls `prepare` (if given) before `apply`, `matrix` or `grand` whenever
 *    the positions (bit for bit), the bead count or the settings generation
 *    differ from those of the last successful `prepare`, so an evaluator can
 *    cache a factorisation, a preconditioner or a tree for the positions it
 *    was last given;
 *  - builds the dense matrix by `apply` to the 3n unit forces when `matrix`
 *    is NULL, and answers ::HF_ENOTSUP for the grand mobility when `grand` is
 *    NULL;
 *  - counts evaluations (hf_mobility_num_evaluations()).
 *
 * Callbacks return an ::hf_status. ::HF_EDOMAIN (a configuration the model
 * cannot handle) lets an adaptive stepper retry a smaller step; any other
 * failure stops it. A callback names what went wrong with
 * hf_mobility_set_error(); without one the library records a generic message.
 * Callbacks must not call hf_mobility_apply() & co. on their own handle.
 *
 * The settings generation: the stepper keeps the dense mobility matrix of a
 * configuration (and its velocities) while the configuration changes little;
 * it drops them when the evaluator's settings generation changes. The
 * built-in setters (hf_mobility_set_order() & co.) bump it; a plug-in
 * evaluator whose parameters change after creation must call
 * hf_mobility_settings_changed().
 *
 * Radius and viscosity: the system owns them (hf_system_set_radius()); the
 * evaluator is given them at creation for its own use, and hf_stepper_create()
 * refuses an evaluator whose radius or viscosity differ from the system's
 * (beyond round-off).
 */
#ifndef HYDROFIBER_EVALUATOR_H
#define HYDROFIBER_EVALUATOR_H

#include <stddef.h>
#include <stdint.h>
#include "hydrofiber/common.h"
#include "hydrofiber/mobility.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Version of ::hf_mobility_ops this header describes. */
#define HF_MOBILITY_OPS_VERSION 1

/** Flags of ::hf_mobility_ops (bitwise or). */
typedef enum hf_mobility_flag {
  /** M does not depend on the positions (e.g. "free"): a stepper computes
   *  the dense matrix once and never again (until the settings change). */
  HF_MOBILITY_CONSTANT = 1,
  /** M depends on the differences of the positions only (no wall, no box
   *  origin): a stepper may then pass positions relative to a moving origin
   *  (accurate far from the coordinate origin) and reuse its cached matrix
   *  while the bead pairs' distances and directions change little. Without
   *  this flag the evaluator always gets absolute positions, and the stepper
   *  reuses the matrix only inside the W-method's matrix, while no bead moved
   *  by more than 1 % of the radius. */
  HF_MOBILITY_TRANSLATION_INVARIANT = 2
} hf_mobility_flag;

/**
 * Operations of a mobility evaluator, version 1. Every callback receives the
 * handle @p m (for hf_mobility_set_error(), hf_mobility_radius(), ...) and the
 * @p impl pointer given to hf_mobility_create_custom(). Arrays are
 * xyz-interleaved: positions x `double[3n]`, forces f and velocities u
 * `double[3n]`, already checked finite; u never aliases f.
 */
typedef struct hf_mobility_ops {
  int version;        /**< ::HF_MOBILITY_OPS_VERSION */
  size_t struct_size; /**< sizeof(hf_mobility_ops) of the caller's header */
  const char *name;   /**< model name, non-empty (copied; hf_mobility_name()) */
  unsigned flags;     /**< ::hf_mobility_flag bits */
  /** Required: u = M(x) f for torque-free beads. */
  int (*apply)(hf_mobility *m, void *impl, size_t n, const double *x, const double *f, double *u);
  /** Optional: dense 3n x 3n translational mobility, row-major (layout of
   *  hf_mobility_matrix()). NULL: built by apply() to the unit forces. */
  int (*matrix)(hf_mobility *m, void *impl, size_t n, const double *x, double *mat);
  /** Optional: dense 6n x 6n grand mobility (layout of
   *  hf_mobility_grand_matrix()). NULL: hf_mobility_grand_matrix() returns ::HF_ENOTSUP. */
  int (*grand)(hf_mobility *m, void *impl, size_t n, const double *x, double *mat);
  /** Optional per-configuration hook, called before the evaluations at x
   *  (see the file's description): cache what depends on x only. */
  int (*prepare)(hf_mobility *m, void *impl, size_t n, const double *x);
  /** Optional: release impl (called by hf_mobility_destroy()). */
  void (*destroy)(void *impl);
} hf_mobility_ops;

/**
 * @brief Create an evaluator from a table of operations.
 * @param[out] out   the evaluator, NULL on failure
 * @param ops        the table; copied. ops->version must be 1..::HF_MOBILITY_OPS_VERSION
 *                   and ops->struct_size at least the size of that version's table
 * @param impl       the evaluator's state, passed to every callback; owned by the
 *                   evaluator on success (ops->destroy releases it), left to the
 *                   caller on failure
 * @param radius     bead radius a > 0 (must equal the system's for a stepper)
 * @param viscosity  fluid viscosity eta > 0 (must equal the system's)
 * @return ::HF_OK; ::HF_EVERSION (unknown ops version, struct_size too small,
 *         flag bits this library does not know); ::HF_EINVAL (NULL out, ops or
 *         apply, empty name, bad radius or viscosity); ::HF_ENOMEM
 */
HF_API int hf_mobility_create_custom(hf_mobility **out, const hf_mobility_ops *ops, void *impl,
                                     double radius, double viscosity);

/**
 * @brief As hf_mobility_create_custom(), and on failure a message saying why
 * in errbuf (see hf_mobility_create_ex()).
 * @param errbuf  caller's buffer of errlen chars (NULL when errlen is 0),
 *                always NUL-terminated when errlen > 0: "" on success
 */
HF_API int hf_mobility_create_custom_ex(hf_mobility **out, const hf_mobility_ops *ops, void *impl,
                                        double radius, double viscosity, char *errbuf,
                                        size_t errlen);

/** @brief The impl pointer of a plug-in evaluator (NULL for NULL or a built-in model). */
HF_API void *hf_mobility_impl(const hf_mobility *m);

/** @brief The ::hf_mobility_flag bits of the evaluator (0 for NULL). */
HF_API unsigned hf_mobility_flags(const hf_mobility *m);

/**
 * @brief Settings generation: a number that changes whenever the evaluator's
 * settings change (built-in setters, hf_mobility_settings_changed()). Caches
 * of matrices compare it. 0 for NULL; >= 1 otherwise.
 */
HF_API uint64_t hf_mobility_settings_generation(const hf_mobility *m);

/**
 * @brief Say that the evaluator's settings changed: bumps the settings
 * generation (steppers drop their cached matrix; the next evaluation calls
 * prepare again). Plug-in evaluators call it from their own setters.
 * @return ::HF_OK, ::HF_EINVAL (NULL)
 */
HF_API int hf_mobility_settings_changed(hf_mobility *m);

/**
 * @brief Record a failure on the evaluator, for callbacks: the message is
 * copied (truncated to 511 bytes) and read by hf_mobility_last_error().
 * @param status  a negative ::hf_status
 * @param msg     the message (NULL: the status' hf_strerror())
 * @return status, so that a callback can `return hf_mobility_set_error(m, HF_EDOMAIN, "...");`
 *         (::HF_EINVAL for a NULL handle or a status >= 0)
 */
HF_API int hf_mobility_set_error(hf_mobility *m, int status, const char *msg);

/**
 * @brief Run the evaluator's prepare hook for x now (it is otherwise run
 * before the first evaluation at x). A no-op when the evaluator has no hook
 * or is already prepared for x and its settings.
 * @param n  number of beads
 * @param x  centres `double[3n]`
 * @return ::HF_OK, ::HF_EINVAL (NULL, non-finite positions), the hook's status
 */
HF_API int hf_mobility_prepare(hf_mobility *m, size_t n, const double *x);

#ifdef __cplusplus
}
#endif
#endif
