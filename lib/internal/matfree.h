/* Matrix-free Galerkin multipole mobility (order L) with an optional
 * lubrication correction, for clouds too large for the dense path
 * (docs/matrix-free.md). Internal API, never exported. Units a = 1, mu = 1.
 *
 * Same model and answers as the dense path (internal/galerkin.h plus the
 * superposition of lib/mobility/multipole.c), but the Galerkin matrix G is
 * applied pair by pair through the rotated coaxial blocks (D^T K D, the
 * machinery of galerkin_coax.c), never assembled:
 *  - no lubrication pairs: preconditioned CG on the SPD block G_hh;
 *  - with lubrication pairs (12x12 friction corrections Delta, computed by the
 *    caller): one right-preconditioned GMRES loop on the unknowns (c_h, V),
 *    the densities and the rigid velocities, with the multipole force
 *    q = F - Delta V: (G [c_h; d q])_h = 0, V = d (G [c_h; d q])_g, the
 *    same solution as (I + M_L Delta) V = M_L (F, 0) without forming M_L or
 *    nesting a solve.
 * Preconditioner: the exact system of clusters of near beads (fibers), dense
 * Cholesky (CG) or LU (GMRES) per cluster.
 * Lifecycle: create (per order), prepare (per configuration: pair data,
 * clusters, factors), apply (per force vector; warm-started), destroy.
 * A handle must not be used by two threads at once; there is no global state.
 * With hf__mf_set_threads > 1 (OpenMP builds) the handle runs its own team. */
#ifndef HF_INTERNAL_MATFREE_H
#define HF_INTERNAL_MATFREE_H

#include <stddef.h>

typedef struct hf__mf hf__mf;

/* Defaults: relative residual of the Krylov solve, and the memory allowed for
 * stored per-pair data (above it the pair data are recomputed every product). */
#define HF__MF_TOL 1e-8
#define HF__MF_MEMORY ((size_t)768 << 20)
/* Beads closer than this (radii) are put in one preconditioner cluster, at
 * most HF__MF_CLUSTER beads a cluster. */
#define HF__MF_CLUSTER_DIST 2.5
#define HF__MF_CLUSTER 8
/* The pair tiling of the G product: blocks of at least HF__MF_TILE beads, at
 * most HF__MF_BLOCKS blocks (fixed by n: the summation order, hence the result,
 * must not depend on the thread count). Tile buffers: about
 * HF__MF_BLOCKS x 45 x 4 bytes a bead at L = 3 (12 MB at 1 024 beads). */
#define HF__MF_TILE 16
#define HF__MF_BLOCKS 128
/* Largest thread count accepted. */
#define HF__MF_MAX_THREADS 256
/* GMRES restart length. */
#define HF__MF_RESTART 40

int hf__mf_create(hf__mf **out, int L);
void hf__mf_destroy(hf__mf *mf);
/* Detail of the last failure; never NULL. */
const char *hf__mf_message(const hf__mf *mf);
/* Relative residual tolerance of the solve, in (0, 1). */
int hf__mf_set_tolerance(hf__mf *mf, double tol);
/* Threads for the pair loops (prepare's pair data, every G product), 1..
 * HF__MF_MAX_THREADS; 1 by default. Results are bit for bit the same for any
 * count. Without OpenMP the loops run on the calling thread whatever the count. */
int hf__mf_set_threads(hf__mf *mf, int threads);
int hf__mf_threads(const hf__mf *mf);
/* Far field (docs/matrix-free.md "Far field"). EXACT: every pair through its
 * rotated coaxial block (O(n^2) a product). FMM: the pairs the FMM's dual tree
 * traversal leaves near exactly, all others through four Laplace expansions
 * a sphere (internal/galerkin_far.h, internal/laplace.h), order chosen from
 * tol (0: the solver tolerance). AUTO (default): FMM from HF__MF_FMM_MIN
 * spheres. Takes effect at the next prepare (which then plans again even
 * for the same configuration), as does a new solver tolerance when tol is 0. */
