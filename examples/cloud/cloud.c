/* Clouds of fibers (issue 12 §3), on the public API only.
 *
 *   hydrofiber-cloud generate [--fibers N] [--radius R | --spacing S] [--seed K] [--gap G]
 *                             [--t-end T] --out FILE [--overwrite]
 *       a scene file (docs/guide.md §5) of N four-bead fibers of the paper's
 *       material, centres uniform in a ball of radius R (or R for a mean bead
 *       spacing S), random orientations, no two beads of different fibers
 *       closer than the surface gap G (default 0.2 d).
 *   hydrofiber-cloud speed [--fibers N1,N2,..] [--radius R | --spacing S] [--seeds K]
 *                          [--model rp|multipole] [--order L] [--lubrication on|off]
 *                          [--solver auto|dense|iterative] [--gap G]
 *       the initial fall speed of the cloud against the drop limit (below).
 *   hydrofiber-cloud check
 *       the CI check of that limit (Rotne-Prager, 64 fibers; exit 1 on failure).
 *   hydrofiber-cloud run [--fibers N] [--radius R | --spacing S] [--seed K] [--gap G]
 *                        [--mobility rp|multipole] [--order L] [--lubrication on|off]
 *                        [--solver S] [--stepper dopri5|ros34pw2] [--t-end T] [--dt-out D]
 *                        [--rtol R] [--repulsion F0] [--snapshots K] [--link H]
 *                        [--min-cluster F] [--cpu-budget S] [--progress P] --out DIR
 *                        [--plot] [--overwrite]
 *       runs the cloud and writes DIR/cloud.csv: t, centroid, centroid velocity
 *       (the mean bead velocity, one mobility apply at that state), gyration
 *       tensor, radius of gyration; DIR/clusters.csv: the secondary clouds
 *       (distance linkage at H, default 1.5 x the initial mean bead spacing;
 *       "big" = at least the fraction F of the beads, default 0.05) and the
 *       torus indicator of the largest (examples/cloud/cloud_shape.h), and the
 *       smallest surface gap between beads of different fibers;
 *       DIR/beads.dat, K (default 4) snapshots of the beads about the
 *       centroid (columns 1-3), their cluster rank (4: 1 = the largest big
 *       cluster, 0 = not in a big one) and their position about the largest
 *       cluster's centroid (5-7); --plot adds DIR/cloud.png, DIR/views.png
 *       (side and top views of the snapshots) and DIR/shape.png (clusters.csv)
 *       by gnuplot; --cpu-budget S ends
 *       the run after the first step past S CPU seconds (stop reason 5, the
 *       step callback's), for a run "as far as it fits"; --progress P prints
 *       t, steps, rejected steps, the last step and the CPU time to stderr
 *       every P CPU seconds. Rotne-Prager
 *       has no lubrication to keep beads of different fibres apart: --repulsion
 *       F0 adds the contact repulsion of docs/model.md §2 (range 0.05 d; not
 *       the paper's model), else such a run ends at the gap floor.
 *
 * The drop limit. A ball of radius R holding point forces of total F at a
 * uniform density moves like a drop of the suspending fluid (viscosity ratio
 * 1, Hadamard-Rybczynski): U_drop = (6/5) F/(6 pi eta R) (Adachi, Kiriyama &
 * Yoshioka 1978; Nitsche & Batchelor 1997). For N point particles at
 * independent uniform positions the mean Oseen interaction with the N - 1
 * others gives (1 - 1/N) U_drop on top of the single-particle speed (the
 * ensemble average of Alabrudzinski, Ekiel-Jezewska et al., Phys. Fluids 21,
 * 073302 (2009)). We compare the cloud's mean bead velocity minus the mean of
 * every fiber's velocity alone (same position and orientation, no other fiber:
 * the isolated-fiber speed, exact for each fiber) with U_drop, F = the
 * cloud's weight; and print the point-force sum of this very configuration
 * (Oseen tensor between fiber centres) to tell sampling from hydrodynamics. */
#define _POSIX_C_SOURCE 200809L
#include "cloud_gen.h"
#include "cloud_shape.h"
#include "example.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

typedef struct opts {
  size_t fibers[32];
  int nfibers;
  double radius, spacing, gap, t_end, dt_out, rtol, repulsion, link, min_cluster, cpu_budget, progress;
  unsigned long seed;
  int seeds, order, lubrication, overwrite, plot, snapshots;
  const char *model, *solver, *stepper, *out;
} opts;

static int usage(void) {
  fprintf(stderr, "usage: hydrofiber-cloud generate|speed|check|run [options] (see examples/cloud/cloud.c)\n");
  return 2;
}

static int parse_double(const char *s, double *v) {
  char *end;
  errno = 0;
  *v = strtod(s, &end);
  return (end == s || *end || errno || !isfinite(*v)) ? -1 : 0;
}

