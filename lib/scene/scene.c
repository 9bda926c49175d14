/* Scenes: the key table, the text parser, and building the objects. */
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hydrofiber/potential.h"
#include "internal/scene_impl.h"
#include "internal/stepper_impl.h"

/* ---- the key table (const: the single description of every key) ---- */

typedef enum { K_REAL, K_POSREAL, K_NONNEG, K_NAME, K_BOOL, K_ORDER, K_PAIRS, K_THREADS } key_type;

typedef struct key_info {
  const char *name;
  key_type type;
  size_t offset;
  const char *help;
} key_info;

#define OFF(field) offsetof(hf__scene_params, field)
static const key_info keys[] = {
    {"radius", K_POSREAL, OFF(radius), "bead radius a (length)"},
    {"viscosity", K_POSREAL, OFF(viscosity), "fluid viscosity eta"},
    {"bead_weight", K_REAL, OFF(bead_weight), "buoyancy-corrected weight m g of one bead, along -z"},
    {"k", K_NONNEG, OFF(k), "spring constant of the bonds (force/length)"},
    {"l0", K_POSREAL, OFF(l0), "rest length of the bonds"},
    {"A", K_NONNEG, OFF(A), "bending stiffness (energy x length)"},
    {"delta", K_NONNEG, OFF(delta), "half-width of the finite-extension window (0: l0 - 2 radius)"},
    {"stretching", K_NAME, OFF(stretching), "bond potential: fene or harmonic"},
    {"t_start", K_REAL, OFF(t_start), "starting time"},
    {"t_end", K_REAL, OFF(t_end), "end time"},
    {"dt_out", K_POSREAL, OFF(dt_out), "output interval (rows at t = k dt_out)"},
    {"stop_dend", K_NONNEG, OFF(stop_dend), "stop when the closest end beads are this close (0: never)"},
    {"mobility", K_NAME, OFF(mobility), "mobility model: multipole, rp or free"},
    {"order", K_ORDER, OFF(order), "multipole order L (1..16)"},
    {"lubrication", K_BOOL, OFF(lubrication), "lubrication correction of the multipole model (on/off)"},
    {"solver", K_NAME, OFF(solver), "multipole solver: dense, iterative (matrix-free) or auto (dense up to 256 beads)"},
    {"solver_tolerance", K_POSREAL, OFF(solver_tolerance), "accuracy of the iterative multipole path against the dense one (1e-14..1e-2)"},
    {"threads", K_THREADS, OFF(threads), "threads of the matrix-free pair loops (1..256; the same numbers for any count)"},
    {"stepper", K_NAME, OFF(stepper), "stepper: euler, rk4, dopri5 or ros34pw2"},
    {"rtol", K_NONNEG, OFF(rtol), "relative tolerance (adaptive steppers)"},
    {"atol", K_NONNEG, OFF(atol), "absolute tolerance (adaptive steppers, length)"},
    {"dt", K_NONNEG, OFF(dt), "fixed step, or first trial step of adaptive steppers (0: automatic)"},
    {"trajectory", K_BOOL, OFF(trajectory), "write trajectory.xyz (0 or 1)"},
    {"checkpoint_every", K_NONNEG, OFF(checkpoint_every), "write DIR/checkpoint at the first step end after every multiple of this time (0: never)"},
    {"repulsion_force", K_NONNEG, OFF(repulsion_force), "contact repulsion between fibers, force at contact (0: off, the paper's model)"},
    {"repulsion_range", K_POSREAL, OFF(repulsion_range), "range of the contact repulsion (length)"},
    {"gap_floor", K_NONNEG, OFF(gap_floor), "stop when a gap between beads not bonded falls below this (length; 0: never)"},
    {"pairs", K_PAIRS, OFF(pairs), "fiber pairs of pairs.csv: auto (all up to 16 fibers), all, none or i-j,... (from 1)"},
};
#undef OFF
#define NKEYS (sizeof keys / sizeof keys[0])
/* which keys a scene or a fiber line gave: one bit a key (unsigned set, mat_set) */
_Static_assert(sizeof keys / sizeof keys[0] <= 32, "the key bit masks hold 32 keys");

/* Keys a fiber line may give for that fiber alone ("fiber ... k=20 A=2"). */
static int is_material_key(const char *name) {
  static const char *const mat[] = {"k", "A", "l0", "delta", "stretching", "bead_weight"};
  for (size_t i = 0; i < sizeof mat / sizeof mat[0]; i++)
    if (strcmp(mat[i], name) == 0) return 1;
  return 0;
}

/* Paper values a scene may leave out (0.x: they run, with a warning naming each). */
static int is_paper_default(const char *name) {
  static const char *const paper[] = {"radius", "viscosity", "bead_weight", "k", "A", "l0"};
  for (size_t i = 0; i < sizeof paper / sizeof paper[0]; i++)
    if (strcmp(paper[i], name) == 0) return 1;
  return 0;
}

static void set_defaults(hf__scene_params *p) {
  memset(p, 0, sizeof *p);
  /* the paper's reduced units (docs/model.md §4) with N = 4; scenes that leave
   * them out get a warning (hf_scene_warning) */
  p->radius = 0.5;
  p->viscosity = 0.31830988618379067;
  p->bead_weight = 0.25;
  p->k = 14.544;
  p->l0 = 1.01;
  p->A = 0.91809;
  p->delta = 0.0;
  snprintf(p->stretching, sizeof p->stretching, "fene");
  p->t_start = 0.0;
  p->t_end = 1600.0;
  p->dt_out = 1.0;
  p->stop_dend = 0.0;
  snprintf(p->mobility, sizeof p->mobility, "multipole");
  p->order = 3;
  p->lubrication = 1;
  snprintf(p->solver, sizeof p->solver, "auto");
  p->solver_tolerance = HF_MOBILITY_SOLVER_TOLERANCE;
  p->threads = 1;
  /* chosen from docs/accuracy-steppers.md: over the paper's long runs dopri5
   * is held at ~3 tau steps by the bond modes, ros34pw2 is not */
  snprintf(p->stepper, sizeof p->stepper, "ros34pw2");
  p->rtol = 1e-6;
  p->atol = 1e-8;
  p->dt = 0.0;
  p->trajectory = 0;
  p->repulsion_force = 0.0;
  p->repulsion_range = 0.01;
  p->gap_floor = HF_GAP_FLOOR_DEFAULT; /* 1e-10 d in the paper's units (d = 1) */
  p->checkpoint_every = 0.0;
  snprintf(p->pairs, sizeof p->pairs, "auto");
}

