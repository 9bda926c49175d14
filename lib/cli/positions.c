/* The positions reader of `hydrofiber mobility`: one "x y z" a line. */
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"

#define MAX_BEADS ((size_t)1 << 20)

int cli_parse_positions(const char *text, size_t len, double **out, size_t *nout, char *err,
                        size_t errlen) {
  *out = NULL;
  *nout = 0;
  size_t cap = 0, n = 0, line = 0;
  double *x = NULL;
  const char *p = text, *end = text + len;
  while (p < end) {
    const char *eol = memchr(p, '\n', (size_t)(end - p));
    const char *le = eol ? eol : end;
    line++;
    char buf[512];
    size_t l = (size_t)(le - p);
    if (l >= sizeof buf) {
      snprintf(err, errlen, "line %zu: longer than %zu characters", line, sizeof buf - 1);
      free(x);
      return -1;
    }
    memcpy(buf, p, l);
    buf[l] = '\0';
    p = eol ? eol + 1 : end;
    if (memchr(buf, '\0', l) != NULL) {
      snprintf(err, errlen, "line %zu: NUL byte", line);
      free(x);
      return -1;
    }
    char *hash = strchr(buf, '#');
    if (hash) *hash = '\0';
    char *s = buf;
    while (isspace((unsigned char)*s)) s++;
    if (*s == '\0') continue;
    double v[3];
    for (int k = 0; k < 3; k++) {
      char *e;
      errno = 0;
      v[k] = strtod(s, &e);
      if (e == s || (errno == ERANGE && fabs(v[k]) >= 1.0) || !isfinite(v[k]) || (*e && !isspace((unsigned char)*e))) {
        snprintf(err, errlen, "line %zu: expected three finite numbers 'x y z'", line);
        free(x);
        return -1;
      }
      s = e;
      while (isspace((unsigned char)*s)) s++;
    }
    if (*s != '\0') {
      snprintf(err, errlen, "line %zu: more than three numbers", line);
      free(x);
      return -1;
    }
    if (n == MAX_BEADS) {
      snprintf(err, errlen, "line %zu: more than %zu beads", line, MAX_BEADS);
      free(x);
      return -1;
    }
    if (n == cap) {
      cap = cap ? 2 * cap : 16;
      double *nx = realloc(x, 3 * cap * sizeof *nx);
      if (nx == NULL) {
        snprintf(err, errlen, "out of memory");
        free(x);
        return -1;
      }
      x = nx;
    }
    memcpy(x + 3 * n, v, sizeof v);
    n++;
  }
  if (n == 0) {
    snprintf(err, errlen, "no bead positions in the input");
    free(x);
    return -1;
  }
  *out = x;
  *nout = n;
  return 0;
}

int cli_read_positions(FILE *f, double **x, size_t *n, char *err, size_t errlen) {
  size_t cap = 4096, len = 0;
  char *text = malloc(cap);
  if (text == NULL) {
    snprintf(err, errlen, "out of memory");
    return -1;
  }
  for (;;) {
    if (len == cap) {
      if (cap > ((size_t)1 << 28)) {
        free(text);
        snprintf(err, errlen, "input too large");
        return -1;
      }
      char *nt = realloc(text, 2 * cap);
      if (nt == NULL) {
        free(text);
        snprintf(err, errlen, "out of memory");
        return -1;
      }
      text = nt;
      cap *= 2;
    }
    size_t got = fread(text + len, 1, cap - len, f);
    len += got;
    if (got == 0) break;
  }
  if (ferror(f)) {
    free(text);
    snprintf(err, errlen, "cannot read: %s", strerror(errno));
    return -1;
  }
  int rc = cli_parse_positions(text, len, x, n, err, errlen);
  free(text);
  return rc;
}
