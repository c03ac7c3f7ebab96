/* run.h: the study runner — jobs from the plan, a content-addressed result cache, a pool of
 * worker processes (one process per job) and, in the hypoload-mpi binary, MPI ranks.
 *
 * The runner does not solve anything itself: the work of one job is a RunJobFn supplied by an
 * executor (RunExecutor) that the caller names in RunConfig.executor: `hypoload run` hands it
 * the tracking executor (run_track_executor, run_track.h) or the test executor "echo" below.
 *
 * Output folder layout (DIR = --out, default: the study file without ".study" plus ".out"):
 *   DIR/cache/<hash>/        one finished job: the executor's files + job.json (runner's record)
 *   DIR/cache/.tmp-*         a job being written (removed on failure; never read as a result)
 *   DIR/cache/.damaged-<hash>-<n>/  a damaged entry moved aside (its job was solved again)
 *   DIR/manifest.json        the run: input hashes, versions, options, per-job statistics
 *   DIR/.hypoload-folder     marks the folder as hypoload's; DIR/.hypoload-lock: the run's lock
 * An entry appears by rename() of a complete, fsync'ed directory, so a crash or Ctrl-C never
 * leaves a half-written result under its hash. */
#ifndef HYPOLOAD_RUN_H
#define HYPOLOAD_RUN_H

#include <stddef.h>
#include <stdio.h>
#include <stdint.h>

#include "hypoload/arena.h"
#include "hypoload/error.h"
#include "hypoload/plan.h"

/* ---- jobs (run_jobs.c) ----------------------------------------------------------------------
 * The design's step study plan --run--> jobs: lang gives the plan without jobs, and a command
 * that needs them (check, plan, run, report) expands them into its own copy of the plan.
 * Sets p->jobs, p->njobs: one job per subject x trial x guess of the problem of the trial's
 * condition, in that nesting order; keys "subject/condition/trial/problem/guess". Allocated in
 * a. HL_OK, HL_ERR_LIMIT beyond RUN_MAX_JOBS ("STUDY: the study has too many jobs ..."), or
 * HL_ERR_NOMEM. */
enum { RUN_MAX_JOBS = 1000000 };
int run_jobs_expand(HlPlan *p, Arena *a, HlError *err);

/* ---- SHA-256 (FIPS 180-4) ----------------------------------------------------------------- */
typedef struct {
  uint32_t h[8];
  uint64_t len;        /* bytes hashed so far */
  uint8_t buf[64];
  size_t nbuf;         /* bytes pending in buf */
} RunSha256;
void run_sha256_init(RunSha256 *s);
void run_sha256_update(RunSha256 *s, const void *data, size_t n);
void run_sha256_final(RunSha256 *s, uint8_t out[32]);
void run_sha256_hex(const void *data, size_t n, char hex[65]);
/* Hash of a file's bytes as 64 hex digits. Every input the runner hashes must be a regular
 * file of at most RUN_INPUT_MAX_BYTES: HL_OK, or err (msg starts with the path) HL_ERR_IO (missing,
 * unreadable), HL_ERR_INPUT ("is a FIFO (named pipe), not a regular file", "is a character
 * device, ...", "is a directory, ...": fs_check_input) or HL_ERR_LIMIT (too large). */
#define RUN_INPUT_MAX_BYTES ((size_t)1 << 30)
int run_sha256_file(const char *path, char hex[65], HlError *err);

/* ---- the per-job interface ---------------------------------------------------------------- */
typedef struct {
  const HlPlan *plan;
  const HlJob *job;
  size_t index;        /* in plan->jobs */
  const char *key;     /* job->key: "P01/0.17 g/hop_0.17g_01/tracking/data_informed" */
  const char *hash;    /* 64 hex digits: the cache key */
  const char *desc;    /* the job's evaluated description (JSON, NUL-terminated): every input
                          that determines the result, file contents as SHA-256 */
  size_t desc_len;
  const char *out_dir; /* empty directory: write the result files here (any names but job.json) */
} RunJob;

/* Progress of one job, reported by the executor as often as it likes (the runner forwards at
 * most a few per second). NaN fields are "not known". */
typedef struct {
  int iter;            /* IPOPT iteration */
  double objective;
  double inf_pr;       /* primal infeasibility */
} RunProgress;
typedef void (*RunProgressFn)(const RunProgress *p, void *progress_ud);

