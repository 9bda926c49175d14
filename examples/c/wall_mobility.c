/* A fiber settling onto a no-slip plane wall, written entirely outside the
 * library through its plug-in points:
 *
 *  - a mobility evaluator (hydrofiber/evaluator.h): Rotne–Prager–Blake, the
 *    Rotne–Prager tensor with the wall corrections of Swan & Brady,
 *    "Simulation of hydrodynamically interacting particles near a no-slip
 *    boundary", Phys. Fluids 19, 113306 (2007), kept positive definite for
 *    beads that come closer to the wall than their radius (the known trap of
 *    this tensor): such a bead is evaluated at height a and its rows and
 *    columns are scaled by z/a (the regularisation of Usabiaga et al.,
 *    J. Comput. Phys. 2016), so M = B M(a-shifted) B stays symmetric positive
 *    definite above the wall. Overlapping beads (centre distance < 2a) are
 *    refused (HF_EDOMAIN, as by the multipole model): there the tensor with
 *    the wall terms can be indefinite (check 4 counts how often);
 *  - a user potential with its Jacobian (hf_system_add_potential()): the
 *    wall's steric repulsion U = F0 lam sum exp(-(z - a)/lam), which the
 *    stiff stepper ros34pw2 then treats implicitly.
 *
 * The program checks what it prints, and exits with status 1 if a check fails:
 *  1. the single-sphere mobilities against the expansions in x = a/h of the
 *     exact wall mobilities (Faxen, parallel: 1 - 9/16 x + 1/8 x^3 - 45/256 x^4
 *     - 1/16 x^5; Lorentz/Brenner, normal: 1 - 9/8 x + 1/2 x^3 - 57/100 x^4
 *     + 1/5 x^5): the tensor reproduces the orders x^0..x^3 exactly, its error
 *     starts at x^4 with the coefficients 45/256 and 57/100;
 *  2. Blake's far field: two beads at height h, a distance rho apart, have a
 *     pair mobility that decays as rho^-3 along their line, 12 h^2/(8 pi eta
 *     rho^3) = 9 a h^2 / rho^3 in units of 1/(6 pi eta a) (the far field of
 *     Blake's 1971 image system), not as rho^-1: the wall screens the Stokeslet;
 *  3. far from the wall the pair mobility is the free Rotne–Prager one;
 *  4. positive definiteness (Cholesky) over random configurations of
 *     non-overlapping beads, many of them closer to the wall than a;
 *  5. a fiber of the paper's material settling onto the wall: with the
 *     repulsion's Jacobian the accepted step at rest does not depend on the
 *     stiffness F0/lam; without it (forces only) the steps shrink with it.
 *
 * Units: the paper's (d = 2a = 1, pi eta = 1, fiber weight 1). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <hydrofiber.h>

#define PI 3.14159265358979323846

static int failures = 0;

static void check(int ok, const char *what) {
  printf("  [%s] %s\n", ok ? "ok" : "FAILED", what);
  if (!ok) failures++;
}

/* ---------------- the Rotne–Prager–Blake evaluator ---------------- */

typedef struct rpb {
  double a, mu0; /* radius, 1/(6 pi eta a) */
} rpb;

/* Free Rotne–Prager block (in units of mu0) for centre difference r, with the
 * overlap form for |r| < 2a. */
static void rp_block(const double *r, double a, double B[9]) {
  const double d = sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
  double ci, cr;
  if (d >= 2.0 * a) {
    ci = 0.75 * a / d + 0.5 * a * a * a / (d * d * d);
    cr = 0.75 * a / d - 1.5 * a * a * a / (d * d * d);
  } else {
    ci = 1.0 - 9.0 * d / (32.0 * a);
    cr = 3.0 * d / (32.0 * a);
  }
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) B[3 * i + j] = (i == j ? ci : 0.0) + (d > 0.0 ? cr * (r[i] * r[j]) / (d * d) : 0.0); /* exactly symmetric */
}

/* Wall correction of the pair block (velocity of bead i per force on bead j),
 * in units of mu0, from the image of bead j: R = (x_i - x_j, y_i - y_j,
 * z_i + z_j)/a (Swan & Brady 2007, appendix C). */
