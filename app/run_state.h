/* run_state.h: the runner's state (a slot per selected job, the run) and the functions its files
 * share: run_plan.c drives run_cache.c (entries), run_pool.c (workers) with run_worker.c (the
 * worker process) and run_display.c (progress), and run_manifest.c. For app/run_*.c only. */
#ifndef HYPOLOAD_RUN_STATE_H
#define HYPOLOAD_RUN_STATE_H

#include <stddef.h>
#include <sys/types.h>

#include "hypoload/plan.h"
#include "run.h"
#include "run_impl.h"

/* One selected job. */
typedef struct {
  size_t index;        /* in plan->jobs */
  char hash[65];
  char *desc;
  size_t desc_len;
  RunStatus status;
  int cached;          /* found in the cache at the start of this run */
  int mine;            /* this rank runs it */
  pid_t pid;           /* worker, 0 when none */
  int fd;              /* read end of the worker's pipe */
  char line[512];      /* partial line from the worker */
  size_t nline;
  int done_seen;       /* the worker reported its end */
  double t0, elapsed, last_print;
  RunProgress prog;
  RunStats stats;
  char msg[256];
} Slot;

/* The run of this rank. */
typedef struct {
  const HlPlan *p;
  const RunConfig *cfg;
  Slot *slots;
  size_t nslots;
  size_t total, finished;  /* jobs this rank runs; of them finished */
  double t0, work;         /* run start; seconds spent in finished jobs */
  int drawn;               /* tty lines of the live area */
  int running;
} Run;

/* Seconds of a monotonic clock. run_plan.c. */
double run_now(void);

/* ---- cache entries (run_cache.c) ---------------------------------------------------------- */
typedef enum { RUN_ENTRY_NONE, RUN_ENTRY_VALID, RUN_ENTRY_DAMAGED } RunEntryState;

/* The checksum of the result files of the entry directory dir (all but job.json) as 64 hex
 * digits; 0, or -1 with the reason in why. */
int run_entry_digest(const char *dir, char hex[65], char *why, size_t cap);
/* The state of entry out/cache/<hash>; deep: also check the files against the checksum. */
RunEntryState run_entry_check(const char *out, const char *hash, int deep, RunStatus *st, char *why,
                              size_t cap);
/* The status of a valid entry, RUN_PENDING when there is none or it is damaged. */
RunStatus run_cached_status(const char *out, const char *hash);
/* Move a damaged entry aside: 0 (aside names the place), 1 when it has gone already, -1. */
int run_entry_move_aside(const char *out, const char *hash, char *aside, size_t cap);
/* The temporary directory in which the worker pid writes the entry of hash. */
void run_worker_tmp(char *out, size_t cap, const char *out_dir, const char *hash, long pid);
/* Remove the temporaries of workers that no longer run from the cache directory. */
void run_sweep_temporaries(const char *cache);
/* Move the damaged entries of the selected jobs aside (reported on stderr). */
void run_heal_entries(Run *r);

/* ---- the worker (run_worker.c) ------------------------------------------------------------ */
/* In the child: run the job of s, write its entry, report through fd (closed at the end). */
void run_worker_main(const HlPlan *p, const RunConfig *cfg, Slot *s, int fd);

/* ---- the display (run_display.c) ---------------------------------------------------------- */
void run_bar_text(Run *r, char *out, size_t cap);                 /* the progress bar line */
void run_prog_text(Run *r, const Slot *s, char *out, size_t cap); /* a running job's line */
void run_clear_area(Run *r);                                      /* erase the live area */
void run_draw_area(Run *r);                                       /* draw it (tty only) */
void run_event(Run *r, const char *text);                         /* an event line */

/* ---- the pool (run_pool.c) ---------------------------------------------------------------- */
/* Run the pending jobs of this rank on cfg->workers processes; SIGINT/SIGTERM stop them. The
 * signal that stopped the run, 0 when none. */
int run_pool(Run *r);

/* ---- the manifest (run_manifest.c) -------------------------------------------------------- */
/* Write out_dir/manifest.json atomically: 0, or -1 with errno. */
int run_write_manifest(Run *r);

#endif