static const key_info *find_key(const char *name) {
  for (size_t i = 0; i < NKEYS; i++)
    if (strcmp(keys[i].name, name) == 0) return &keys[i];
  return NULL;
}

static const char *const stretchings[] = {"fene", "harmonic", NULL};
static const char *const mobilities[] = {"multipole", "rp", "rpy", "free", NULL};
static const char *const steppers[] = {"euler", "rk4", "dopri5", "ros34pw2", NULL};
static const char *const solvers[] = {"auto", "dense", "iterative", NULL};

static const char *const *allowed_names(const key_info *k) {
  if (strcmp(k->name, "stretching") == 0) return stretchings;
  if (strcmp(k->name, "mobility") == 0) return mobilities;
  if (strcmp(k->name, "solver") == 0) return solvers;
  return steppers;
}

/* Parse one number: the whole token must be a finite double. */
static int parse_real(const char *s, double *out) {
  char *end;
  errno = 0;
  double v = strtod(s, &end);
  /* ERANGE on underflow still gives the (subnormal or zero) value: accept it, so
   * that every value written by hf_scene_get reads back; refuse only overflow */
  if (end == s || *end != '\0' || !isfinite(v) || (errno == ERANGE && fabs(v) >= 1.0)) return 0;
  *out = v;
  return 1;
}

/* A pair list "i-j,k-l,..." (fibers from 1, i != j): calls fn for each pair
 * (i < j after ordering) when fn is not NULL; 0 with a message when malformed. */
static int parse_pair_list(const char *s, char *msg, size_t len,
                           int (*fn)(size_t i, size_t j, void *ud), void *ud) {
  const char *c = s;
  for (;;) {
    char *end;
    errno = 0;
    const unsigned long long i = strtoull(c, &end, 10);
    if (end == c || *end != '-' || errno != 0 || !isdigit((unsigned char)*c)) break;
    c = end + 1;
    const unsigned long long j = strtoull(c, &end, 10);
    if (end == c || errno != 0 || !isdigit((unsigned char)*c) || i == 0 || j == 0 || i == j) break;
    if (fn && fn((size_t)(i < j ? i : j) - 1, (size_t)(i < j ? j : i) - 1, ud) != 0) return 0;
    if (*end == '\0') return 1;
    if (*end != ',') break;
    c = end + 1;
  }
  snprintf(msg, len, "'pairs' needs auto, all, none or a list i-j,k-l of two different fibers each (from 1), got '%s'", s);
  return 0;
}

/* Set key k of p from text; on failure write a message into msg. */
static int set_key(hf__scene_params *p, const key_info *k, const char *value, char *msg, size_t len) {
  char *field = (char *)p + k->offset;
  double v;
  switch (k->type) {
  case K_REAL:
  case K_POSREAL:
  case K_NONNEG:
    if (!parse_real(value, &v)) {
      snprintf(msg, len, "'%s' needs a finite number, got '%s'", k->name, value);
      return HF_EPARSE;
    }
    if (k->type == K_POSREAL && !(v > 0.0)) {
      snprintf(msg, len, "'%s' must be > 0, got %s", k->name, value);
      return HF_EINVAL;
    }
    if (k->type == K_NONNEG && !(v >= 0.0)) {
      snprintf(msg, len, "'%s' must be >= 0, got %s", k->name, value);
      return HF_EINVAL;
    }
    memcpy(field, &v, sizeof v);
    return HF_OK;
  case K_ORDER:
  case K_THREADS: { /* integers in 1..max */
    const int max = k->type == K_ORDER ? HF_MULTIPOLE_MAX_ORDER : HF_MOBILITY_MAX_THREADS;
    if (!parse_real(value, &v) || v != floor(v) || v < 1 || v > max) {
      snprintf(msg, len, "'%s' needs an integer in 1..%d, got '%s'", k->name, max, value);
      return HF_EPARSE;
    }
    const int o = (int)v;
    memcpy(field, &o, sizeof o);
    return HF_OK;
  }
  case K_BOOL: {
    int b;
    if (strcmp(value, "1") == 0 || strcmp(value, "yes") == 0 || strcmp(value, "on") == 0 ||
        strcmp(value, "true") == 0)
      b = 1;
    else if (strcmp(value, "0") == 0 || strcmp(value, "no") == 0 || strcmp(value, "off") == 0 ||
             strcmp(value, "false") == 0)
      b = 0;
    else {
      snprintf(msg, len, "'%s' needs 0 or 1, got '%s'", k->name, value);
      return HF_EPARSE;
    }
    memcpy(field, &b, sizeof b);
    return HF_OK;
  }
  case K_PAIRS:
    if (strlen(value) >= HF__PAIRS_LEN) {
      snprintf(msg, len, "'%s' is longer than %d characters", k->name, HF__PAIRS_LEN - 1);
      return HF_EINVAL;
    }
    if (strcmp(value, "auto") != 0 && strcmp(value, "all") != 0 && strcmp(value, "none") != 0 &&
        !parse_pair_list(value, msg, len, NULL, NULL))
      return HF_EPARSE;
    snprintf(field, HF__PAIRS_LEN, "%s", value);
    return HF_OK;
  case K_NAME: {
    const char *const *names = allowed_names(k);
    for (size_t i = 0; names[i]; i++)
      if (strcmp(names[i], value) == 0) {
        snprintf(field, HF__NAME_LEN, "%s", value);
        return HF_OK;
      }
    char list[128] = "";
    for (size_t i = 0; names[i]; i++) {
      strncat(list, names[i], sizeof list - strlen(list) - 1);
      if (names[i + 1]) strncat(list, ", ", sizeof list - strlen(list) - 1);
    }
    snprintf(msg, len, "unknown %s '%s' (known: %s)", k->name, value, list);
    return HF_EINVAL;
  }
  }
  return HF_EINVAL;
}