static void wall_pair(const double *xi, const double *xj, double a, double W[9]) {
  const double R[3] = {(xi[0] - xj[0]) / a, (xi[1] - xj[1]) / a, (xi[2] + xj[2]) / a};
  const double Rn = sqrt(R[0] * R[0] + R[1] * R[1] + R[2] * R[2]);
  const double e[3] = {R[0] / Rn, R[1] / Rn, R[2] / Rn}, ez = e[2], ez2 = ez * ez;
  const double hh = xj[2] / (xi[2] + xj[2]); /* h_j / (a R_z) */
  const double R3 = Rn * Rn * Rn, R5 = R3 * Rn * Rn;
  const double c_ee = -0.25 * (3.0 * (1.0 - 6.0 * hh * (1.0 - hh) * ez2) / Rn - 6.0 * (1.0 - 5.0 * ez2) / R3 +
                               10.0 * (1.0 - 7.0 * ez2) / R5);
  const double c_id = -0.25 * (3.0 * (1.0 + 2.0 * hh * (1.0 - hh) * ez2) / Rn + 2.0 * (1.0 - 3.0 * ez2) / R3 -
                               2.0 * (2.0 - 5.0 * ez2) / R5);
  const double c_ez = 0.5 * (3.0 * hh * (1.0 - 6.0 * (1.0 - hh) * ez2) / Rn - 6.0 * (1.0 - 5.0 * ez2) / R3 +
                             10.0 * (2.0 - 7.0 * ez2) / R5);
  const double c_ze = 0.5 * (3.0 * hh / Rn - 10.0 / R5);
  const double c_zz = -(3.0 * hh * hh * ez2 / Rn + 3.0 * ez2 / R3 + (2.0 - 15.0 * ez2) / R5);
  for (int p = 0; p < 3; p++)
    for (int q = 0; q < 3; q++) {
      double w = c_ee * e[p] * e[q] + (p == q ? c_id : 0.0);
      if (q == 2) w += c_ez * e[p] * ez; /* e (ez e_z)^T */
      if (p == 2) w += c_ze * ez * e[q]; /* (ez e_z) e^T */
      if (p == 2 && q == 2) w += c_zz;   /* e_z e_z^T */
      W[3 * p + q] = w;
    }
}

/* Wall correction of a bead's own block at height h (units of mu0):
 * parallel -(9/h - 2/h^3 + 1/h^5)/16, normal -(9/h - 4/h^3 + 1/h^5)/8, h in radii. */
static void wall_self(double h, double S[3]) {
  const double x = 1.0 / h, x3 = x * x * x, x5 = x3 * x * x;
  S[0] = S[1] = -(9.0 * x - 2.0 * x3 + x5) / 16.0;
  S[2] = -(9.0 * x - 4.0 * x3 + x5) / 8.0;
}

/* The dense 3n x 3n mobility, regularised below z = a (no overlap check). */
static int rpb_fill(hf_mobility *m, const rpb *p, size_t n, const double *x, double *mat) {
  const double a = p->a;
  const size_t ld = 3 * n;
  double *xs = malloc(3 * n * sizeof *xs), *damp = malloc(n * sizeof *damp);
  if (xs == NULL || damp == NULL) {
    free(xs);
    free(damp);
    return hf_mobility_set_error(m, HF_ENOMEM, "rpb: out of memory");
  }
  for (size_t i = 0; i < n; i++) {
    const double z = x[3 * i + 2];
    if (!(z > 0.0)) {
      free(xs);
      free(damp);
      char msg[128];
      snprintf(msg, sizeof msg, "rpb: bead %zu is at or below the wall (z = %.17g)", i, z);
      return hf_mobility_set_error(m, HF_EDOMAIN, msg);
    }
    memcpy(xs + 3 * i, x + 3 * i, 3 * sizeof *x);
    if (z < a) xs[3 * i + 2] = a; /* evaluated at height a ... */
    damp[i] = z < a ? z / a : 1.0; /* ... and scaled by z/a: B M B */
  }
  for (size_t i = 0; i < n; i++)
    for (size_t j = 0; j < n; j++) {
      double B[9] = {0}, W[9];
      if (i == j) {
        double S[3];
        wall_self(xs[3 * i + 2] / a, S);
        for (int k = 0; k < 3; k++) B[4 * k] = 1.0 + S[k];
      } else {
        const double r[3] = {xs[3 * i] - xs[3 * j], xs[3 * i + 1] - xs[3 * j + 1], xs[3 * i + 2] - xs[3 * j + 2]};
        rp_block(r, a, B);
        if (i < j) wall_pair(xs + 3 * i, xs + 3 * j, a, W);
        else { /* the transpose of the (j, i) block: the matrix is symmetric */
          double Wt[9];
          wall_pair(xs + 3 * j, xs + 3 * i, a, Wt);
          for (int r0 = 0; r0 < 3; r0++)
            for (int c0 = 0; c0 < 3; c0++) W[3 * r0 + c0] = Wt[3 * c0 + r0];
        }
        for (int k = 0; k < 9; k++) B[k] += W[k];
      }
      const double s = p->mu0 * (damp[i] * damp[j]); /* the same product for (i, j) and (j, i) */
      for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++) mat[(3 * i + r) * ld + 3 * j + c] = s * B[3 * r + c];
    }
  free(xs);
  free(damp);
  return HF_OK;
}