static int parse_opts(int argc, char **argv, opts *o) {
  *o = (opts){.nfibers = 1, .radius = 0, .spacing = 3.0, .gap = 0.2, .t_end = 300, .dt_out = 1,
              .rtol = 1e-6, .seed = 1, .seeds = 1, .order = 3, .lubrication = 1, .snapshots = 4,
              .min_cluster = 0.05,
              .model = "rp", .solver = "auto", .stepper = "dopri5"};
  o->fibers[0] = 64;
  for (int i = 2; i < argc; ++i) {
    const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
    double d;
    if (!strcmp(a, "--overwrite")) { o->overwrite = 1; continue; }
    if (!strcmp(a, "--plot")) { o->plot = 1; continue; }
    if (!v) { fprintf(stderr, "hydrofiber-cloud: %s needs a value\n", a); return -1; }
    ++i;
    if (!strcmp(a, "--fibers")) {
      o->nfibers = 0;
      for (const char *p = v; *p && o->nfibers < 32;) {
        char *end;
        const unsigned long n = strtoul(p, &end, 10);
        if (end == p || n < 1 || n > 100000 || (*end && *end != ',')) {
          fprintf(stderr, "hydrofiber-cloud: bad --fibers '%s'\n", v);
          return -1;
        }
        o->fibers[o->nfibers++] = n;
        p = *end ? end + 1 : end;
      }
    } else if (!strcmp(a, "--out")) o->out = v;
    else if (!strcmp(a, "--model") || !strcmp(a, "--mobility")) o->model = v;
    else if (!strcmp(a, "--solver")) o->solver = v;
    else if (!strcmp(a, "--stepper")) o->stepper = v;
    else if (!strcmp(a, "--lubrication")) {
      if (strcmp(v, "on") && strcmp(v, "off")) { fprintf(stderr, "hydrofiber-cloud: --lubrication on|off\n"); return -1; }
      o->lubrication = !strcmp(v, "on");
    } else if (!strcmp(a, "--seed") || !strcmp(a, "--seeds") || !strcmp(a, "--order") || !strcmp(a, "--snapshots")) {
      char *end;
      const long n = strtol(v, &end, 10);
      if (end == v || *end || n < 0 || (strcmp(a, "--seed") && n < 1) || (!strcmp(a, "--snapshots") && (n < 2 || n > 12))) {
        fprintf(stderr, "hydrofiber-cloud: bad %s '%s'\n", a, v);
        return -1;
      }
      if (!strcmp(a, "--seed")) o->seed = (unsigned long)n;
      else if (!strcmp(a, "--seeds")) o->seeds = (int)n;
      else if (!strcmp(a, "--snapshots")) o->snapshots = (int)n;
      else o->order = (int)n;
    } else if (parse_double(v, &d) == 0 && d > 0 && !strcmp(a, "--radius")) o->radius = d;
    else if (parse_double(v, &d) == 0 && d > 0 && !strcmp(a, "--spacing")) o->spacing = d;
    else if (parse_double(v, &d) == 0 && d >= 0 && !strcmp(a, "--gap")) o->gap = d;
    else if (parse_double(v, &d) == 0 && d > 0 && !strcmp(a, "--t-end")) o->t_end = d;
    else if (parse_double(v, &d) == 0 && d > 0 && !strcmp(a, "--dt-out")) o->dt_out = d;
    else if (parse_double(v, &d) == 0 && d > 0 && !strcmp(a, "--rtol")) o->rtol = d;
    else if (parse_double(v, &d) == 0 && d >= 0 && !strcmp(a, "--repulsion")) o->repulsion = d;
    else if (parse_double(v, &d) == 0 && d > 0 && !strcmp(a, "--link")) o->link = d;
    else if (parse_double(v, &d) == 0 && d >= 0 && !strcmp(a, "--cpu-budget")) o->cpu_budget = d;
    else if (parse_double(v, &d) == 0 && d > 0 && !strcmp(a, "--progress")) o->progress = d;
    else if (parse_double(v, &d) == 0 && d > 0 && d <= 1 && !strcmp(a, "--min-cluster")) o->min_cluster = d;
    else {
      fprintf(stderr, "hydrofiber-cloud: unknown option or bad value: %s %s\n", a, v);
      return -1;
    }
  }
  return 0;
}

static double radius_of(const opts *o, size_t nf) {
  return o->radius > 0 ? o->radius : cloud_radius_for_spacing(nf, o->spacing);
}

static int make_mobility(const opts *o, hf_mobility **m) {
  char err[512];
  int rc = hf_mobility_create_ex(m, o->model, CLOUD_RADIUS, CLOUD_VISCOSITY, err, sizeof err);
  if (rc) {
    fprintf(stderr, "hydrofiber-cloud: %s\n", err);
    return rc;
  }
  if (!strcmp(hf_mobility_name(*m), "multipole")) {
    if (!rc) rc = hf_mobility_set_order(*m, o->order);
    if (!rc) rc = hf_mobility_set_lubrication(*m, o->lubrication);
  }
  if (!rc) rc = hf_mobility_set_solver(*m, o->solver);
  if (rc) {
    const char *msg;
    hf_mobility_last_error(*m, &msg);
    fprintf(stderr, "hydrofiber-cloud: mobility settings: %s\n", msg);
    hf_mobility_destroy(m);
  }
  return rc;
}

