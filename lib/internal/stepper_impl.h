/* Internals of steppers: a small vtable behind the opaque handle. */
#ifndef HF_STEPPER_IMPL_H
#define HF_STEPPER_IMPL_H

#include <math.h>
#include <stdint.h>

#include "hydrofiber/stepper.h"
#include "internal/cells.h"
#include "internal/hf_internal.h"

/* Distance of beads bi and bj of the coordinates x (3M): the one formula of
 * the stepper's pair searches, so that the cell-list paths and the all-pairs
 * loops they replace agree bit for bit. */
static inline double hf__bead_distance(const double *x, size_t bi, size_t bj) {
  const double *p = x + 3 * bi, *q = x + 3 * bj;
  return sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) + (p[2] - q[2]) * (p[2] - q[2]));
}

#define HF__MAX_STAGES 7

typedef struct hf__stepper_ops {
  const char *name;
  int order;
  int adaptive;
  /* One trial step of size h from (t, y), where st->k[0] = y'(t, y) is valid.
   * Writes the propagated solution to ynew; adaptive steppers also write the
   * scaled RMS error estimate to *err and leave y'(t+h, ynew) in st->k_last
   * when they are FSAL. Returns HF_OK or an evaluation status (recoverable:
   * HF_EDOMAIN, HF_ESTEP, HF_ENUMERIC; otherwise fatal). Never modifies y or
   * st->k[0], so that it can be repeated from the same start. */
  int (*trial)(hf_stepper *st, double t, const double *y, double h, double *ynew, double *err);
  int fsal;
  /* 1 for linearly implicit steppers: they use the force Jacobian and the
   * mobility matrix (lib/stepper/rosenbrock.c). */
  int implicit;
  /* The method's own continuous extension, as the term r5 theta^2 (1 - theta)^2
   * added to the cubic Hermite interpolant (lib/stepper/interpolant.c), from
   * the stages of the step of size h just accepted and the velocities f0, f1
   * at its ends; NULL: the cubic Hermite interpolant is the method's (its
   * error is of the order of the method's local error). */
  void (*dense_r5)(const hf_stepper *st, double h, const double *f0, const double *f1, double *r5);
} hf__stepper_ops;

/* The interpolant of the last accepted step from t0 to t1, relative to the
 * origin at t1 (lib/stepper/interpolant.c): end points, end velocities, the
 * method's own term r5 (when own), and its powers of theta p[k] = p_{k+1}. */
typedef struct hf__interp {
  double t0, t1, origin[3];
  double *y0, *y1, *f0, *f1, *r5;
  double *p[4];
  int own;
} hf__interp;

/* Coefficients of an s-stage Rosenbrock-W method in the form
 *   (I - h gamma W) K_i = h f(t + alpha_i h, y + sum_{j<i} a_ij K_j) + h W sum_{j<i} g_ij K_j,
 *   y1 = y + sum b_i K_i,  error estimate sum (b_i - bhat_i) K_i,
 * with alpha_i = sum_j a_ij and g_ii = gamma. */
#define HF__ROS_MAX_STAGES 4
typedef struct hf__ros_tableau {
  int stages, order, order_embedded;
  double gamma;
  double a[HF__ROS_MAX_STAGES][HF__ROS_MAX_STAGES];
  double g[HF__ROS_MAX_STAGES][HF__ROS_MAX_STAGES]; /* strictly lower part; diagonal = gamma */
  double b[HF__ROS_MAX_STAGES], bhat[HF__ROS_MAX_STAGES];
} hf__ros_tableau;

extern const hf__ros_tableau hf__ros34pw2_tableau;

