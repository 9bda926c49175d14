/* Checkpoints: the whole state of a stepper in one file, written atomically,
 * so that a run continued from it is bit-identical to an uninterrupted one.
 *
 * Layout (native byte order and IEEE doubles; docs/steppers.md):
 *   header   CK_HEADER bytes: magic, format version, byte-order mark, library
 *            version, stepper name, bead count, lengths of the file, payload
 *            and extra section, fingerprints of the system and the mobility,
 *            the mobility's name;
 *   payload  the stepper state (fields in the order of put_state());
 *   extra    bytes of the caller (hf_stepper_save_checkpoint_extra(); hf_scene_run():
 *            output file lengths);
 *   trailer  FNV-1a 64 of every byte before it.
 * Not saved, because each is overwritten before it is read: ynew, ytmp, force,
 * xscratch, and of implicit steppers jac (only feeds W), lu and ipiv (I - h
 * gamma W is factorised afresh at every trial step). */
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <unistd.h>

#include "hydrofiber/version.h"
#include "internal/mobility_impl.h"
#include "internal/stepper_impl.h"
#include "internal/system_impl.h"

#define CK_FORMAT 1u
#define CK_BOM 0x01020304u
#define CK_NAME 16
#define CK_HEADER 112
#define CK_TRAILER 8
static const unsigned char ck_magic[8] = {'H', 'F', 'C', 'K', 'P', 'T', '\0', '\n'};

/* ---- FNV-1a 64 ---- */

static uint64_t fnv(uint64_t h, const void *p, size_t n) {
  const unsigned char *b = p;
  for (size_t i = 0; i < n; i++) {
    h ^= b[i];
    h *= 0x100000001b3ULL;
  }
  return h;
}
#define FNV_INIT 0xcbf29ce484222325ULL

uint64_t hf__fnv1a(uint64_t h, const void *p, size_t n) { return fnv(h ? h : FNV_INIT, p, n); }

/* What the saved state depends on besides itself: the system's beads per
 * fiber, radius, viscosity, potentials and whether it has a force callback. */
static uint64_t system_fingerprint(const hf_system *sys) {
  uint64_t h = FNV_INIT;
  const uint64_t nf = sys->nfibers, np = sys->npot, cb = sys->user_fn != NULL;
  h = fnv(h, &sys->radius, sizeof sys->radius);
  h = fnv(h, &sys->viscosity, sizeof sys->viscosity);
  h = fnv(h, &nf, sizeof nf);
  for (size_t k = 0; k <= sys->nfibers; k++) {
    const uint64_t o = sys->fiber_off[k];
    h = fnv(h, &o, sizeof o);
  }
  h = fnv(h, &np, sizeof np);
  for (size_t k = 0; k < sys->npot; k++) {
    const uint64_t kind = (uint64_t)sys->pot[k].kind;
    h = fnv(h, &kind, sizeof kind);
    h = fnv(h, sys->pot[k].p, sizeof sys->pot[k].p);
  }
  return fnv(h, &cb, sizeof cb);
}

/* The mobility model and its settings (the cached matrix is only valid for them). */
static uint64_t mobility_fingerprint(const hf_mobility *m) {
  uint64_t h = fnv(FNV_INIT, m->ops->name, strlen(m->ops->name));
  h = fnv(h, &m->radius, sizeof m->radius);
  h = fnv(h, &m->viscosity, sizeof m->viscosity);
  if (m->ops == &hf__multipole_ops) {
    const int64_t L = hf__multipole_order(m), lub = hf__multipole_lubrication(m);
    const double tol = hf__multipole_tolerance(m);
    h = fnv(h, &L, sizeof L);
    h = fnv(h, &lub, sizeof lub);
    h = fnv(h, &tol, sizeof tol);
  }
  return h;
}

/* ---- serialisation ---- */

typedef struct ck_buf {
  unsigned char *b;
  size_t pos, len;
} ck_buf;

static void put(ck_buf *w, const void *p, size_t n) {
  memcpy(w->b + w->pos, p, n);
  w->pos += n;
}
static void put_u64(ck_buf *w, uint64_t v) { put(w, &v, sizeof v); }
static void put_f64(ck_buf *w, double v) { put(w, &v, sizeof v); }
static void put_vec(ck_buf *w, const double *v, size_t n) { put(w, v, n * sizeof *v); }