static int make_cloud(const opts *o, size_t nf, unsigned long seed, cloud *c) {
  const double R = radius_of(o, nf);
  const int rc = cloud_make(c, nf, R, o->gap, seed);
  if (rc == -2) fprintf(stderr, "hydrofiber-cloud: %zu fibers do not fit in R = %g with gap %g\n", nf, R, o->gap);
  if (rc == -1) fprintf(stderr, "hydrofiber-cloud: out of memory\n");
  return rc;
}

/* ---- the initial speed against the drop limit ---- */

typedef struct speed {
  double single;   /* mean isolated-fiber fall speed */
  double excess;   /* cloud's mean bead fall speed minus the isolated one */
  double drop;     /* (6/5) F/(6 pi eta R) */
  double oseen;    /* point forces at the fiber centres, this configuration */
} speed;

static int measure_speed(const cloud *c, hf_mobility *m, speed *s) {
  const size_t n = CLOUD_BEADS * c->nf;
  hf_system *sys = NULL;
  double *f = malloc(3 * n * sizeof *f), *u = malloc(3 * n * sizeof *u), ui[3 * CLOUD_BEADS];
  int rc = (!f || !u) ? HF_ENOMEM : cloud_system(c, &sys);
  if (!rc) rc = hf_system_forces(sys, 0.0, NULL, f);
  if (!rc) rc = hf_mobility_apply(m, n, c->x, f, u);
  double mean = 0.0, alone = 0.0, wtot = 0.0;
  for (size_t k = 0; k < c->nf && !rc; ++k) {
    const size_t o = 3 * CLOUD_BEADS * k;
    rc = hf_mobility_apply(m, CLOUD_BEADS, c->x + o, f + o, ui);
    for (size_t b = 0; b < CLOUD_BEADS && !rc; ++b) {
      mean -= u[o + 3 * b + 2] / (double)n;
      alone -= ui[3 * b + 2] / (double)n;
      wtot -= f[o + 3 * b + 2];
    }
  }
  if (rc) {
    const char *msg;
    hf_mobility_last_error(m, &msg);
    fprintf(stderr, "hydrofiber-cloud: speed: %s\n", msg);
  } else {
    const double eta = CLOUD_VISCOSITY, wf = wtot / (double)c->nf;
    double os = 0.0; /* sum over i != j of the Oseen tensor's zz entry times the fiber weight */
    for (size_t i = 0; i < c->nf; ++i)
      for (size_t j = 0; j < c->nf; ++j) {
        if (i == j) continue;
        const double *p = c->centre + 3 * i, *q = c->centre + 3 * j;
        const double d[3] = {p[0] - q[0], p[1] - q[1], p[2] - q[2]};
        const double r = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        os += wf * (1.0 + d[2] * d[2] / (r * r)) / (8.0 * CLOUD_PI * eta * r);
      }
    s->single = alone;
    s->excess = mean - alone;
    s->drop = 1.2 * wtot / (6.0 * CLOUD_PI * eta * c->R);
    s->oseen = os / (double)c->nf;
  }
  hf_system_destroy(&sys);
  free(f);
  free(u);
  return rc;
}

static int cmd_speed(const opts *o) {
  hf_mobility *m = NULL;
  if (make_mobility(o, &m)) return 1;
  printf("# initial fall speed of a cloud of four-bead fibers (paper's units, d/tau), model %s", hf_mobility_name(m));
  if (!strcmp(hf_mobility_name(m), "multipole"))
    printf(" L = %d, lubrication %s", o->order, o->lubrication ? "on" : "off");
  printf(", %d seed(s) each: mean (standard deviation over seeds)\n", o->seeds);
  printf("# U_1: isolated-fiber speed; U_c - U_1: cloud's mean bead speed minus it; U_drop = (6/5) F/(6 pi eta R)\n");
  printf("# %6s %6s %8s %8s %-9s %10s %10s %10s %20s %20s %10s\n", "fibers", "M", "R", "phi", "solver", "U_1",
         "U_c-U_1", "U_drop", "(U_c-U_1)/U_drop", "oseen/U_drop", "1-1/N");
  for (int k = 0; k < o->nfibers; ++k) {
    const size_t nf = o->fibers[k], n = CLOUD_BEADS * nf;
    double sr = 0, sr2 = 0, so = 0, so2 = 0, s1 = 0, se = 0, R = 0, drop = 0;
    for (int s = 0; s < o->seeds; ++s) {
      cloud c;
      speed sp;
      if (make_cloud(o, nf, o->seed + (unsigned long)s, &c)) return 1;
      const int rc = measure_speed(&c, m, &sp);
      R = c.R;
      cloud_free(&c);
      if (rc) return 1;
      const double r = sp.excess / sp.drop, q = sp.oseen / sp.drop;
      sr += r, sr2 += r * r, so += q, so2 += q * q, s1 += sp.single, se += sp.excess, drop = sp.drop;
    }
    const double ns = o->seeds, mr = sr / ns, mq = so / ns;
    const double dr = ns > 1 ? sqrt(fmax(0, (sr2 - ns * mr * mr) / (ns - 1))) : 0;
    const double dq = ns > 1 ? sqrt(fmax(0, (so2 - ns * mq * mq) / (ns - 1))) : 0;
    /* volume fraction of the bead volume in the ball of centres */
    const double phi = (double)n * CLOUD_RADIUS * CLOUD_RADIUS * CLOUD_RADIUS / (R * R * R);
    printf("  %6zu %6zu %8.3f %8.4f %-9s %10.5f %10.5f %10.5f %10.4f (%6.4f) %10.4f (%6.4f) %10.4f\n", nf, n, R,
           phi, hf_mobility_solver(m, n)[0] ? hf_mobility_solver(m, n) : "-", s1 / ns, se / ns, drop, mr, dr, mq, dq,
           1.0 - 1.0 / (double)nf);
    fflush(stdout);
  }
  hf_mobility_destroy(&m);
  return 0;
}