/* The index of a bead overlapping another (centre distance < 2a), or n. */
static size_t overlapping(size_t n, const double *x, double a, size_t *other) {
  for (size_t i = 0; i < n; i++)
    for (size_t j = i + 1; j < n; j++) {
      const double d[3] = {x[3 * i] - x[3 * j], x[3 * i + 1] - x[3 * j + 1], x[3 * i + 2] - x[3 * j + 2]};
      if (d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < 4.0 * a * a) {
        *other = j;
        return i;
      }
    }
  return n;
}

static int rpb_matrix(hf_mobility *m, void *impl, size_t n, const double *x, double *mat) {
  const rpb *p = impl;
  size_t j;
  const size_t i = overlapping(n, x, p->a, &j);
  if (i < n) {
    char msg[160];
    snprintf(msg, sizeof msg, "rpb: beads %zu and %zu overlap (the wall-corrected tensor needs r >= 2a)", i, j);
    return hf_mobility_set_error(m, HF_EDOMAIN, msg);
  }
  return rpb_fill(m, p, n, x, mat);
}

static int rpb_apply(hf_mobility *m, void *impl, size_t n, const double *x, const double *f, double *u) {
  double *mat = malloc(9 * n * n * sizeof *mat);
  if (mat == NULL) return hf_mobility_set_error(m, HF_ENOMEM, "rpb: out of memory");
  int rc = rpb_matrix(m, impl, n, x, mat);
  for (size_t r = 0; r < 3 * n && rc == HF_OK; r++) {
    double s = 0.0;
    for (size_t c = 0; c < 3 * n; c++) s += mat[r * 3 * n + c] * f[c];
    u[r] = s;
  }
  free(mat);
  return rc;
}

static hf_mobility *make_rpb(double a, double eta) {
  rpb *p = malloc(sizeof *p);
  if (p == NULL) return NULL;
  p->a = a;
  p->mu0 = 1.0 / (6.0 * PI * eta * a);
  /* not translation invariant (the wall): the stepper passes absolute positions */
  const hf_mobility_ops ops = {HF_MOBILITY_OPS_VERSION, sizeof ops, "rotne-prager-blake", 0, rpb_apply, rpb_matrix,
                               NULL, NULL, free};
  hf_mobility *m = NULL;
  char err[256];
  if (hf_mobility_create_custom_ex(&m, &ops, p, a, eta, err, sizeof err) != HF_OK) {
    fprintf(stderr, "rpb: %s\n", err);
    free(p);
    return NULL;
  }
  return m;
}

/* ---------------- the wall's steric repulsion ---------------- */

typedef struct steric {
  double F0, lam;
} steric;

static int steric_forces(hf_system *sys, void *impl, size_t n, const double *x, double *f, double *U) {
  const steric *w = impl;
  const double a = hf_system_radius(sys);
  double e = 0.0;
  for (size_t i = 0; i < n; i++) {
    const double q = exp(-(x[3 * i + 2] - a) / w->lam);
    if (f) f[3 * i + 2] += w->F0 * q;
    e += w->F0 * w->lam * q;
  }
  if (U) *U += e;
  return isfinite(e) ? HF_OK : hf_system_set_error(sys, HF_EDOMAIN, "steric: a bead went through the wall");
}

/* dF/dx: only dFz_i/dz_i = -(F0/lam) exp(-(z_i - a)/lam). */
static int steric_jacobian(hf_system *sys, void *impl, size_t n, const double *x, double *J) {
  const steric *w = impl;
  const double a = hf_system_radius(sys);
  for (size_t i = 0; i < n; i++)
    J[(3 * i + 2) * 3 * n + 3 * i + 2] += -w->F0 / w->lam * exp(-(x[3 * i + 2] - a) / w->lam);
  return HF_OK;
}

