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

#include <signal.h>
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
 * stop the run (::HF_EUSER). hf_scene_run_checked() reports after every step
 * instead (::hf_run_progress_fn).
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

/**
 * @brief Number of warnings about the scene: one for each of the paper's
 * values (radius, viscosity, bead_weight, k, A, l0) the scene does not give
 * and therefore takes as a default (a material key given on every fiber line
 * is not defaulted). The library never prints; the CLI writes them to stderr.
 * 0 for NULL.
 */
HF_API size_t hf_scene_num_warnings(const hf_scene *sc);

/**
 * @brief Warning @p i (from 0) as text into buf[len] (truncated to fit),
 * e.g. "'k' not given: using the paper's k = 14.544".
 * @return ::HF_OK, ::HF_EINVAL (NULL, len 0), ::HF_EDIM (no warning i)
 */
HF_API int hf_scene_warning(const hf_scene *sc, size_t i, char *buf, size_t len);

/**
 * @brief The pair of fibers (numbered from 0) whose end beads reached
 * stop_dend and stopped the last hf_scene_run() or hf_scene_resume() (run.txt:
 * `stop_pair = i j`, numbered from 1).
 * @return ::HF_OK, ::HF_EINVAL (NULL), ::HF_EUNDEFINED (the last run did not stop at stop_dend)
 */
HF_API int hf_scene_stop_pair(const hf_scene *sc, size_t *i, size_t *j);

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
 * pairs.csv (the same rows for every pair of fibers the key `pairs` selects;
 * not written when it selects none),
 * run.txt (resolved parameters, library version, models, tolerances,
 * statistics), final.scene (a scene file that continues the run), with
 * key trajectory = 1 also trajectory.xyz (extended XYZ), and with key
 * checkpoint_every > 0 also checkpoint (see hf_scene_resume()); a checkpoint
 * left in @p outdir by an earlier run is deleted first, and the other files of
 * an earlier run are replaced without a word (hf_scene_run_checked() refuses
 * them instead). An invalid initial state (see hf_scene_run_checked()) is
 * refused with ::HF_EDOMAIN before any file is written.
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
 * (hf_stepper_save_checkpoint_extra(), atomically) at the end of the first
 * step at or after every multiple of T (so that checkpoints do not change the
 * steps), with the lengths of observables.csv and trajectory.xyz at that moment. This function loads it, cuts those files back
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
 * What hf_scene_run_checked() does with an output directory that holds files
 * of a previous run (observables.csv, trajectory.xyz, run.txt, final.scene,
 * checkpoint, checkpoint.tmp, pairs.csv, progress). An absent or empty
 * directory, or one holding only other files, is always fine.
 */
typedef enum hf_output_policy {
  HF_OUTPUT_REFUSE = 0,    /**< refuse with ::HF_EEXIST, changing no file */
  HF_OUTPUT_OVERWRITE = 1, /**< remove those files (never any other file), then run afresh */
  HF_OUTPUT_RESUME = 2,    /**< continue from outdir/checkpoint, as hf_scene_resume() */
  /** Flag (OR it with one of the above): allow an output whose planned size
   * (hf_scene_planned_output()) exceeds 1 GB or the free space of the
   * directory's file system; without it such a run is refused with ::HF_ENOSPC. */
  HF_OUTPUT_ALLOW_LARGE = 16
} hf_output_policy;

/** Planned output above which hf_scene_run_checked() asks for ::HF_OUTPUT_ALLOW_LARGE (bytes). */
#define HF_OUTPUT_LARGE_BYTES 1000000000

/**
 * The state of a run, handed to the progress callback of hf_scene_run_checked()
 * after every accepted step (and once before the first). Fields may be
 * appended in later versions; struct_size tells which are present.
 */