/* ---- scene file ---- */

static FILE *open_new(const char *path, int overwrite) {
  const int fd = open(path, O_WRONLY | O_CREAT | (overwrite ? O_TRUNC : O_EXCL), 0644);
  if (fd < 0) {
    fprintf(stderr, "hydrofiber-cloud: %s: %s%s\n", path, strerror(errno),
            errno == EEXIST ? " (use --overwrite to replace it)" : "");
    return NULL;
  }
  return fdopen(fd, "w");
}

static int cmd_generate(const opts *o) {
  if (!o->out) {
    fprintf(stderr, "hydrofiber-cloud generate: --out FILE is required\n");
    return 2;
  }
  cloud c;
  const size_t nf = o->fibers[0];
  if (make_cloud(o, nf, o->seed, &c)) return 1;
  FILE *fp = open_new(o->out, o->overwrite);
  if (!fp) {
    cloud_free(&c);
    return 1;
  }
  fprintf(fp, "# A cloud of %zu four-bead fibers of the paper's material (docs/model.md section 4),\n", nf);
  fprintf(fp, "# centres uniform in a ball of radius %.6g d, random orientations, surface gaps >= %g d;\n", c.R, o->gap);
  fprintf(fp, "# made by: hydrofiber-cloud generate --fibers %zu --radius %.17g --seed %lu --gap %.15g\n", nf, c.R,
          o->seed, o->gap);
  fprintf(fp, "radius      = %.17g\nviscosity   = %.17g\nbead_weight = %.17g\n", CLOUD_RADIUS, CLOUD_VISCOSITY,
          CLOUD_BEAD_WEIGHT);
  fprintf(fp, "k           = %.17g\nA           = %.17g\nl0          = %.17g\nstretching  = fene\n", CLOUD_K, CLOUD_A,
          CLOUD_L0);
  fprintf(fp, "mobility    = multipole\norder       = 3\nlubrication = on\nsolver      = auto\n");
  fprintf(fp, "stepper     = ros34pw2\nrtol        = 1e-6\natol        = 1e-8\nt_end       = %.17g\ndt_out      = 1\n\n",
          o->t_end);
  fprintf(fp, "# fiber N xc yc zc theta phi (degrees)\n");
  for (size_t k = 0; k < nf; ++k)
    fprintf(fp, "fiber 4 %.17g %.17g %.17g %.17g %.17g\n", c.centre[3 * k], c.centre[3 * k + 1], c.centre[3 * k + 2],
            c.theta[k] * 180.0 / CLOUD_PI, c.phi[k] * 180.0 / CLOUD_PI);
  const int bad = ferror(fp) | fclose(fp);
  cloud_free(&c);
  if (bad) {
    fprintf(stderr, "hydrofiber-cloud: writing %s failed\n", o->out);
    return 1;
  }
  printf("wrote %s: %zu fibers, %zu beads, R = %.6g d\n", o->out, nf, CLOUD_BEADS * nf, c.R);
  return 0;
}

/* ---- the CI check ---- */

/* Mean of (U_c - U_1)/U_drop over seeds 1..nseeds, and the largest deviation
 * of U_c - U_1 from the point-force sum of the same configuration. */
static int check_clouds(const opts *o, hf_mobility *m, size_t nf, int nseeds, double *ratio, double *dev) {
  *ratio = 0.0, *dev = 0.0;
  for (int s = 0; s < nseeds; ++s) {
    cloud c;
    speed sp;
    if (make_cloud(o, nf, (unsigned long)s + 1, &c)) return 1;
    const int rc = measure_speed(&c, m, &sp);
    cloud_free(&c);
    if (rc) return 1;
    *ratio += sp.excess / sp.drop / nseeds;
    *dev = fmax(*dev, fabs(sp.excess / sp.oseen - 1.0));
  }
  return 0;
}

/* Two checks (bands from the measured finite-N trend, docs/clouds.md):
 * 1. continuum: Rotne-Prager, 64 fibers (256 beads) at mean bead spacing 3 d
 *    and 6 d, the mean of (U_c - U_1)/U_drop over seeds 1..8 within three
 *    standard errors of the mean measured over 16 seeds (0.946 and 0.970,
 *    seed-to-seed deviations 0.031 and 0.036): below the point-force value
 *    1 - 1/N = 0.984 by the excluded volume, and far from the 0.83 that a
 *    rigid sphere's drag (1 instead of 6/5) or a 10 % error of the far field
 *    would give;
 * 2. the same configurations: U_c - U_1 equal to the point-force sum of the
 *    very configuration (Oseen tensor between fibre centres, computed here)
 *    within 1 % for Rotne-Prager (measured at most 0.45 %) and 4 % for the
 *    multipole model at L = 3 with lubrication on 16 fibres (measured 1.9 %;
 *    1.3-1.6 % for the larger clouds of docs/clouds.md: the fibres' finite
 *    size and the induced multipoles, which point forces lack). */
