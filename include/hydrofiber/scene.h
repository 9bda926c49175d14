/**
 * @file scene.h
 * @brief Scenes: a text description of a system and of how to run it.
 *
 * A scene holds every physical parameter (bead radius, viscosity, bead
 * weight, stretching and bending constants, fibers) and the run settings
 * (mobility model, stepper, tolerances, end time, output interval, stopping
 * distance). It is read from a scene file (format in docs/guide.md, section 5),
 * modified key by key (hf_scene_set(), as the CLI does for its options), and
 * run by hf_scene_run(), which writes the output files. The CLI, the examples
 * and the Fortran module share this one implementation.
 *
 * Angles in scene files are in degrees.
 */
#ifndef HYDROFIBER_SCENE_H
#define HYDROFIBER_SCENE_H

#include <stddef.h>
#include "hydrofiber/common.h"
#include "hydrofiber/mobility.h"
#include "hydrofiber/stepper.h"
#include "hydrofiber/system.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Opaque scene. */
typedef struct hf_scene hf_scene;

/**
 * @brief Progress callback of hf_scene_run(): called after each output row
 * is written (every dt_out of simulated time), however often that is; a
 * caller that wants fewer reports throttles them itself. Return nonzero to
 * stop the run (::HF_EUSER).
 */
typedef int (*hf_progress_fn)(double t, double t_end, void *user_data);

/** @brief Create a scene with built-in defaults and no fibers. */
HF_API int hf_scene_create(hf_scene **out);
/**
 * @brief As hf_scene_create(), and on failure a message saying why in the
 * caller's buffer (see hf_mobility_create_ex()).
 * @param errbuf  buffer of errlen chars (may be NULL when errlen is 0),
 *                NUL-terminated when errlen > 0, "" on success
 */
HF_API int hf_scene_create_ex(hf_scene **out, char *errbuf, size_t errlen);
/** @brief Destroy a scene and set *sc to NULL. Accepts NULL. */
HF_API void hf_scene_destroy(hf_scene **sc);
/** @brief Status and message of the last failure; parse messages name file and line. */
HF_API int hf_scene_last_error(const hf_scene *sc, const char **msg);

/**
 * @brief Read a scene file; its keys override the current values, its fibers
 * are appended. On failure (::HF_EIO, ::HF_EPARSE) the scene is unchanged and
 * the message is "FILE:LINE: ...".
 */
HF_API int hf_scene_load_file(hf_scene *sc, const char *path);

/** @brief As hf_scene_load_file() from a string; @p name labels messages. */
HF_API int hf_scene_parse_string(hf_scene *sc, const char *text, const char *name);

/**
 * @brief Set one key (any key of the scene format) from its text value, as a
 * line "key = value" of a scene file would. ::HF_EPARSE / ::HF_EINVAL on a
 * bad key or value, with a message.
 */
HF_API int hf_scene_set(hf_scene *sc, const char *key, const char *value);

/**
 * @brief The current value of a key as text (as it would be written in a
 * scene file) into buf[len]; real values as the shortest decimal that reads
 * back to the same double. ::HF_EINVAL for an unknown key, ::HF_EDIM if
 * buf is too small.
 */
HF_API int hf_scene_get(const hf_scene *sc, const char *key, char *buf, size_t len);

/** @brief Number of fibers in the scene. */
HF_API size_t hf_scene_num_fibers(const hf_scene *sc);

/** @brief Build the system the scene describes (beads, radius, viscosity, potentials). */
HF_API int hf_scene_build_system(hf_scene *sc, hf_system **out);
/** @brief Create the scene's mobility evaluator. */
HF_API int hf_scene_build_mobility(hf_scene *sc, hf_mobility **out);
/** @brief Create the scene's stepper for sys and mob, with the scene's tolerances, dt and stop distance. */
HF_API int hf_scene_build_stepper(hf_scene *sc, hf_system *sys, hf_mobility *mob,
                                  hf_stepper **out);

/**
 * @brief Run the scene and write its outputs into directory @p outdir
 * (created if missing): observables.csv (every dt_out and at the stop),
 * run.txt (resolved parameters, library version, models, tolerances,
 * statistics), final.scene (a scene file that continues the run), with
 * key trajectory = 1 also trajectory.xyz (extended XYZ), and with key
 * checkpoint_every > 0 also checkpoint (see hf_scene_resume()); a checkpoint
 * left in @p outdir by an earlier run is deleted first.
 * @param progress   optional progress callback (NULL: none)
 * @param t_final    optional output: the time reached
 * @param stop       optional output: ::hf_stop_reason
 * @return ::HF_OK or the failure status (the files written so far are kept,
 *         final.scene holds the last accepted state).
 */
HF_API int hf_scene_run(hf_scene *sc, const char *outdir, hf_progress_fn progress,
                        void *user_data, double *t_final, int *stop);

/**
 * @brief Continue the run of hf_scene_run() in @p outdir from its last
 * checkpoint, outdir/checkpoint.
 *
 * With key checkpoint_every = T > 0, hf_scene_run() writes outdir/checkpoint
 * (hf_stepper_save_checkpoint(), atomically) at the first output time at or
 * after every multiple of T, with the lengths of observables.csv and
 * trajectory.xyz at that moment. This function loads it, cuts those files back
 * to the recorded lengths and continues appending, so that observables.csv,
 * trajectory.xyz, final.scene and run.txt (its statistics are cumulative) are
 * byte-identical to those of an uninterrupted run, except the cpu_seconds line
 * of run.txt. @p sc must describe the same run: every key but t_end and
 * checkpoint_every, and the fibers, as when the checkpoint was written.
 * Parameters and outputs as hf_scene_run().
 * @return ::HF_OK; ::HF_EIO (no checkpoint, output files shorter than recorded),
 *         ::HF_EPARSE (corrupt checkpoint, or one not written by a scene run),
 *         ::HF_EINVAL (another scene or other settings, t_end before the
 *         checkpoint time), or a failure of the continued run. A resume that
 *         fails before integrating leaves run.txt and final.scene untouched.
 */
HF_API int hf_scene_resume(hf_scene *sc, const char *outdir, hf_progress_fn progress,
                           void *user_data, double *t_final, int *stop);

/**
 * @brief Write the scene (all keys with their current values and all fibers)
 * to a scene file at @p path.
 */
HF_API int hf_scene_write_file(const hf_scene *sc, const char *path);

#ifdef __cplusplus
}
#endif
#endif
