/* Status strings and the per-handle error record. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "internal/hf_internal.h"

/* One list gives the codes and their messages, so they cannot drift apart. */
#define HF_STATUS_LIST(X)                                                   \
  X(HF_OK, "success")                                                       \
  X(HF_EINVAL, "invalid argument")                                          \
  X(HF_ENOMEM, "out of memory")                                             \
  X(HF_EDIM, "inconsistent sizes or indices")                               \
  X(HF_ENOTSUP, "operation not supported by this object")                   \
  X(HF_ENUMERIC, "factorisation or solve failed")                           \
  X(HF_ENOCONV, "iteration did not converge")                               \
  X(HF_ESTEP, "step size underflow or refused fixed step")                  \
  X(HF_EUSER, "a user callback asked to stop")                              \
  X(HF_ELAPACK, "LAPACK reported an error")                                 \
  X(HF_EVERSION, "incompatible header and library versions")                \
  X(HF_EDOMAIN, "configuration outside the model's domain")                 \
  X(HF_EUNDEFINED, "quantity undefined for this configuration")             \
  X(HF_EIO, "file could not be read or written")                            \
  X(HF_EPARSE, "malformed input text") \
  X(HF_EEXIST, "output files of a previous run exist") \
  X(HF_ENOSPC, "planned output too large")

const char *hf_strerror(int status) {
  switch (status) {
#define HF_CASE(code, text) \
  case code:                \
    return text;
    HF_STATUS_LIST(HF_CASE)
#undef HF_CASE
  default:
    return "unknown status";
  }
}

int hf__fail(hf__error *e, int status, const char *fmt, ...) {
  if (e != NULL) {
    e->status = status;
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(e->msg, sizeof e->msg, fmt, ap);
    va_end(ap);
    if (n < 0) snprintf(e->msg, sizeof e->msg, "%s", hf_strerror(status));
  }
  return status;
}

int hf__errbuf(char *errbuf, size_t errlen, int status, const char *fmt, ...) {
  if (errbuf != NULL && errlen > 0) {
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(errbuf, errlen, fmt, ap);
    va_end(ap);
  }
  return status;
}

int hf__create_result(int status, const void *out, const char *what, char *errbuf, size_t errlen) {
  if (status == HF_OK) return hf__errbuf(errbuf, errlen, HF_OK, "%s", "");
  if (out == NULL) return hf__errbuf(errbuf, errlen, status, "%s: out is NULL", what);
  return hf__errbuf(errbuf, errlen, status, "%s: %s", what, hf_strerror(status));
}

void hf__clear(hf__error *e) {
  if (e != NULL) {
    e->status = HF_OK;
    e->msg[0] = '\0';
  }
}

int hf__propagate(hf__error *dst, const hf__error *src) {
  if (dst != NULL && src != NULL && dst != src) {
    dst->status = src->status;
    memcpy(dst->msg, src->msg, sizeof dst->msg);
  }
  return src ? src->status : HF_EINVAL;
}

int hf__last(const hf__error *e, const char **msg) {
  if (e == NULL) {
    if (msg) *msg = "NULL handle";
    return HF_EINVAL;
  }
  if (msg) *msg = e->status == HF_OK ? "success" : e->msg;
  return e->status;
}

int hf__all_finite(const double *v, size_t n) {
  for (size_t i = 0; i < n; i++)
    if (!isfinite(v[i])) return 0;
  return 1;
}