/* Reads never run past the end: the payload length is checked beforehand. */
static void get(ck_buf *r, void *p, size_t n) {
  memcpy(p, r->b + r->pos, n);
  r->pos += n;
}
static uint64_t get_u64(ck_buf *r) {
  uint64_t v;
  get(r, &v, sizeof v);
  return v;
}
static double get_f64(ck_buf *r) {
  double v;
  get(r, &v, sizeof v);
  return v;
}

static size_t payload_size(const hf_stepper *st) {
  const size_t n3 = st->n3;
  /* t, origin, x/y/xabs, flags and t_k0, stages, controller, counters,
   * stop reason, settings (7 doubles, max_steps, reuse, dense) */
  size_t words = 1 + 3 + 3 * n3 + 3 + (HF__MAX_STAGES + 3) * n3 + 3 + 8 + 1 + 10;
  if (st->ops->implicit) words += 2 + 2 * n3 + 2 * n3 * n3;
  return words * 8;
}

/* The payload: every field that is read before it is written again. */
static void put_state(const hf_stepper *st, double t, ck_buf *w) {
  const size_t n3 = st->n3;
  put_f64(w, t);
  put_vec(w, st->origin, 3);
  put_vec(w, st->sys->x, n3);
  put_vec(w, st->y, n3);
  put_vec(w, st->xabs, n3);
  put_u64(w, (uint64_t)st->have_state);
  put_u64(w, (uint64_t)st->have_k0);
  put_f64(w, st->t_k0);
  for (int s = 0; s < HF__MAX_STAGES; s++) put_vec(w, st->k[s], n3);
  put_vec(w, st->k_last, n3);
  put_vec(w, st->ev_y0, n3);
  put_vec(w, st->ev_k0, n3);
  put_f64(w, st->h_next);
  put_f64(w, st->err_prev);
  put_f64(w, st->last_dt);
  const size_t cnt[8] = {st->nsteps, st->nrejected, st->nforce, st->nmobility,
                         st->njac,   st->nlinsolve, st->nmatrix, st->nreuse};
  for (int i = 0; i < 8; i++) put_u64(w, (uint64_t)cnt[i]);
  put_u64(w, (uint64_t)(int64_t)st->stop_reason);
  const double set[7] = {st->dt, st->rtol, st->atol, st->dt_min, st->dt_max, st->stop_dend, st->gap_floor};
  put_vec(w, set, 7);
  put_u64(w, (uint64_t)st->max_steps);
  put_u64(w, (uint64_t)st->reuse);
  put_u64(w, (uint64_t)st->dense);
  if (st->ops->implicit && st->jac == NULL) {
    /* fiber-block mode without the dense arrays: the same layout, nothing
     * cached (the block W is recomputed from the state, deterministically) */
    put_u64(w, 0);
    put_u64(w, 0);
    memset(w->b + w->pos, 0, (2 * n3 + 2 * n3 * n3) * sizeof(double));
    w->pos += (2 * n3 + 2 * n3 * n3) * sizeof(double);
  } else if (st->ops->implicit) {
    put_u64(w, (uint64_t)st->have_mob);
    put_u64(w, (uint64_t)st->have_w);
    put_vec(w, st->mob_y, n3);
    put_vec(w, st->w_y, n3);
    put_vec(w, st->mob_mat, n3 * n3);
    put_vec(w, st->wmat, n3 * n3);
  }
}

static void put_name(ck_buf *w, const char *s) {
  char name[CK_NAME] = {0};
  snprintf(name, sizeof name, "%s", s);
  put(w, name, sizeof name);
}

static int write_all(int fd, const unsigned char *b, size_t n) {
  while (n > 0) {
    const ssize_t k = write(fd, b, n);
    if (k < 0) {
      if (errno == EINTR) continue;
      return -1;
    }
    b += k;
    n -= (size_t)k;
  }
  return 0;
}

/* fsync the directory holding path, so that the rename itself is durable. */
static int sync_dir(const char *path) {
  const char *slash = strrchr(path, '/');
  char dir[4096];
  if (slash == NULL)
    snprintf(dir, sizeof dir, ".");
  else if (slash == path)
    snprintf(dir, sizeof dir, "/");
  else if ((size_t)(slash - path) < sizeof dir)
    snprintf(dir, sizeof dir, "%.*s", (int)(slash - path), path);
  else
    return -1;
  const int fd = open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return -1;
  const int rc = fsync(fd);
  close(fd);
  return rc;
}

