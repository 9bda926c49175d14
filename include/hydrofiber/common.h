/**
 * @file common.h
 * @brief Status codes, error strings and version queries of libhydrofiber.
 *
 * Every fallible function returns an ::hf_status (0 on success, a negative
 * code on failure). Each handle also keeps the code and a detailed message of
 * the outcome of its most recent fallible call (`hf_<object>_last_error`):
 * the failure that call returned, or ::HF_OK ("success") when it succeeded —
 * a failure the library recovered from inside a call (a rejected trial step
 * that was retried) leaves no record. Calls that cannot fail (getters) leave
 * the record alone. The library never prints, never aborts, and never returns
 * a non-finite number as a result.
 *
 * Creating a handle can fail before there is a handle to ask: the `*_create_ex`
 * variants (hf_system_create_ex(), hf_mobility_create_ex(),
 * hf_stepper_create_ex(), hf_scene_create_ex(), hf_mobility_create_custom_ex())
 * write the message into a buffer of the caller, so they are thread-safe
 * without any state shared between calls.
 */
#ifndef HYDROFIBER_COMMON_H
#define HYDROFIBER_COMMON_H

#include <stddef.h>
#include "hydrofiber/export.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Status codes. Values are fixed forever; new codes are only appended. */
typedef enum hf_status {
  HF_OK = 0,           /**< success */
  HF_EINVAL = -1,      /**< invalid argument (NULL, out of range, non-finite) */
  HF_ENOMEM = -2,      /**< out of memory */
  HF_EDIM = -3,        /**< inconsistent sizes or indices */
  HF_ENOTSUP = -4,     /**< operation not supported by this object */
  HF_ENUMERIC = -5,    /**< a factorisation or solve failed */
  HF_ENOCONV = -6,     /**< an iteration did not converge */
  HF_ESTEP = -7,       /**< step size underflow, or a fixed step was refused */
  HF_EUSER = -8,       /**< a user callback asked to stop */
  HF_ELAPACK = -9,     /**< LAPACK reported an error */
  HF_EVERSION = -10,   /**< header and library versions are incompatible */
  HF_EDOMAIN = -11,    /**< configuration outside the model (bond outside its
                            window, overlapping spheres, non-finite values) */
  HF_EUNDEFINED = -12, /**< the requested quantity is undefined here */
  HF_EIO = -13,        /**< file could not be read or written */
  HF_EPARSE = -14,     /**< malformed input text (scene or positions file) */
  HF_EEXIST = -15,     /**< output files of a previous run exist (hf_scene_run_checked()) */
  HF_ENOSPC = -16      /**< the planned output is too large (hf_scene_run_checked()) */
} hf_status;

/**
 * @brief Static English description of a status code.
 * @param status any int; unknown codes give "unknown status".
 * @return a string with static storage; never NULL. MT-safe.
 */
HF_API const char *hf_strerror(int status);

/**
 * @brief Version of the library that is linked (not of the headers).
 * @return "MAJOR.MINOR.PATCH", static storage. MT-safe.
 */
HF_API const char *hf_version_string(void);

/**
 * @brief Version numbers of the library that is linked.
 * @param[out] major, minor, patch  may each be NULL.
 */
HF_API void hf_version(int *major, int *minor, int *patch);

/**
 * @brief Header/library version handshake: is the linked library compatible
 * with the headers a program was compiled with? Call it as
 * `hf_version_check(HF_VERSION_MAJOR, HF_VERSION_MINOR, HF_VERSION_PATCH)`
 * (hydrofiber/version.h). Compatible (docs/ABI.md): for 0.x the same minor
 * version and a patch level >= the headers'; from 1.0 on the same major
 * version and (minor, patch) >= the headers'.
 * @return ::HF_OK, or ::HF_EVERSION when the library is older or of another
 *         ABI series; ::HF_EINVAL for negative numbers. MT-safe.
 */
HF_API int hf_version_check(int major, int minor, int patch);

#ifdef __cplusplus
}
#endif
#endif