struct hf_stepper {
  const hf__stepper_ops *ops;
  hf_system *sys;
  hf_mobility *mob;
  hf__error err;
  size_t n3;
  /* The state is kept relative to a moving origin (the bead centroid), so that
   * small differences stay resolvable however far the fibers fall; the system
   * holds origin + y, and xabs is the copy last written there. */
  double origin[3];
  double *y;                 /* state at the start of the step, relative to origin */
  double *xabs;              /* origin + y as last written into the system */
  double *xscratch;          /* absolute positions handed to the user callback */
  int have_state;
  double *ynew, *ytmp, *force;
  double *k[HF__MAX_STAGES]; /* stage derivatives; k[0] = y'(t, y) */
  double *k_last;            /* FSAL: y'(t+h, ynew) of the last trial */
  double *ev_y0, *ev_k0;     /* start of the last step, kept for event location */
  hf__interp interp;         /* the last step's interpolant (dense output, events inside steps) */
  int dense;                 /* outputs by interpolation (adaptive steppers) */
  hf_step_fn step_fn;        /* called after every accepted step of integrate (may be NULL) */
  void *step_ud;
  int have_k0;               /* k[0] is valid for y at t_k0 */
  double t_k0;
  /* settings */
  double dt, rtol, atol, dt_min, dt_max, stop_dend;
  /* stop when a non-bonded surface gap falls below this (0: off; < 0: the
   * default, 1e-10 bead diameters, read at the check) */
  double gap_floor;
  size_t max_steps;
  /* controller */
  double h_next, err_prev;
  /* linearly implicit steppers (allocated on first use, n3 x n3 each) */
  double *jac, *wmat, *lu, *w_y; /* dF/dx, W = M dF/dx, LU of I - h gamma W; y of W */
  void *ipiv;                    /* lapack_int[n3] */
  int have_w;                    /* W is valid for the configuration w_y */
  /* the Jacobian mode (HF_JACOBIAN_*) as set, and the block W (allocated
   * on first use): fiber f's (3 n_f)^2 block of dF/dx at offset boff[f]; the
   * groups' mobility, W and LU below */
  int jac_mode;
  size_t *boff;                   /* [nfibers + 1] */
  double *bjac;                   /* boff[nfibers] doubles: the fibers' blocks of dF/dx */
  void *bipiv;                    /* lapack_int[n3] */
  double *bw_y;                   /* y of the block W */
  int have_bw;
  /* the blocks of W are groups of fibers: fibers with beads closer than
   * HF__BLOCK_JOIN radii share one (built with W, docs/steppers.md) */
  size_t ngroup;
  size_t *gfib, *gfstart;         /* fibers of group g: gfib[gfstart[g] .. gfstart[g + 1]) */
  size_t *gbead, *gbstart;        /* their beads in that order: gbead[gbstart[g] .. gbstart[g + 1]) */
  size_t *goff;                   /* [ngroup + 1] offsets of the groups' (3 m_g)^2 blocks */
  double *gmob, *gw, *glu;        /* goff[ngroup] doubles each: mobility, W, LU of I - h gamma W */
  double *gx, *gv, *gwv;          /* n3 each: gathered positions and vectors */
  size_t *gfib_of;                /* [n] the fiber of each bead */
  size_t *gscratch;               /* [3 nfibers] work of the grouping */
  size_t gcap;                    /* doubles allocated for each of gmob, gw, glu */
  hf__pairs gpairs;               /* close bead pairs of the last grouping */
  /* Jacobian test hook: when set, W is computed from this instead of the
   * analytic Jacobian (tests of the W-method property); never set by the API. */
  int (*jac_override)(hf_stepper *st, const double *y, double *W, void *ctx);
  void *jac_override_ctx;
  /* the mobility cache: M(mob_y), reused while the configuration changes little */
  double *mob_mat, *mob_y;
  int have_mob;
  int reuse;                     /* reuse policy on (1) or off (0) */
  uint64_t mob_generation;       /* the evaluator's settings generation the cache is of */
  /* statistics */
  size_t nsteps, nrejected, nforce, nmobility;
  size_t njac, nlinsolve, nmatrix, nreuse;
  double last_dt;
  int stop_reason;
  /* the pair, gap and time of the last HF_STOP_GAP_FLOOR, and its message */
  size_t gap_i, gap_j;
  double gap_value, gap_t;
  char gap_msg[HF_ERRMSG_LEN];
  hf__pairs pairs; /* scratch of the cell-list pair searches */
};

/* y' = M(y) F(t, y) into dydt; counts evaluations. */
int hf__stepper_rhs(hf_stepper *st, double t, const double *y, double *dydt);