enum { HF__MF_FAR_AUTO = 0, HF__MF_FAR_EXACT = 1, HF__MF_FAR_FMM = 2 };
#define HF__MF_FMM_MIN 600
/* Acceptance parameter and leaf size of the FMM's tree (measured optimum of
 * near pairs against translations at L = 3 with relaxed GMRES,
 * docs/matrix-free.md), the constant of its error model (far_order in
 * galerkin_matfree.c), its largest order, and the far-field tolerance per
 * solver tolerance when none is set (the velocities' error is about a tenth
 * of the product's). */
#define HF__MF_FMM_THETA 0.5
#define HF__MF_FMM_LEAF 6
#define HF__MF_FMM_C 0.072 /* the largest measured (leaves of 8); up to 0.05 at leaves of 6 */
#define HF__MF_FMM_PMAX 30
#define HF__MF_FAR_PER_SOLVER 50.0
/* Relaxed GMRES: iteration j's product may carry a far-field error of
 * HF__MF_RELAX x the Krylov tolerance x ||b|| / ||r_j||, or the far-field
 * tolerance where that is larger (early iterations); measured: no
 * extra iteration and no failed true-residual check on the 1 024-bead cloud
 * at 0.3, one restart at 1 (docs/matrix-free.md "Relaxed products"). */
#define HF__MF_RELAX 0.3
int hf__mf_set_far(hf__mf *mf, int mode, double tol);
/* 1 if the last prepare chose the FMM; its order (0 without); the pairs
 * applied exactly (all of them without the FMM). */
int hf__mf_far_used(const hf__mf *mf);
int hf__mf_far_order(const hf__mf *mf);
size_t hf__mf_near_pairs(const hf__mf *mf);
size_t hf__mf_far_m2l(const hf__mf *mf); /* the FMM's cell-cell translations (0 without) */
/* Cap in bytes for stored pair data (0: always recompute). */
void hf__mf_set_memory(hf__mf *mf, size_t bytes);

/* Set the configuration: n centres x[3n] (radius 1, no two closer than 2:
 * HF_EDOMAIN otherwise) and the lubrication corrections: npairs pairs
 * (pi[k] < pj[k]) with 12x12 row-major blocks delta[144 k] (rows and columns
 * (U_i, Omega_i, U_j, Omega_j) x (F_i, T_i, F_j, T_j) in friction form).
 * npairs = 0: no correction. Copies what it needs. */
int hf__mf_prepare(hf__mf *mf, size_t n, const double *x, size_t npairs, const size_t *pi, const size_t *pj,
                   const double *delta);
/* Torque-free velocities u[3n] under forces f[3n] for the prepared configuration.
 * Starts from the previous solution when the configuration size is unchanged. */
int hf__mf_apply(hf__mf *mf, const double *f, double *u);
/* Grand mobility's apply: velocities and angular velocities uw[6n] (U_i,
 * Omega_i) under forces and torques ft[6n] (F_i, T_i). */
int hf__mf_apply_grand(hf__mf *mf, const double *ft, double *uw);
/* Drop the warm start (the next apply starts from zero). */
void hf__mf_reset(hf__mf *mf);

/* Statistics of the last apply / prepare. */
int hf__mf_iterations(const hf__mf *mf);
double hf__mf_residual(const hf__mf *mf);
/* G products of the last apply: all of them, and those with a relaxed
 * (lower-order) far field. */
int hf__mf_products(const hf__mf *mf, int *relaxed);
size_t hf__mf_bytes(const hf__mf *mf);     /* heap held by the handle */
int hf__mf_stored(const hf__mf *mf);       /* 1 if all pair data are stored (else the first ones that fit) */
size_t hf__mf_clusters(const hf__mf *mf);  /* number of preconditioner clusters */

/* Building block (tests): t = G c for the prepared configuration, c and t of
 * length n N_L in the unknown order of hf__mp_idx per bead. */
int hf__mf_galerkin_apply(hf__mf *mf, const double *c, double *t);

#endif