/* The shortest decimal that reads back to the same double: scene files and
 * run.txt stay exact (a resumed or re-read scene is bit-identical) and say
 * 1e-06 rather than 9.9999999999999995e-07. */
static void format_real(double v, char *buf, size_t len) {
  int prec = 1;
  while (prec < 17) {
    snprintf(buf, len, "%.*g", prec, v);
    if (strtod(buf, NULL) == v) break;
    prec++;
  }
  /* whole numbers below 1e15 without an exponent: 1600, not 1.6e+03 */
  const double e = v != 0.0 && isfinite(v) ? floor(log10(fabs(v))) : -1.0;
  if (e >= 0.0 && e < 15.0 && prec <= (int)e) prec = (int)e + 1;
  snprintf(buf, len, "%.*g", prec, v);
}

static void format_key(const hf__scene_params *p, const key_info *k, char *buf, size_t len) {
  const char *field = (const char *)p + k->offset;
  double v;
  int b;
  switch (k->type) {
  case K_REAL:
  case K_POSREAL:
  case K_NONNEG:
    memcpy(&v, field, sizeof v);
    format_real(v, buf, len);
    return;
  case K_BOOL:
    memcpy(&b, field, sizeof b);
    snprintf(buf, len, strcmp(k->name, "lubrication") == 0 ? (b ? "on" : "off") : "%d", b);
    return;
  case K_ORDER:
  case K_THREADS:
    memcpy(&b, field, sizeof b);
    snprintf(buf, len, "%d", b);
    return;
  case K_NAME:
  case K_PAIRS:
    snprintf(buf, len, "%s", field);
    return;
  }
}

/* ---- handle ---- */

int hf_scene_create(hf_scene **out) {
  if (out == NULL) return HF_EINVAL;
  *out = NULL;
  hf_scene *sc = calloc(1, sizeof *sc);
  if (sc == NULL) return HF_ENOMEM;
  set_defaults(&sc->p);
  sc->stop_pair[0] = sc->stop_pair[1] = SIZE_MAX;
  *out = sc;
  return HF_OK;
}

int hf_scene_create_ex(hf_scene **out, char *errbuf, size_t errlen) {
  return hf__create_result(hf_scene_create(out), out, "hf_scene_create", errbuf, errlen);
}

static void free_fibers(hf__fiber_spec *f, size_t n) {
  for (size_t i = 0; i < n; i++) free(f[i].x);
  free(f);
}

void hf_scene_destroy(hf_scene **sc) {
  if (sc == NULL || *sc == NULL) return;
  free_fibers((*sc)->fib, (*sc)->nfib);
  free(*sc);
  *sc = NULL;
}

int hf_scene_last_error(const hf_scene *sc, const char **msg) {
  return hf__last(sc ? &sc->err : NULL, msg);
}

size_t hf_scene_num_fibers(const hf_scene *sc) { return sc ? sc->nfib : 0; }

double hf__scene_delta(const hf_scene *sc) {
  return sc->p.delta > 0.0 ? sc->p.delta : sc->p.l0 - 2.0 * sc->p.radius;
}

/* Copy the material fields between a fiber's material and full parameters. */
static void material_to_params(const hf__fiber_material *m, hf__scene_params *p) {
  p->k = m->k;
  p->A = m->A;
  p->l0 = m->l0;
  p->delta = m->delta;
  p->bead_weight = m->bead_weight;
  memcpy(p->stretching, m->stretching, sizeof p->stretching);
}
static void params_to_material(const hf__scene_params *p, hf__fiber_material *m) {
  m->k = p->k;
  m->A = p->A;
  m->l0 = p->l0;
  m->delta = p->delta;
  m->bead_weight = p->bead_weight;
  memcpy(m->stretching, p->stretching, sizeof m->stretching);
}

/* The parameters fiber f runs with: the scene's, with the keys its line gives. */
static void fiber_params(const hf_scene *sc, const hf__fiber_spec *f, hf__scene_params *q) {
  *q = sc->p;
  hf__scene_params own = sc->p;
  material_to_params(&f->mat, &own);
  for (size_t i = 0; i < NKEYS; i++)
    if (f->mat_set & (1u << i)) memcpy((char *)q + keys[i].offset, (const char *)&own + keys[i].offset,
                                       keys[i].type == K_NAME ? (size_t)HF__NAME_LEN : sizeof(double));
}

void hf__scene_fiber_fields(const hf__fiber_spec *f, char *buf, size_t len) {
  size_t off = 0;
  buf[0] = '\0';
  hf__scene_params own;
  memset(&own, 0, sizeof own);
  material_to_params(&f->mat, &own);
  for (size_t i = 0; i < NKEYS; i++) {
    if (!(f->mat_set & (1u << i))) continue;
    char v[64];
    format_key(&own, &keys[i], v, sizeof v);
    const int n = snprintf(buf + off, len - off, " %s=%s", keys[i].name, v);
    if (n < 0 || (size_t)n >= len - off) return;
    off += (size_t)n;
  }
}

size_t hf_scene_num_warnings(const hf_scene *sc) {
  size_t n = 0;
  char buf[8];
  while (sc && hf_scene_warning(sc, n, buf, sizeof buf) != HF_EDIM) n++;
  return n;
}

