/* hf-bench steppers: work against precision of the steppers on scene S2, and
 * the paper's long run of S1 with the candidate default settings. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include <hydrofiber.h>

#include "bench.h"
#include "example.h"

#define PROG "hf-bench steppers"

#define SB_MAXB 64   /* S2 has 8 beads */
#define SB_MAXRUN 40 /* runs per case */
#define SB_NCASE 4   /* rp, multipole; each without and with output times */

enum { SB_RK4, SB_DOPRI5, SB_ROS_ON, SB_ROS_OFF, SB_REF, SB_NCURVE };
static const char *const sb_curve_label[SB_NCURVE] = {"rk4", "dopri5", "ros34pw2 reuse on", "ros34pw2 reuse off",
                                                       "dopri5 reference"};

typedef struct sb_run {
  const char *mob; /* "rp" or "multipole" */
  int curve;       /* SB_* */
  double par;      /* rk4: dt; adaptive steppers: rtol */
  double atol;
  int role;        /* 0: table run, 1: reference, 2: second reference (checks the first) */
  double dt_out;   /* steps also land on its multiples (0: only on t_end) */
  int status;      /* HF_OK, or the failure */
  char why[200];   /* failure text */
  double t_reached, err, wall, cpu;
  bench_counts n;
  double x[3 * SB_MAXB];
} sb_run;

typedef struct sb_opts {
  const char *outdir;
  int quick, mob_mask; /* bit 0: rp, bit 1: multipole */
  double t_end, dt_out, max_cpu; /* dt_out > 0: also the cases with output times */
  int plot;
  int long_run; /* also the S1 long runs (sb_long) */
} sb_opts;

static const char *sb_stepper(int curve) {
  return curve == SB_RK4 ? "rk4" : (curve == SB_ROS_ON || curve == SB_ROS_OFF) ? "ros34pw2" : "dopri5";
}


/* atol rule of the whole table (the pair of scene S2: rtol 1e-8, atol 1e-10). */
static double sb_atol(double rtol) { return 1e-2 * rtol; }

static size_t sb_add(sb_run *r, size_t n, const char *mob, int curve, double par, int role) {
  if (n >= SB_MAXRUN) return n;
  const double dt_out = r[0].dt_out; /* set by the caller for the whole case */
  memset(&r[n], 0, sizeof r[n]);
  r[n].dt_out = dt_out;
  r[n].mob = mob;
  r[n].curve = curve;
  r[n].par = par;
  r[n].atol = curve == SB_RK4 ? 0.0 : sb_atol(par);
  r[n].role = role;
  r[n].err = NAN;
  return n + 1;
}

/* The runs of one mobility; references first (the errors need them). The
 * reference is dopri5 at 1e3 x the tightest tolerance of the table, the
 * second reference at 1e2 x: their distance bounds the reference's error. */
static size_t sb_plan(sb_run *r, const char *mob, const sb_opts *o, double dt_out, int refs) {
  size_t n = 0;
  r[0].dt_out = dt_out;
  const int rp = strcmp(mob, "rp") == 0;
  if (o->quick) {
    static const double dt[] = {0.2, 0.1, 0.05}, dtol[] = {1e-4, 1e-6, 1e-8}, rtol[] = {1e-4, 1e-6};
    if (refs) {
      n = sb_add(r, n, mob, SB_REF, 1e-11, 1);
      n = sb_add(r, n, mob, SB_REF, 1e-10, 2);
    }
    for (size_t i = 0; i < 3; i++) n = sb_add(r, n, mob, SB_RK4, dt[i], 0);
    for (size_t i = 0; i < 3; i++) n = sb_add(r, n, mob, SB_DOPRI5, dtol[i], 0);
    for (int c = SB_ROS_ON; c <= SB_ROS_OFF; c++)
      for (size_t i = 0; i < 2; i++) n = sb_add(r, n, mob, c, rtol[i], 0);
    return n;
  }
  /* rk4: the stiff bond modes bound the step (the largest steps are expected
   * to fail); lubrication slows those modes, so multipole allows larger ones. */
  static const double dt_rp[] = {1, 0.5, 0.4, 0.3, 0.25, 0.1, 0.05, 0.025}, dt_mp[] = {4, 3, 2, 1, 0.5, 0.25};
  if (refs) {
    n = sb_add(r, n, mob, SB_REF, 1e-13, 1);
    n = sb_add(r, n, mob, SB_REF, 1e-12, 2);
  }
  const double *dt = rp ? dt_rp : dt_mp;
  const size_t ndt = rp ? sizeof dt_rp / sizeof *dt_rp : sizeof dt_mp / sizeof *dt_mp;
  /* with output times a fixed step longer than dt_out is dt_out: not a new setting */
  for (size_t i = 0; i < ndt; i++)
    if (!(dt_out > 0.0 && dt[i] > dt_out)) n = sb_add(r, n, mob, SB_RK4, dt[i], 0);
  for (int e = 4; e <= 10; e++) n = sb_add(r, n, mob, SB_DOPRI5, pow(10.0, -e), 0);
  for (int c = SB_ROS_ON; c <= SB_ROS_OFF; c++)
    for (int e = 3; e <= 8; e++) n = sb_add(r, n, mob, c, pow(10.0, -e), 0);
  return n;
}