typedef struct hf_run_status {
  size_t struct_size;    /**< sizeof(hf_run_status) of the library */
  double t;              /**< the time reached */
  double t_start, t_end; /**< the run's start (the checkpoint's time when resumed) and end */
  size_t steps, rejected;/**< accepted and rejected steps (cumulative over resumes) */
  size_t mobility_evals; /**< mobility evaluations (cumulative over resumes) */
  size_t beads;          /**< beads of the system */
  double stop_dend;      /**< the stop distance (0: none) */
  double dend;           /**< the closest end-bead distance now (NaN without a stop distance) */
} hf_run_status;

/**
 * @brief Progress callback of hf_scene_run_checked(); throttle in the callback.
 * @return 0 to go on, nonzero to stop the run (::HF_EUSER)
 */
typedef int (*hf_run_progress_fn)(const hf_run_status *status, void *user_data);

/**
 * @brief The planned size of a run's output: the rows of observables.csv
 * ((t_end - t_start) / dt_out + 2) and, estimated from the columns and beads,
 * the bytes of observables.csv, pairs.csv (its selected pairs) and
 * trajectory.xyz (when on). An upper bound
 * when a stop distance or the gap floor ends the run early.
 * @param sc     the scene
 * @param rows   receives the row count (may be NULL)
 * @param bytes  receives the estimated bytes (may be NULL)
 * @return ::HF_OK, ::HF_EINVAL (NULL scene)
 */
HF_API int hf_scene_planned_output(const hf_scene *sc, double *rows, double *bytes);

/**
 * @brief hf_scene_run() or hf_scene_resume() that never loses earlier work:
 * checks the output directory and the planned output first, and can be asked
 * to stop between steps.
 *
 * - @p policy decides what happens to a previous run's files in @p outdir
 *   (::hf_output_policy): refused (::HF_EEXIST, nothing changed, the message
 *   lists them), removed first, or continued from the checkpoint.
 * - An output planned above ::HF_OUTPUT_LARGE_BYTES or above the free space of
 *   @p outdir's file system is refused (::HF_ENOSPC, with the row count and
 *   the size) unless @p policy has ::HF_OUTPUT_ALLOW_LARGE.
 * - An invalid initial state is refused (::HF_EDOMAIN, the bead and fiber
 *   named, counted from 1) before any file is written: coincident beads;
 *   under the multipole model, overlapping or touching beads; with a gap
 *   floor, non-bonded beads whose surface gap is already below it;
 *   coordinates too large for the bond length to be resolved; bonds outside
 *   the finite-extension window (hf_scene_run() does the same).
 * - @p interrupt (may be NULL) is read after every accepted step (and before
 *   the first): when *interrupt is nonzero the run stops at that step's end
 *   and writes run.txt (stop_reason = signal, interrupt = the flag's value),
 *   final.scene and, with checkpoint_every > 0, a checkpoint to resume from;
 *   it returns ::HF_OK with *stop = ::HF_STOP_CALLBACK. Setting the flag is
 *   async-signal-safe: a signal handler may set it (the library installs none).
 * - @p progress (may be NULL) is called after every accepted step with the
 *   run's state (::hf_run_status).
 * Checkpoints (key checkpoint_every) are written at the end of the first step
 * at or after each multiple of checkpoint_every: a run with checkpoints takes
 * the same steps, and writes the same files, as one without.
 * @param sc         the scene
 * @param outdir     output directory (created if missing)
 * @param policy     ::HF_OUTPUT_REFUSE, ::HF_OUTPUT_OVERWRITE or ::HF_OUTPUT_RESUME, optionally | ::HF_OUTPUT_ALLOW_LARGE
 * @param interrupt  stop flag, or NULL
 * @param progress   progress callback, or NULL
 * @param user_data  passed to progress
 * @param t_final    optional output: the time reached
 * @param stop       optional output: ::hf_stop_reason
 * @return ::HF_OK; ::HF_EEXIST, ::HF_ENOSPC, ::HF_EDOMAIN as above (no file
 *         changed); ::HF_EINVAL (NULL, unknown policy); or as hf_scene_run() /
 *         hf_scene_resume()
 */
HF_API int hf_scene_run_checked(hf_scene *sc, const char *outdir, int policy,
                                const volatile sig_atomic_t *interrupt, hf_run_progress_fn progress,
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