static int steric_jvp(hf_system *sys, void *impl, size_t n, const double *x, const double *v, double *Jv) {
  const steric *w = impl;
  const double a = hf_system_radius(sys);
  for (size_t i = 0; i < n; i++) Jv[3 * i + 2] += -w->F0 / w->lam * exp(-(x[3 * i + 2] - a) / w->lam) * v[3 * i + 2];
  return HF_OK;
}

/* ---------------- the checks ---------------- */

/* One bead at height h (radii): the (xx, zz) entries of its mobility / mu0. */
static int self_mobility(hf_mobility *m, double h, double *par, double *nor) {
  const double a = hf_mobility_radius(m), mu0 = 1.0 / (6.0 * PI * hf_mobility_viscosity(m) * a);
  const double x[3] = {0.0, 0.0, h * a};
  double M[9];
  int rc = hf_mobility_matrix(m, 1, x, M);
  *par = M[0] / mu0;
  *nor = M[8] / mu0;
  return rc;
}

static double faxen(double x) { return 1 - 9.0 / 16 * x + x * x * x / 8 - 45.0 / 256 * pow(x, 4) - pow(x, 5) / 16; }
static double lorentz(double x) { return 1 - 9.0 / 8 * x + x * x * x / 2 - 0.57 * pow(x, 4) + 0.2 * pow(x, 5); }

static void check_wall_expansions(hf_mobility *m) {
  printf("1. single sphere at height h, x = a/h: error against the wall expansions\n");
  printf("   %8s %14s %14s %14s %14s\n", "x", "par - Faxen", "(..)/x^4", "nor - Lorentz", "(..)/x^4");
  double ep[2], en[2];
  const double xs[2] = {0.02, 0.01};
  for (int k = 0; k < 2; k++) {
    double par, nor;
    if (self_mobility(m, 1.0 / xs[k], &par, &nor) != HF_OK) {
      check(0, "self mobility evaluated");
      return;
    }
    ep[k] = par - faxen(xs[k]);
    en[k] = nor - lorentz(xs[k]);
    printf("   %8.3f %14.6e %14.8f %14.6e %14.8f\n", xs[k], ep[k], ep[k] / pow(xs[k], 4), en[k], en[k] / pow(xs[k], 4));
  }
  const double pp = log2(ep[0] / ep[1]), pn = log2(en[0] / en[1]);
  printf("   leading order of the error: parallel %.4f, normal %.4f (orders x^0..x^3 reproduced)\n", pp, pn);
  check(fabs(pp - 4.0) < 1e-6 && fabs(pn - 4.0) < 0.02, "the error starts at x^4 in both directions");
  /* the parallel error is exactly the missing Faxen term, the normal one the Lorentz terms */
  check(fabs(ep[1] / pow(xs[1], 4) - 45.0 / 256) < 1e-6, "parallel: error / x^4 = 45/256 (the x^5 term is Faxen's)");
  check(fabs(en[1] / pow(xs[1], 4) - 0.57) < 0.01, "normal: error / x^4 -> 57/100");
  /* no sign change nor loss of definiteness of the self term down to the wall */
  double par, nor, pmin = 1, nmin = 1;
  for (double h = 1.0; h < 20.0; h *= 1.1) {
    self_mobility(m, h, &par, &nor);
    pmin = fmin(pmin, par);
    nmin = fmin(nmin, nor);
  }
  printf("   smallest self mobilities for h >= a: parallel %.4f, normal %.4f\n", pmin, nmin);
  check(pmin > 0.0 && nmin > 0.0, "positive self mobilities down to contact");
}