static void sb_execute(sb_run *r, const sb_opts *o) {
  const double dt_out = r->dt_out;
  hf_scene *sc = NULL;
  hf_system *sys = NULL;
  hf_mobility *mob = NULL;
  hf_stepper *st = NULL;
  const char *msg = "";
  r->status = HF_EINVAL;
  if (hf_scene_create(&sc) != HF_OK) {
    snprintf(r->why, sizeof r->why, "out of memory");
    return;
  }
  int rc = hf_scene_parse_string(sc, ex_scene_text(1), "S2");
  if (rc == HF_OK) rc = hf_scene_set(sc, "mobility", r->mob);
  if (rc == HF_OK) rc = hf_scene_build_system(sc, &sys);
  if (rc == HF_OK) rc = hf_scene_build_mobility(sc, &mob);
  if (rc != HF_OK) {
    hf_scene_last_error(sc, &msg);
    goto setup_fail;
  }
  if (hf_system_num_beads(sys) > SB_MAXB) {
    rc = HF_EDIM;
    msg = "too many beads";
    goto setup_fail;
  }
  if ((rc = hf_stepper_create(&st, sb_stepper(r->curve), sys, mob)) != HF_OK) {
    msg = "cannot create the stepper";
    goto setup_fail;
  }
  if (r->curve == SB_RK4)
    rc = hf_stepper_set_dt(st, r->par);
  else
    rc = hf_stepper_set_tolerances(st, r->par, r->atol);
  if (rc == HF_OK && (r->curve == SB_ROS_ON || r->curve == SB_ROS_OFF))
    rc = hf_stepper_set_mobility_reuse(st, r->curve == SB_ROS_ON);
  if (rc != HF_OK) {
    hf_stepper_last_error(st, &msg);
    goto setup_fail;
  }
  /* Our own step loop (as hf_stepper_integrate lands on output times) so that
   * a run can be cut off at its CPU budget. Setup is not timed. */
  const size_t nb = hf_system_num_beads(sys);
  double t = 0.0;
  size_t k = 1;
  const double w0 = ex_wall(), c0 = ex_cpu();
  rc = HF_OK;
  while (t < o->t_end) {
    double tmax = o->t_end;
    if (dt_out > 0.0 && (double)k * dt_out < o->t_end) tmax = (double)k * dt_out;
    if ((rc = hf_stepper_step(st, &t, tmax)) != HF_OK) {
      hf_stepper_last_error(st, &msg);
      snprintf(r->why, sizeof r->why, "failed at t = %.4g: %s", t, msg);
      break;
    }
    if (t >= tmax) k++;
    const double *x = hf_system_positions(sys);
    int bad = 0;
    for (size_t i = 0; i < 3 * nb; i++) bad |= !(fabs(x[i]) < 1e8);
    if (bad) {
      rc = HF_EDOMAIN;
      snprintf(r->why, sizeof r->why, "blew up at t = %.4g", t);
      break;
    }
    if ((hf_stepper_num_steps(st) & 63) == 0 && ex_cpu() - c0 > o->max_cpu) {
      rc = HF_ESTEP;
      snprintf(r->why, sizeof r->why, "stopped at t = %.4g: CPU budget %.0f s", t, o->max_cpu);
      break;
    }
  }
  r->wall = ex_wall() - w0;
  r->cpu = ex_cpu() - c0;
  r->status = rc;
  r->t_reached = t;
  memcpy(r->x, hf_system_positions(sys), 3 * nb * sizeof *r->x);
  bench_counts_read(st, &r->n);
  hf_stepper_destroy(&st);
  hf_mobility_destroy(&mob);
  hf_system_destroy(&sys);
  hf_scene_destroy(&sc);
  return;
setup_fail:
  r->status = rc;
  snprintf(r->why, sizeof r->why, "setup failed: %s", msg ? msg : "");
  hf_stepper_destroy(&st);
  hf_mobility_destroy(&mob);
  hf_system_destroy(&sys);
  hf_scene_destroy(&sc);
}

static void sb_param(const sb_run *r, char *buf, size_t len) {
  if (r->curve == SB_RK4)
    snprintf(buf, len, "dt = %g", r->par);
  else
    snprintf(buf, len, "rtol = %.0e", r->par);
}

static int sb_ok(const sb_run *r) { return r->status == HF_OK && isfinite(r->err); }

