/* The experiment's protocol as a sweep (issue: reproduce the paper, beyond it):
 * pairs of straight fibers of N beads released near the parallel horizontal
 * configuration 4.7 d apart along y, with random deviations of the angles and
 * centres, classified over a fall of 250 d as staying together or moving apart
 * horizontally and/or vertically. Runs on MPI when built with it (runs are
 * dealt out by index and gathered on rank 0), in one process otherwise; the
 * same seed gives the same table whatever the number of processes, because
 * every run draws from its own generator seeded by (seed, run index).
 *
 * Units: d = 1, the weight of ONE bead m g = 1/4, pi eta = 1, i.e. the paper's
 * material at N = 4 (k/(m g/d) = 58.18, A/(d^2 m g) = 3.672) for every N. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <hydrofiber.h>
#ifdef HF_SWEEP_MPI
#include <mpi.h>
#endif

#define PI 3.14159265358979323846

typedef struct opts {
  unsigned long long seed;
  int runs;            /* runs per bead count and deviation scale */
  int nlist[8], nn;    /* bead counts */
  double scales[4];    /* deviation scale factors */
  int ns;
  const char *mobility;
  int order;
  const char *stepper; /* stepper name and its relative tolerance (atol = rtol * 1e-4) */
  double rtol;
  double depth;        /* fall depth of the window, d */
  int list;            /* also print every run's numbers */
} opts;