/* The shape measures on point sets whose answer is known by construction:
 * two balls far apart are two clusters of their sizes (and one at a linkage
 * longer than the gap); a ball is not a torus (axis density the largest); a
 * solid torus of ring radius b has an empty axis and its densest annulus near b. */
static int check_shape(void) {
  enum { NB = 400 };
  double *x = malloc(3 * 2 * NB * sizeof *x);
  size_t *label = malloc(2 * NB * sizeof *label), *size = malloc(2 * NB * sizeof *size);
  int fails = 0;
  if (!x || !label || !size) {
    free(x), free(label), free(size);
    return 1;
  }
  uint64_t s = 12345;
  for (size_t i = 0; i < 2 * NB; ++i) { /* balls of radius 5: 3NB/2 points at the origin, NB/2 at z = -30 */
    double p[3], r2;
    do {
      for (int a = 0; a < 3; ++a) p[a] = 10.0 * cloud_rand(&s) - 5.0;
      r2 = p[0] * p[0] + p[1] * p[1] + p[2] * p[2];
    } while (r2 > 25.0);
    for (int a = 0; a < 3; ++a) x[3 * i + a] = p[a];
    if (i >= 3 * NB / 2) x[3 * i + 2] -= 30.0;
  }
  size_t nc = cloud_clusters(2 * NB, x, 3.0, label, size);
  int ok = nc == 2 && size[0] == 3 * NB / 2 && size[1] == NB / 2 && label[0] == 0 && label[2 * NB - 1] == 1;
  printf("cloud check: shape, two balls 20 d apart: %zu clusters of %zu and %zu beads (want 2: %d, %d): %s\n", nc,
         size[0], nc > 1 ? size[1] : 0, 3 * NB / 2, NB / 2, ok ? "ok" : "FAILED");
  fails += !ok;
  nc = cloud_clusters(2 * NB, x, 30.0, label, size);
  ok = nc == 1 && size[0] == 2 * NB;
  printf("cloud check: shape, the same at linkage 30 d: %zu cluster(s): %s\n", nc, ok ? "ok" : "FAILED");
  fails += !ok;
  cloud_torus_t t;
  for (size_t i = 0; i < NB; ++i) label[i] = 0;
  cloud_torus(NB, x, label, 0, &t);
  ok = t.ratio > 0.7 && fabs(t.Rh - sqrt(0.4) * 5.0) < 0.1 * sqrt(0.4) * 5.0;
  printf("cloud check: shape, ball of radius 5: axis ratio %.2f > 0.7, R_h %.2f (exact %.2f): %s\n", t.ratio, t.Rh,
         sqrt(0.4) * 5.0, ok ? "ok" : "FAILED");
  fails += !ok;
  for (size_t i = 0; i < NB; ++i) { /* solid torus: ring radius 10, tube radius 2.5, uniform by rejection */
    double p[3], q;
    do {
      for (int a = 0; a < 2; ++a) p[a] = 25.0 * cloud_rand(&s) - 12.5;
      p[2] = 5.0 * cloud_rand(&s) - 2.5;
      q = hypot(p[0], p[1]) - 10.0;
    } while (q * q + p[2] * p[2] > 6.25);
    for (int a = 0; a < 3; ++a) x[3 * i + a] = p[a];
  }
  cloud_torus(NB, x, label, 0, &t);
  ok = t.ratio < 0.1 && fabs(t.ring - 10.0) < 1.5;
  printf("cloud check: shape, torus b = 10, a = 2.5: axis ratio %.2f < 0.1, ring radius %.2f (10 +- 1.5): %s\n",
         t.ratio, t.ring, ok ? "ok" : "FAILED");
  fails += !ok;
  free(x), free(label), free(size);
  return fails;
}