static void sb_table(FILE *md, const sb_run *r, size_t n) {
  fprintf(md, "| stepper | setting | error at t_end (d) | wall (s) | CPU (s) | steps | rejected | forces | "
              "mobility evals | of which matrices | reuses | Jacobians | linear solves |\n"
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (size_t i = 0; i < n; i++) {
    char p[64], e[240];
    sb_param(&r[i], p, sizeof p);
    if (r[i].status != HF_OK)
      snprintf(e, sizeof e, "**%s**", r[i].why);
    else if (r[i].role == 1)
      snprintf(e, sizeof e, "(reference)");
    else
      snprintf(e, sizeof e, "%.2e%s", r[i].err, r[i].role == 2 ? " (vs reference)" : "");
    fprintf(md, "| %s | %s | %s | %.3g | %.3g | %zu | %zu | %zu | %zu | %zu | %zu | %zu | %zu |\n",
            sb_curve_label[r[i].curve], p, e, r[i].wall, r[i].cpu, r[i].n.steps, r[i].n.rejected, r[i].n.forces, r[i].n.mobility, r[i].n.matrices,
            r[i].n.reuses, r[i].n.jacobians, r[i].n.solves);
  }
}

/* Cheapest run (CPU time) among table runs of the curves in mask with error <= target; -1 if none. */
static int sb_cheapest(const sb_run *r, size_t n, double target, unsigned mask) {
  int best = -1;
  for (size_t i = 0; i < n; i++)
    if (r[i].role == 0 && sb_ok(&r[i]) && r[i].err <= target && (mask >> r[i].curve & 1u) &&
        (best < 0 || r[i].cpu < r[best].cpu))
      best = (int)i;
  return best;
}

static void sb_describe(FILE *md, const sb_run *r) {
  char p[64];
  sb_param(r, p, sizeof p);
  fprintf(md, "**%s at %s** (error %.1e d, CPU %.3g s, wall %.3g s, %zu steps, %zu mobility evaluations)",
          sb_curve_label[r->curve], p, r->err, r->cpu, r->wall, r->n.steps, r->n.mobility);
}

/* Recommendation sentences computed from the measured table. */
static void sb_recommend(FILE *md, const sb_run *r, size_t n, const char *mob, double ref_err, double t_end) {
  /* 1e-3 d is the goals' requirement; 1e-4 the same with a 10x margin for other scenes */
  static const double targets[4] = {1e-3, 1e-4, 1e-5, 1e-7};
  static const char *const why[4] = {" (the goals' requirement)", " (the requirement with a 10x margin)", "", ""};
  fprintf(md, "\n**%s.**\n\n", mob);
  for (int q = 0; q < 4; q++) {
    const double tg = targets[q];
    fprintf(md, "- error <= %.0e d at t = %g%s: ", tg, t_end, why[q]);
    if (!(ref_err < 0.3 * tg)) {
      fprintf(md, "not decidable here: the reference's own error (%.1e d) is not well below the target.\n", ref_err);
      continue;
    }
    const int b = sb_cheapest(r, n, tg, ~0u);
    if (b < 0) {
      fprintf(md, "no run of the table reaches it.\n");
      continue;
    }
    fprintf(md, "cheapest is ");
    sb_describe(md, &r[b]);
    /* the best of each other stepper, so that the choice can weigh robustness */
    int first = 1;
    for (int c = SB_RK4; c <= SB_ROS_OFF; c++) {
      if (c == r[b].curve) continue;
      const int o = sb_cheapest(r, n, tg, 1u << c);
      if (o < 0) continue;
      fprintf(md, first ? "; the cheapest of the others: " : ", ");
      first = 0;
      char p[64];
      sb_param(&r[o], p, sizeof p);
      fprintf(md, "%s (%s) at %.2g x the CPU time", sb_curve_label[c], p, r[o].cpu / fmax(r[b].cpu, 1e-9));
    }
    int close = 0;
    for (size_t i = 0; i < n; i++)
      if ((int)i != b && r[i].role == 0 && sb_ok(&r[i]) && r[i].err <= tg && r[i].curve != r[b].curve &&
          r[i].cpu <= 1.25 * r[b].cpu)
        close = 1;
    fprintf(md, ".%s\n", close ? " Another stepper is within 25 % of its CPU time, i.e. within the timing noise: "
                                 "compare the mobility evaluations." : "");
  }
}

/* Observations computed from one mobility's table: where dopri5's step is
 * set by stability rather than by the tolerance, and what the reuse saved. */
static void sb_observe(FILE *md, const sb_run *r, size_t n, double t_end) {
  const sb_run *d0 = NULL;
  int flat = 0;
  for (size_t i = 0; i < n; i++)
    if (r[i].role == 0 && r[i].curve == SB_DOPRI5 && sb_ok(&r[i])) {
      if (d0 == NULL) d0 = &r[i];
      if ((double)r[i].n.steps <= 1.15 * (double)d0->n.steps) flat = (int)i;
    }
  if (d0 && &r[flat] != d0) {
    const int capped = d0->dt_out > 0.0 && (double)d0->n.steps <= 1.15 * t_end / d0->dt_out;
    fprintf(md, "\ndopri5 takes about the same number of steps from rtol %.0e to %.0e (%zu to %zu): there its step is\n"
                "bounded by %s, not by the tolerance, so that a looser tolerance saves nothing.\n",
            d0->par, r[flat].par, d0->n.steps, r[flat].n.steps,
            capped ? "the output interval" : "the stability of the stiff bond modes");
  }
  double c_on = 0, c_off = 0;
  size_t m_on = 0, m_off = 0, e_on = 0, e_off = 0;
  int pairs = 0;
  for (size_t i = 0; i < n; i++) {
    if (r[i].role != 0 || r[i].curve != SB_ROS_ON || !sb_ok(&r[i])) continue;
    for (size_t j = 0; j < n; j++)
      if (r[j].role == 0 && r[j].curve == SB_ROS_OFF && sb_ok(&r[j]) && r[j].par == r[i].par) {
        c_on += r[i].cpu, c_off += r[j].cpu, m_on += r[i].n.matrices, m_off += r[j].n.matrices, e_on += r[i].n.mobility, e_off += r[j].n.mobility;
        pairs++;
      }
  }
  size_t old_used = 0;
  for (size_t i = 0; i < n; i++)
    if (r[i].curve == SB_ROS_ON && r[i].n.reuses > r[i].n.matrices) old_used += r[i].n.reuses - r[i].n.matrices;
  if (pairs > 0)
    fprintf(md, "\nros34pw2, mobility reuse on against off, summed over the %d tolerances: %zu against %zu dense matrices,\n"
                "%zu against %zu mobility evaluations (matrices and applies), %.3g against %.3g s of CPU; %zu stage\n"
                "velocities were served by an older matrix (the rest of the saving is in W only).\n",
            pairs, m_on, m_off, e_on, e_off, c_on, c_off, old_used);
}

/* Where the CLI's current defaults (a fresh scene's keys) stand in the table. */
static void sb_defaults(FILE *md, sb_run *const runs[SB_NCASE], const size_t nrun[SB_NCASE], const char *const title[SB_NCASE]) {
  hf_scene *sc = NULL;
  char stp[32] = "", rt[32] = "", at[32] = "", mb[32] = "", od[32] = "", lb[32] = "";
  if (hf_scene_create(&sc) != HF_OK) return;
  const int ok = hf_scene_get(sc, "stepper", stp, sizeof stp) == HF_OK && hf_scene_get(sc, "rtol", rt, sizeof rt) == HF_OK &&
                 hf_scene_get(sc, "atol", at, sizeof at) == HF_OK && hf_scene_get(sc, "mobility", mb, sizeof mb) == HF_OK &&
                 hf_scene_get(sc, "order", od, sizeof od) == HF_OK && hf_scene_get(sc, "lubrication", lb, sizeof lb) == HF_OK;
  hf_scene_destroy(&sc);
  if (!ok) return;
  const double rtol = strtod(rt, NULL), atol = strtod(at, NULL);
  int nfound = 0;
  fprintf(md, "\nThe CLI's current defaults (a scene without run keys): mobility %s (order %s, lubrication %s), "
              "stepper %s, rtol %.3g, atol %.3g%s. That setting in the tables:",
          mb, od, lb, stp, rtol, atol, fabs(atol - sb_atol(rtol)) <= 1e-6 * atol ? "" : " (not the table's atol = 1e-2 rtol)");
  for (int m = 0; m < SB_NCASE; m++)
    for (size_t i = 0; i < nrun[m]; i++) {
      const sb_run *r = &runs[m][i];
      if (r->role != 0 || strcmp(sb_stepper(r->curve), stp) != 0 || r->curve == SB_ROS_OFF ||
          !(fabs(r->par - rtol) <= 1e-6 * rtol))
        continue;
      fprintf(md, "%s %s: error %s%.1e d at CPU %.3g s", nfound++ ? ";" : "", title[m], sb_ok(r) ? "" : "(failed) ", r->err,
              r->cpu);
      const int b = sb_cheapest(runs[m], nrun[m], 1e-3, ~0u);
      if (b >= 0) fprintf(md, ", %.2g x the cheapest run within 1e-3 d", r->cpu / fmax(runs[m][b].cpu, 1e-9));
    }
  fprintf(md, "%s\n", nfound ? "." : " none (not a setting of the tables).");
}

static void sb_machine(FILE *md) {
  char cpu_model[256] = "unknown";
  FILE *f = fopen("/proc/cpuinfo", "r");
  if (f) {
    char line[512];
    while (fgets(line, sizeof line, f))
      if (strncmp(line, "model name", 10) == 0) {
        const char *c = strchr(line, ':');
        if (c) {
          c++;
          while (*c == ' ' || *c == '\t') c++;
          snprintf(cpu_model, sizeof cpu_model, "%s", c);
          cpu_model[strcspn(cpu_model, "\n")] = '\0';
        }
        break;
      }
    fclose(f);
  }
  char date[64] = "?";
  const time_t now = time(NULL);
  struct tm tmv;
  if (gmtime_r(&now, &tmv)) strftime(date, sizeof date, "%Y-%m-%d %H:%M UTC", &tmv);
  const char *threads = getenv("OPENBLAS_NUM_THREADS");
  fprintf(md,
          "Machine: %ld online processors, CPU \"%s\", OPENBLAS_NUM_THREADS=%s; %s; libhydrofiber %s.\n\n",
          sysconf(_SC_NPROCESSORS_ONLN), cpu_model, threads ? threads : "unset", date, hf_version_string());
}

/* Data file: one block (two blank lines apart) per mobility and curve, so
 * that gnuplot's `index` selects a curve. Returns the number of blocks; the
 * block index of (mobility m, curve c) goes to blk[m][c] (-1: none). */
static int sb_write_dat(FILE *dat, sb_run *const runs[SB_NCASE], const size_t nrun[SB_NCASE], int blk[SB_NCASE][SB_NCURVE]) {
  fprintf(dat, "# hf-bench steppers: scene S2, error of the bead positions at t_end against the reference\n"
               "# columns: mobility stepper reuse role dt_or_rtol atol status err_d wall_s cpu_s steps rejected "
               "force_evals mobility_evals matrices reuses jacobians solves t_reached dt_out\n"
               "# role: run (table), ref (the reference), refcheck (second reference; err = its distance from ref)\n"
               "# dt_out: steps also land on its multiples (0: only on t_end); such runs use the dt_out = 0 reference\n");
  int nb = 0;
  for (int m = 0; m < SB_NCASE; m++)
    for (int c = 0; c < SB_NCURVE; c++) {
      blk[m][c] = -1;
      int any = 0;
      for (size_t i = 0; i < nrun[m]; i++) {
        const sb_run *r = &runs[m][i];
        if (r->curve != c) continue;
        if (!any) {
          if (nb > 0) fprintf(dat, "\n\n");
          fprintf(dat, "# block %d: %s %s dt_out %g\n", nb, r->mob, sb_curve_label[c], r->dt_out);
          blk[m][c] = nb++;
          any = 1;
        }
        fprintf(dat, "%s %s %s %s %.6e %.6e %s %.6e %.6e %.6e %zu %zu %zu %zu %zu %zu %zu %zu %.6e %g\n", r->mob,
                sb_stepper(c), c == SB_ROS_ON ? "on" : c == SB_ROS_OFF ? "off" : "-",
                r->role == 0 ? "run" : r->role == 1 ? "ref" : "refcheck", r->par, r->atol,
                r->status == HF_OK ? "ok" : "failed", r->role == 1 ? 0.0 : r->err, r->wall, r->cpu, r->n.steps,
                r->n.rejected, r->n.forces, r->n.mobility, r->n.matrices, r->n.reuses, r->n.jacobians, r->n.solves, r->t_reached, r->dt_out);
      }
    }
  return nb;
}

static void sb_plot(const char *outdir, const char *const title[SB_NCASE], const size_t nrun[SB_NCASE],
                    int blk[SB_NCASE][SB_NCURVE]) {
  char *script = NULL;
  size_t len = 0;
  FILE *g = open_memstream(&script, &len);
  if (g == NULL) return;
  int np = 0;
  for (int m = 0; m < SB_NCASE; m++) np += nrun[m] > 0;
  if (np == 0) np = 1;
  /* one row per case: error against wall time (as asked) and against CPU time (less noisy on shared cores) */
  fprintf(g, "set terminal pngcairo size 1400,%d noenhanced\nset output 'accuracy-steppers.png'\n"
             "set datafile missing 'nan'\nset logscale xy\nset autoscale xfix\nset grid\nset format y '%%.0e'\n"
             "set ylabel 'max bead position error at t_end (d)'\n"
             "set key bottom left\nset multiplot layout %d,2\n",
          450 * np, np);
  static const int pt[4] = {7, 5, 9, 11};
  for (int m = 0; m < SB_NCASE; m++) {
    if (nrun[m] == 0) continue;
    for (int col = 0; col < 2; col++) {
      fprintf(g, "set title 'S2, %s'\nset xlabel '%s time of the run (s)'\nplot", title[m], col ? "CPU" : "wall");
      for (int c = SB_RK4; c <= SB_ROS_OFF; c++) {
        if (blk[m][c] < 0) continue;
        /* failed runs have err nan and drop out; error 0 cannot occur off the reference */
        fprintf(g, " 'accuracy-steppers.dat' index %d u %d:(strcol(7) eq \"ok\" ? $8 : 1/0) w lp pt %d t '%s',",
                blk[m][c], col ? 10 : 9, pt[c], sb_curve_label[c]);
      }
      fprintf(g, " 1e-3 w l dt 2 lc 'black' t 'requirement 1e-3 d'\n");
    }
  }
  fprintf(g, "unset multiplot\n");
  if (fclose(g) == 0) ex_gnuplot(PROG, outdir, "accuracy-steppers.gp", script);
  free(script);
}

static void sb_help(FILE *f) {
  fprintf(f,
          "usage: hf-bench steppers [--out DIR] [--quick] [--mobility rp|multipole|both]\n"
          "                                 [--t-end T] [--dt-out DT] [--max-run-cpu S] [--no-plot]\n"
          "                                 [--no-long]\n"
          "\n"
          "Work against precision of the steppers on scene S2: rk4 at several fixed steps, dopri5\n"
          "at rtol 1e-4..1e-10 and ros34pw2 at rtol 1e-3..1e-8 with mobility reuse on and off\n"
          "(atol = 1e-2 rtol), under Rotne-Prager and multipole L = 3 with lubrication. Error:\n"
          "the largest bead position distance (d) at t_end from a dopri5 reference at rtol 1e-13,\n"
          "itself checked against dopri5 at 1e-12. Writes DIR/accuracy-steppers.md, .dat and .png\n"
          "(gnuplot). With the multipole mobility it also runs S1's long run to contact (the paper's\n"
          "long runs) with dopri5 and ros34pw2 at several tolerances: the part of the work the S2\n"
          "window does not show, and the reason for the CLI's defaults. Run it with\n"
          "OPENBLAS_NUM_THREADS=1; about 9 min of CPU in full.\n"
          "\n"
          "  --out DIR          output directory (default hf-bench-out; docs only when named)\n"
          "  --quick            a few cheap runs under rp to t_end = 50 (a test of the program)\n"
          "  --mobility M       rp, multipole or both (default both; --quick: rp)\n"
          "  --t-end T          end time in tau (default 1500; --quick: 50)\n"
          "  --dt-out DT        second table per mobility with steps landing on every multiple of\n"
          "                     DT, as 'hydrofiber run' does with dense output off (default 1; 0: no such\n"
          "                     table; --quick: 0)\n"
          "  --max-run-cpu S    stop (and report) a run after S seconds of CPU (default 300)\n"
          "  --no-plot          do not call gnuplot\n"
          "  --no-long          leave out the S1 long runs\n");
}

static int sb_main(const sb_opts *op, sb_run *const runs[SB_NCASE], int argc, char **argv);

int bench_steppers(int argc, char **argv) {
  sb_opts o = {"hf-bench-out", 0, 3, NAN, NAN, 300.0, 1, 1};
  int mob_set = 0;
  for (int i = 1; i < argc; i++) {
    const char *a = argv[i];
    if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
      sb_help(stdout);
      return 0;
    }
    if (strcmp(a, "--quick") == 0) {
      o.quick = 1;
      continue;
    }
    if (strcmp(a, "--no-plot") == 0) {
      o.plot = 0;
      continue;
    }
    if (strcmp(a, "--no-long") == 0) {
      o.long_run = 0;
      continue;
    }
    if (i + 1 >= argc) {
      fprintf(stderr, PROG ": %s needs a value (or is unknown; see --help)\n", a);
      return 2;
    }
    const char *v = argv[++i];
    if (strcmp(a, "--out") == 0)
      o.outdir = v;
    else if (strcmp(a, "--mobility") == 0) {
      mob_set = 1;
      if (strcmp(v, "rp") == 0)
        o.mob_mask = 1;
      else if (strcmp(v, "multipole") == 0)
        o.mob_mask = 2;
      else if (strcmp(v, "both") == 0)
        o.mob_mask = 3;
      else {
        fprintf(stderr, PROG ": --mobility takes rp, multipole or both\n");
        return 2;
      }
    } else if (strcmp(a, "--t-end") == 0) {
      if (!ex_real(PROG, a, v, &o.t_end)) return 2;
      if (!(o.t_end > 0.0)) {
        fprintf(stderr, PROG ": --t-end must be > 0\n");
        return 2;
      }
    } else if (strcmp(a, "--dt-out") == 0) {
      if (!ex_real(PROG, a, v, &o.dt_out)) return 2;
      if (o.dt_out < 0.0) {
        fprintf(stderr, PROG ": --dt-out must be >= 0\n");
        return 2;
      }
    } else if (strcmp(a, "--max-run-cpu") == 0) {
      if (!ex_real(PROG, a, v, &o.max_cpu)) return 2;
    } else {
      fprintf(stderr, PROG ": unknown option %s\n", a);
      return 2;
    }
  }
  /* the pages are written after minutes of runs: check the folder first */
  if (ex_output_dir(PROG, o.outdir) != 0) return 1;
  if (o.quick && !mob_set) o.mob_mask = 1;
  if (isnan(o.t_end)) o.t_end = o.quick ? 50.0 : 1500.0;
  if (isnan(o.dt_out)) o.dt_out = o.quick ? 0.0 : 1.0;
  sb_run *runs[SB_NCASE];
  int okm = 1;
  for (int k = 0; k < SB_NCASE; k++) okm &= (runs[k] = calloc(SB_MAXRUN, sizeof(sb_run))) != NULL;
  const int rc = okm ? sb_main(&o, runs, argc, argv) : 1;
  for (int k = 0; k < SB_NCASE; k++) free(runs[k]);
  return rc;
}