int hf_scene_warning(const hf_scene *sc, size_t i, char *buf, size_t len) {
  if (sc == NULL || buf == NULL || len == 0) return HF_EINVAL;
  size_t n = 0;
  for (size_t q = 0; q < NKEYS; q++) {
    const key_info *k = &keys[q];
    if (!is_paper_default(k->name) || (sc->set & (1u << q))) continue;
    /* a material default is used only when some fiber does not give its own */
    size_t users = sc->nfib == 0 ? 1 : 0;
    for (size_t f = 0; f < sc->nfib; f++)
      if (!(sc->fib[f].mat_set & (1u << q))) users++;
    if (users == 0) continue;
    if (n++ != i) continue;
    char v[64];
    format_key(&sc->p, k, v, sizeof v);
    snprintf(buf, len, "'%s' not given: using the paper's %s = %s%s", k->name, k->name, v,
             strcmp(k->name, "bead_weight") == 0 ? " (1/N in the paper's units, for N = 4)" : "");
    return HF_OK;
  }
  return HF_EDIM;
}

typedef struct pair_acc {
  size_t nf, *pairs, np, bad;
} pair_acc;

static int add_pair(size_t i, size_t j, void *ud) {
  pair_acc *a = ud;
  if (j >= a->nf) {
    a->bad = j + 1;
    return 1;
  }
  for (size_t q = 0; q < a->np; q++)
    if (a->pairs[2 * q] == i && a->pairs[2 * q + 1] == j) return 0; /* listed twice: once */
  a->pairs[2 * a->np] = i;
  a->pairs[2 * a->np + 1] = j;
  a->np++;
  return 0;
}

/* What the selection sel means for nf fibers: no pairs, all pairs, or a list
 * (the one place of the rule "auto = all up to 16 fibers, none above"). */
typedef enum { PAIRS_NONE, PAIRS_ALL, PAIRS_LIST } pairs_mode;
static pairs_mode pairs_selected(const char *sel, size_t nf) {
  if (nf < 2 || strcmp(sel, "none") == 0 || (strcmp(sel, "auto") == 0 && nf > 16)) return PAIRS_NONE;
  return strcmp(sel, "all") == 0 || strcmp(sel, "auto") == 0 ? PAIRS_ALL : PAIRS_LIST;
}

int hf__scene_pairs(hf_scene *sc, size_t nf, size_t **pairs, size_t *np) {
  *pairs = NULL;
  *np = 0;
  const char *sel = sc->p.pairs;
  const pairs_mode mode = pairs_selected(sel, nf);
  if (mode == PAIRS_NONE) return HF_OK;
  const int all = mode == PAIRS_ALL;
  /* a list has at most strlen/4 + 1 pairs ("1-2," is 4 characters) */
  const size_t cap = all ? nf * (nf - 1) / 2 : strlen(sel) / 4 + 1;
  if (all && nf > 100000) return hf__fail(&sc->err, HF_EINVAL, "pairs = all: %zu fibers have too many pairs", nf);
  pair_acc a = {nf, malloc(2 * cap * sizeof(size_t)), 0, 0};
  if (a.pairs == NULL) return hf__fail(&sc->err, HF_ENOMEM, "cannot allocate %zu pairs", cap);
  if (all) {
    for (size_t i = 0; i < nf; i++)
      for (size_t j = i + 1; j < nf; j++) add_pair(i, j, &a);
  } else {
    char m[320];
    if (!parse_pair_list(sel, m, sizeof m, add_pair, &a)) {
      free(a.pairs);
      if (a.bad)
        return hf__fail(&sc->err, HF_EINVAL, "pairs = %s names fiber %zu, but the scene has %zu fibers", sel, a.bad, nf);
      return hf__fail(&sc->err, HF_EINVAL, "%s", m);
    }
  }
  *pairs = a.pairs;
  *np = a.np;
  return HF_OK;
}

size_t hf__scene_num_pairs(const hf_scene *sc) {
  const size_t nf = sc->nfib;
  const char *sel = sc->p.pairs;
  const pairs_mode mode = pairs_selected(sel, nf);
  if (mode == PAIRS_NONE) return 0;
  if (mode == PAIRS_ALL) return nf * (nf - 1) / 2;
  size_t n = 1;
  for (const char *c = sel; *c; c++) n += *c == ',';
  return n;
}

int hf_scene_stop_pair(const hf_scene *sc, size_t *i, size_t *j) {
  if (sc == NULL || i == NULL || j == NULL) return HF_EINVAL;
  if (sc->stop_pair[0] == SIZE_MAX) return HF_EUNDEFINED;
  *i = sc->stop_pair[0];
  *j = sc->stop_pair[1];
  return HF_OK;
}

int hf_scene_set(hf_scene *sc, const char *key, const char *value) {
  if (sc == NULL) return HF_EINVAL;
  hf__clear(&sc->err);
  if (key == NULL || value == NULL) return hf__fail(&sc->err, HF_EINVAL, "key or value is NULL");
  const key_info *k = find_key(key);
  if (k == NULL) return hf__fail(&sc->err, HF_EINVAL, "unknown scene key '%s'", key);
  char msg[256];
  int rc = set_key(&sc->p, k, value, msg, sizeof msg);
  if (rc != HF_OK) return hf__fail(&sc->err, rc, "%s", msg);
  sc->set |= 1u << (k - keys);
  return HF_OK;
}

int hf_scene_get(const hf_scene *sc, const char *key, char *buf, size_t len) {
  if (sc == NULL || key == NULL || buf == NULL) return HF_EINVAL;
  const key_info *k = find_key(key);
  if (k == NULL) return HF_EINVAL;
  char tmp[HF__PAIRS_LEN + 64];
  format_key(&sc->p, k, tmp, sizeof tmp);
  if (strlen(tmp) + 1 > len) return HF_EDIM;
  memcpy(buf, tmp, strlen(tmp) + 1);
  return HF_OK;
}

