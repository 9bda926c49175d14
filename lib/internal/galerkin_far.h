/* Exact maps between the Galerkin unknowns of one sphere and four Laplace
 * expansions, for the fast multipole far field of the matrix-free product
 * (docs/galerkin-far.md). Internal API, never exported.
 *
 * The velocity of a surface force density f on a sphere is
 *   u = (1/(8 pi)) [phi - x_j grad phi_j + grad psi],
 *   phi_k(x) = int f_k(y) / |x - y| dS_y,  psi(x) = int (y . f(y)) / |x - y| dS_y,
 * with x and y in the caller's (absolute) coordinates. The four harmonic
 * potentials (phi_1, phi_2, phi_3, psi) are stored one after the other, each
 * an expansion of hf__lap_ncoef(order) coefficients (lib/internal/laplace.h).
 *  - source: the NL = 3L(L+2) coefficients c (hf__mp_idx order, the basis of
 *    hf__mp_pair_block) of a sphere centred at C -> the four multipole
 *    expansions about C, order ps = L + 1 (exact: the Cartesian components
 *    of the density have harmonic degrees <= L + 1);
 *  - target: the four local expansions about a sphere's centre C, order
 *    pt = L + 1 -> the NL test integrals t_k = int b_k . u dS over that sphere
 *    (exact for any harmonic potentials: the velocity of a local term of
 *    order l has vector-harmonic degrees >= l - 1 only, orthogonal to the
 *    test space of degrees <= L once l > L + 1).
 * Hence t = target(m2l(source(c))) is the pair block G_ij c exactly (up to
 * rounding). A handle is immutable after creation: any number of threads may
 * use one at once. No global state. */
#ifndef HF_INTERNAL_GALERKIN_FAR_H
#define HF_INTERNAL_GALERKIN_FAR_H

#include <stddef.h>

typedef struct hf__gfar hf__gfar;

/* 1 <= L <= HF__MP_LMAX; HF_OK, HF_EINVAL, HF_ENOMEM (then *out = NULL).
 * Builds the maps by a quadrature: 0.4 ms at L = 3, 0.5 s at L = 16. */
int hf__gfar_create(hf__gfar **out, int L);
/* As hf__gfar_create with other expansion orders 0 <= ps, pt <= HF__LAP_PMAX
 * (tests: lower orders are not exact). */
int hf__gfar_create_orders(hf__gfar **out, int L, int ps, int pt);
void hf__gfar_destroy(hf__gfar *g);
int hf__gfar_order(const hf__gfar *g); /* L */
int hf__gfar_ps(const hf__gfar *g);
int hf__gfar_pt(const hf__gfar *g);
/* Floating-point operations of one source plus one target call. */
size_t hf__gfar_flops(const hf__gfar *g);

/* M (4 x hf__lap_ncoef(ps), overwritten) = multipole expansions about C of
 * phi_1..3 and psi of the density with coefficients c[NL] on the sphere at C. */
void hf__gfar_source(const hf__gfar *g, const double *c, const double C[3], double *M);
/* t[NL] += the test integrals over the sphere at C of the velocity whose four
 * potentials have the local expansions Lc (4 x hf__lap_ncoef(pt)) about C. */
void hf__gfar_target(const hf__gfar *g, const double *Lc, const double C[3], double *t);

#endif
