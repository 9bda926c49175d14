/* hydrofiber mobility: the dense translational mobility of given bead centres,
 * or (--apply) the velocities under given forces. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "hydrofiber.h"

static void help(FILE *f) {
  fprintf(f,
          "usage: hydrofiber mobility [--model rp|free|multipole] [--order L] [--lubrication on|off]\n"
          "                           [--grand] [--radius A] [--viscosity ETA]\n"
          "                           [--solver dense|iterative|auto] [--solver-tolerance T]\n"
          "                           [--threads N] [--apply FORCES]\n"
          "                           [FILE]\n"
          "\n"
          "Reads bead centres, one 'x y z' a line ('#' starts a comment), from FILE or\n"
          "standard input, and prints the 3M x 3M translational mobility of torque-free\n"
          "beads: one row a line, space-separated, %%.17g. Entry (3i+a, 3j+b) is velocity\n"
          "component a of bead i per unit force component b on bead j. With --grand: the\n"
          "6M x 6M grand mobility, bead by bead (U_i, Omega_i) against (F_i, T_i).\n"
          "With --apply: the torque-free velocities under the forces in FORCES (read like\n"
          "the positions, one 'fx fy fz' a line): M lines 'ux uy uz', %%.17g.\n"
          "\n"
          "  --model M       rp (Rotne-Prager-Yamakawa, default), free (free draining) or\n"
          "                  multipole (multipole expansion of order L)\n"
          "  --order L       multipole order, 1..16 (default 3)\n"
          "  --lubrication S on or off: lubrication correction of the multipole model (default on)\n"
          "  --grand         print the grand mobility (translation and rotation)\n"
          "  --solver S      dense, iterative (matrix-free) or auto (default: dense up to 256\n"
          "                  beads); multipole model only, accepted and ignored by rp and free\n"
          "  --solver-tolerance T  accuracy of the iterative path against the dense one\n"
          "                  (relative, 1e-14..1e-2, default 1e-6; docs/matrix-free.md)\n"
          "  --threads N     threads of the matrix-free pair loops (default 1; same numbers\n"
          "                  for any N; ignored by the dense path, rp and free)\n"
          "  --apply FORCES  print the velocities under these forces instead of the matrix\n"
          "  --radius A      bead radius (default 0.5)\n"
          "  --viscosity E   fluid viscosity (default 0.3183098861837907 = 1/pi)\n");
}

/* --apply: read the forces (one 'fx fy fz' a line, like the positions), print
 * the velocities. Returns the exit status. */
static int apply_forces(hf_mobility *m, const char *file, size_t n, const double *x) {
  FILE *in = strcmp(file, "-") == 0 ? stdin : fopen(file, "rb");
  if (in == NULL) {
    perror(file);
    return 1;
  }
  double *f = NULL;
  size_t nf = 0;
  char err[256];
  int rc = cli_read_positions(in, &f, &nf, err, sizeof err);
  if (in != stdin) fclose(in);
  if (rc != 0) {
    fprintf(stderr, "hydrofiber mobility: %s: %s\n", file, err);
    return 1;
  }
  if (nf != n) {
    fprintf(stderr, "hydrofiber mobility: %s has %zu forces for %zu beads\n", file, nf, n);
    free(f);
    return 1;
  }
  double *u = malloc((3 * n + 1) * sizeof *u);
  if (u == NULL) {
    fprintf(stderr, "hydrofiber mobility: out of memory for %zu beads\n", n);
    free(f);
    return 1;
  }
  rc = hf_mobility_apply(m, n, x, f, u);
  if (rc != HF_OK) {
    const char *msg;
    hf_mobility_last_error(m, &msg);
    fprintf(stderr, "hydrofiber mobility: %s\n", msg);
  } else {
    for (size_t i = 0; i < n; i++) printf("%.17g %.17g %.17g\n", u[3 * i], u[3 * i + 1], u[3 * i + 2]);
  }
  free(f);
  free(u);
  return rc == HF_OK ? 0 : 1;
}