/* ---- parser ---- */

typedef struct parser {
  const char *name;
  const char *text, *pos;
  size_t line;
  char buf[1024];
} parser;

/* Next line into p->buf without comment and surrounding blanks; 0 at the end. */
static int next_line(parser *p, int *too_long) {
  *too_long = 0;
  if (*p->pos == '\0') return 0;
  const char *eol = strchr(p->pos, '\n');
  size_t n = eol ? (size_t)(eol - p->pos) : strlen(p->pos);
  p->line++;
  if (n >= sizeof p->buf) {
    *too_long = 1;
    n = sizeof p->buf - 1;
  }
  memcpy(p->buf, p->pos, n);
  p->buf[n] = '\0';
  p->pos = eol ? eol + 1 : p->pos + strlen(p->pos);
  char *hash = strchr(p->buf, '#');
  if (hash) *hash = '\0';
  for (char *c = p->buf; *c; c++)
    if (*c == '\r' || *c == '\t') *c = ' ';
  size_t len = strlen(p->buf);
  while (len && isspace((unsigned char)p->buf[len - 1])) p->buf[--len] = '\0';
  size_t lead = strspn(p->buf, " ");
  memmove(p->buf, p->buf + lead, len - lead + 1);
  return 1;
}

/* Split s into at most max whitespace-separated tokens. */
static size_t tokenize(char *s, char **tok, size_t max) {
  size_t n = 0;
  for (char *save = NULL, *t = strtok_r(s, " ", &save); t; t = strtok_r(NULL, " ", &save)) {
    if (n == max) return max + 1;
    tok[n++] = t;
  }
  return n;
}

static int push_fiber(hf__fiber_spec **fib, size_t *n, size_t *cap, hf__fiber_spec f) {
  if (*n == *cap) {
    size_t nc = *cap ? 2 * *cap : 4;
    hf__fiber_spec *nf = realloc(*fib, nc * sizeof *nf);
    if (nf == NULL) return HF_ENOMEM;
    *fib = nf;
    *cap = nc;
  }
  (*fib)[(*n)++] = f;
  return HF_OK;
}

#define HF_MAX_FIBER_BEADS 1000000
#define HF__MAX_TOKENS 16 /* "fiber N xc yc zc theta phi" and its material fields */

/* Parse the whole text into a copy of the parameters and a fiber list, then
 * commit both only when everything parsed (the scene stays unchanged on error). */
