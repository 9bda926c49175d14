/* Cell-list pair search (see internal/cells.h). The grid is sized to about one
 * point per cell but never finer than the cut-off, and is capped at ~8n cells
 * so a sparse cloud does not allocate a huge grid. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "hydrofiber/common.h"
#include "internal/cells.h"

void hf__pairs_free(hf__pairs *p) {
  if (!p) return;
  free(p->i);
  free(p->j);
  free(p->r);
  memset(p, 0, sizeof *p);
}

static int push(hf__pairs *p, size_t i, size_t j, double r) {
  if (p->n == p->cap) {
    const size_t cap = p->cap ? 2 * p->cap : 64;
    size_t *a = realloc(p->i, cap * sizeof *a);
    if (a) p->i = a;
    size_t *b = realloc(p->j, cap * sizeof *b);
    if (b) p->j = b;
    double *c = realloc(p->r, cap * sizeof *c);
    if (c) p->r = c;
    if (!a || !b || !c) return HF_ENOMEM;
    p->cap = cap;
  }
  p->i[p->n] = i < j ? i : j;
  p->j[p->n] = i < j ? j : i;
  p->r[p->n] = r;
  p->n++;
  return HF_OK;
}

static int cmp_pair(const void *a, const void *b) {
  const size_t *x = a, *y = b;
  if (x[0] != y[0]) return x[0] < y[0] ? -1 : 1;
  return (x[1] > y[1]) - (x[1] < y[1]);
}

/* Sort the pairs by (i, j) so that the result does not depend on the grid. */
static int sort_pairs(hf__pairs *p) {
  if (p->n < 2) return HF_OK;
  size_t *key = malloc(3 * p->n * sizeof *key);
  double *r = malloc(p->n * sizeof *r);
  if (!key || !r) {
    free(key);
    free(r);
    return HF_ENOMEM;
  }
  for (size_t k = 0; k < p->n; ++k) {
    key[3 * k] = p->i[k];
    key[3 * k + 1] = p->j[k];
    key[3 * k + 2] = k;
  }
  qsort(key, p->n, 3 * sizeof *key, cmp_pair);
  for (size_t k = 0; k < p->n; ++k) r[k] = p->r[key[3 * k + 2]];
  for (size_t k = 0; k < p->n; ++k) {
    p->i[k] = key[3 * k];
    p->j[k] = key[3 * k + 1];
  }
  memcpy(p->r, r, p->n * sizeof *r);
  free(key);
  free(r);
  return HF_OK;
}

int hf__cell_pairs(size_t n, const double *x, double cutoff, hf__pairs *out) {
  if (!out || !(cutoff > 0.0) || !isfinite(cutoff)) return HF_EINVAL;
  out->n = 0;
  if (n < 2) return HF_OK;
  double lo[3], hi[3];
  for (int k = 0; k < 3; ++k) lo[k] = hi[k] = x[k];
  for (size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) {
      const double v = x[3 * i + k];
      if (!isfinite(v)) return HF_EINVAL;
      lo[k] = fmin(lo[k], v);
      hi[k] = fmax(hi[k], v);
    }
  /* cell side: the cut-off, enlarged until the grid has at most ~8n cells */
  double side = cutoff;
  size_t nc[3], total;
  for (;;) {
    total = 1;
    for (int k = 0; k < 3; ++k) {
      const double cells = floor((hi[k] - lo[k]) / side) + 1.0;
      nc[k] = cells > 1e6 ? 1000000 : (size_t)cells;
      total *= nc[k];
    }
    if (total <= 8 * n + 27) break;
    side *= 1.5;
  }
  size_t *head = malloc(total * sizeof *head), *next = malloc(n * sizeof *next), *cell = malloc(n * sizeof *cell);
  if (!head || !next || !cell) {
    free(head);
    free(next);
    free(cell);
    return HF_ENOMEM;
  }
  const size_t NONE = (size_t)-1;
  for (size_t c = 0; c < total; ++c) head[c] = NONE;
  for (size_t i = n; i-- > 0;) {
    size_t c = 0;
    for (int k = 2; k >= 0; --k) {
      size_t ck = (size_t)((x[3 * i + k] - lo[k]) / side);
      if (ck >= nc[k]) ck = nc[k] - 1;
      c = c * nc[k] + ck;
    }
    cell[i] = c;
    next[i] = head[c];
    head[c] = i;
  }
  int st = HF_OK;
  const double c2 = cutoff * cutoff;
  for (size_t i = 0; i < n && st == HF_OK; ++i) {
    const size_t c = cell[i];
    const long cx = (long)(c % nc[0]), cy = (long)((c / nc[0]) % nc[1]), cz = (long)(c / (nc[0] * nc[1]));
    for (long dz = -1; dz <= 1; ++dz)
      for (long dy = -1; dy <= 1; ++dy)
        for (long dx = -1; dx <= 1; ++dx) {
          const long X = cx + dx, Y = cy + dy, Z = cz + dz;
          if (X < 0 || Y < 0 || Z < 0 || X >= (long)nc[0] || Y >= (long)nc[1] || Z >= (long)nc[2]) continue;
          const size_t cc = (size_t)X + nc[0] * ((size_t)Y + nc[1] * (size_t)Z);
          for (size_t j = head[cc]; j != NONE; j = next[j]) {
            if (j <= i) continue; /* each pair once, from its smaller index */
            const double d[3] = {x[3 * j] - x[3 * i], x[3 * j + 1] - x[3 * i + 1], x[3 * j + 2] - x[3 * i + 2]};
            const double r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            if (r2 < c2 && (st = push(out, i, j, sqrt(r2))) != HF_OK) break;
          }
        }
  }
  free(head);
  free(next);
  free(cell);
  return st == HF_OK ? sort_pairs(out) : st;
}