/* Cases: k = 2 m + q, mobility m (rp, multipole), q = 0 steps land only on
 * t_end, q = 1 also on every multiple of dt_out (the reference of q = 0 serves
 * both, since they approximate the same solution). */
/* The paper's long run (S1 to contact, multipole L = 3 + lubrication, steps
 * landing every 10 tau like hf-paper's long runs): the part of the
 * work the S2 window above does not show, and what the CLI defaults are for. */
static void sb_long(FILE *md, const sb_run *mp, size_t nmp, double t_end) {
  typedef struct lsetting { const char *stepper, *rtol, *atol; } lsetting;
  static const lsetting set[] = {{"dopri5", "1e-6", "1e-8"},  {"dopri5", "1e-8", "1e-10"}, {"ros34pw2", "1e-5", "1e-7"},
                                 {"ros34pw2", "1e-6", "1e-8"}, {"ros34pw2", "1e-7", "1e-9"}};
  enum { NL = sizeof set / sizeof set[0] };
  bench_long_result r[NL];
  for (int i = 0; i < NL; i++) {
    const char *kv[] = {"stepper", set[i].stepper, "rtol", set[i].rtol, "atol", set[i].atol, NULL};
    bench_long_run(ex_scene_text(0), kv, 40000.0, 1.005, 10.0, &r[i]);
    fprintf(stderr, "hf-bench: S1 long run %s %s: t = %.3f, %.3g s CPU, %zu steps\n", set[i].stepper, set[i].rtol, r[i].t,
            r[i].cpu, r[i].steps);
  }
  fprintf(md, "\n## The paper's long run (why the defaults)\n\n"
              "Scene S1 from t = 0 until the closest end beads are 1.005 d apart (the paper's long runs, about\n"
              "18 000 tau), multipole L = 3 with lubrication, as `hydrofiber run` does it (dense output: the\n"
              "output times do not shorten the steps), one run each:\n\n"
              "| stepper | rtol, atol | contact time (tau) | CPU (s) | wall (s) | steps | rejected | mobility evals | of which matrices |\n"
              "|---|---|---|---|---|---|---|---|---|\n");
  int best = -1;
  for (int i = 0; i < NL; i++) {
    fprintf(md, "| %s | %s, %s | %s%.3f | %.2f | %.2f | %zu | %zu | %zu | %zu |\n", set[i].stepper, set[i].rtol,
            set[i].atol, r[i].status == HF_OK && r[i].stop == HF_STOP_EVENT ? "" : "not reached, t = ", r[i].t, r[i].cpu,
            r[i].wall, r[i].steps, r[i].rejected, r[i].mobility, r[i].matrices);
  }
  const double tref = r[1].t;
  for (int i = 0; i < NL; i++)
    if (r[i].status == HF_OK && r[i].stop == HF_STOP_EVENT && fabs(r[i].t - tref) <= 0.1 &&
        (best < 0 || r[i].cpu < r[best].cpu))
      best = i;
  if (best < 0 || r[1].status != HF_OK) return;
  fprintf(md,
          "\nThe cheapest setting whose contact time is within 0.1 tau of dopri5 at rtol 1e-8 is **%s at rtol %s**\n"
          "(%.2f s CPU, %.1f x faster than dopri5 at 1e-8, %.1f x faster than dopri5 at 1e-6).",
          set[best].stepper, set[best].rtol, r[best].cpu, r[1].cpu / r[best].cpu, r[0].cpu / r[best].cpu);
  /* dopri5's step held by stability: about as many steps at rtol 1e-6 as at 1e-8 */
  if ((double)r[1].steps <= 1.15 * (double)r[0].steps)
    fprintf(md, " dopri5 takes about the same number of steps at rtol 1e-6 and 1e-8 (%zu and %zu): its mean step,\n"
                "%.1f tau, is held by the stability of the bond modes, not by the tolerance.",
            r[0].steps, r[1].steps, r[1].t / (double)r[1].steps);
  else
    fprintf(md, " dopri5 takes %zu steps at rtol 1e-6 and %zu at 1e-8: its step follows the tolerance.", r[0].steps,
            r[1].steps);
  if ((double)r[4].steps >= 1.5 * (double)r[2].steps)
    fprintf(md, " ros34pw2 (L-stable, linearly implicit) takes steps set by accuracy:\n%zu, %zu and %zu at rtol 1e-5, 1e-6, 1e-7.",
            r[2].steps, r[3].steps, r[4].steps);
  fprintf(md, "\n");
  /* the defaults of a scene without run keys, against the multipole table of S2 */
  hf_scene *sc = NULL;
  char dst[32] = "?", drt[32] = "?", dat_[32] = "?";
  if (hf_scene_create(&sc) == HF_OK) {
    hf_scene_get(sc, "stepper", dst, sizeof dst);
    hf_scene_get(sc, "rtol", drt, sizeof drt);
    hf_scene_get(sc, "atol", dat_, sizeof dat_);
  }
  hf_scene_destroy(&sc);
  const double drtol = strtod(drt, NULL);
  double e_def = NAN, c_def = NAN, ratio_lo = INFINITY, ratio_hi = 0.0, loosest = NAN;
  for (size_t i = 0; i < nmp; i++)
    if (mp[i].curve == SB_ROS_ON && mp[i].role == 0 && sb_ok(&mp[i])) {
      if (fabs(mp[i].par / drtol - 1.0) < 1e-9) e_def = mp[i].err, c_def = mp[i].cpu;
      ratio_lo = fmin(ratio_lo, mp[i].err / mp[i].par);
      ratio_hi = fmax(ratio_hi, mp[i].err / mp[i].par);
      if (mp[i].err <= 1e-4 && !(mp[i].par <= loosest)) loosest = mp[i].par;
    }
  fprintf(md, "\nThe scene files and the CLI default to **%s at rtol %g, atol %g**.", dst, drtol, strtod(dat_, NULL));
  if (strcmp(dst, "ros34pw2") == 0 && isfinite(e_def) && ratio_hi > 0.0) {
    fprintf(md, " On S2 at t = %g (multipole table above) ros34pw2's error at that rtol is %.1e d, and\n"
                "its error is %.0f-%.0f x its rtol over the table.", t_end, e_def, ratio_lo, ratio_hi);
    if (isfinite(loosest))
      fprintf(md, " The loosest ros34pw2 tolerance of that table within 1e-4 d (the 1e-3 d requirement with a\n"
                  "10x margin) is rtol %g%s.", loosest,
              fabs(loosest / drtol - 1.0) < 1e-9 ? ": the default" : " (not the default)");
  }
  const int b = sb_cheapest(mp, nmp, 1e-4, ~0u);
  if (b >= 0 && isfinite(c_def) && mp[b].cpu < c_def) {
    char p[64];
    sb_param(&mp[b], p, sizeof p);
    fprintf(md, " Over the S2 window alone (%g tau) %s at %s is cheaper within 1e-4 d (%.3g s CPU\n"
                "against the default's %.3g s: recommendations above): choose it for runs of that length.",
            t_end, sb_curve_label[mp[b].curve], p, mp[b].cpu, c_def);
  }
  fprintf(md, "\nros34pw2 factorises a dense 3M x 3M matrix a step (M beads); docs/guide.md (section 4) measures\n"
              "where that starts to matter.\n");
}
static int sb_main(const sb_opts *op, sb_run *const runs[SB_NCASE], int argc, char **argv) {
  const sb_opts o = *op;
  const char *const mobs[2] = {"rp", "multipole"};
  char title[SB_NCASE][160];
  const char *tp[SB_NCASE];
  for (int k = 0; k < SB_NCASE; k++) {
    if (k % 2)
      snprintf(title[k], sizeof title[k], "%s, steps landing on every %g tau", k / 2 ? "multipole L = 3 + lubrication"
                                                                                     : "Rotne-Prager (rp)", o.dt_out);
    else
      snprintf(title[k], sizeof title[k], "%s", k / 2 ? "multipole L = 3 + lubrication" : "Rotne-Prager (rp)");
    tp[k] = title[k];
  }
  size_t nrun[SB_NCASE] = {0, 0, 0, 0};
  double ref_err[SB_NCASE] = {NAN, NAN, NAN, NAN};
  const double c_all = ex_cpu(), w_all = ex_wall();
  size_t nb = 0;
  {
    hf_scene *sc = NULL;
    if (hf_scene_create(&sc) != HF_OK || hf_scene_parse_string(sc, ex_scene_text(1), "S2") != HF_OK) return 1;
    hf_system *sys = NULL;
    if (hf_scene_build_system(sc, &sys) != HF_OK) return 1;
    nb = hf_system_num_beads(sys);
    hf_system_destroy(&sys);
    hf_scene_destroy(&sc);
  }
  for (int m = 0; m < SB_NCASE; m++) {
    if (!(o.mob_mask >> (m / 2) & 1) || (m % 2 && !(o.dt_out > 0.0))) continue;
    sb_run *r = runs[m];
    const sb_run *ref = runs[m - m % 2];
    nrun[m] = sb_plan(r, mobs[m / 2], &o, m % 2 ? o.dt_out : 0.0, m % 2 == 0);
    ref_err[m] = ref_err[m - m % 2];
    for (size_t i = 0; i < nrun[m]; i++) {
      sb_execute(&r[i], &o);
      if (r[i].status == HF_OK && r[i].role == 2)
        r[i].err = ref_err[m] = bench_max_bead_distance(r[i].x, ref->x, nb);
      else if (r[i].status == HF_OK && r[i].role == 0)
        r[i].err = bench_max_bead_distance(r[i].x, ref->x, nb);
      char p[64];
      sb_param(&r[i], p, sizeof p);
      fprintf(stderr, "hf-bench: %s %s %s: error %.2e, %.3g s CPU, %zu steps%s%s\n", tp[m], sb_curve_label[r[i].curve],
              p, r[i].err, r[i].cpu, r[i].n.steps, r[i].status == HF_OK ? "" : "; ", r[i].status == HF_OK ? "" : r[i].why);
      if (r[i].role == 1 && r[i].status != HF_OK) {
        fprintf(stderr, "hf-bench: the reference run failed; no errors can be measured\n");
        return 1;
      }
    }
  }
  const double c_total = ex_cpu() - c_all, w_total = ex_wall() - w_all;
  char path[4200];
  snprintf(path, sizeof path, "%s/accuracy-steppers.dat", o.outdir);
  FILE *dat = fopen(path, "w");
  if (dat == NULL) {
    perror(path);
    return 1;
  }
  int blk[SB_NCASE][SB_NCURVE];
  sb_write_dat(dat, runs, nrun, blk);
  fclose(dat);
  snprintf(path, sizeof path, "%s/accuracy-steppers.md", o.outdir);
  FILE *md = fopen(path, "w");
  if (md == NULL) {
    perror(path);
    return 1;
  }
  fprintf(md, "# Steppers: error against work on scene S2\n\nGenerated by\n\n    OPENBLAS_NUM_THREADS=%s hf-bench",
          getenv("OPENBLAS_NUM_THREADS") ? getenv("OPENBLAS_NUM_THREADS") : "1");
  for (int i = 0; i < argc; i++) fprintf(md, " %s", argv[i]);
  fprintf(md, "\n\n(`hf-bench steppers`, examples/bench/steppers.c). Do not edit; rerun it instead.\n");
  if (o.quick) fprintf(md, "\n**This is a --quick run (a test of the program), not the measurement.**\n");
  fprintf(md, "\n");
  sb_machine(md);
  fprintf(md,
          "Scene S2 of the paper (`examples/scenes/S2.scene`: two fibers of 4 beads, d = 1, tau units, FENE\n"
          "bonds k = 14.544, window 0.01 d) from t = 0 to t_end = %g tau with each stepper. **Error**: the\n"
          "largest distance over the %zu beads between the position at t_end and that of the reference run, in\n"
          "units of d. Adaptive runs use atol = 1e-2 rtol (the ratio of the scenes' own atol / rtol); their\n"
          "first step is chosen automatically. %s\n\n"
          "The **reference** for each mobility is dopri5 at rtol 1e3 times tighter than the tightest tolerance\n"
          "of the table; a second reference 10 times looser estimates its error (the distance between the\n"
          "two; the true error of the tighter one is, for a converging method, smaller). Counts are from the\n"
          "`hf_stepper_num_*` functions: mobility evaluations are applies plus dense matrices (ros34pw2);\n"
          "\"reuses\" are velocities computed from a dense matrix instead of an apply (the matrix just evaluated\n"
          "at a step start, or, with reuse on, an older one). A run that fails (a step\n"
          "refused by the force or mobility evaluation, which for a fixed-step stepper ends the run) is\n"
          "reported with the time it reached.\n\n"
          "**Our accuracy requirement** (goals): the bead positions at t = 1500 tau within **1e-3 d** of the\n"
          "reference. The recommendations at the end are for that error (also with a 10x margin) and for\n"
          "two stricter ones.\n\n"
          "**Timing noise**: each configuration ran once on a machine with 2 shared cores, so wall times\n"
          "carry other processes' load; CPU time (CLOCK_PROCESS_CPUTIME_ID, one OpenBLAS thread) is the\n"
          "steadier measure and the one the recommendations use. Take both to about 20 %%; the mobility\n"
          "evaluation counts are exact. The whole bench took %.0f s of CPU (%.0f s wall).\n",
          o.t_end, nb,
          o.dt_out > 0.0 ? "Each mobility has two tables: steps landing only on t_end (the steppers' own\n"
                           "work against precision, and what `hydrofiber run` costs: with dense output, the default\n"
                           "of the adaptive steppers, output times are interpolated and do not shorten the steps), and\n"
                           "steps also landing on every output time (dense output off, `hf_stepper_set_dense_output`;\n"
                           "the interval is in the table's title), which caps steps longer than it; the second uses\n"
                           "the first's reference."
                         : "Steps land only on t_end, as in `hydrofiber run` with dense output (the default of the\n"
                           "adaptive steppers: output times are interpolated).",
          c_total, w_total);
  for (int m = 0; m < SB_NCASE; m++) {
    if (nrun[m] == 0) continue;
    const sb_run *ref = runs[m - m % 2];
    fprintf(md, "\n## %s\n\nReference: dopri5 at rtol %.0e%s, estimated error %.1e d (distance from dopri5 at rtol %.0e).\n\n",
            tp[m], ref[0].par, m % 2 ? " without output times (the table above)" : "", ref_err[m], ref[1].par);
    sb_table(md, runs[m], nrun[m]);
    sb_observe(md, runs[m], nrun[m], o.t_end);
  }
  fprintf(md, "\n![error against wall and CPU time](accuracy-steppers.png)\n\n"
              "Work-precision plot, log-log: error against wall time (left) and CPU time (right), one row per\n"
              "table, one curve per stepper (rk4 by step, the adaptive ones by tolerance); failed runs are\n"
              "absent from it (they are in the tables).\n");
  fprintf(md, "\n## Recommendation (computed from the tables above)\n\n"
              "For each mobility and target error, the table run with the least CPU time whose error at t_end\n"
              "is at most the target, and the cheapest run of each other stepper that reaches it.\n");
  for (int m = 0; m < SB_NCASE; m++)
    if (nrun[m]) sb_recommend(md, runs[m], nrun[m], tp[m], ref_err[m], o.t_end);
  sb_defaults(md, runs, nrun, tp);
  if (!o.quick && (o.mob_mask & 2) && o.long_run) sb_long(md, runs[2], nrun[2], o.t_end);
  fclose(md);
  if (o.plot) sb_plot(o.outdir, tp, nrun, blk);
  fprintf(stderr, "hf-bench: wrote %s (%.0f s CPU)\n", path, c_total);
  return 0;
}