/* Final figures of one job, filled by the executor (NaN / -1 when not known). */
typedef struct {
  int iterations;
  double objective;
  double inf_pr;
  char solver_status[64]; /* "Solve_Succeeded", ... ("" if none) */
} RunStats;

/* Status of a RunJobFn, also the job status in job.json and the manifest. */
#define RUN_STATUS_LIST(X)                                                           \
  X(RUN_OK, 0, "solved")          /* converged; result cached */                      \
  X(RUN_FAILED, 2, "failed")      /* ran to the end without converging; cached, marked */ \
  X(RUN_ERROR, 3, "error")        /* could not run (bad input, I/O); not cached */     \
  X(RUN_CRASHED, 4, "crashed")    /* the worker died (signal); not cached */          \
  X(RUN_INTERRUPTED, 5, "interrupted") /* stopped by SIGINT/SIGTERM; not cached */     \
  X(RUN_PENDING, 6, "pending")    /* not run (yet) */
typedef enum {
#define RUN_STATUS_ENUM(name, code, text) name = code,
  RUN_STATUS_LIST(RUN_STATUS_ENUM)
#undef RUN_STATUS_ENUM
} RunStatus;
const char *run_status_name(RunStatus s);

/* Solve one job. Runs in its own process (a crash takes down only this job). Writes result
 * files into job->out_dir, fills *stats, returns RUN_OK, RUN_FAILED or RUN_ERROR, with the
 * job's message in *err (never NULL, cleared by the runner): why it could not run (RUN_ERROR,
 * a negative code, with its place when it points into the study) or did not converge
 * (RUN_FAILED), or a note on the result (RUN_OK, code HL_OK: "converged in 12 iterations").
 * The runner keeps it as one line, "file:line:col: message" for a located error (job.json,
 * the progress display); ud is the executor's RunExecutor.ud. */
typedef RunStatus (*RunJobFn)(const RunJob *job, RunProgressFn progress, void *progress_ud,
                              RunStats *stats, HlError *err, void *ud);

typedef struct {
  const char *name;    /* goes into every job's hash: results of two executors never mix */
  const char *version; /* idem ("" if none) */
  RunJobFn fn;
  void *ud;
} RunExecutor;

/* Built-in test executor "echo[:opt,...]": writes the job's description as result.json.
 * Options (tests only): delay=SECONDS per job, crash=SUBSTR (SIGSEGV in jobs whose key contains
 * SUBSTR), fail=SUBSTR (RUN_FAILED for those). The executor and its options (its ud) are
 * allocated in a. NULL with err (HL_ERR_INPUT) on a bad spec, (HL_ERR_NOMEM) out of memory. */
const RunExecutor *run_echo_executor(const char *spec, Arena *a, HlError *err);

/* ---- job selection and description -------------------------------------------------------- */
/* Does job match every filter "KEY=VALUE"? KEY: subject, condition, trial, problem, guess.
 * Returns 1/0, or RUN_FILTER_BAD with err (HL_ERR_INPUT) for an unknown KEY or a filter
 * without '='. */
enum { RUN_FILTER_BAD = -1 };
int run_job_matches(const HlPlan *p, const HlJob *j, const char *const *filters, size_t nfilters,
                    HlError *err);
/* The job's description (JSON, hl_malloc'd, NUL-terminated; free with hl_free) and its hash
 * (SHA-256 of the description). NULL with err (HL_ERR_IO) when an input file cannot be read,
 * (HL_ERR_INPUT) when it is no regular file (a FIFO, a device), (HL_ERR_LIMIT) when it is too large,
 * (HL_ERR_INPUT) when a condition's file field is not a file name, or out of memory. */
char *run_job_describe(const HlPlan *p, size_t index, const RunExecutor *ex, char hash[65],
                       size_t *len, HlError *err);

/* ---- the output folder (run_out.c) ---------------------------------------------------------
 * run_out_claim makes dir (when missing) hypoload's and takes its lock for this process:
 *   - a folder is hypoload's when it holds the marker file DIR/.hypoload-folder (written at first
 *     use) or, made before the marker existed, manifest.json and cache/;
 *   - a missing or empty folder is taken and marked; an existing non-empty folder that is not
 *     hypoload's is refused unless force (then marked);
 *   - the lock is flock(LOCK_EX) on DIR/.hypoload-lock: a second run on the folder is refused
 *     while the first lives (the kernel drops the lock when a run dies, even by SIGKILL).
 * HL_OK with *lock_fd (give it to run_out_release when done), or HL_ERR_INPUT saying why. */