/* Make st->y the system's state at t and st->k[0] its derivative. */
int hf__stepper_sync(hf_stepper *st, double t);

/* Make y (relative to the origin) the accepted state and publish it into the
 * system (hf__system_publish_positions); HF_OK or its failure. */
int hf__stepper_set_state(hf_stepper *st, const double *y);

/* x = origin + y. */
void hf__stepper_absolute(const hf_stepper *st, const double *y, double *x);

/* Build st->interp for the step just accepted from (t0, ev_y0, ev_k0) with
 * origin0 to (t1, y, k[0]) (k[0] = y'(t1) must be valid). */
void hf__interp_build(hf_stepper *st, double t0, double t1, const double *origin0);

/* Positions at tq in [t0, t1] on the interpolant, relative to its origin
 * (st->interp.origin, the stepper's origin at t1). */
void hf__interp_eval(const hf_stepper *st, double tq, double *y);

/* Does |y_i - y_j| fall below L on the interpolant? 1 and *theta (the first
 * such point's step fraction, pinned to ~1e-15), else 0. Rigorous up to
 * rounding: Bernstein bounds with subdivision, no sampling. */
int hf__interp_first_below(const hf_stepper *st, size_t i, size_t j, double L, double *theta);

/* Cheap filter: 0 when beads i and j stay at least L apart over the step,
 * from a bound of their relative motion on the interpolant; 1 if they may not. */
int hf__interp_may_come_within(const hf_stepper *st, size_t i, size_t j, double L);

/* ---- pair searches by cell lists (lib/stepper/pair_search.c) ---- */

/* The smallest surface gap below gfloor between beads that are not bonded
 * neighbours at positions x (relative or absolute): *gap (INFINITY if none)
 * and its pair, the first in (i, j) order among equal gaps, as the all-pairs
 * loop finds them. pairs is scratch storage (reused). HF_OK, HF_EDOMAIN
 * (non-finite positions) or HF_ENOMEM. */
int hf__gap_floor_search(const hf_system *sys, const double *x, double gfloor, hf__pairs *pairs, size_t *bi,
                         size_t *bj, double *gap);

/* The first point in the last step (st->interp) where such a gap falls below
 * gfloor: *found, *theta and the pair, as the all-pairs loop over
 * hf__interp_may_come_within / hf__interp_first_below finds them. */
int hf__gap_inside_search(hf_stepper *st, double gfloor, hf__pairs *pairs, double *theta, size_t *bi, size_t *bj,
                          int *found);

/* The closest distance between end beads of different fibers at x, by cell
 * lists (the all-pairs loop's value): HF_OK and *dmin, or HF_ENOTSUP (fewer
 * than 32 fibers, or the search cannot run: use the all-pairs loop). */
int hf__end_distance_search(const hf_system *sys, const double *x, hf__pairs *pairs, double *dmin);

/* The first step fraction in the last step (st->interp) where end beads of
 * different fibers come closer than D: *found and *theta as the all-pairs
 * loop finds them; HF_ENOTSUP as for hf__end_distance_search. */
int hf__end_dip_search(hf_stepper *st, double D, hf__pairs *pairs, double *theta, int *found);

/* Statuses after which a trial step may be retried with a smaller step. */
int hf__is_recoverable(int status);

/* The error of a trial step from its estimate e (states y0 -> y1): the
 * larger of the scaled RMS norm against rtol and atol and the domain
 * margins, i.e. the estimate's share of a fraction HF__DOMAIN_FRAC of each
 * close non-bonded pair's surface gap (hf__gap_margin_ratio) and of each
 * FENE bond's distance to its window's edge (hf__bond_margin_ratio). Near a
 * contact or a bond's limit an RMS over 3M coordinates scaled by |y| allows
 * errors larger than the gap itself; the margins bound the error of the
 * step's result there (not of its stages, which may still cross a contact
 * and be refused: docs/steppers.md "Domain margins"). HF_OK or the pair
 * search's failure. */