static int cmd_check(void) {
  opts o;
  char *argv0[] = {"", "check"};
  parse_opts(2, argv0, &o);
  hf_mobility *m = NULL;
  int fails = 0;
  const double spacing[2] = {3.0, 6.0}, centre[2] = {0.946, 0.970}, sd[2] = {0.031, 0.036};
  if (make_mobility(&o, &m)) return 1;
  for (int k = 0; k < 2; ++k) {
    double r, dev;
    o.spacing = spacing[k];
    if (check_clouds(&o, m, 64, 8, &r, &dev)) return 1;
    const double lo = centre[k] - 3.0 * sd[k] / sqrt(8.0), hi = centre[k] + 3.0 * sd[k] / sqrt(8.0);
    const int ok = r >= lo && r <= hi && dev <= 0.01;
    printf("cloud check: rp, 64 fibers, spacing %g d: (U_c - U_1)/U_drop = %.4f in [%.3f, %.3f], "
           "max |U_c - U_1 - oseen|/oseen = %.2e <= 1e-2: %s\n", o.spacing, r, lo, hi, dev, ok ? "ok" : "FAILED");
    fails += !ok;
  }
  hf_mobility_destroy(&m);
  o.model = "multipole";
  o.spacing = 3.0;
  if (make_mobility(&o, &m)) return 1;
  double r, dev;
  if (check_clouds(&o, m, 16, 2, &r, &dev)) return 1;
  const int ok = dev <= 0.04;
  printf("cloud check: multipole L = 3 + lubrication, 16 fibers, spacing 3 d: (U_c - U_1)/U_drop = %.4f, "
         "max |U_c - U_1 - oseen|/oseen = %.2e <= 4e-2: %s\n", r, dev, ok ? "ok" : "FAILED");
  fails += !ok;
  hf_mobility_destroy(&m);
  fails += check_shape();
  if (!fails) printf("cloud check: all checks passed\n");
  return fails ? 1 : 0;
}

/* ---- a run with cloud observables ---- */

typedef struct run_obs {
  FILE *fp;
  FILE *clu;        /* clusters.csv */
  hf_system *sys;   /* the stepper's system (forces at the observed state) */
  hf_mobility *m;   /* a second evaluator for the observed velocities */
  FILE *snap;       /* bead positions relative to the centroid, every snap_every outputs */
  size_t snap_every;
  double link, min_cluster;
  double cpu_budget; /* CPU seconds, 0 = none */
  double progress, next_progress; /* CPU seconds between progress lines, 0 = none */
  clock_t cpu0;
  double *f, *u;
  size_t *label, *size;
  int rc;
} run_obs;

static int observe(const hf_system *sys, double t, size_t k, void *ud) {
  run_obs *r = ud;
  const size_t n = hf_system_num_beads(sys);
  const double *x = hf_system_positions(sys);
  double c[3], g[6], v[3] = {0, 0, 0};
  cloud_gyration(n, x, c, g);
  if ((r->rc = hf_system_forces(r->sys, t, x, r->f)) || (r->rc = hf_mobility_apply(r->m, n, x, r->f, r->u)))
    return -1;
  for (size_t i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a) v[a] += r->u[3 * i + a] / (double)n;
  fprintf(r->fp, "%.10g %.10g %.10g %.10g %.10g %.10g %.10g %.10g %.10g %.10g %.10g %.10g %.10g %.10g\n", t, c[0],
          c[1], c[2], v[0], v[1], v[2], g[0], g[1], g[2], g[3], g[4], g[5], sqrt(g[0] + g[1] + g[2]));
  fflush(r->fp); /* a long run can be watched */
  const size_t nc = cloud_clusters(n, x, r->link, r->label, r->size);
  cloud_torus_t tor;
  if (!nc || cloud_torus(n, x, r->label, 0, &tor)) {
    r->rc = HF_ENOMEM;
    return -1;
  }
  size_t big = 0;
  while (big < nc && (double)r->size[big] >= r->min_cluster * (double)n) ++big;
  double frac[4] = {0, 0, 0, 0};
  for (size_t j = 0; j < 4 && j < nc; ++j) frac[j] = (double)r->size[j] / (double)n;
  size_t gi, gj;
  const double gap = cloud_min_gap(n, x, CLOUD_BEADS, CLOUD_RADIUS, &gi, &gj);
  fprintf(r->clu, "%.10g %zu %zu %.6g %.6g %.6g %.6g %.10g %.10g %.10g %.6g %.6g %.6g %.6g %zu %zu\n", t, nc, big,
          frac[0], frac[1], frac[2], frac[3], tor.centre[0], tor.centre[1], tor.centre[2], tor.Rh, tor.ring, tor.ratio,
          gap, gi / CLOUD_BEADS + 1, gj / CLOUD_BEADS + 1);
  fflush(r->clu);
  if (r->snap && k % r->snap_every == 0) {
    fprintf(r->snap, "# t = %g\n", t);
    for (size_t i = 0; i < n; ++i)
      fprintf(r->snap, "%.8g %.8g %.8g %zu %.8g %.8g %.8g\n", x[3 * i] - c[0], x[3 * i + 1] - c[1], x[3 * i + 2] - c[2],
              r->label[i] < big ? r->label[i] + 1 : 0, x[3 * i] - tor.centre[0], x[3 * i + 1] - tor.centre[1],
              x[3 * i + 2] - tor.centre[2]);
    fprintf(r->snap, "\n\n");
    fflush(r->snap);
  }
  return ferror(r->fp) || ferror(r->clu) || (r->snap && ferror(r->snap)) ? -1 : 0;
}

/* After every accepted step: progress lines, and the end at the CPU budget. */
static int step_done(hf_stepper *st, double t, void *ud) {
  run_obs *r = ud;
  const double cpu = (double)(clock() - r->cpu0) / CLOCKS_PER_SEC;
  if (r->progress > 0 && cpu >= r->next_progress) {
    fprintf(stderr, "hydrofiber-cloud: t = %.6g, %zu steps (%zu rejected), last step %.3g, cpu %.1f s\n", t,
            hf_stepper_num_steps(st), hf_stepper_num_rejected(st), hf_stepper_last_dt(st), cpu);
    r->next_progress = cpu + r->progress;
  }
  return r->cpu_budget > 0 && cpu >= r->cpu_budget ? 1 : 0;
}

