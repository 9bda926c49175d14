/* Internal helpers shared by the library's modules. Not installed.
 * Internal cross-file symbols start with hf__ and are never exported
 * (the library is built with hidden visibility; only HF_API is public). */
#ifndef HF_INTERNAL_H
#define HF_INTERNAL_H

#include <stddef.h>
#include "hydrofiber/common.h"

#define HF_ERRMSG_LEN 512
#define HF_PI 3.14159265358979323846

/* The last failure of a handle: its status and a detailed message. */
typedef struct hf__error {
  int status;
  char msg[HF_ERRMSG_LEN];
} hf__error;

/* Record a failure on e (e may be NULL) and return status, so that callers can
 * write `return hf__fail(&h->err, HF_EINVAL, "radius %g <= 0", r);`. */
int hf__fail(hf__error *e, int status, const char *fmt, ...)
#if defined(__GNUC__)
  __attribute__((format(printf, 3, 4)))
#endif
  ;

/* Clear the record: at the start of every fallible public call (the record
 * is scoped to the most recent call, common.h), and after failures a call
 * recovered from (a rejected trial step). */
void hf__clear(hf__error *e);

/* The caller's error buffer of the *_create_ex calls (errbuf may be NULL or
 * errlen 0: then nothing is written): format the message there, return status. */
int hf__errbuf(char *errbuf, size_t errlen, int status, const char *fmt, ...)
#if defined(__GNUC__)
  __attribute__((format(printf, 4, 5)))
#endif
  ;

/* A plain create's status as its *_create_ex reports it: "" on success, else
 * "<what>: out is NULL" (out == NULL) or the status' text. */
int hf__create_result(int status, const void *out, const char *what, char *errbuf, size_t errlen);

/* Copy src's record into dst (propagating a sub-object's failure). */
int hf__propagate(hf__error *dst, const hf__error *src);

/* Read the record: the status, and *msg (if msg != NULL) the message. */
int hf__last(const hf__error *e, const char **msg);

/* True when all n values are finite. */
int hf__all_finite(const double *v, size_t n);

#endif