int hf_scene_parse_string(hf_scene *sc, const char *text, const char *name) {
  if (sc == NULL) return HF_EINVAL;
  hf__clear(&sc->err);
  if (text == NULL) return hf__fail(&sc->err, HF_EINVAL, "scene text is NULL");
  parser ps = {name ? name : "<string>", text, text, 0, {0}};
  hf__scene_params p = sc->p;
  unsigned set = 0;
  hf__fiber_spec *fib = NULL;
  size_t nfib = 0, cap = 0;
  int rc = HF_OK, too_long;
  char msg[320];
#define FAIL(code, ...)                            \
  do {                                             \
    rc = (code);                                   \
    snprintf(msg, sizeof msg, __VA_ARGS__);        \
    goto fail;                                     \
  } while (0)
  while (next_line(&ps, &too_long)) {
    if (too_long) FAIL(HF_EPARSE, "line longer than %zu characters", sizeof ps.buf - 1);
    if (ps.buf[0] == '\0') continue;
    /* "key = value", unless a fiber or beads line with key=value fields */
    const size_t w = strcspn(ps.buf, " =");
    const int fiber_line = (w == 5 && (strncmp(ps.buf, "fiber", 5) == 0 || strncmp(ps.buf, "beads", 5) == 0) &&
                            ps.buf[5] == ' ');
    char *eq = fiber_line ? NULL : strchr(ps.buf, '=');
    if (eq != NULL) {
      *eq = '\0';
      char *tk[3], *tv[3];
      size_t nk = tokenize(ps.buf, tk, 2), nv = tokenize(eq + 1, tv, 2);
      if (nk != 1) FAIL(HF_EPARSE, "expected 'key = value'");
      if (nv != 1) FAIL(HF_EPARSE, "'%s' needs exactly one value", tk[0]);
      const key_info *k = find_key(tk[0]);
      if (k == NULL) FAIL(HF_EPARSE, "unknown key '%s'", tk[0]);
      char m[256];
      int r = set_key(&p, k, tv[0], m, sizeof m);
      if (r != HF_OK) FAIL(HF_EPARSE, "%s", m);
      set |= 1u << (k - keys);
      continue;
    }
    char *tok[HF__MAX_TOKENS + 1] = {NULL};
    size_t nt = tokenize(ps.buf, tok, HF__MAX_TOKENS);
    if (nt == 0 || tok[0] == NULL) continue; /* only blanks: cannot happen after trimming */
    if (nt > HF__MAX_TOKENS) FAIL(HF_EPARSE, "too many fields");
    /* trailing key=value fields of a fiber or beads line: that fiber's material */
    size_t nfields = nt;
    while (nfields > 1 && strchr(tok[nfields - 1], '=') != NULL) nfields--;
    unsigned mat_set = 0;
    hf__scene_params mat = p;
    if (strcmp(tok[0], "fiber") == 0 || strcmp(tok[0], "beads") == 0) {
      for (size_t i = nfields; i < nt; i++) {
        char *e = strchr(tok[i], '=');
        *e = '\0';
        const key_info *k = find_key(tok[i]);
        if (k == NULL || !is_material_key(tok[i]))
          FAIL(HF_EPARSE, "'%s' cannot be given for one fiber (a fiber line takes k, A, l0, delta, stretching, bead_weight as key=value)",
               tok[i]);
        if (e[1] == '\0') FAIL(HF_EPARSE, "'%s=' needs a value (no blanks around '=' on a fiber line)", tok[i]);
        char m[256];
        if (set_key(&mat, k, e + 1, m, sizeof m) != HF_OK) FAIL(HF_EPARSE, "%s", m);
        mat_set |= 1u << (k - keys);
      }
    }
    nt = nfields;
    if (strcmp(tok[0], "fiber") == 0) {
      if (nt != 7) FAIL(HF_EPARSE, "expected 'fiber N xc yc zc theta phi [key=value ...]' (angles in degrees)");
      double v[6];
      for (int i = 0; i < 6; i++)
        if (!parse_real(tok[i + 1], &v[i])) FAIL(HF_EPARSE, "'%s' is not a finite number", tok[i + 1]);
      if (v[0] < 1 || v[0] > HF_MAX_FIBER_BEADS || v[0] != floor(v[0]))
        FAIL(HF_EPARSE, "bead count must be an integer in 1..%d, got %s", HF_MAX_FIBER_BEADS, tok[1]);
      hf__fiber_spec f = {(size_t)v[0], 0, {v[1], v[2], v[3]}, v[4], v[5], NULL, mat_set, {0, 0, 0, 0, 0, ""}};
      params_to_material(&mat, &f.mat);
      if (push_fiber(&fib, &nfib, &cap, f) != HF_OK) FAIL(HF_ENOMEM, "out of memory");
    } else if (strcmp(tok[0], "beads") == 0) {
      double nb;
      if (nt != 2 || !parse_real(tok[1], &nb) || nb < 1 || nb > HF_MAX_FIBER_BEADS || nb != floor(nb))
        FAIL(HF_EPARSE, "expected 'beads N [key=value ...]' (N in 1..%d) followed by N lines 'x y z'", HF_MAX_FIBER_BEADS);
      hf__fiber_spec f = {(size_t)nb, 1, {0, 0, 0}, 0, 0, NULL, mat_set, {0, 0, 0, 0, 0, ""}};
      params_to_material(&mat, &f.mat);
      f.x = malloc(3 * f.nbeads * sizeof *f.x);
      if (f.x == NULL) FAIL(HF_ENOMEM, "out of memory");
      if (push_fiber(&fib, &nfib, &cap, f) != HF_OK) {
        free(f.x);
        FAIL(HF_ENOMEM, "out of memory");
      }
      for (size_t b = 0; b < f.nbeads;) {
        if (!next_line(&ps, &too_long))
          FAIL(HF_EPARSE, "end of input: 'beads %zu' got only %zu bead lines", f.nbeads, b);
        if (too_long) FAIL(HF_EPARSE, "line longer than %zu characters", sizeof ps.buf - 1);
        if (ps.buf[0] == '\0') continue;
        char *c[4];
        if (tokenize(ps.buf, c, 3) != 3) FAIL(HF_EPARSE, "expected a bead line 'x y z'");
        for (int a = 0; a < 3; a++)
          if (!parse_real(c[a], &f.x[3 * b + a])) FAIL(HF_EPARSE, "'%s' is not a finite number", c[a]);
        b++;
      }
    } else {
      FAIL(HF_EPARSE, "unknown statement '%s' (expected 'key = value', 'fiber ...' or 'beads N')",
           tok[0]);
    }
  }
#undef FAIL
  /* commit */
  for (size_t i = 0; i < nfib; i++) {
    if (push_fiber(&sc->fib, &sc->nfib, &sc->fib_cap, fib[i]) != HF_OK) {
      /* roll back the fibers appended so far; they are still owned by fib */
      sc->nfib -= i;
      free_fibers(fib, nfib);
      return hf__fail(&sc->err, HF_ENOMEM, "%s: out of memory", ps.name);
    }
  }
  free(fib);
  sc->p = p;
  sc->set |= set;
  return HF_OK;
fail:
  free_fibers(fib, nfib);
  return hf__fail(&sc->err, rc, "%s:%zu: %s", ps.name, ps.line, msg);
}

int hf_scene_load_file(hf_scene *sc, const char *path) {
  if (sc == NULL) return HF_EINVAL;
  hf__clear(&sc->err);
  if (path == NULL) return hf__fail(&sc->err, HF_EINVAL, "path is NULL");
  FILE *f = fopen(path, "rb");
  if (f == NULL) return hf__fail(&sc->err, HF_EIO, "%s: cannot open: %s", path, strerror(errno));
  size_t cap = 4096, n = 0;
  char *text = malloc(cap);
  if (text == NULL) {
    fclose(f);
    return hf__fail(&sc->err, HF_ENOMEM, "out of memory");
  }
  for (;;) {
    if (n + 1 >= cap) {
      if (cap > ((size_t)1 << 30)) {
        free(text);
        fclose(f);
        return hf__fail(&sc->err, HF_EIO, "%s: file too large", path);
      }
      char *nt = realloc(text, 2 * cap);
      if (nt == NULL) {
        free(text);
        fclose(f);
        return hf__fail(&sc->err, HF_ENOMEM, "out of memory");
      }
      text = nt;
      cap *= 2;
    }
    size_t got = fread(text + n, 1, cap - n - 1, f);
    n += got;
    if (got == 0) break;
  }
  int bad = ferror(f), err = errno;
  fclose(f);
  if (bad) {
    free(text);
    return hf__fail(&sc->err, HF_EIO, "%s: cannot read: %s", path, strerror(err));
  }
  text[n] = '\0';
  if (memchr(text, '\0', n) != NULL) {
    free(text);
    return hf__fail(&sc->err, HF_EPARSE, "%s: contains a NUL byte (not a text file)", path);
  }
  int rc = hf_scene_parse_string(sc, text, path);
  free(text);
  return rc;
}

/* ---- writing ---- */