/* splitmix64: a generator per run, seeded by (seed, index) */
static unsigned long long mix(unsigned long long *s) {
  unsigned long long z = (*s += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}
static double uniform(unsigned long long *s) { return (double)(mix(s) >> 11) * (1.0 / 9007199254740992.0); }
static double pm(unsigned long long *s, double half) { return half * (2.0 * uniform(s) - 1.0); }

/* One run's numbers (all doubles: gathered with one MPI_Reduce). zc: the
 * pair's mean centre height at t_end. */
typedef struct result {
  double dH0, dH1, dZ1, t_end, zc, status;
} result;
#define NRES ((int)(sizeof(result) / sizeof(double)))

static int stop_at_depth(const hf_system *sys, double t, size_t k, void *ud) {
  (void)t;
  (void)k;
  const double depth = *(const double *)ud;
  double c1[3], c2[3];
  hf_fiber_centre(sys, 0, c1);
  hf_fiber_centre(sys, 1, c2);
  return 0.5 * (c1[2] + c2[2]) <= -depth ? 1 : 0;
}

/* One run: N beads, deviations scaled by `scale`, index `idx` for its generator. */
static result one_run(const opts *o, int nb, double scale, long idx) {
  result r = {NAN, NAN, NAN, NAN, NAN, -1};
  unsigned long long s = o->seed ^ (0x1000193ULL * (unsigned long long)(idx + 1));
  mix(&s);
  const double dth = 15.0 * scale, dph = 15.0 * scale, dc = 0.5 * scale;
  double c[2][3], th[2], ph[2];
  for (int f = 0; f < 2; f++) {
    c[f][0] = pm(&s, dc);
    c[f][1] = (f ? 4.7 : 0.0) + pm(&s, dc);
    c[f][2] = pm(&s, dc);
    th[f] = (90.0 + pm(&s, dth)) * PI / 180;
    ph[f] = pm(&s, dph) * PI / 180;
  }
  hf_system *sys = NULL;
  hf_mobility *mob = NULL;
  hf_stepper *st = NULL;
  const double g[3] = {0, 0, -0.25};
  int rc = hf_system_create(&sys);
  for (int f = 0; f < 2 && !rc; f++) rc = hf_system_add_straight_fiber(sys, c[f], th[f], ph[f], (size_t)nb, 1.01);
  if (!rc) rc = hf_system_add_fene(sys, 14.544, 1.01, 0.01);
  if (!rc) rc = hf_system_add_bending(sys, 0.91809, 1.01);
  if (!rc) rc = hf_system_add_constant_force(sys, g);
  if (!rc) rc = hf_mobility_create(&mob, o->mobility, 0.5, 1.0 / PI);
  if (!rc && strcmp(o->mobility, "multipole") == 0) rc = hf_mobility_set_order(mob, o->order);
  if (!rc) rc = hf_stepper_create(&st, o->stepper, sys, mob);
  if (!rc) rc = hf_stepper_set_tolerances(st, o->rtol, 1e-4 * o->rtol);
  if (!rc) hf_pair_separation(sys, 0, 1, &r.dH0, NULL, NULL);
  double t = 0.0;
  double depth = o->depth;
  if (!rc) rc = hf_stepper_integrate(st, &t, 1e5, 5.0, stop_at_depth, &depth);
  if (!rc) {
    hf_pair_separation(sys, 0, 1, &r.dH1, &r.dZ1, NULL);
    double c1[3], c2[3];
    hf_fiber_centre(sys, 0, c1);
    hf_fiber_centre(sys, 1, c2);
    r.zc = 0.5 * (c1[2] + c2[2]);
    r.t_end = t;
    r.status = 0;
  }
  hf_stepper_destroy(&st);
  hf_mobility_destroy(&mob);
  hf_system_destroy(&sys);
  return r;
}

static int parse(int argc, char **argv, opts *o) {
  o->seed = 20261213ULL;
  o->runs = 56;
  o->nn = 4;
  for (int i = 0; i < 4; i++) o->nlist[i] = 3 + i;
  o->ns = 3;
  o->scales[0] = 1.0, o->scales[1] = 0.5, o->scales[2] = 2.0;
  o->mobility = "multipole";
  o->order = 3;
  o->stepper = "ros34pw2";
  o->rtol = 1e-6;
  o->depth = 250.0;
  o->list = 0;
  for (int i = 1; i < argc; i++) {
    const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
    if (strcmp(a, "--help") == 0) return 1;
    if (strcmp(a, "--list") == 0) {
      o->list = 1;
      continue;
    }
    if (v == NULL) return -1;
    i++;
    if (strcmp(a, "--seed") == 0)
      o->seed = strtoull(v, NULL, 10);
    else if (strcmp(a, "--runs") == 0)
      o->runs = atoi(v);
    else if (strcmp(a, "--mobility") == 0)
      o->mobility = v;
    else if (strcmp(a, "--order") == 0)
      o->order = atoi(v);
    else if (strcmp(a, "--stepper") == 0)
      o->stepper = v;
    else if (strcmp(a, "--rtol") == 0)
      o->rtol = atof(v);
    else if (strcmp(a, "--depth") == 0)
      o->depth = atof(v);
    else if (strcmp(a, "--beads") == 0 || strcmp(a, "--scales") == 0) {
      int cnt = 0;
      char buf[256];
      snprintf(buf, sizeof buf, "%s", v);
      for (char *s = NULL, *t = strtok_r(buf, ",", &s); t && cnt < 8; t = strtok_r(NULL, ",", &s), cnt++) {
        if (a[2] == 'b')
          o->nlist[cnt] = atoi(t);
        else if (cnt < 4)
          o->scales[cnt] = atof(t);
      }
      if (a[2] == 'b')
        o->nn = cnt;
      else
        o->ns = cnt < 4 ? cnt : 4;
    } else
      return -1;
  }
  if (o->runs < 1 || o->nn < 1 || o->ns < 1 || !(o->depth > 0) || !(o->rtol > 0)) return -1;
  for (int k = 0; k < o->nn; k++)
    if (o->nlist[k] < 2 || o->nlist[k] > 64) return -1;
  return 0;
}

int main(int argc, char **argv) {
  int rank = 0, size = 1;
#ifdef HF_SWEEP_MPI
  MPI_Init(&argc, &argv);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
#endif
  opts o;
  const int p = parse(argc, argv, &o);
  if (p != 0) {
    if (rank == 0)
      fprintf(p > 0 ? stdout : stderr,
              "usage: hydrofiber-sweep [--runs R] [--beads 3,4,5,6] [--scales 1,0.5,2] [--seed S]\n"
              "                        [--mobility multipole|rp|free] [--order L] [--depth D]\n"
              "                        [--stepper ros34pw2|dopri5|...] [--rtol R] [--list]\n"
              "Runs R pairs per bead count and deviation scale (theta = 90 +- 15 deg, phi +- 15 deg,\n"
              "centres +- 0.5 d per axis, all times the scale), classifies each over a fall of D = 250 d.\n"
              "--list also prints every run: the horizontal distance of the centres at the start (dH0)\n"
              "and at the end (dH1), their vertical distance (dZ1), t_end and the mean centre height zc.\n"
              "With MPI: mpirun -n P hydrofiber-sweep ...; the table does not depend on P.\n");
#ifdef HF_SWEEP_MPI
    MPI_Finalize();
#endif
    return p > 0 ? 0 : 2;
  }
  const long total = (long)o.nn * o.ns * o.runs;
  double *res = calloc((size_t)total * NRES, sizeof *res), *all = calloc((size_t)total * NRES, sizeof *all);
  if (!res || !all) return 1;
  for (long i = rank; i < total; i += size) {
    const int k = (int)(i / ((long)o.ns * o.runs)), q = (int)((i / o.runs) % o.ns);
    result r = one_run(&o, o.nlist[k], o.scales[q], i);
    memcpy(res + NRES * i, &r, sizeof r);
  }
#ifdef HF_SWEEP_MPI
  MPI_Reduce(res, all, (int)(NRES * total), MPI_DOUBLE, MPI_SUM, 0, MPI_COMM_WORLD);
#else
  memcpy(all, res, (size_t)total * NRES * sizeof *res);
#endif
  if (rank == 0) {
    char model[64] = "";
    if (strcmp(o.mobility, "multipole") == 0) snprintf(model, sizeof model, " L=%d lubrication", o.order);
    printf("# hydrofiber-sweep (libhydrofiber %s): seed %llu, %d runs per cell, mobility %s%s, "
           "stepper %s rtol %g, fall %g d\n",
           hf_version_string(), o.seed, o.runs, o.mobility, model, o.stepper, o.rtol, o.depth);
    printf("| N | deviation scale | together | apart horizontally | both | apart vertically | failed |\n|---|---|---|---|---|---|---|\n");
    for (int k = 0; k < o.nn; k++)
      for (int q = 0; q < o.ns; q++) {
        int cnt[5] = {0};
        for (int j = 0; j < o.runs; j++) {
          const result *r = (const result *)(all + NRES * (((long)k * o.ns + q) * o.runs + j));
          if (r->status != 0) {
            cnt[4]++;
            continue;
          }
          const int hor = r->dH1 > 1.5 * r->dH0, ver = fabs(r->dZ1) > 2.0;
          cnt[hor && ver ? 2 : hor ? 1 : ver ? 3 : 0]++;
        }
        printf("| %d | %g | %d | %d | %d | %d | %d |\n", o.nlist[k], o.scales[q], cnt[0], cnt[1], cnt[2], cnt[3], cnt[4]);
      }
    printf("\nPaper (experiment, 56 trials): 39 together, 5 apart horizontally, 7 both, 5 apart vertically.\n");
    if (o.list) {
      printf("\n| run | N | deviation scale | dH0 (d) | dH1 (d) | dZ1 (d) | t_end (tau) | zc (d) | status |\n"
             "|---|---|---|---|---|---|---|---|---|\n");
      for (long i = 0; i < total; i++) {
        const result *r = (const result *)(all + NRES * i);
        printf("| %ld | %d | %g | %.17g | %.17g | %.17g | %.17g | %.17g | %s |\n", i,
               o.nlist[i / ((long)o.ns * o.runs)], o.scales[(i / o.runs) % o.ns], r->dH0, r->dH1, r->dZ1, r->t_end,
               r->zc, r->status == 0 ? "ok" : "failed");
      }
    }
  }
  free(res);
  free(all);
#ifdef HF_SWEEP_MPI
  MPI_Finalize();
#endif
  return 0;
}
