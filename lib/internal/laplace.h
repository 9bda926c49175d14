/* Laplace expansions and a fast multipole method for the far field of the
 * matrix-free Galerkin product (docs/matrix-free.md "Far field").
 * Internal API, never exported; no global state, handles independent.
 *
 * A harmonic function is expanded about a centre c to order p in
 * hf__lap_ncoef(p) = (p + 1)^2 real numbers:
 *  - multipole (exterior) expansion: valid for |x - c| > rho (the sources'
 *    extent), of Phi(x) = sum_k q_k / |x - y_k|;
 *  - local (interior) expansion: valid for |x - c| < the distance to the
 *    nearest source.
 * The layout and normalisation of the coefficients are private to
 * lib/multipole/laplace.c; callers only combine the functions below (every
 * function adds into its output, "+=", so that sums need no temporaries).
 * Several expansions about one centre (nv of them, e.g. the four harmonic
 * potentials of a Stokes flow) are stored one after the other and share the
 * geometry work of a translation. */
#ifndef HF_INTERNAL_LAPLACE_H
#define HF_INTERNAL_LAPLACE_H

#include <stddef.h>

/* Highest order of any expansion. */
#define HF__LAP_PMAX 40

/* Real coefficients of one expansion of order p (0 <= p <= HF__LAP_PMAX). */
size_t hf__lap_ncoef(int p);

/* M += multipole expansion of order p, about the centre, of q / |x - y|
 * (y relative to the centre). */
void hf__lap_p2m(int p, double q, const double y[3], double *M);
/* Mp += the multipole expansion Mc (order p, about the child centre) moved
 * to the parent centre; d = child centre - parent centre. nv expansions. */
void hf__lap_m2m(int p, int nv, const double *Mc, const double d[3], double *Mp);
/* Lt += local expansion of order pl about the target centre of the field of
 * the multipole expansion M (order pm about the source centre);
 * d = target centre - source centre (|d| larger than both radii together).
 * Exact up to order pl when M has only orders <= pm (no truncation of the
 * sum over M's orders). nv expansions. */
void hf__lap_m2l(int pm, int pl, int nv, const double *M, const double d[3], double *Lt);
/* The same as hf__lap_m2l by rotation of d onto the z axis (O(p^3) instead
 * of O(p^4)); work holds hf__lap_rot_work(max(pm, pl)) doubles. (The FMM
 * keeps the rotation tables; this entry point rebuilds them, for tests.) */
size_t hf__lap_rot_work(int p);
void hf__lap_m2l_rot(int pm, int pl, int nv, const double *M, const double d[3], double *Lt, double *work);
/* Lc += the local expansion Lp (order pp, about the parent centre) about the
 * child centre, truncated to order pc; d = child centre - parent centre. */
void hf__lap_l2l(int pp, int pc, int nv, const double *Lp, const double d[3], double *Lc);
/* Value and gradient at x (relative to the centre) of the local expansion L
 * of order p: *phi += value, grad += gradient (grad may be NULL). */
void hf__lap_l2p(int p, const double *L, const double x[3], double *phi, double grad[3]);
/* Value and gradient at x (relative to the centre) of the multipole
 * expansion M of order p (|x| > its radius); for tests and checks. */
void hf__lap_m2p(int p, const double *M, const double x[3], double *phi, double grad[3]);

/* ---- fast multipole method over points carrying expansions ----
 *
 * n points x[3n] (e.g. sphere centres), each a source whose field is given by
 * nv multipole expansions of order ps about the point, valid outside radius
 * rad of the point, and a target that wants nv local expansions of order pt
 * about the point, valid inside radius rad. The far field of target i is the
 * sum of the fields of all sources j != i except its near partners; the near
 * pairs (i < j) are returned for the caller to treat exactly. Every ordered
 * pair (i, j), i != j, is either near or in the far field, never both.
 *
 * The tree is adaptive (cells split until they hold at most leaf points) and
 * the interaction lists come from a dual tree traversal: two cells interact
 * through their expansions (order p) when (r_A + r_B) <= theta |c_A - c_B|,
 * with r the cell's radius about its expansion centre including rad; leaf
 * pairs that never satisfy it are near. Error: decreases like theta^(p+1).
 * Deterministic: the result does not depend on anything but the inputs.
 * (Implementation: a point is a node of its own, of radius rad about itself;
 * two small nodes (points, or leaves of at most leaf points) that fail the
 * criterion are near as a whole: every pair of their points is near, since
 * the caller's exact pair action costs less than translations between a few
 * points. The near pairs thus include every pair with 2 rad > theta
 * |x_i - x_j| (and coincident points), and more the larger leaf is. An
 * internal cell that fails is split. Far pairs with a point on one side
 * translate directly between the point's own expansions (orders ps, pt) and
 * the cell's (order p).) */
typedef struct hf__fmm hf__fmm;

int hf__fmm_create(hf__fmm **out);
void hf__fmm_destroy(hf__fmm *f);
/* Detail of the last failure; never NULL. */
const char *hf__fmm_message(const hf__fmm *f);
/* Build the tree and the interaction lists for this configuration.
 * 0 < theta < 1, p >= max(ps, pt), leaf >= 1, rad >= 0, finite coordinates.
 * HF_OK, HF_EINVAL (bad argument, message says which), HF_ENOMEM. */
int hf__fmm_plan(hf__fmm *f, size_t n, const double *x, double rad, int ps, int pt, int p, double theta,
                 int nv, size_t leaf);
/* The near pairs (i < j, sorted by (i, j)) of the last plan. */
size_t hf__fmm_near(const hf__fmm *f, const size_t **pi, const size_t **pj);
/* Far field: src holds n x nv x ncoef(ps) source multipoles (point by point),
 * tgt receives (is overwritten with) n x nv x ncoef(pt) local expansions.
 * HF_OK or HF_EINVAL (no plan). No allocation after the first call of a plan. */
int hf__fmm_eval(hf__fmm *f, const double *src, double *tgt);
/* The same at a lower order: the cells' expansions and every far pair's
 * order as a plan of order `order` would have them (clamped to
 * [max(ps, pt), the plan's p]), on the plan's tree and lists. For a product
 * that needs less accuracy (relaxed Krylov iterations). */
int hf__fmm_eval_order(hf__fmm *f, const double *src, double *tgt, int order);
/* Threads of an evaluation (OpenMP builds; 1 by default): the upward and
 * downward passes level by level, the far terms target by target in a fixed
 * order: the same bits for any count. HF_OK, HF_EINVAL (threads < 1),
 * HF_ENOMEM (scratch for them). */
int hf__fmm_set_threads(hf__fmm *f, int threads);
/* Work counts of the last plan (for benchmarks): translations between
 * accepted pairs (M2L, two per far pair: cell-cell, cell-point, point-point
 * together) and near pairs (hf__fmm_near). */
size_t hf__fmm_m2l_count(const hf__fmm *f);
/* The far pairs of the last plan by kind (each gives two translations). */
void hf__fmm_far_counts(const hf__fmm *f, size_t *cell_cell, size_t *cell_point, size_t *point_point);
/* Cells of the last plan's tree (nodes holding >= 2 points). */
size_t hf__fmm_cells(const hf__fmm *f);
/* M2L of the far pairs by rotation (on != 0, the default, O(p^3)) or by the
 * direct O(p^4) sum (for comparisons); takes effect at the next eval. */
void hf__fmm_set_rotation(hf__fmm *f, int on);
/* Heap bytes held by the handle. */
size_t hf__fmm_bytes(const hf__fmm *f);

#endif