static int write_plot(const char *dir, double snap_dt, double R, int nsnap) {
  char gp[12288];
  const int len = snprintf(gp, sizeof gp,
           "set terminal pngcairo size 1500,440\nset output 'cloud.png'\nset multiplot layout 1,3\n"
           "set xlabel 't / tau'\nset ylabel 'fall speed of the centroid, d / tau'\nset key bottom right\n"
           "plot 'cloud.csv' using 1:(-$7) with lines title '-u_z (mean bead velocity)'\n"
           "set ylabel 'gyration tensor, d^2'\nset key top left\n"
           "plot 'cloud.csv' using 1:8 w l t 'G_{xx}', '' using 1:9 w l t 'G_{yy}', '' using 1:10 w l t 'G_{zz}'\n"
           "set size ratio -1\nset xlabel 'x - x_c, d'\nset ylabel 'z - z_c, d (a tail may leave the frame)'\n"
           "set xrange [%g:%g]\nset yrange [%g:%g]\nset key top left horizontal\n"
           "plot for [i=0:*] 'beads.dat' index i using 1:3 with points pt 7 ps 0.3 "
           "title sprintf('t = %%g tau', i * %.17g)\nunset multiplot\n"
           /* side (x, z) and top (x, y) views about the largest cluster's centroid, coloured by cluster */
           "set terminal pngcairo size %d,800\nset output 'views.png'\nset multiplot layout 2,%d\n"
           "unset key\nset size ratio -1\nset xrange [%g:%g]\nset yrange [%g:%g]\n"
           "set palette defined (0 'gray70', 1 'black', 2 'red', 3 'blue', 4 'dark-green', 5 'orange', 6 'purple')\n"
           "set cbrange [0:6]\nunset colorbox\nset xlabel 'x, d'\nset ylabel 'z, d'\n"
           "do for [i=0:%d] { set title sprintf('side, t = %%g tau', i * %.17g)\n"
           "  plot 'beads.dat' index i using 5:7:($4 > 6 ? 6 : $4) with points pt 7 ps 0.3 lc palette }\n"
           "set ylabel 'y, d'\nset yrange [%g:%g]\n"
           "do for [i=0:%d] { set title sprintf('top view, t = %%g tau', i * %.17g)\n"
           "  plot 'beads.dat' index i using 5:6:($4 > 6 ? 6 : $4) with points pt 7 ps 0.3 lc palette }\n"
           "unset multiplot\n"
           /* the shape measures of clusters.csv against time */
           "reset\nset terminal pngcairo size 1500,440\nset output 'shape.png'\nset multiplot layout 1,3\n"
           "set xlabel 't / tau'\nset ylabel 'largest cluster: axis / ring column density'\nset yrange [0:1.5]\n"
           "plot 'clusters.csv' using 1:13 with lines title 'axis ratio (ball: about 1, torus: about 0)'\n"
           "set ylabel 'clusters'\nset yrange [0:*]\nset key top left\n"
           "plot 'clusters.csv' using 1:3 with steps title 'big clusters', '' using 1:(10 * $4) with lines "
           "title '10 x bead fraction of the largest'\n"
           "set ylabel 'largest cluster, d'\n"
           "plot 'clusters.csv' using 1:11 with lines title 'R_h (rms distance from its axis)', '' using 1:12 "
           "with lines title 'ring radius (densest annulus)'\nunset multiplot\n",
           -2 * R, 2 * R, -3 * R, 3 * R, snap_dt, 340 * nsnap, nsnap, -3 * R, 3 * R, -3 * R, 3 * R, nsnap - 1, snap_dt,
           -3 * R, 3 * R, nsnap - 1, snap_dt);
  if (len < 0 || (size_t)len >= sizeof gp) return -1; /* the script did not fit */
  return ex_gnuplot("hydrofiber-cloud", dir, "cloud.gp", gp) < 0 ? -1 : 0;
}