static int checkpoint_save(hf_stepper *st, double t, const char *path, const void *extra, size_t nextra) {
  if (path == NULL || path[0] == '\0') return hf__fail(&st->err, HF_EINVAL, "checkpoint path is NULL or empty");
  if (!isfinite(t)) return hf__fail(&st->err, HF_EINVAL, "checkpoint time must be finite (got %g)", t);
  if (extra == NULL && nextra > 0) return hf__fail(&st->err, HF_EINVAL, "extra data is NULL");
  if (st->sys->nbeads * 3 != st->n3)
    return hf__fail(&st->err, HF_EDIM, "the system's bead count changed after the stepper was made");
  const size_t np = payload_size(st);
  if (nextra > SIZE_MAX / 2 - np - CK_HEADER - CK_TRAILER)
    return hf__fail(&st->err, HF_EINVAL, "extra data too large (%zu bytes)", nextra);
  const size_t total = CK_HEADER + np + nextra + CK_TRAILER;
  ck_buf w = {malloc(total), 0, total};
  if (w.b == NULL) return hf__fail(&st->err, HF_ENOMEM, "cannot allocate a %zu-byte checkpoint", total);
  put(&w, ck_magic, sizeof ck_magic);
  const uint32_t fmt = CK_FORMAT, bom = CK_BOM;
  put(&w, &fmt, sizeof fmt);
  put(&w, &bom, sizeof bom);
  put_name(&w, hf_version_string());
  put_name(&w, st->ops->name);
  put_u64(&w, (uint64_t)(st->n3 / 3));
  put_u64(&w, (uint64_t)total);
  put_u64(&w, (uint64_t)np);
  put_u64(&w, (uint64_t)nextra);
  put_u64(&w, system_fingerprint(st->sys));
  put_u64(&w, mobility_fingerprint(st->mob));
  put_name(&w, st->mob->ops->name);
  put_state(st, t, &w);
  if (nextra) put(&w, extra, nextra);
  put_u64(&w, fnv(FNV_INIT, w.b, w.pos));
  if (w.pos != total) { /* payload_size() and put_state() disagree: a bug, never a bad file */
    free(w.b);
    return hf__fail(&st->err, HF_EINVAL, "internal error: checkpoint size %zu != %zu", w.pos, total);
  }

  /* path.tmp, fsync, rename, fsync the directory: the file at path is always
   * a complete checkpoint, the old one or the new one */
  const size_t pl = strlen(path);
  char *tmp = malloc(pl + 5);
  if (tmp == NULL) {
    free(w.b);
    return hf__fail(&st->err, HF_ENOMEM, "out of memory");
  }
  memcpy(tmp, path, pl);
  memcpy(tmp + pl, ".tmp", 5);
  int rc = HF_OK;
  const int fd = open(tmp, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
  if (fd < 0) {
    rc = hf__fail(&st->err, HF_EIO, "cannot write checkpoint %s: %s", tmp, strerror(errno));
  } else {
    const int bad = write_all(fd, w.b, w.pos) != 0 || fsync(fd) != 0;
    const int err = errno;
    if (close(fd) != 0 || bad) {
      rc = hf__fail(&st->err, HF_EIO, "cannot write checkpoint %s: %s", tmp, strerror(bad ? err : errno));
      remove(tmp);
    } else if (rename(tmp, path) != 0) {
      rc = hf__fail(&st->err, HF_EIO, "cannot rename %s to %s: %s", tmp, path, strerror(errno));
      remove(tmp);
    } else if (sync_dir(path) != 0) {
      rc = hf__fail(&st->err, HF_EIO, "checkpoint %s written, but its directory could not be synced: %s",
                    path, strerror(errno));
    }
  }
  free(tmp);
  free(w.b);
  return rc;
}

/* ---- reading ---- */

static int fits_size(uint64_t v) { return (uint64_t)(size_t)v == v; }

static int get_name(ck_buf *r, char out[CK_NAME]) {
  get(r, out, CK_NAME);
  if (memchr(out, '\0', CK_NAME) == NULL) return 0;
  return 1;
}

/* skip_extra: the caller's bytes are not wanted (hf_stepper_load_checkpoint()). */
static int checkpoint_load(hf_stepper *st, double *t, const char *path, void *extra, size_t capacity,
                           size_t *nextra, int skip_extra) {
  if (nextra) *nextra = 0;
  if (extra == NULL && capacity > 0) return hf__fail(&st->err, HF_EINVAL, "extra buffer is NULL");
  if (t == NULL) return hf__fail(&st->err, HF_EINVAL, "time pointer is NULL");
  if (path == NULL || path[0] == '\0') return hf__fail(&st->err, HF_EINVAL, "checkpoint path is NULL or empty");
  FILE *f = fopen(path, "rb");
  if (f == NULL) return hf__fail(&st->err, HF_EIO, "cannot open checkpoint %s: %s", path, strerror(errno));
  int rc = HF_OK;
  unsigned char head[CK_HEADER];
  ck_buf r = {head, 0, CK_HEADER};
  unsigned char *all = NULL;
  struct stat sb;
  const size_t got = fread(head, 1, sizeof head, f);
  if (got < sizeof head) {
    rc = ferror(f) ? hf__fail(&st->err, HF_EIO, "%s: cannot read: %s", path, strerror(errno))
         : got >= sizeof ck_magic && memcmp(head, ck_magic, sizeof ck_magic) != 0
             ? hf__fail(&st->err, HF_EPARSE, "%s is not a hydrofiber checkpoint (bad magic)", path)
             : hf__fail(&st->err, HF_EIO, "%s: truncated checkpoint (%zu bytes, the header alone has %d)",
                        path, got, CK_HEADER);
    goto out;
  }
  unsigned char magic[8];
  uint32_t fmt, bom;
  char libver[CK_NAME], sname[CK_NAME], mname[CK_NAME];
  get(&r, magic, sizeof magic);
  get(&r, &fmt, sizeof fmt);
  get(&r, &bom, sizeof bom);
  if (memcmp(magic, ck_magic, sizeof magic) != 0) {
    rc = hf__fail(&st->err, HF_EPARSE, "%s is not a hydrofiber checkpoint (bad magic)", path);
    goto out;
  }
  if (bom != CK_BOM) {
    rc = hf__fail(&st->err, HF_EPARSE, "%s was written on a machine of another byte order", path);
    goto out;
  }
  if (fmt != CK_FORMAT) {
    rc = hf__fail(&st->err, HF_EPARSE, "%s: checkpoint format %u is not supported (this library reads %u)",
                  path, (unsigned)fmt, CK_FORMAT);
    goto out;
  }
  const int names_ok = get_name(&r, libver) & get_name(&r, sname);
  const uint64_t nbeads = get_u64(&r), total = get_u64(&r), np = get_u64(&r), ne = get_u64(&r);
  const uint64_t sys_fp = get_u64(&r), mob_fp = get_u64(&r);
  const int mname_ok = get_name(&r, mname);
  if (fstat(fileno(f), &sb) != 0) {
    rc = hf__fail(&st->err, HF_EIO, "%s: cannot stat: %s", path, strerror(errno));
    goto out;
  }
  const uint64_t size = (uint64_t)sb.st_size;
  if (size < total) {
    rc = hf__fail(&st->err, HF_EIO, "%s: truncated checkpoint (%llu of %llu bytes)", path,
                  (unsigned long long)size, (unsigned long long)total);
    goto out;
  }
  if (size > total) {
    rc = hf__fail(&st->err, HF_EPARSE, "%s: %llu bytes after the end of the checkpoint", path,
                  (unsigned long long)(size - total));
    goto out;
  }
  if (np > total || ne > total || total != CK_HEADER + np + ne + CK_TRAILER || total > SIZE_MAX / 2) {
    rc = hf__fail(&st->err, HF_EPARSE, "%s: inconsistent section lengths (corrupt checkpoint)", path);
    goto out;
  }
  all = malloc((size_t)total);
  if (all == NULL) {
    rc = hf__fail(&st->err, HF_ENOMEM, "cannot allocate %llu bytes for checkpoint %s",
                  (unsigned long long)total, path);
    goto out;
  }
  memcpy(all, head, CK_HEADER);
  if (fread(all + CK_HEADER, 1, (size_t)total - CK_HEADER, f) != (size_t)total - CK_HEADER) {
    rc = hf__fail(&st->err, HF_EIO, "%s: read error or truncated checkpoint", path);
    goto out;
  }
  uint64_t sum;
  memcpy(&sum, all + total - CK_TRAILER, sizeof sum);
  if (sum != fnv(FNV_INIT, all, (size_t)total - CK_TRAILER)) {
    rc = hf__fail(&st->err, HF_EPARSE, "%s: checksum mismatch (corrupt checkpoint)", path);
    goto out;
  }
  if (!names_ok || !mname_ok) {
    rc = hf__fail(&st->err, HF_EPARSE, "%s: malformed header (corrupt checkpoint)", path);
    goto out;
  }
  if (strcmp(sname, st->ops->name) != 0) {
    rc = hf__fail(&st->err, HF_EINVAL, "%s holds a '%s' stepper; cannot load it into a '%s' stepper", path,
                  sname, st->ops->name);
    goto out;
  }
  if (nbeads != st->n3 / 3) {
    rc = hf__fail(&st->err, HF_EDIM, "%s holds %llu beads; this stepper's system has %zu", path,
                  (unsigned long long)nbeads, st->n3 / 3);
    goto out;
  }
  if (strcmp(mname, st->mob->ops->name) != 0 || mob_fp != mobility_fingerprint(st->mob)) {
    rc = hf__fail(&st->err, HF_EINVAL, "%s was written with mobility '%s'%s; this stepper uses '%s'", path,
                  mname, strcmp(mname, st->mob->ops->name) == 0 ? " with other settings" : "",
                  st->mob->ops->name);
    goto out;
  }
  if (sys_fp != system_fingerprint(st->sys)) {
    rc = hf__fail(&st->err, HF_EINVAL,
                  "%s was written for another system (fibers, radius, viscosity or potentials differ)", path);
    goto out;
  }
  if (np != payload_size(st)) {
    rc = hf__fail(&st->err, HF_EPARSE, "%s: payload of %llu bytes, expected %zu (corrupt checkpoint)", path,
                  (unsigned long long)np, payload_size(st));
    goto out;
  }
  /* Vectors stay in the buffer until the commit: st changes only on success.
   * Every field is 8 bytes at an offset checked against np above. */
  ck_buf p = {all + CK_HEADER, 0, (size_t)np};
  const size_t n3 = st->n3, vb = n3 * sizeof(double);
  const double t0 = get_f64(&p);
  double origin[3];
  get(&p, origin, sizeof origin);
  const size_t o_pos = p.pos; /* sys->x, y, xabs */
  p.pos += 3 * vb;
  const uint64_t have_state = get_u64(&p), have_k0 = get_u64(&p);
  const double t_k0 = get_f64(&p);
  const size_t o_k = p.pos; /* k[], k_last, ev_y0, ev_k0 */
  p.pos += (HF__MAX_STAGES + 3) * vb;
  const double h_next = get_f64(&p), err_prev = get_f64(&p), last_dt = get_f64(&p);
  uint64_t cnt[8], cnt_or = 0;
  for (int i = 0; i < 8; i++) cnt_or |= cnt[i] = get_u64(&p);
  const int64_t stop_reason = (int64_t)get_u64(&p);
  double set[7];
  get(&p, set, sizeof set);
  const uint64_t max_steps = get_u64(&p), reuse = get_u64(&p), dense = get_u64(&p);
  uint64_t have_mob = 0, have_w = 0;
  size_t o_imp = 0;
  if (st->ops->implicit) {
    have_mob = get_u64(&p);
    have_w = get_u64(&p);
    o_imp = p.pos;
  }
  /* a valid checksum does not make the values usable: finite positions, flags
   * 0/1, settings the setters would accept */
  int vec_ok = 1;
  for (size_t i = 0; i < 3 * n3 && vec_ok; i++) {
    double v;
    memcpy(&v, p.b + o_pos + 8 * i, sizeof v);
    vec_ok = isfinite(v);
  }
  const int flags_ok = have_state <= 1 && have_k0 <= 1 && reuse <= 1 && have_mob <= 1 && have_w <= 1 &&
                       stop_reason >= 0 && stop_reason <= 255 && (reuse == 0 || st->ops->implicit) &&
                       dense <= 1 && (dense == 0 || st->ops->adaptive);
  const int set_ok = isfinite(t0) && hf__all_finite(origin, 3) && isfinite(t_k0) && isfinite(h_next) &&
                     isfinite(err_prev) && isfinite(last_dt) && hf__all_finite(set, 7) && set[0] >= 0.0 &&
                     set[1] >= 0.0 && set[2] >= 0.0 && set[1] + set[2] > 0.0 && set[3] > 0.0 &&
                     set[4] >= 0.0 && set[5] >= 0.0;
  if (!vec_ok || !flags_ok || !set_ok || !fits_size(cnt_or) || !fits_size(max_steps)) {
    rc = hf__fail(&st->err, HF_EPARSE, "%s: invalid values in the checkpoint (corrupt, or not written by this library)", path);
    goto out;
  }
  if (nextra) *nextra = (size_t)ne;
  if (ne > capacity && !skip_extra) {
    rc = hf__fail(&st->err, HF_EDIM, "%s holds %llu bytes of the caller's, more than the %zu the buffer takes",
                  path, (unsigned long long)ne, capacity);
    goto out;
  }
  /* The system owns its positions: they go in through the one publishing call
   * (from an aligned copy: the payload is a byte buffer), before anything else
   * is committed, so that a refusal leaves the stepper as it was. */
  double *xsys = malloc(vb ? vb : 1);
  if (xsys == NULL) {
    rc = hf__fail(&st->err, HF_ENOMEM, "out of memory reading %s", path);
    goto out;
  }
  memcpy(xsys, p.b + o_pos, vb);
  rc = hf__system_publish_positions(st->sys, xsys, st->n3);
  free(xsys);
  if (rc != HF_OK) {
    hf__fail(&st->err, rc, "%s: the system refused the checkpoint's positions", path);
    goto out;
  }
  if (ne > 0 && !skip_extra) memcpy(extra, all + CK_HEADER + np, (size_t)ne);
  /* commit */
  *t = t0;
  memcpy(st->origin, origin, sizeof origin);
  memcpy(st->y, p.b + o_pos + vb, vb);
  memcpy(st->xabs, p.b + o_pos + 2 * vb, vb);
  st->have_state = (int)have_state;
  st->have_k0 = (int)have_k0;
  st->t_k0 = t_k0;
  for (int s = 0; s < HF__MAX_STAGES; s++) memcpy(st->k[s], p.b + o_k + (size_t)s * vb, vb);
  memcpy(st->k_last, p.b + o_k + (size_t)HF__MAX_STAGES * vb, vb);
  memcpy(st->ev_y0, p.b + o_k + (size_t)(HF__MAX_STAGES + 1) * vb, vb);
  memcpy(st->ev_k0, p.b + o_k + (size_t)(HF__MAX_STAGES + 2) * vb, vb);
  st->h_next = h_next;
  st->err_prev = err_prev;
  st->last_dt = last_dt;
  st->nsteps = (size_t)cnt[0];
  st->nrejected = (size_t)cnt[1];
  st->nforce = (size_t)cnt[2];
  st->nmobility = (size_t)cnt[3];
  st->njac = (size_t)cnt[4];
  st->nlinsolve = (size_t)cnt[5];
  st->nmatrix = (size_t)cnt[6];
  st->nreuse = (size_t)cnt[7];
  st->stop_reason = (int)stop_reason;
  st->dt = set[0];
  st->rtol = set[1];
  st->atol = set[2];
  st->dt_min = set[3];
  st->dt_max = set[4];
  st->stop_dend = set[5];
  st->gap_floor = set[6];
  st->max_steps = (size_t)max_steps;
  st->reuse = (int)reuse;
  st->dense = (int)dense;
  st->have_bw = 0;
  if (st->ops->implicit && st->jac == NULL) {
    st->have_mob = 0; /* fiber-block mode: no dense arrays to restore */
    st->have_w = 0;
  } else if (st->ops->implicit) {
    st->have_mob = (int)have_mob;
    st->have_w = (int)have_w;
    memcpy(st->mob_y, p.b + o_imp, vb);
    memcpy(st->w_y, p.b + o_imp + vb, vb);
    memcpy(st->mob_mat, p.b + o_imp + 2 * vb, n3 * vb);
    memcpy(st->wmat, p.b + o_imp + 2 * vb + n3 * vb, n3 * vb);
  }
out:
  free(all);
  fclose(f);
  return rc;
}

int hf_stepper_save_checkpoint(hf_stepper *st, double t, const char *path) {
  if (st == NULL) return HF_EINVAL;
  return checkpoint_save(st, t, path, NULL, 0);
}

int hf_stepper_load_checkpoint(hf_stepper *st, double *t, const char *path) {
  if (st == NULL) return HF_EINVAL;
  return checkpoint_load(st, t, path, NULL, 0, NULL, 1); /* the caller's bytes, if any, skipped */
}

int hf_stepper_save_checkpoint_extra(hf_stepper *st, double t, const char *path, const void *extra,
                                     size_t nextra) {
  if (st == NULL) return HF_EINVAL;
  return checkpoint_save(st, t, path, extra, nextra);
}

int hf_stepper_load_checkpoint_extra(hf_stepper *st, double *t, const char *path, void *extra, size_t capacity,
                                     size_t *nextra) {
  if (st == NULL) return HF_EINVAL;
  return checkpoint_load(st, t, path, extra, capacity, nextra, 0);
}
