/* Multipole (Galerkin / Cichocki et al. 1994) mobility of N equal spheres in
 * unbounded Stokes flow, truncated at multipole order L (no lubrication).
 * Internal API, never exported. Units: radius a = 1, viscosity mu = 1.
 *
 * Formulation (docs/multipole-core.md): real spherical harmonics; the unknowns
 * are the orthonormal vector-spherical-harmonic (VSH) coefficients of the
 * surface force density of every sphere (degrees n = 1..L, 3L(L+2) per sphere).
 * Galerkin projection with identical trial and test spaces gives a real
 * symmetric positive definite matrix G; the grand mobility is the Schur
 * complement of G onto the 6 force/torque-carrying directions per sphere. */
#ifndef HF_INTERNAL_GALERKIN_H
#define HF_INTERNAL_GALERKIN_H

#include <stddef.h>
#include "hydrofiber/common.h"

#define HF__MP_LMAX 16

typedef struct hf__mp hf__mp; /* per-handle workspace for one order L */

/* 1 <= L <= HF__MP_LMAX. *out is NULL on failure. */
int hf__mp_create(hf__mp **out, int L);
/* As hf__mp_create, but the coaxial blocks come directly from a quadrature with nq
 * nodes instead of their fitted polynomial form (tests only; nq <= 0: default). */
int hf__mp_create_nq(hf__mp **out, int L, int nq);
void hf__mp_destroy(hf__mp *mp);
int hf__mp_order(const hf__mp *mp);
/* Detail of the last failure (e.g. which pair overlaps); never NULL. */
const char *hf__mp_message(const hf__mp *mp);

/* Grand mobility of n spheres, centres x[3n]: 6n x 6n row-major, bead by bead
 * (U_i, Omega_i) against (F_i, T_i). */
int hf__mp_grand(hf__mp *mp, size_t n, const double *x, double *M);
/* 3n x 3n translational mobility of torque-free spheres (tt block of grand). */
int hf__mp_translational(hf__mp *mp, size_t n, const double *x, double *Mtt);
/* Velocities u[3n] of torque-free spheres under forces f[3n] (one solve). */
int hf__mp_apply(hf__mp *mp, size_t n, const double *x, const double *f, double *u);
/* The ten resistance scalars of an isolated pair at centre distance s computed
 * by this code at this L (inverse of its 12x12 mobility), Jeffrey-Onishi
 * normalisation, order X11A X12A Y11A Y12A Y11B Y12B X11C X12C Y11C Y12C.
 * Y^B convention: T_1 = 4 pi (Y11B E U_1 + Y12B E U_2), E v = v x e, e from 1 to 2. */
int hf__mp_pair_resistance(hf__mp *mp, double s, double out[10]);

/* ---- building blocks, shared between the galerkin*.c files and tests ---- */

/* Number of unknowns per sphere, 3L(L+2). */
size_t hf__mp_nunk(int L);
/* Local index of (degree n, real order m in -n..n, family f in 0..2).
 * m > 0: cos(m phi) harmonic, m < 0: sin(|m| phi), families f = Y, Psi, Phi
 * (force-density / test VSH) or P, D, R (Lamb modes). */
static inline size_t hf__mp_idx(int n, int m, int f) {
  return (size_t)(3 * (n * n - 1) + 3 * (m + n) + f);
}

/* Gauss-Legendre nodes/weights on [-1, 1] (Newton on P_n), n >= 1. */
void hf__mp_gauss_legendre(int n, double *x, double *w);

/* Recurrence coefficients of the normalised Legendre functions (no sqrt per call). */
typedef struct hf__mp_legtab {
  int L;
  double A[(HF__MP_LMAX + 1) * (HF__MP_LMAX + 1)], B[(HF__MP_LMAX + 1) * (HF__MP_LMAX + 1)];
  double dc[(HF__MP_LMAX + 1) * (HF__MP_LMAX + 1)], pmm[HF__MP_LMAX + 1], p1[HF__MP_LMAX + 1];
} hf__mp_legtab;
void hf__mp_legtab_init(hf__mp_legtab *t, int L);

/* Orthonormal real Legendre factors Pt[n][m] (= sqrt(2) Pbar_n^m for m >= 1, no
 * Condon-Shortley phase), dPt/dtheta and m Pt / sin(theta), n, m <= L, at
 * x = cos(theta), y = sin(theta) > 0. Arrays of (L+1)^2 entries, index n*(L+1)+m. */
void hf__mp_legendre(const hf__mp_legtab *t, double x, double y, double *P, double *dP, double *mPs);
/* Real orthonormal harmonics Y_{n,m}(u) for all n <= L at the unit vector u,
 * stored at n*n + (m + n) (n = 0..L, m = -n..n); pole-safe. */
void hf__mp_ylm_real(const hf__mp_legtab *t, const double u[3], double *Y);
/* The same for degrees n <= nmax <= t->L only. */
void hf__mp_ylm_real_n(const hf__mp_legtab *t, int nmax, const double u[3], double *Y);

/* Radial factors of the exterior Lamb modes of degree n at rho (Lamb's general solution):
 * ab[0..1] = A_P, B_P; ab[2..3] = A_D, B_D; ab[4] = C_R. */
void hf__mp_lamb_radial(int n, double rho, double ab[5]);
/* Map of degree n: raw force-density VSH coefficients (f^Y, f^Psi, f^Phi) -> Lamb
 * coefficients (s^P, s^D, s^R), 3x3 row-major (single-layer jump conditions). */
void hf__mp_force_to_lamb(int n, double C[9]);

/* Rotation Q (row-major 3x3, orthogonal, det +1) with Q e = e_z for a unit e. */
void hf__mp_frame(const double e[3], double Q[9]);

/* Wigner matrices of real harmonics (n = 1 from Q, n >= 2 by interpolation at
 * 2n+1 fixed points, equivalent to the exact quadrature over the sphere): D[n] is
 * (2n+1)^2 row-major at offset sum_{k<n} (2k+1)^2 (n = 1..L, offset of n = 1 is 0),
 * D_n[m][m'] = integral Y_nm(u) Y_nm'(Q^T u) dOmega. */
size_t hf__mp_wigner_size(int L);
int hf__mp_wigner(hf__mp *mp, const double Q[9], double *D);

/* Pair block G_ij (tests on sphere i, force-density basis functions on sphere j)
 * for R_i - R_j = dist * e, N_L x N_L row-major, in the unknown basis of the
 * Galerkin matrix: per (n, m) the orthonormal force-density VSH
 * f = 0: Yhat, 1: Psihat = Psi/sqrt(n(n+1)), 2: Phihat, except at n = 1 where
 * (f0, f1) = (g, h), g = (Yhat + sqrt2 Psihat)/sqrt3 (carries force),
 * h = (sqrt2 Yhat - Psihat)/sqrt3 (force free). Entry = integral over sphere i of
 * (test function) . (velocity of the unit density on sphere j), mu = 1. */
int hf__mp_pair_block(hf__mp *mp, double dist, const double e[3], double *G);
/* Self block of degree n in the same basis: 3x3 row-major (m independent). */
void hf__mp_self_block(int n, double S[9]);

#endif
