/* A spherical cloud of straight fibers of the paper's material, in the paper's
 * units (docs/model.md §4: d = 1, bead radius 0.5, pi eta = 1, bead weight
 * 1/4), for the cloud example and the cloud benchmark. Public API only.
 *
 * Placement: fiber centres uniform in the ball of radius R, directions uniform
 * on the unit sphere, drawn by rejection from a seeded generator (the same seed
 * gives the same cloud on every machine: integer arithmetic and IEEE doubles),
 * a fiber refused while one of its beads comes closer than the minimum surface
 * gap to a bead of an earlier fiber. The beads of a fiber near the boundary may
 * stick out of the ball by up to half a fiber length: R is the radius of the
 * ball of centres, the one the point-force (Stokeslet) averages below use. */
#ifndef HF_EXAMPLE_CLOUD_GEN_H
#define HF_EXAMPLE_CLOUD_GEN_H

#include <hydrofiber.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>

#define CLOUD_PI 3.14159265358979323846

/* The paper's material and units (docs/model.md §4). */
enum { CLOUD_BEADS = 4 };
#define CLOUD_RADIUS 0.5
#define CLOUD_VISCOSITY (1.0 / CLOUD_PI)
#define CLOUD_BEAD_WEIGHT 0.25
#define CLOUD_K 14.544
#define CLOUD_A 0.91809
#define CLOUD_L0 1.01

typedef struct cloud {
  size_t nf;      /* fibers */
  double R;       /* radius of the ball of fiber centres, d */
  double *centre; /* [3 nf] */
  double *theta;  /* [nf] radians, docs/model.md §4 */
  double *phi;    /* [nf] */
  double *x;      /* [3 * 4 nf] bead centres */
} cloud;

static inline double cloud_rand(uint64_t *s) { /* xorshift64*, uniform in [0, 1) */
  *s ^= *s >> 12;
  *s ^= *s << 25;
  *s ^= *s >> 27;
  return (double)((*s * 2685821657736338717ULL) >> 11) * (1.0 / 9007199254740992.0);
}

/* Radius of the ball of centres that gives a mean bead spacing (number
 * density 1/spacing^3) for nf fibers of four beads. */
static inline double cloud_radius_for_spacing(size_t nf, double spacing) {
  return spacing * cbrt(3.0 * CLOUD_BEADS * (double)nf / (4.0 * CLOUD_PI));
}

static inline void cloud_free(cloud *c) {
  free(c->centre);
  free(c->theta);
  free(c->phi);
  free(c->x);
  c->centre = c->theta = c->phi = c->x = NULL;
}

/* Fills *c; 0 on success, -1 when out of memory, -2 when no placement was
 * found within 200000 tries for some fiber (too many fibers for R and gap). */
static inline int cloud_make(cloud *c, size_t nf, double R, double gap, uint64_t seed) {
  const size_t nb = CLOUD_BEADS;
  c->nf = nf;
  c->R = R;
  c->centre = malloc(3 * nf * sizeof *c->centre);
  c->theta = malloc(nf * sizeof *c->theta);
  c->phi = malloc(nf * sizeof *c->phi);
  c->x = malloc(3 * nb * nf * sizeof *c->x);
  if (!c->centre || !c->theta || !c->phi || !c->x) {
    cloud_free(c);
    return -1;
  }
  uint64_t s = seed * 0x9E3779B97F4A7C15ULL + 0x2545F4914F6CDD1DULL;
  if (s == 0) s = 1;
  const double dmin = 2.0 * CLOUD_RADIUS + gap;
  for (size_t f = 0; f < nf; ++f) {
    for (long tries = 0;; ++tries) {
      if (tries > 200000) {
        cloud_free(c);
        return -2;
      }
      double p[3];
      do {
        for (int k = 0; k < 3; ++k) p[k] = R * (2.0 * cloud_rand(&s) - 1.0);
      } while (p[0] * p[0] + p[1] * p[1] + p[2] * p[2] > R * R);
      const double ct = 2.0 * cloud_rand(&s) - 1.0, ph = CLOUD_PI * (2.0 * cloud_rand(&s) - 1.0);
      const double st = sqrt(1.0 - ct * ct), e[3] = {st * cos(ph), st * sin(ph), ct};
      double *xf = c->x + 3 * nb * f;
      for (size_t b = 0; b < nb; ++b)
        for (int k = 0; k < 3; ++k) xf[3 * b + k] = p[k] + ((double)b - 0.5 * (double)(nb - 1)) * CLOUD_L0 * e[k];
      int ok = 1;
      for (size_t i = 0; i < 3 * nb * f && ok; i += 3)
        for (size_t b = 0; b < nb && ok; ++b) {
          const double *q = xf + 3 * b, *r = c->x + i;
          const double d2 = (q[0] - r[0]) * (q[0] - r[0]) + (q[1] - r[1]) * (q[1] - r[1]) + (q[2] - r[2]) * (q[2] - r[2]);
          ok = d2 >= dmin * dmin;
        }
      if (!ok) continue;
      for (int k = 0; k < 3; ++k) c->centre[3 * f + k] = p[k];
      c->theta[f] = acos(ct);
      c->phi[f] = ph;
      break;
    }
  }
  return 0;
}

/* A system of the cloud's fibers with the paper's material and gravity. */
static inline int cloud_system(const cloud *c, hf_system **out) {
  hf_system *sys = NULL;
  const double g[3] = {0.0, 0.0, -CLOUD_BEAD_WEIGHT};
  int rc = hf_system_create(&sys);
  if (!rc) rc = hf_system_set_radius(sys, CLOUD_RADIUS);
  if (!rc) rc = hf_system_set_viscosity(sys, CLOUD_VISCOSITY);
  if (!rc) rc = hf_system_add_fene(sys, CLOUD_K, CLOUD_L0, CLOUD_L0 - 2.0 * CLOUD_RADIUS);
  if (!rc) rc = hf_system_add_bending(sys, CLOUD_A, CLOUD_L0);
  if (!rc) rc = hf_system_add_constant_force(sys, g);
  for (size_t f = 0; f < c->nf && !rc; ++f)
    rc = hf_system_add_fiber(sys, CLOUD_BEADS, c->x + 3 * CLOUD_BEADS * f);
  if (rc) hf_system_destroy(&sys);
  *out = sys;
  return rc;
}

/* Centroid and gyration tensor G = (1/M) sum (r - c)(r - c)^T of n points:
 * g[6] = Gxx Gyy Gzz Gxy Gxz Gyz. */
static inline void cloud_gyration(size_t n, const double *x, double c[3], double g[6]) {
  c[0] = c[1] = c[2] = 0.0;
  for (size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) c[k] += x[3 * i + k] / (double)n;
  for (int k = 0; k < 6; ++k) g[k] = 0.0;
  for (size_t i = 0; i < n; ++i) {
    const double d[3] = {x[3 * i] - c[0], x[3 * i + 1] - c[1], x[3 * i + 2] - c[2]};
    g[0] += d[0] * d[0], g[1] += d[1] * d[1], g[2] += d[2] * d[2];
    g[3] += d[0] * d[1], g[4] += d[0] * d[2], g[5] += d[1] * d[2];
  }
  for (int k = 0; k < 6; ++k) g[k] /= (double)n;
}

#endif