static void check_far_fields(hf_mobility *m) {
  printf("2./3. pair mobility far along the wall (Blake) and far from the wall (free Rotne-Prager)\n");
  const double a = hf_mobility_radius(m), mu0 = 1.0 / (6.0 * PI * hf_mobility_viscosity(m) * a);
  const double h = 10.0 * a;
  double M[36];
  printf("   %10s %16s %16s %16s\n", "rho/a", "rho^3 Mxx/(a h^2)", "rho^3 Myy/(..)", "rho^3 Mzz/(..)");
  double last = 0.0, lyy = 0.0, lzz = 0.0;
  for (double rho = 1e3 * a; rho <= 1.01e5 * a; rho *= 10.0) {
    const double x[6] = {0, 0, h, rho, 0, h};
    hf_mobility_matrix(m, 2, x, M);
    const double s = rho * rho * rho / (a * h * h) / mu0;
    last = M[3] * s;        /* row 0 (x of bead 0), column 3 (x of bead 1) */
    lyy = M[6 + 4] * s;     /* row 1, column 4 */
    lzz = M[2 * 6 + 5] * s; /* row 2, column 5 */
    printf("   %10.0f %16.8f %16.3e %16.3e\n", rho / a, last, lyy, lzz);
  }
  check(fabs(last - 9.0) < 1e-5 * 9.0, "along the line: 9 a h^2 / rho^3 (Blake's far field), not 1/rho");
  check(fabs(lyy) < 1e-2 && fabs(lzz) < 1e-2, "across the line and normal to the wall: faster than rho^-3");
  /* far from the wall: free Rotne–Prager */
  hf_mobility *rp = NULL;
  hf_mobility_create(&rp, "rp", a, hf_mobility_viscosity(m));
  double worst = 0.0;
  for (double H = 1e2; H <= 1e6; H *= 100.0) {
    const double x[6] = {0, 0, H * a, 1.3 * a, 2.1 * a, H * a + 0.7 * a};
    double F[36];
    hf_mobility_matrix(m, 2, x, M);
    hf_mobility_matrix(rp, 2, x, F);
    worst = 0.0;
    for (int i = 0; i < 36; i++) worst = fmax(worst, fabs(M[i] - F[i]) / mu0);
    printf("   height %8.0e a: |M - M_rp| / mu0 = %.3e (the wall's 9/16 a/h = %.3e)\n", H, worst, 9.0 / 16.0 / H);
  }
  check(worst < 1e-5, "far from the wall the pair mobility is free Rotne-Prager (error ~ a/h)");
  hf_mobility_destroy(&rp);
}

static unsigned long long seed = 88172645463325252ULL;
static double uniform(void) {
  seed ^= seed << 13;
  seed ^= seed >> 7;
  seed ^= seed << 17;
  return (double)(seed >> 11) * (1.0 / 9007199254740992.0);
}

static int cholesky(double *A, size_t n) {
  for (size_t j = 0; j < n; j++) {
    double d = A[j * n + j];
    for (size_t k = 0; k < j; k++) d -= A[j * n + k] * A[j * n + k];
    if (!(d > 0.0)) return 0;
    d = sqrt(d);
    A[j * n + j] = d;
    for (size_t i = j + 1; i < n; i++) {
      double s = A[i * n + j];
      for (size_t k = 0; k < j; k++) s -= A[i * n + k] * A[j * n + k];
      A[i * n + j] = s / d;
    }
  }
  return 1;
}

/* n beads in a box of side `box` radii, heights a (zlo .. zhi); with
 * separate = 1 redrawn until no two overlap. 0 if that failed. */
static int random_beads(double *x, size_t n, double a, double box, double zlo, double zhi, int separate) {
  for (size_t i = 0; i < n; i++) {
    int placed = 0;
    for (int tries = 0; tries < 10000 && !placed; tries++) {
      x[3 * i] = box * a * uniform();
      x[3 * i + 1] = box * a * uniform();
      x[3 * i + 2] = a * (zlo + (zhi - zlo) * uniform());
      size_t other;
      placed = !separate || overlapping(i + 1, x, a, &other) == i + 1;
    }
    if (!placed) return 0;
  }
  return 1;
}

