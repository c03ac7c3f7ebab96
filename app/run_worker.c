/* run_worker.c: the worker process of one job: run the executor, write its job record, place
 * the entry in the cache atomically, report progress and the end through its pipe. */
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "hypoload/error.h"
#include "run_state.h"

typedef struct {
  int fd;
  double last;
} ChildProgress;

static void child_progress(const RunProgress *p, void *ud) {
  ChildProgress *c = ud;
  double t = run_now();
  if (t - c->last < 0.2) return; /* at most five lines a second reach the parent */
  c->last = t;
  char line[160];
  int n = snprintf(line, sizeof line, "P %d %.9g %.9g\n", p->iter, p->objective, p->inf_pr);
  if (n > 0) run_write_all(c->fd, line, (size_t)n);
}

static void one_line(char *s) {
  for (; *s; s++) if (*s == '\n' || *s == '\t' || *s == '\r') *s = ' ';
}

/* The one-line form of a job's message (job.json, the worker protocol, the display): an error
 * located in the study keeps its place in front, "file:line:col: message", without the quoted
 * line of hl_error_format. */
static void job_message(const HlError *e, char *out, size_t n) {
  if (e->file[0] && e->line > 0) snprintf(out, n, "%s:%d:%d: %s", e->file, e->line, e->col, e->msg);
  else snprintf(out, n, "%s", e->msg);
  one_line(out);
}

/* Runs in the child: solve, write the entry, report "D status iter obj inf elapsed solver\tmsg". */
void run_worker_main(const HlPlan *p, const RunConfig *cfg, Slot *s, int fd) {
  signal(SIGINT, SIG_DFL);
  signal(SIGTERM, SIG_DFL);
  char tmp[4096], final[4096];
  run_worker_tmp(tmp, sizeof tmp, cfg->out_dir, s->hash, (long)getpid());
  snprintf(final, sizeof final, "%s/cache/%s", cfg->out_dir, s->hash);
  double t0 = run_now();
  RunStats st = {.iterations = -1, .objective = NAN, .inf_pr = NAN};
  char msg[256] = "";
  RunStatus rc;
  if (mkdir(tmp, 0755)) {
    snprintf(msg, sizeof msg, "%s: cannot create: %s", tmp, strerror(errno));
    rc = RUN_ERROR;
  } else {
    const HlJob *j = &p->jobs[s->index];
    RunJob job = {p, j, s->index, j->key, s->hash, s->desc, s->desc_len, tmp};
    ChildProgress cp = {fd, 0};
    HlError e = {0};
    rc = cfg->executor->fn(&job, child_progress, &cp, &st, &e, cfg->executor->ud);
    job_message(&e, msg, sizeof msg);
    if (rc != RUN_OK && rc != RUN_FAILED) rc = RUN_ERROR;
  }
  double el = run_now() - t0;
  one_line(msg);
  one_line(st.solver_status);
  char sum[65] = "", why[256] = "";
  if ((rc == RUN_OK || rc == RUN_FAILED) && run_entry_digest(tmp, sum, why, sizeof why)) {
    snprintf(msg, sizeof msg, "%s: the result files cannot be checksummed: %s", tmp, why);
    rc = RUN_ERROR;
  }
  if (rc == RUN_OK || rc == RUN_FAILED) {
    RunBuf b = {0};
    runbuf_puts(&b, "{\n  \"format\": \"hypoload-job-record-2\",\n  \"key\": ");
    runbuf_json_str(&b, p->jobs[s->index].key);
    runbuf_puts(&b, ",\n  \"hash\": "); runbuf_json_str(&b, s->hash);
    runbuf_puts(&b, ",\n  \"status\": "); runbuf_json_str(&b, run_status_name(rc));
    runbuf_puts(&b, ",\n  \"executor\": "); runbuf_json_str(&b, cfg->executor->name);
    runbuf_printf(&b, ",\n  \"iterations\": %d", st.iterations);
    runbuf_puts(&b, ",\n  \"objective\": "); runbuf_json_num(&b, st.objective);
    runbuf_puts(&b, ",\n  \"inf_pr\": "); runbuf_json_num(&b, st.inf_pr);
    runbuf_puts(&b, ",\n  \"solver_status\": "); runbuf_json_str(&b, st.solver_status);
    runbuf_puts(&b, ",\n  \"message\": "); runbuf_json_str(&b, msg);
    runbuf_printf(&b, ",\n  \"elapsed_s\": %.3f", el);
    runbuf_printf(&b, ",\n  \"result_sha256\": \"%s\"\n}\n", sum);
    char jp[4096];
    snprintf(jp, sizeof jp, "%s/job.json", tmp);
    int fdj = b.oom ? -1 : open(jp, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    int bad = fdj < 0 || run_write_all(fdj, b.s, b.n);
    if (fdj >= 0) close(fdj);
    runbuf_free(&b);
    /* placed: 1 ours is the entry, 2 an equal valid entry (the same job, written meanwhile)
     * was in the way and is kept; a damaged one in the way is moved aside, never ignored. */
    int placed = 0;
    if (!bad && !run_fsync_flat_dir(tmp)) {
      if (rename(tmp, final) == 0) {
        placed = 1;
      } else if (errno == EEXIST || errno == ENOTEMPTY) {
        RunStatus est;
        char aside[4096];
        if (run_entry_check(cfg->out_dir, s->hash, 1, &est, why, sizeof why) == RUN_ENTRY_VALID) placed = 2;
        else if (run_entry_move_aside(cfg->out_dir, s->hash, aside, sizeof aside) >= 0 && rename(tmp, final) == 0)
          placed = 1;
      }
    }
    if (!placed) {
      snprintf(msg, sizeof msg, "%s: cannot write the cache entry: %s", final, strerror(errno));
      rc = RUN_ERROR;
      run_rm_flat_dir(tmp);
    } else if (placed == 2) {
      run_rm_flat_dir(tmp);
    } else {
      char cache[4096];
      snprintf(cache, sizeof cache, "%s/cache", cfg->out_dir);
      run_fsync_dir(cache);
    }
  } else {
    run_rm_flat_dir(tmp);
  }
  char line[512];
  int n = snprintf(line, sizeof line, "D %d %d %.9g %.9g %.6f %s\t%s\n", (int)rc, st.iterations,
                   st.objective, st.inf_pr, el, st.solver_status[0] ? st.solver_status : "-", msg);
  if (n > 0) run_write_all(fd, line, (size_t)n < sizeof line ? (size_t)n : sizeof line - 1);
  close(fd);
}