int hf__scene_write_keys(const hf_scene *sc, void *file) {
  FILE *f = file;
  for (size_t i = 0; i < NKEYS; i++) {
    char v[HF__PAIRS_LEN + 64];
    format_key(&sc->p, &keys[i], v, sizeof v);
    if (fprintf(f, "%-12s = %-24s # %s\n", keys[i].name, v, keys[i].help) < 0) return HF_EIO;
  }
  return HF_OK;
}

int hf_scene_write_file(const hf_scene *sc, const char *path) {
  if (sc == NULL || path == NULL) return HF_EINVAL;
  FILE *f = fopen(path, "w");
  if (f == NULL) return HF_EIO;
  int rc = hf__scene_write_keys(sc, f);
  for (size_t i = 0; rc == HF_OK && i < sc->nfib; i++) {
    const hf__fiber_spec *fs = &sc->fib[i];
    char fields[512];
    hf__scene_fiber_fields(fs, fields, sizeof fields);
    if (!fs->explicit_beads) {
      if (fprintf(f, "fiber %zu %.17g %.17g %.17g %.17g %.17g%s\n", fs->nbeads, fs->c[0], fs->c[1],
                  fs->c[2], fs->theta_deg, fs->phi_deg, fields) < 0)
        rc = HF_EIO;
      continue;
    }
    if (fprintf(f, "beads %zu%s\n", fs->nbeads, fields) < 0) rc = HF_EIO;
    for (size_t b = 0; rc == HF_OK && b < fs->nbeads; b++)
      if (fprintf(f, "%.17g %.17g %.17g\n", fs->x[3 * b], fs->x[3 * b + 1], fs->x[3 * b + 2]) < 0)
        rc = HF_EIO;
  }
  if (fclose(f) != 0) rc = HF_EIO;
  return rc;
}

uint64_t hf__scene_fingerprint(const hf_scene *sc) {
  uint64_t h = 0;
  for (size_t i = 0; i < NKEYS; i++) {
    /* threads: the same trajectory on any count, and checkpoints made before the key existed keep resuming */
    if (strcmp(keys[i].name, "t_end") == 0 || strcmp(keys[i].name, "checkpoint_every") == 0 ||
        strcmp(keys[i].name, "threads") == 0)
      continue;
    char v[HF__PAIRS_LEN + 64];
    format_key(&sc->p, &keys[i], v, sizeof v);
    /* keys added after 0.1.1 count only when not at their default, so that a
     * checkpoint of 0.1.1 still resumes */
    if (strcmp(keys[i].name, "pairs") == 0 && strcmp(v, "auto") == 0) continue;
    h = hf__fnv1a(h, keys[i].name, strlen(keys[i].name) + 1);
    h = hf__fnv1a(h, v, strlen(v) + 1);
  }
  for (size_t i = 0; i < sc->nfib; i++) {
    const hf__fiber_spec *f = &sc->fib[i];
    const uint64_t nb = f->nbeads, ex = (uint64_t)f->explicit_beads;
    h = hf__fnv1a(h, &nb, sizeof nb);
    h = hf__fnv1a(h, &ex, sizeof ex);
    if (f->mat_set) {
      char fields[512];
      hf__scene_fiber_fields(f, fields, sizeof fields);
      h = hf__fnv1a(h, fields, strlen(fields));
    }
    if (f->explicit_beads) {
      h = hf__fnv1a(h, f->x, 3 * f->nbeads * sizeof *f->x);
    } else {
      const double g[5] = {f->c[0], f->c[1], f->c[2], f->theta_deg, f->phi_deg};
      h = hf__fnv1a(h, g, sizeof g);
    }
  }
  return h;
}

/* ---- building ---- */

/* The finite-extension window of material m: delta, or l0 - 2 radius when 0. */
static double window_of(const hf__scene_params *m, double l0, double radius) {
  return m->delta > 0.0 ? m->delta : l0 - 2.0 * radius;
}

static int check_window(hf_scene *sc, const char *stretching, double delta, double l0, size_t fiber1) {
  if (strcmp(stretching, "fene") != 0 || (delta > 0.0 && delta <= l0)) return HF_OK;
  char who[48] = "";
  if (fiber1) snprintf(who, sizeof who, " of fiber %zu", fiber1);
  return hf__fail(&sc->err, HF_EINVAL,
                  "finite-extension window delta = %g%s must be in (0, l0]; with delta = 0 it is "
                  "l0 - 2 radius, so l0 must exceed the bead diameter",
                  delta, who);
}

void hf__scene_fiber_bonds(const hf_scene *sc, size_t k, int *fene, double *l0, double *delta) {
  hf__scene_params q = sc->p;
  if (k < sc->nfib) fiber_params(sc, &sc->fib[k], &q);
  *fene = strcmp(q.stretching, "fene") == 0;
  *l0 = q.l0;
  *delta = window_of(&q, q.l0, q.radius);
}

/* The potentials of fiber fi from its own material (keys it does not give: the
 * scene's; delta = 0 follows its own l0). */
static int add_fiber_material(hf_scene *sc, hf_system *sys, size_t fi) {
  hf__scene_params q;
  fiber_params(sc, &sc->fib[fi], &q);
  const double g[3] = {0.0, 0.0, -q.bead_weight};
  int rc;
  if ((rc = strcmp(q.stretching, "fene") == 0 ? hf_system_add_fiber_fene(sys, fi, q.k, q.l0, window_of(&q, q.l0, q.radius))
                                              : hf_system_add_fiber_harmonic(sys, fi, q.k, q.l0)) ||
      (rc = hf_system_add_fiber_bending(sys, fi, q.A, q.l0)) || (rc = hf_system_add_fiber_constant_force(sys, fi, g)))
    return rc;
  return HF_OK;
}