static int cmd_run(const opts *o) {
  if (!o->out) {
    fprintf(stderr, "hydrofiber-cloud run: --out DIR is required\n");
    return 2;
  }
  if (mkdir(o->out, 0755) && errno != EEXIST) {
    fprintf(stderr, "hydrofiber-cloud: %s: %s\n", o->out, strerror(errno));
    return 1;
  }
  const clock_t cpu0 = clock();
  char path[4096];
  snprintf(path, sizeof path, "%s/cloud.csv", o->out);
  cloud c;
  const size_t nf = o->fibers[0], n = CLOUD_BEADS * nf;
  if (make_cloud(o, nf, o->seed, &c)) return 1;
  run_obs r = {0};
  hf_mobility *m = NULL;
  hf_stepper *st = NULL;
  int rc = 1;
  char err[512];
  /* the initial mean bead spacing: number density 1/S^3 in the ball of centres */
  r.link = o->link > 0 ? o->link : 1.5 * c.R / cbrt(3.0 * (double)n / (4.0 * CLOUD_PI));
  r.min_cluster = o->min_cluster;
  r.cpu_budget = o->cpu_budget;
  r.progress = r.next_progress = o->progress;
  r.cpu0 = cpu0;
  r.f = malloc(3 * n * sizeof *r.f);
  r.u = malloc(3 * n * sizeof *r.u);
  r.label = malloc(n * sizeof *r.label);
  r.size = malloc(n * sizeof *r.size);
  if (!r.f || !r.u || !r.label || !r.size || cloud_system(&c, &r.sys) || make_mobility(o, &m) ||
      make_mobility(o, &r.m))
    goto done;
  if (o->repulsion > 0 && hf_system_add_contact_repulsion(r.sys, o->repulsion, 0.05)) goto done;
  if (hf_stepper_create_ex(&st, o->stepper, r.sys, m, err, sizeof err)) {
    fprintf(stderr, "hydrofiber-cloud: %s\n", err);
    goto done;
  }
  hf_stepper_set_tolerances(st, o->rtol, 1e-2 * o->rtol);
  if ((o->cpu_budget > 0 || o->progress > 0) && hf_stepper_set_step_callback(st, step_done, &r)) goto done;
  if (!(r.fp = open_new(path, o->overwrite))) goto done;
  snprintf(path, sizeof path, "%s/clusters.csv", o->out);
  if (!(r.clu = open_new(path, o->overwrite))) goto done;
  snprintf(path, sizeof path, "%s/beads.dat", o->out);
  if (!(r.snap = open_new(path, o->overwrite))) goto done;
  r.snap_every = (size_t)fmax(1.0, floor(o->t_end / o->dt_out / (double)(o->snapshots - 1)));
  snprintf(path, sizeof path, "%s/cloud.csv", o->out);
  fprintf(r.fp, "# %zu fibers, %zu beads, R = %.6g d, seed %lu, mobility %s, stepper %s, rtol %g, repulsion %g\n",
          nf, n, c.R, o->seed, hf_mobility_name(m), o->stepper, o->rtol, o->repulsion);
  fprintf(r.fp, "# t xc yc zc uxc uyc uzc Gxx Gyy Gzz Gxy Gxz Gyz Rg\n");
  fprintf(r.clu, "# %zu beads, R = %.6g d; clusters by distance linkage at h = %.6g d, big = at least %g of the beads\n",
          n, c.R, r.link, r.min_cluster);
  fprintf(r.clu, "# t clusters big f1 f2 f3 f4 xc1 yc1 zc1 Rh1 ring1 axis_ratio1 gap fiber_a fiber_b (1 = the largest "
                "cluster; axis_ratio1: column density on its axis / the largest annulus density, ring1 that annulus' "
                "radius; gap: the smallest surface gap between beads of different fibers, d, and those fibers)\n");
  double t = 0.0;
  rc = hf_stepper_integrate(st, &t, o->t_end, o->dt_out, observe, &r);
  if (rc) {
    const char *msg;
    hf_stepper_last_error(st, &msg);
    fprintf(stderr, "hydrofiber-cloud: run stopped at t = %g: %s\n", t, r.rc ? hf_strerror(r.rc) : msg);
    rc = 1;
  }
  printf("%s: t = %g, %zu steps (%zu rejected), stop reason %d\n", path, t, hf_stepper_num_steps(st),
         hf_stepper_num_rejected(st), hf_stepper_stop_reason(st));
  printf("cpu time %.1f s%s\n", (double)(clock() - cpu0) / CLOCKS_PER_SEC,
         hf_stepper_stop_reason(st) == HF_STOP_CALLBACK ? " (stopped at the CPU budget)" : "");
  if (fclose(r.fp) | fclose(r.clu) | fclose(r.snap)) rc = 1;
  r.fp = r.clu = r.snap = NULL;
  /* snapshots written: outputs k = 0, snap_every, ... up to the last output time reached */
  const int nsnap = (int)floor(t / o->dt_out / (double)r.snap_every + 1e-9) + 1;
  if (!rc && o->plot && write_plot(o->out, (double)r.snap_every * o->dt_out, c.R, nsnap)) rc = 1;
done:
  if (r.fp) fclose(r.fp);
  if (r.clu) fclose(r.clu);
  if (r.snap) fclose(r.snap);
  hf_stepper_destroy(&st);
  hf_mobility_destroy(&m);
  hf_mobility_destroy(&r.m);
  hf_system_destroy(&r.sys);
  free(r.f);
  free(r.u);
  free(r.label);
  free(r.size);
  cloud_free(&c);
  return rc ? 1 : 0;
}

int main(int argc, char **argv) {
  if (argc < 2) return usage();
  opts o;
  if (parse_opts(argc, argv, &o)) return 2;
  if (!strcmp(argv[1], "generate")) return cmd_generate(&o);
  if (!strcmp(argv[1], "speed")) return cmd_speed(&o);
  if (!strcmp(argv[1], "check")) return cmd_check();
  if (!strcmp(argv[1], "run")) return cmd_run(&o);
  return usage();
}