static void check_positive_definite(hf_mobility *m) {
  printf("4. positive definiteness over random configurations (Cholesky)\n");
  enum { N = 12, TRIALS = 4000 };
  const double a = hf_mobility_radius(m);
  static double M[9 * N * N];
  double x[3 * N];
  int spd = 0, symmetric = 1, below = 0, shifted_close = 0, made = 0;
  for (int t = 0; t < TRIALS; t++) {
    /* a layer on the wall (heights 0.05a .. 1.5a) or a thicker one (.. 3a) */
    if (!random_beads(x, N, a, 8.0, 0.05, t % 2 ? 1.5 : 3.0, 1)) continue;
    made++;
    for (int i = 0; i < N; i++) {
      below += x[3 * i + 2] < a;
      for (int j = i + 1; j < N; j++) { /* pairs the shift to z = a brings closer than 2a */
        const double dz = fmax(x[3 * i + 2], a) - fmax(x[3 * j + 2], a);
        shifted_close += hypot(hypot(x[3 * i] - x[3 * j], x[3 * i + 1] - x[3 * j + 1]), dz) < 2 * a;
      }
    }
    if (hf_mobility_matrix(m, N, x, M) != HF_OK) continue;
    for (int r = 0; r < 3 * N; r++)
      for (int c = 0; c < r; c++)
        if (M[r * 3 * N + c] != M[c * 3 * N + r]) symmetric = 0;
    spd += cholesky(M, 3 * N);
  }
  printf("   %d of %d configurations of %d beads positive definite (%d beads below z = a, %d pairs closer than 2a\n"
         "   once shifted to z = a)\n", spd, made, N, below, shifted_close);
  check(made == TRIALS, "the random configurations were drawn");
  check(symmetric, "the matrix is exactly symmetric");
  check(spd == made, "positive definite in every configuration");
  /* the traps the evaluator avoids */
  double S[3];
  wall_self(0.3, S);
  printf("   without the regularisation, the self mobility at z = 0.3 a: parallel %.3f, normal %.3f (x mu0)\n", 1 + S[0],
         1 + S[2]);
  check(1 + S[2] < 0.0, "(the plain tensor is indefinite below z = a: the regularisation is needed)");
  rpb p = {a, 1.0 / (6.0 * PI * hf_mobility_viscosity(m) * a)};
  int indefinite = 0;
  for (int t = 0; t < 1000; t++) {
    random_beads(x, N, a, 2.0, 0.05, 1.5, 0); /* dense clusters, overlaps allowed */
    rpb_fill(m, &p, N, x, M);
    indefinite += !cholesky(M, 3 * N);
  }
  const double xo[6] = {0, 0, 2 * a, 1.5 * a, 0, 2 * a}, fo[6] = {0, 0, 1, 0, 0, 1};
  double uo[6];
  const char *msg = "";
  const int rc = hf_mobility_apply(m, 2, xo, fo, uo);
  hf_mobility_last_error(m, &msg);
  printf("   with overlapping beads allowed, %d of 1000 dense clusters would be indefinite; the evaluator\n"
         "   refuses overlaps: \"%s\"\n", indefinite, msg);
  check(rc == HF_EDOMAIN, "overlapping beads are refused with HF_EDOMAIN");
}

/* ---------------- the fiber settling onto the wall ---------------- */

typedef struct rest_stats {
  double mean_dt, z_min;
  size_t steps, rejected, total; /* at rest; over the whole run */
  int rc;
} rest_stats;

/* A 5-bead fiber of the paper's material falls from 1.5 d onto the wall
 * (RPB hydrodynamics, steric repulsion F0 = fiber weight, range lam); the
 * accepted steps are measured at rest, over t in [150, 250]. */
static rest_stats settle(double lam, int with_jacobian) {
  rest_stats out = {0, 0, 0, 0, 0, HF_OK};
  hf_system *sys = NULL;
  hf_stepper *st = NULL;
  const double c[3] = {0.0, 0.0, 1.5}, g[3] = {0.0, 0.0, -0.2};
  hf_system_create(&sys);
  hf_system_add_straight_fiber(sys, c, 80.0 * PI / 180.0, 0.0, 5, 1.01);
  hf_system_add_fene(sys, 14.544, 1.01, 0.01);
  hf_system_add_bending(sys, 0.91809, 1.01);
  hf_system_add_constant_force(sys, g);
  steric w = {1.0, lam};
  const hf_potential_ops ops = {HF_POTENTIAL_OPS_VERSION, sizeof ops, "steric wall", 0, steric_forces,
                                with_jacobian ? steric_jacobian : NULL, with_jacobian ? steric_jvp : NULL, NULL};
  hf_system_add_potential(sys, &ops, &w);
  hf_mobility *m = make_rpb(hf_system_radius(sys), hf_system_viscosity(sys));
  char err[512];
  out.rc = hf_stepper_create_ex(&st, "ros34pw2", sys, m, err, sizeof err);
  double t = 0.0;
  if (out.rc == HF_OK) out.rc = hf_stepper_integrate(st, &t, 150.0, 0.0, NULL, NULL);
  const size_t s0 = hf_stepper_num_steps(st), r0 = hf_stepper_num_rejected(st);
  if (out.rc == HF_OK) out.rc = hf_stepper_integrate(st, &t, 250.0, 0.0, NULL, NULL);
  if (out.rc != HF_OK) {
    const char *msg = err;
    if (st) hf_stepper_last_error(st, &msg);
    fprintf(stderr, "settle (lam %g): %s\n", lam, msg);
  } else {
    out.steps = hf_stepper_num_steps(st) - s0;
    out.rejected = hf_stepper_num_rejected(st) - r0;
    out.mean_dt = 100.0 / (double)out.steps;
    out.total = hf_stepper_num_steps(st);
    const double *x = hf_system_positions(sys);
    out.z_min = INFINITY;
    for (int i = 0; i < 5; i++) out.z_min = fmin(out.z_min, x[3 * i + 2]);
  }
  hf_stepper_destroy(&st);
  hf_mobility_destroy(&m);
  hf_system_destroy(&sys);
  return out;
}