int hf_scene_build_system(hf_scene *sc, hf_system **out) {
  if (out == NULL) return HF_EINVAL;
  *out = NULL;
  if (sc == NULL) return HF_EINVAL;
  hf__clear(&sc->err);
  if (sc->nfib == 0) return hf__fail(&sc->err, HF_EINVAL, "the scene has no fibers");
  const hf__scene_params *p = &sc->p;
  int per_fiber = 0;
  for (size_t i = 0; i < sc->nfib; i++) per_fiber |= sc->fib[i].mat_set != 0;
  const double delta = hf__scene_delta(sc);
  int rc;
  if (!per_fiber && (rc = check_window(sc, p->stretching, delta, p->l0, 0)) != HF_OK) return rc;
  for (size_t i = 0; per_fiber && i < sc->nfib; i++) {
    hf__scene_params q;
    fiber_params(sc, &sc->fib[i], &q);
    if ((rc = check_window(sc, q.stretching, window_of(&q, q.l0, q.radius), q.l0, i + 1)) != HF_OK) return rc;
  }
  hf_system *sys;
  /* the scene always gives radius and viscosity (the paper's, with a warning, if left out) */
  rc = hf_system_create_unset(&sys);
  if (rc != HF_OK) return hf__fail(&sc->err, rc, "cannot create the system");
  const char *msg = NULL;
  if ((rc = hf_system_set_radius(sys, p->radius)) || (rc = hf_system_set_viscosity(sys, p->viscosity)))
    goto fail;
  for (size_t i = 0; i < sc->nfib; i++) {
    const hf__fiber_spec *f = &sc->fib[i];
    if (f->explicit_beads)
      rc = hf_system_add_fiber(sys, f->nbeads, f->x);
    else {
      hf__scene_params q; /* placed with its own bond length */
      fiber_params(sc, f, &q);
      rc = hf_system_add_straight_fiber(sys, f->c, f->theta_deg * HF_PI / 180.0, f->phi_deg * HF_PI / 180.0,
                                        f->nbeads, q.l0);
    }
    if (rc) goto fail;
  }
  if (per_fiber) {
    for (size_t i = 0; i < sc->nfib; i++)
      if ((rc = add_fiber_material(sc, sys, i))) goto fail;
  } else {
    if (strcmp(p->stretching, "fene") == 0)
      rc = hf_system_add_fene(sys, p->k, p->l0, delta);
    else
      rc = hf_system_add_harmonic(sys, p->k, p->l0);
    if (rc) goto fail;
    if ((rc = hf_system_add_bending(sys, p->A, p->l0))) goto fail;
    const double g[3] = {0.0, 0.0, -p->bead_weight};
    if ((rc = hf_system_add_constant_force(sys, g))) goto fail;
  }
  if (p->repulsion_force > 0.0 && (rc = hf_system_add_contact_repulsion(sys, p->repulsion_force, p->repulsion_range)))
    goto fail;
  *out = sys;
  return HF_OK;
fail:
  hf_system_last_error(sys, &msg);
  rc = hf__fail(&sc->err, rc, "building the system: %s", msg ? msg : hf_strerror(rc));
  hf_system_destroy(&sys);
  return rc;
}

int hf_scene_build_mobility(hf_scene *sc, hf_mobility **out) {
  if (out == NULL) return HF_EINVAL;
  *out = NULL;
  if (sc == NULL) return HF_EINVAL;
  hf__clear(&sc->err);
  int rc = hf_mobility_create(out, sc->p.mobility, sc->p.radius, sc->p.viscosity);
  if (rc != HF_OK)
    return hf__fail(&sc->err, rc, "cannot create mobility '%s': %s", sc->p.mobility, hf_strerror(rc));
  hf_mobility_set_threads(*out, sc->p.threads); /* in range: checked when the key was set */
  if (strcmp(sc->p.mobility, "multipole") == 0) {
    if ((rc = hf_mobility_set_order(*out, sc->p.order)) == HF_OK)
      rc = hf_mobility_set_lubrication(*out, sc->p.lubrication);
    if (rc == HF_OK) rc = hf_mobility_set_solver(*out, sc->p.solver);
    if (rc == HF_OK) rc = hf_mobility_set_solver_tolerance(*out, sc->p.solver_tolerance);
    if (rc != HF_OK) {
      const char *msg;
      hf_mobility_last_error(*out, &msg);
      rc = hf__fail(&sc->err, rc, "configuring the multipole mobility: %s", msg);
      hf_mobility_destroy(out);
      return rc;
    }
  }
  return HF_OK;
}

int hf_scene_build_stepper(hf_scene *sc, hf_system *sys, hf_mobility *mob, hf_stepper **out) {
  if (out == NULL) return HF_EINVAL;
  *out = NULL;
  if (sc == NULL) return HF_EINVAL;
  hf__clear(&sc->err);
  if (sys == NULL || mob == NULL) return hf__fail(&sc->err, HF_EINVAL, "system or mobility is NULL");
  int rc = hf_stepper_create(out, sc->p.stepper, sys, mob);
  if (rc != HF_OK)
    return hf__fail(&sc->err, rc, "cannot create stepper '%s': %s", sc->p.stepper, hf_strerror(rc));
  const char *msg = NULL;
  const int adaptive = hf_stepper_is_adaptive(*out);
  if (!adaptive && !(sc->p.dt > 0.0)) {
    hf_stepper_destroy(out);
    return hf__fail(&sc->err, HF_EINVAL, "stepper '%s' has a fixed step: set dt > 0", sc->p.stepper);
  }
  if ((rc = hf_stepper_set_dt(*out, sc->p.dt)) ||
      (adaptive && (rc = hf_stepper_set_tolerances(*out, sc->p.rtol, sc->p.atol))) ||
      (rc = hf_stepper_set_stop_end_distance(*out, sc->p.stop_dend)) ||
      (rc = hf_stepper_set_gap_floor(*out, sc->p.gap_floor))) {
    hf_stepper_last_error(*out, &msg);
    rc = hf__fail(&sc->err, rc, "configuring the stepper: %s", msg);
    hf_stepper_destroy(out);
    return rc;
  }
  return HF_OK;
}
