/* The later shape of a cloud (docs/clouds.md): secondary clouds by
 * distance linkage and a torus indicator, for the cloud example. No library
 * calls: plain geometry on bead centres.
 *
 * Secondary clouds. Two beads belong to the same cluster when a chain of
 * beads joins them with every link shorter than the linkage distance h
 * (single linkage, i.e. the connected components of the graph "closer than
 * h"). Union-find over all pairs: O(M^2) a call, a few ms at M = 2 048,
 * negligible next to the mobility applies of a step.
 *
 * Torus indicator. Seen from below (the bottom views of Metzger, Nicolas &
 * Guazzelli 2007), a torus is a ring with a hole on its axis. For one cluster
 * the beads' horizontal distances rho from its vertical axis (through its
 * centroid) are binned in annuli of width delta = R_h / 4, R_h = the rms of
 * rho; the projected (column) density of annulus k is its bead count over its
 * area pi delta^2 (2k + 1). The indicator is the axis density (k = 0) over
 * the largest annulus density, and the ring radius the centre of that
 * annulus: a ball projects to a disc whose density is largest on the axis
 * (indicator 1 up to noise), a torus of ring radius b to a ring (indicator
 * near 0, ring radius near b). */
#ifndef HF_EXAMPLE_CLOUD_SHAPE_H
#define HF_EXAMPLE_CLOUD_SHAPE_H

#include <math.h>
#include <stddef.h>
#include <stdlib.h>

enum { CLOUD_TORUS_BINS = 12 };

static inline size_t cloud_uf_root(size_t *parent, size_t i) {
  while (parent[i] != i) i = parent[i] = parent[parent[i]]; /* path halving */
  return i;
}

typedef struct cloud_rank_item {
  size_t root, size;
} cloud_rank_item;

static inline int cloud_rank_cmp(const void *a, const void *b) { /* by size descending, then root */
  const cloud_rank_item *p = a, *q = b;
  if (p->size != q->size) return p->size < q->size ? 1 : -1;
  return (p->root > q->root) - (p->root < q->root);
}

/* Labels each of the n beads x[3n] with its cluster's rank (0 = the largest
 * cluster, ties broken by the lowest bead index) and writes the cluster sizes
 * in that order to size[] (n entries available). Returns the number of
 * clusters, or 0 when out of memory (n > 0). */
static inline size_t cloud_clusters(size_t n, const double *x, double h, size_t *label, size_t *size) {
  size_t *parent = malloc((n ? n : 1) * sizeof *parent);
  cloud_rank_item *item = malloc((n ? n : 1) * sizeof *item);
  if (!parent || !item) {
    free(parent);
    free(item);
    return 0;
  }
  const double h2 = h * h;
  for (size_t i = 0; i < n; ++i) parent[i] = i;
  for (size_t i = 0; i < n; ++i)
    for (size_t j = i + 1; j < n; ++j) {
      const double dx = x[3 * i] - x[3 * j], dy = x[3 * i + 1] - x[3 * j + 1], dz = x[3 * i + 2] - x[3 * j + 2];
      if (dx * dx + dy * dy + dz * dz >= h2) continue;
      const size_t a = cloud_uf_root(parent, i), b = cloud_uf_root(parent, j);
      if (a != b) parent[a > b ? a : b] = a < b ? a : b; /* the lower index is the root */
    }
  size_t nc = 0;
  for (size_t i = 0; i < n; ++i) size[i] = 0;
  for (size_t i = 0; i < n; ++i) ++size[cloud_uf_root(parent, i)];
  for (size_t i = 0; i < n; ++i)
    if (size[i]) item[nc++] = (cloud_rank_item){i, size[i]};
  qsort(item, nc, sizeof *item, cloud_rank_cmp);
  for (size_t k = 0; k < nc; ++k) size[item[k].root] = k; /* size[] reused as root -> rank */
  for (size_t i = 0; i < n; ++i) label[i] = size[cloud_uf_root(parent, i)];
  for (size_t k = 0; k < nc; ++k) size[k] = item[k].size;
  free(parent);
  free(item);
  return nc;
}

typedef struct cloud_torus_t {
  double centre[3]; /* the cluster's centroid */
  double Rh;        /* rms horizontal distance from its vertical axis */
  double ratio;     /* axis column density / largest annulus column density */
  double ring;      /* centre radius of that annulus */
} cloud_torus_t;

/* The torus indicator of the beads labelled `which`; 0 on success, -1 when
 * that cluster has fewer than two beads. */
static inline int cloud_torus(size_t n, const double *x, const size_t *label, size_t which, cloud_torus_t *t) {
  size_t m = 0;
  double c[3] = {0, 0, 0}, rr = 0.0;
  for (size_t i = 0; i < n; ++i)
    if (label[i] == which) {
      ++m;
      for (int a = 0; a < 3; ++a) c[a] += x[3 * i + a];
    }
  if (m < 2) return -1;
  for (int a = 0; a < 3; ++a) c[a] /= (double)m;
  for (size_t i = 0; i < n; ++i)
    if (label[i] == which) {
      const double dx = x[3 * i] - c[0], dy = x[3 * i + 1] - c[1];
      rr += dx * dx + dy * dy;
    }
  const double Rh = sqrt(rr / (double)m), delta = Rh / 4.0;
  double count[CLOUD_TORUS_BINS] = {0};
  for (size_t i = 0; i < n; ++i)
    if (label[i] == which) {
      const double rho = hypot(x[3 * i] - c[0], x[3 * i + 1] - c[1]);
      const size_t k = delta > 0 ? (size_t)(rho / delta) : 0;
      if (k < CLOUD_TORUS_BINS) count[k] += 1.0;
    }
  size_t kmax = 0;
  double smax = 0.0;
  for (size_t k = 0; k < CLOUD_TORUS_BINS; ++k) {
    const double s = count[k] / (double)(2 * k + 1); /* column density up to the common pi delta^2 */
    if (s > smax) smax = s, kmax = k;
  }
  *t = (cloud_torus_t){{c[0], c[1], c[2]}, Rh, smax > 0 ? count[0] / smax : 1.0, ((double)kmax + 0.5) * delta};
  return 0;
}

/* The smallest surface gap |r_i - r_j| - 2a between beads of different
 * fibers (nb beads a fiber, consecutive), and that pair; the closest contact
 * the lubrication or the repulsion has to hold. */
static inline double cloud_min_gap(size_t n, const double *x, size_t nb, double a, size_t *bi, size_t *bj) {
  double best = INFINITY;
  *bi = *bj = 0;
  for (size_t i = 0; i < n; ++i)
    for (size_t j = (i / nb + 1) * nb; j < n; ++j) {
      const double dx = x[3 * i] - x[3 * j], dy = x[3 * i + 1] - x[3 * j + 1], dz = x[3 * i + 2] - x[3 * j + 2];
      const double d2 = dx * dx + dy * dy + dz * dz;
      if (d2 < best) best = d2, *bi = i, *bj = j;
    }
  return isfinite(best) ? sqrt(best) - 2.0 * a : best;
}

#endif