static void check_implicit_repulsion(void) {
  printf("5. fiber at rest on the wall: accepted steps vs the repulsion's stiffness F0/lam (ros34pw2, rtol 1e-6)\n");
  printf("   accepted steps over the whole run (fall, landing, rest: t in [0, 250]) and the mean step at rest\n"
         "   (t in [150, 250]), with the repulsion's Jacobian and without it (forces only)\n");
  printf("   %8s %8s | %8s %10s %9s | %8s %10s\n", "lam/d", "F0/lam", "steps J", "dt rest J", "z_min/d",
         "steps -", "dt rest -");
  const double lams[3] = {0.02, 0.004, 0.0008};
  rest_stats wj[3], nj[3];
  for (int k = 0; k < 3; k++) {
    wj[k] = settle(lams[k], 1);
    nj[k] = settle(lams[k], 0);
    printf("   %8.4f %8.0f | %8zu %10.4g %9.5f | %8zu %10.4g\n", lams[k], 1.0 / lams[k], wj[k].total, wj[k].mean_dt,
           wj[k].z_min, nj[k].total, nj[k].mean_dt);
  }
  int ok = 1;
  for (int k = 0; k < 3; k++) ok &= wj[k].rc == HF_OK && nj[k].rc == HF_OK;
  check(ok, "all runs completed");
  if (!ok) return;
  /* at rest the lowest bead sits where the repulsion carries its share of the weight */
  check(wj[2].z_min > 0.5 && wj[2].z_min < 0.5 + 0.02, "the fiber rests on the wall (a < z < a + 0.02 d)");
  const double spread = (double)wj[2].total / (double)wj[0].total;
  printf("   with the Jacobian: steps of the stiffest / the softest run over a 25x stiffness range: %.2f;\n"
         "   at rest one step spans the whole window [150, 250] (%.4g) at every stiffness\n", spread, wj[2].mean_dt);
  check(spread < 2.0 && wj[0].mean_dt == wj[2].mean_dt, "with the Jacobian the step does not depend on the stiffness");
  printf("   without it: the step shrinks %.1fx over the same range\n", nj[0].mean_dt / nj[2].mean_dt);
  check(nj[2].mean_dt < 0.2 * nj[0].mean_dt && nj[2].mean_dt < 0.2 * wj[2].mean_dt,
        "without the Jacobian the step shrinks with the stiffness (explicit treatment)");
}

int main(void) {
  if (hf_version_check(HF_VERSION_MAJOR, HF_VERSION_MINOR, HF_VERSION_PATCH) != HF_OK) {
    fprintf(stderr, "wall_mobility: built with the headers of %s, linked to library %s\n", HF_VERSION_STRING,
            hf_version_string());
    return 1;
  }
  hf_mobility *m = make_rpb(0.5, 1.0 / PI);
  if (m == NULL) return 1;
  printf("Rotne-Prager-Blake evaluator \"%s\" (a plug-in through hydrofiber/evaluator.h)\n", hf_mobility_name(m));
  check_wall_expansions(m);
  check_far_fields(m);
  check_positive_definite(m);
  hf_mobility_destroy(&m);
  check_implicit_repulsion();
  if (failures) {
    printf("%d check(s) FAILED\n", failures);
    return 1;
  }
  printf("wall_mobility: all checks passed\n");
  return 0;
}
