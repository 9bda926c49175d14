/* hydrofiber mobility: the dense translational mobility of given bead centres. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "hydrofiber.h"

static void help(FILE *f) {
  fprintf(f,
          "usage: hydrofiber mobility [--model rp|free] [--radius A] [--viscosity ETA] [FILE]\n"
          "\n"
          "Reads bead centres, one 'x y z' a line ('#' starts a comment), from FILE or\n"
          "standard input, and prints the 3M x 3M translational mobility of torque-free\n"
          "beads: one row a line, space-separated, %%.17g. Entry (3i+a, 3j+b) is velocity\n"
          "component a of bead i per unit force component b on bead j.\n"
          "\n"
          "  --model M       rp (Rotne-Prager-Yamakawa, default) or free (free draining)\n"
          "  --radius A      bead radius (default 0.5)\n"
          "  --viscosity E   fluid viscosity (default 0.3183098861837907 = 1/pi)\n");
}

int cmd_mobility(int argc, char **argv) {
  const char *model = "rp", *file = NULL;
  double radius = 0.5, viscosity = 0.3183098861837907;
  for (int i = 1; i < argc; i++) {
    const char *a = argv[i];
    const char *val = NULL;
    if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
      help(stdout);
      return 0;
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
      else if (strcmp(name, "--radius") == 0) {
        if (!cli_real(name, val, &radius)) return 2;
      } else if (strcmp(name, "--viscosity") == 0) {
        if (!cli_real(name, val, &viscosity)) return 2;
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
  if (!(radius > 0.0) || !(viscosity > 0.0)) {
    fprintf(stderr, "hydrofiber mobility: radius and viscosity must be > 0\n");
    return 2;
  }
  hf_mobility *m = NULL;
  int rc = hf_mobility_create(&m, model, radius, viscosity);
  if (rc != HF_OK) {
    fprintf(stderr, "hydrofiber mobility: cannot create model '%s': %s (known models: rp, free)\n",
            model, hf_strerror(rc));
    return 2;
  }
  FILE *in = stdin;
  if (file && strcmp(file, "-") != 0) {
    in = fopen(file, "rb");
    if (in == NULL) {
      perror(file);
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
  double *M = malloc(9 * n * n * sizeof *M);
  if (M == NULL) {
    fprintf(stderr, "hydrofiber mobility: out of memory for %zu beads\n", n);
    free(x);
    hf_mobility_destroy(&m);
    return 1;
  }
  rc = hf_mobility_matrix(m, n, x, M);
  if (rc != HF_OK) {
    const char *msg;
    hf_mobility_last_error(m, &msg);
    fprintf(stderr, "hydrofiber mobility: %s\n", msg);
  } else {
    for (size_t i = 0; i < 3 * n; i++) {
      for (size_t j = 0; j < 3 * n; j++) printf(j ? " %.17g" : "%.17g", M[i * 3 * n + j]);
      putchar('\n');
    }
  }
  free(M);
  free(x);
  hf_mobility_destroy(&m);
  if (fflush(stdout) != 0) return 1;
  return rc == HF_OK ? 0 : 1;
}
