/* Small helpers of the CLI: numbers, output folders and the progress line. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "cli.h"

int cli_mkdirs(const char *dir) {
  char tmp[4096];
  if (snprintf(tmp, sizeof tmp, "%s", dir) >= (int)sizeof tmp) {
    errno = ENAMETOOLONG;
    return -1;
  }
  for (char *p = tmp + 1; *p; p++)
    if (*p == '/') {
      *p = '\0';
      if (mkdir(tmp, 0777) != 0 && errno != EEXIST) return -1;
      *p = '/';
    }
  if (mkdir(tmp, 0777) != 0 && errno != EEXIST) return -1;
  return 0;
}

int cli_output_dir(const char *cmd, const char *dir) {
  if (cli_mkdirs(dir) != 0 || access(dir, W_OK) != 0) {
    fprintf(stderr, "%s: cannot write into %s: %s\n", cmd, dir, strerror(errno));
    return -1;
  }
  return 0;
}

int cli_real(const char *opt, const char *text, double *out) {
  char *end;
  errno = 0;
  double v = text ? strtod(text, &end) : 0.0;
  if (text == NULL || end == text || *end != '\0' || (errno == ERANGE && fabs(v) >= 1.0) || !isfinite(v)) {
    fprintf(stderr, "hydrofiber: %s needs a finite number, got '%s'\n", opt, text ? text : "");
    return 0;
  }
  *out = v;
  return 1;
}

double cli_wall_now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void cli_progress_init(cli_progress *p, const char *label) {
  p->enabled = isatty(STDERR_FILENO);
  p->wall0 = cli_wall_now();
  p->last = 0.0;
  p->label = label;
}

int cli_progress_cb(double t, double t_end, void *ud) {
  cli_progress *p = ud;
  if (!p->enabled) return 0;
  const double now = cli_wall_now();
  if (now - p->last < 0.2) return 0;
  p->last = now;
  const double el = now - p->wall0;
  const double frac = t_end > 0.0 ? fmin(1.0, fmax(0.0, t / t_end)) : 1.0;
  const double eta = frac > 0.0 ? el * (1.0 - frac) / frac : 0.0;
  fprintf(stderr, "\r%s t = %.6g / %.6g (%5.1f%%)  elapsed %.1f s  ETA %.1f s   ", p->label, t, t_end,
          100.0 * frac, el, eta);
  fflush(stderr);
  return 0;
}

void cli_progress_done(cli_progress *p) {
  if (p->enabled) fprintf(stderr, "\n");
}