int hf__step_error(hf_stepper *st, const double *e, const double *y0, const double *y1, double *err);
#define HF__DOMAIN_FRAC 0.25
/* Non-bonded pairs with a surface gap below this many diameters at y1 are
 * watched. A pair farther apart exceeds its margin only with an error of a
 * quarter diameter or more, which the RMS norm rejects by itself unless the
 * tolerance is loose (at 1 024 beads in a cloud of radius 20 d: rtol above
 * about 2e-4). */
#define HF__DOMAIN_WATCH 1.0
/* The largest of |(e_i - e_j) . n| / (frac gap) over non-bonded bead pairs
 * with a positive surface gap below HF__DOMAIN_WATCH diameters at y1, n the
 * unit vector between their centres; 0 if none. Cell lists (st->pairs). */
int hf__gap_margin_ratio(hf_stepper *st, const double *e, const double *y1, double frac, double *ratio);

extern const hf__stepper_ops hf__euler_ops, hf__rk4_ops, hf__dopri5_ops, hf__ros34pw2_ops;

/* ---- the mobility cache (lib/stepper/mobility_cache.c) ---- */

/* Relative configuration change between y and the cached configuration c
 * (both relative coordinates): the largest over bead pairs of
 * max(|d - d_c| / s, |r/d - r_c/d_c|), with r the pair vector, d = |r| and
 * s = min(d_c, gap_c) the distance scale (gap_c = d_c - 2a the surface gap; a
 * for overlapping pairs). 0 for a single bead. Cell lists for 64 beads and
 * more (lib/stepper/mobility_cache.c), the all-pairs result bit for bit. */
double hf__config_change(const hf_stepper *st, const double *y, const double *c);

/* The same by the all-pairs loop (O(M^2); the reference, and the path for
 * small systems and non-finite input). */
double hf__config_change_all(const hf_stepper *st, const double *y, const double *c);

/* hf__config_change against the cached configuration, and for evaluators
 * that are not translation invariant also the largest bead displacement in
 * radii; 0 for constant evaluators. */
double hf__cache_change(const hf_stepper *st, const double *y);

/* The positions an evaluator is given for the state y: y itself for
 * translation-invariant evaluators, else origin + y written into xabs. */
const double *hf__mobility_positions(hf_stepper *st, const double *y, double *xabs);

/* Thresholds of the reuse policy: velocities from the cached matrix while the
 * change stays below hf__reuse_tol_rhs (= rtol), the matrix inside W below
 * hf__reuse_tol_w (= max(rtol, 1e-2)); 0 when reuse is off. */
double hf__reuse_tol_rhs(const hf_stepper *st);
double hf__reuse_tol_w(const hf_stepper *st);

/* Make the cached matrix valid for y within tol (recompute at y when the
 * change exceeds tol, or always when tol < 0). */
int hf__mobility_cache(hf_stepper *st, const double *y, double tol);

/* Before a step: refuse an evaluator whose radius or viscosity differ from the
 * system's (HF_EINVAL, message naming both), and drop the cached matrix, W and
 * y'(t) when the evaluator's settings generation changed since they were made. */
int hf__mobility_cache_check(hf_stepper *st);

/* The radius/viscosity check alone, writing its message with hf__fail into err. */
int hf__check_parameters(const hf_system *sys, const hf_mobility *mob, hf__error *err);

/* Allocate the n3 x n3 work arrays of implicit steppers and the cache. */
int hf__stepper_alloc_implicit(hf_stepper *st);

/* 1 when the next implicit step uses the fiber-block W (mode resolved). */
int hf__stepper_uses_blocks(const hf_stepper *st);

/* Allocate the fiber-block arrays (O(M) for fibers of bounded length). */
int hf__stepper_alloc_blocks(hf_stepper *st);
/* Fibers with beads closer than this many radii (a surface gap below one
 * radius) share a block of W, up to this many beads a block. */
#define HF__BLOCK_JOIN 3.0
#define HF__BLOCK_MAX_BEADS 64

/* ---- checkpoints (lib/stepper/checkpoint.c) ---- */

/* FNV-1a 64 of n bytes continuing from h (0: start a new hash). */
uint64_t hf__fnv1a(uint64_t h, const void *p, size_t n);

#endif