int cmd_mobility(int argc, char **argv) {
  const char *model = "rp", *file = NULL, *solver = "auto", *forces = NULL;
  double radius = 0.5, viscosity = 0.3183098861837907, order = 3, threads = 1, solver_tol = HF_MOBILITY_SOLVER_TOLERANCE;
  int lubrication = 1, grand = 0, order_set = 0, lub_set = 0;
  for (int i = 1; i < argc; i++) {
    const char *a = argv[i];
    const char *val = NULL;
    if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
      help(stdout);
      return 0;
    }
    if (strcmp(a, "--grand") == 0) {
      grand = 1;
      continue;
    }
    if (strncmp(a, "--", 2) == 0 && a[2]) {
      const char *eq = strchr(a, '=');
      char name[64];
      size_t l = eq ? (size_t)(eq - a) : strlen(a);
      if (l >= sizeof name) l = sizeof name - 1;
      memcpy(name, a, l);
      name[l] = '\0';
      if (eq)
        val = eq + 1;
      else if (i + 1 < argc)
        val = argv[++i];
      else {
        fprintf(stderr, "hydrofiber mobility: %s needs a value\n", name);
        return 2;
      }
      if (strcmp(name, "--model") == 0)
        model = val;
      else if (strcmp(name, "--solver") == 0) {
        if (strcmp(val, "dense") != 0 && strcmp(val, "iterative") != 0 && strcmp(val, "auto") != 0) {
          fprintf(stderr, "hydrofiber mobility: --solver needs dense, iterative or auto, got '%s'\n", val);
          return 2;
        }
        solver = val;
      } else if (strcmp(name, "--solver-tolerance") == 0) {
        if (!cli_real(name, val, &solver_tol)) return 2;
      } else if (strcmp(name, "--threads") == 0) {
        if (!cli_real(name, val, &threads)) return 2;
        if (threads != floor(threads) || threads < 1 || threads > HF_MOBILITY_MAX_THREADS) {
          fprintf(stderr, "hydrofiber mobility: --threads needs an integer in 1..%d\n", HF_MOBILITY_MAX_THREADS);
          return 2;
        }
      } else if (strcmp(name, "--apply") == 0)
        forces = val;
      else if (strcmp(name, "--radius") == 0) {
        if (!cli_real(name, val, &radius)) return 2;
      } else if (strcmp(name, "--viscosity") == 0) {
        if (!cli_real(name, val, &viscosity)) return 2;
      } else if (strcmp(name, "--order") == 0) {
        if (!cli_real(name, val, &order)) return 2;
        if (order != floor(order) || order < 1 || order > HF_MULTIPOLE_MAX_ORDER) {
          fprintf(stderr, "hydrofiber mobility: --order needs an integer in 1..%d\n", HF_MULTIPOLE_MAX_ORDER);
          return 2;
        }
        order_set = 1;
      } else if (strcmp(name, "--lubrication") == 0) {
        if (strcmp(val, "on") == 0)
          lubrication = 1;
        else if (strcmp(val, "off") == 0)
          lubrication = 0;
        else {
          fprintf(stderr, "hydrofiber mobility: --lubrication needs on or off, got '%s'\n", val);
          return 2;
        }
        lub_set = 1;
      } else {
        fprintf(stderr, "hydrofiber mobility: unknown option %s (see --help)\n", name);
        return 2;
      }
    } else if (file == NULL) {
      file = a;
    } else {
      fprintf(stderr, "hydrofiber mobility: more than one input file\n");
      return 2;
    }
  }
  if (forces && grand) {
    fprintf(stderr, "hydrofiber mobility: --apply and --grand exclude each other\n");
    return 2;
  }
  if (!(radius > 0.0) || !(viscosity > 0.0)) {
    fprintf(stderr, "hydrofiber mobility: radius and viscosity must be > 0\n");
    return 2;
  }
  hf_mobility *m = NULL;
  int rc = hf_mobility_create(&m, model, radius, viscosity);
  if (rc != HF_OK) {
    fprintf(stderr, "hydrofiber mobility: cannot create model '%s': %s (known models: rp, free, multipole)\n",
            model, hf_strerror(rc));
    return 2;
  }
  hf_mobility_set_threads(m, (int)threads); /* in range: checked above */
  if (strcmp(hf_mobility_name(m), "multipole") == 0) {
    if ((rc = hf_mobility_set_order(m, (int)order)) == HF_OK) rc = hf_mobility_set_lubrication(m, lubrication);
    if (rc == HF_OK) rc = hf_mobility_set_solver(m, solver);
    if (rc == HF_OK) rc = hf_mobility_set_solver_tolerance(m, solver_tol);
    if (rc != HF_OK) {
      const char *msg;
      hf_mobility_last_error(m, &msg);
      fprintf(stderr, "hydrofiber mobility: %s\n", msg);
      hf_mobility_destroy(&m);
      return 2;
    }
  } else if (order_set || lub_set) {
    fprintf(stderr, "hydrofiber mobility: --order and --lubrication apply to --model multipole only\n");
    hf_mobility_destroy(&m);
    return 2;
  }
  FILE *in = stdin;
  if (file && strcmp(file, "-") != 0) {
    in = fopen(file, "rb");
    if (in == NULL) {
      fprintf(stderr, "hydrofiber mobility: cannot open %s: %s\n", file, strerror(errno));
      hf_mobility_destroy(&m);
      return 1;
    }
  }
  double *x = NULL;
  size_t n = 0;
  char err[256];
  rc = cli_read_positions(in, &x, &n, err, sizeof err);
  if (in != stdin) fclose(in);
  if (rc != 0) {
    fprintf(stderr, "hydrofiber mobility: %s: %s\n", file ? file : "<stdin>", err);
    hf_mobility_destroy(&m);
    return 1;
  }
  if (forces) {
    rc = apply_forces(m, forces, n, x);
    free(x);
    hf_mobility_destroy(&m);
    if (fflush(stdout) != 0) return 1;
    return rc;
  }
  const size_t dim = (grand ? 6 : 3) * n;
  double *M = malloc(dim * dim * sizeof *M);
  if (M == NULL) {
    fprintf(stderr, "hydrofiber mobility: out of memory for %zu beads\n", n);
    free(x);
    hf_mobility_destroy(&m);
    return 1;
  }
  rc = grand ? hf_mobility_grand_matrix(m, n, x, M) : hf_mobility_matrix(m, n, x, M);
  if (rc != HF_OK) {
    const char *msg;
    hf_mobility_last_error(m, &msg);
    fprintf(stderr, "hydrofiber mobility: %s\n", msg);
  } else {
    for (size_t i = 0; i < dim; i++) {
      for (size_t j = 0; j < dim; j++) printf(j ? " %.17g" : "%.17g", M[i * dim + j]);
      putchar('\n');
    }
  }
  free(M);
  free(x);
  hf_mobility_destroy(&m);
  if (fflush(stdout) != 0) return 1;
  return rc == HF_OK ? 0 : 1;
}