#define RUN_OUT_MARKER ".hypoload-folder"
#define RUN_OUT_LOCK ".hypoload-lock"
int run_out_claim(const char *dir, int force, int *lock_fd, HlError *err);
void run_out_release(int lock_fd);

/* ---- running a study ---------------------------------------------------------------------- */
/* MPI hooks (hypoload-mpi only); NULL in the plain binary. */
typedef struct {
  int (*init)(int *argc, char ***argv);
  int (*rank)(void);
  int (*size)(void);
  void (*barrier)(void);
  int (*max_int)(int v);   /* max of v over ranks */
  void (*finalize)(void);
  void (*abort_all)(int code);
} RunMpi;
const RunMpi *run_mpi_backend(void);

/* ---- stages the jobs share (run_stage.c) -----------------------------------------------------
 * Every subject whose model is scaled(...) (plan.h HlScaling) is scaled once (trials_scale) into
 * the stage DIR/stages/scale-<hash>/ (scaled_model.osim, scale_factors.xml, static_pose.mot,
 * scaling.txt), or found there: hash = SHA-256 of the stage version, hypoload's version, the
 * subject's name and mass, the generic model's, static trial's, setup's and marker set's (and
 * the setup's own trial and marker set when the study gives none) contents and the scaling as
 * written. The stage's files are copied to DIR/scaled/<subject>/. p->models becomes a copy (in a)
 * in which each scaled model's `resolved` is its stage's scaled_model.osim, so the jobs read the
 * scaled model and their hashes follow its contents. log: the scaling of each subject (NULL:
 * quiet). Errors: trials_scale's (located in the study), HL_ERR_IO. */
int run_stage_scale(HlPlan *p, const char *dir, Arena *a, FILE *log, HlError *err);
/* The figures of the scaling stage whose scaled model is `model` (a path run_stage_scale put in
 * the plan) appended to r as subject's ResultsScaling. HL_ERR_IO (no such stage), HL_ERR_INPUT. */
typedef struct Results Results;
int run_stage_scaling_read(const char *model, const char *subject, Results *r, HlError *err);
/* The IK of every marker trial (motion_capture) once per subject, for the jobs that match the
 * filters only: solved (trials_ik) into DIR/stages/ik-<hash>/ (ik.mot, ik_marker_errors.sto,
 * ik_summary.txt; hash = SHA-256 of the stage version, hypoload's version, the subject's model
 * (after run_stage_scale: the scaled one), the .trc and the IK setup), or found there; p->ik_stages
 * (in a) then names each, so that the trial's jobs (its guesses) copy it instead of solving it.
 * A trial whose IK fails gets no stage (its jobs solve it and report the error). */
int run_stage_ik(HlPlan *p, const char *dir, const char *const *only, size_t nonly, Arena *a, FILE *log, HlError *err);

typedef struct {
  const char *study;       /* study file */
  const char *out_dir;     /* output folder */
  int workers;             /* processes; <= 0: number of cores */
  const char *const *only; /* filters "KEY=VALUE", size nonly */
  size_t nonly;
  const RunExecutor *executor;
  int rank, nranks;        /* MPI: this rank and the number of ranks (0, 1 locally) */
  const RunMpi *mpi;       /* NULL locally */
  int tty;                 /* 1: redraw a progress display; 0: plain lines */
  int quiet;               /* no per-job progress lines */
} RunConfig;

/* Run the jobs of a loaded plan with cfg->executor. Prints progress to stdout and problems to
 * stderr (the runner is part of the application layer; its caller is app/cmd_run.c). Returns
 *   HL_OK            every selected job solved (or was cached as solved) or failed with its
 *                    trial rescued by another guess
 *   RUN_FAILED       a job crashed or could not run, or a trial has no converged guess
 *   RUN_INTERRUPTED  stopped by SIGINT/SIGTERM (a rerun resumes)
 *   HL_ERR_INPUT     a bad --only filter, a job whose inputs cannot be read, no job selected,
 *                    or an output folder that cannot be created (nothing was run)
 *   HL_ERR_NOMEM     out of memory;  HL_ERR_IO  the manifest could not be written */
int run_plan(const HlPlan *p, const RunConfig *cfg);

#endif
