/* run_pool.c: run a plan's jobs — cache lookup, a pool of one-process-per-job workers, progress
 * display, atomic cache entries, the run manifest. */
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <IpoptConfig.h>
#include <dmumps_c.h>

#include "hypoload/arena.h"
#include "hypoload/error.h"
#include "hypoload/fs.h"
#include "hypoload/term.h"
#include "run.h"
#include "hypoload/version.h"
#include "run_impl.h"

const char *run_status_name(RunStatus s) {
  switch (s) {
#define RUN_STATUS_CASE(name, code, text) case name: return text;
    RUN_STATUS_LIST(RUN_STATUS_CASE)
#undef RUN_STATUS_CASE
  }
  return "unknown";
}

static double now(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* ---- files -------------------------------------------------------------------------------- */
int run_fsync_dir(const char *dir) {
  int fd = open(dir, O_RDONLY | O_DIRECTORY);
  if (fd < 0) return -1;
  int rc = fsync(fd);
  close(fd);
  return rc;
}

static int write_all(int fd, const char *p, size_t n) {
  while (n) {
    ssize_t w = write(fd, p, n);
    if (w < 0) { if (errno == EINTR) continue; return -1; }
    p += w; n -= (size_t)w;
  }
  return 0;
}

static void dir_of(const char *path, char *dir, size_t cap) {
  const char *sl = strrchr(path, '/');
  if (!sl) snprintf(dir, cap, ".");
  else snprintf(dir, cap, "%.*s", (int)(sl - path) > 0 ? (int)(sl - path) : 1, path);
}

int run_write_atomic(const char *path, const char *data, size_t n) {
  char tmp[4096], dir[4096];
  snprintf(tmp, sizeof tmp, "%s.tmp%ld", path, (long)getpid());
  int fd = open(tmp, O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) return -1;
  if (write_all(fd, data, n) || fsync(fd)) { close(fd); unlink(tmp); return -1; }
  close(fd);
  if (rename(tmp, path)) { unlink(tmp); return -1; }
  dir_of(path, dir, sizeof dir);
  return run_fsync_dir(dir);
}

/* Remove the directory name (relative to the directory at, or AT_FDCWD) and the entries in it
 * (cache entries are flat). Never follows a symbolic link: a link in name's place is left alone
 * (O_NOFOLLOW), a link inside is removed itself, not its target (unlinkat), and a subdirectory
 * stops the removal. 0 when the directory is gone. */
static int rm_flat_dir_at(int at, const char *name) {
  int fd = openat(at, name, O_RDONLY | O_NOFOLLOW | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return -1;
  DIR *d = fdopendir(fd);
  if (!d) { close(fd); return -1; }
  struct dirent *e;
  while ((e = readdir(d))) {
    if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, "..")) continue;
    unlinkat(fd, e->d_name, 0);
  }
  closedir(d);
  return unlinkat(at, name, AT_REMOVEDIR);
}

static void rm_flat_dir(const char *dir) { rm_flat_dir_at(AT_FDCWD, dir); }
void run_rm_flat_dir(const char *dir) { rm_flat_dir_at(AT_FDCWD, dir); }

/* fsync every file of a flat directory and the directory itself. */
static int fsync_flat_dir(const char *dir) {
  DIR *d = opendir(dir);
  if (!d) return -1;
  struct dirent *e;
  char p[4096];
  int rc = 0;
  while ((e = readdir(d))) {
    if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, "..")) continue;
    snprintf(p, sizeof p, "%s/%s", dir, e->d_name);
    int fd = open(p, O_RDONLY);
    if (fd < 0 || fsync(fd)) rc = -1;
    if (fd >= 0) close(fd);
  }
  closedir(d);
  return rc | run_fsync_dir(dir);
}

/* The file's bytes (hl_malloc'd, NUL-terminated), NULL if it cannot be read. */
static char *read_file(const char *path, size_t *len) {
  char *s;
  return fs_read_file(path, NULL, &s, len, NULL) == HL_OK ? s : NULL;
}

/* ---- cache entries -------------------------------------------------------------------------
 * An entry DIR/cache/<hash>/ is the executor's result files plus the runner's job.json, which
 * records "result_sha256": the SHA-256 of the lines "NAME\0SHA256-OF-ITS-BYTES\n" of every other
 * file of the entry, in byte order of the names. An entry is valid only when job.json parses,
 * names a final status and its checksum matches the files (a file deleted, truncated, edited or
 * added breaks it), and every *.json result parses. Entries of an older hypoload, whose job.json
 * has no checksum, are treated as damaged: nothing vouches for their files. A damaged entry is
 * moved aside (cache/.damaged-<hash>-<n>/, kept for inspection) and its job solved again. */
enum { RUN_RECORD_MAX = 1 << 20, RUN_ENTRY_MAX_FILES = 4096 };
typedef enum { ENTRY_NONE, ENTRY_VALID, ENTRY_DAMAGED } EntryState;

static int cmp_names(const void *a, const void *b) {
  return strcmp(*(char *const *)a, *(char *const *)b);
}

/* The checksum of the result files of the entry directory dir (all but job.json); 0, or -1
 * with the reason in why. */
static int entry_digest(const char *dir, char hex[65], char *why, size_t cap) {
  DIR *d = opendir(dir);
  if (!d) { snprintf(why, cap, "cannot list: %s", strerror(errno)); return -1; }
  char **names = hl_calloc(RUN_ENTRY_MAX_FILES, sizeof *names);
  size_t n = 0;
  int rc = names ? 0 : -1;
  if (!names) snprintf(why, cap, "out of memory");
  struct dirent *e;
  while (rc == 0 && (e = readdir(d))) {
    if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, "..") || !strcmp(e->d_name, "job.json")) continue;
    if (n == RUN_ENTRY_MAX_FILES) { snprintf(why, cap, "more than %d files", RUN_ENTRY_MAX_FILES); rc = -1; break; }
    size_t len = strlen(e->d_name) + 1;
    names[n] = hl_malloc(len);
    if (!names[n]) { snprintf(why, cap, "out of memory"); rc = -1; break; }
    memcpy(names[n++], e->d_name, len);
  }
  closedir(d);
  if (rc == 0) qsort(names, n, sizeof *names, cmp_names);
  RunSha256 sh;
  run_sha256_init(&sh);
  for (size_t i = 0; i < n && rc == 0; i++) {
    char p[4096], fh[65];
    struct stat st;
    snprintf(p, sizeof p, "%s/%s", dir, names[i]);
    HlError fe;
    if (lstat(p, &st) || !S_ISREG(st.st_mode)) { snprintf(why, cap, "%s is not a regular file", names[i]); rc = -1; }
    else if (run_sha256_file(p, fh, &fe)) { snprintf(why, cap, "%s", fe.msg); rc = -1; }
    else {
      run_sha256_update(&sh, names[i], strlen(names[i]) + 1);
      run_sha256_update(&sh, fh, 64);
      run_sha256_update(&sh, "\n", 1);
    }
  }
  for (size_t i = 0; names && i < n; i++) hl_free(names[i]);
  hl_free(names);
  if (rc) return -1;
  uint8_t dg[32];
  run_sha256_final(&sh, dg);
  static const char digits[] = "0123456789abcdef";
  for (int i = 0; i < 32; i++) { hex[2 * i] = digits[dg[i] >> 4]; hex[2 * i + 1] = digits[dg[i] & 15]; }
  hex[64] = 0;
  return 0;
}

/* The text of field name ("name": "text") of a record we wrote, copied into out. */
static int record_str(const char *rec, const char *name, char *out, size_t cap) {
  char pat[64];
  snprintf(pat, sizeof pat, "\"%s\": \"", name);
  const char *q = strstr(rec, pat);
  if (!q) return -1;
  q += strlen(pat);
  const char *e = strchr(q, '"');
  if (!e || (size_t)(e - q) >= cap) return -1;
  memcpy(out, q, (size_t)(e - q));
  out[e - q] = 0;
  return 0;
}

/* Is every *.json result file of the entry well-formed JSON? -1 with why when not. */
static int entry_json_parse(const char *dir, char *why, size_t cap) {
  DIR *d = opendir(dir);
  if (!d) { snprintf(why, cap, "cannot list: %s", strerror(errno)); return -1; }
  struct dirent *e;
  int rc = 0;
  while (rc == 0 && (e = readdir(d))) {
    size_t l = strlen(e->d_name);
    if (l < 5 || strcmp(e->d_name + l - 5, ".json") || !strcmp(e->d_name, "job.json")) continue;
    char p[4096], *txt = NULL;
    size_t len = 0;
    snprintf(p, sizeof p, "%s/%s", dir, e->d_name);
    FsReadOpts o = {RUN_INPUT_MAX_BYTES, true};
    if (fs_read_file(p, &o, &txt, &len, NULL) != HL_OK || !run_json_valid(txt, len)) {
      snprintf(why, cap, "%s is not valid JSON", e->d_name);
      rc = -1;
    }
    hl_free(txt);
  }
  closedir(d);
  return rc;
}

/* The state of entry DIR/cache/<hash>: *st its recorded status when valid; why says what is
 * wrong when damaged. deep: also check the result files against the checksum (else job.json
 * alone: it parses and names a status; for entries checked earlier in this run). */
static EntryState entry_check(const char *out, const char *hash, int deep, RunStatus *st, char *why,
                              size_t cap) {
  char dir[4096], p[4096];
  struct stat sb;
  *st = RUN_PENDING;
  snprintf(dir, sizeof dir, "%s/cache/%s", out, hash);
  if (lstat(dir, &sb)) {
    if (errno == ENOENT) return ENTRY_NONE;
    snprintf(why, cap, "cannot inspect: %s", strerror(errno));
    return ENTRY_DAMAGED;
  }
  if (!S_ISDIR(sb.st_mode)) { snprintf(why, cap, "not a directory"); return ENTRY_DAMAGED; }
  snprintf(p, sizeof p, "%s/job.json", dir);
  char *rec = NULL;
  size_t len = 0;
  FsReadOpts o = {RUN_RECORD_MAX, true};
  int rr = fs_read_file(p, &o, &rec, &len, NULL);
  if (rr != HL_OK) {
    snprintf(why, cap, errno == ENOENT ? "job.json is missing" : "job.json cannot be read");
    return ENTRY_DAMAGED;
  }
  EntryState es = ENTRY_DAMAGED;
  char status[16], sum[72], have[65];
  if (!run_json_valid(rec, len)) snprintf(why, cap, "job.json is not valid JSON");
  else if (record_str(rec, "status", status, sizeof status) ||
           (strcmp(status, "solved") && strcmp(status, "failed")))
    snprintf(why, cap, "job.json names no final status");
  else if (record_str(rec, "result_sha256", sum, sizeof sum) || strlen(sum) != 64)
    snprintf(why, cap, "job.json has no result checksum (an entry of an older hypoload)");
  else if (deep && entry_digest(dir, have, why, cap)) { /* why set */ }
  else if (deep && strcmp(have, sum))
    snprintf(why, cap, "the result files do not match job.json's checksum (a file was deleted, truncated or edited)");
  else if (deep && entry_json_parse(dir, why, cap)) { /* why set */ }
  else {
    es = ENTRY_VALID;
    *st = !strcmp(status, "solved") ? RUN_OK : RUN_FAILED;
  }
  hl_free(rec);
  return es;
}

/* The status of a valid entry, RUN_PENDING when there is none or it is damaged. */
static RunStatus cached_status(const char *out, const char *hash) {
  RunStatus st;
  char why[256];
  return entry_check(out, hash, 0, &st, why, sizeof why) == ENTRY_VALID ? st : RUN_PENDING;
}

/* Move the damaged entry DIR/cache/<hash> aside to DIR/cache/.damaged-<hash>-<n> (the first n
 * free; a rename never replaces an existing one). 0 (aside names the place), 1 when the entry
 * has gone already (another rank moved it), -1 on failure. */
static int entry_move_aside(const char *out, const char *hash, char *aside, size_t cap) {
  char from[4096];
  snprintf(from, sizeof from, "%s/cache/%s", out, hash);
  for (int n = 1; n < 10000; n++) {
    struct stat sb;
    snprintf(aside, cap, "%s/cache/.damaged-%s-%d", out, hash, n);
    if (lstat(aside, &sb) == 0 || errno != ENOENT) continue;
    if (rename(from, aside) == 0) return 0;
    if (errno == ENOENT) return 1;
    if (errno != EEXIST && errno != ENOTEMPTY) return -1;
  }
  errno = EEXIST;
  return -1;
}

/* ---- state -------------------------------------------------------------------------------- */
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

static volatile sig_atomic_t stop_signal;
static void on_stop(int sig) { stop_signal = sig; }

/* ---- the worker (child process) ----------------------------------------------------------- */
typedef struct {
  int fd;
  double last;
} ChildProgress;

static void child_progress(const RunProgress *p, void *ud) {
  ChildProgress *c = ud;
  double t = now();
  if (t - c->last < 0.2) return; /* at most five lines a second reach the parent */
  c->last = t;
  char line[160];
  int n = snprintf(line, sizeof line, "P %d %.9g %.9g\n", p->iter, p->objective, p->inf_pr);
  if (n > 0) write_all(c->fd, line, (size_t)n);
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
static void child_main(const HlPlan *p, const RunConfig *cfg, Slot *s, int fd) {
  signal(SIGINT, SIG_DFL);
  signal(SIGTERM, SIG_DFL);
  char tmp[4096], final[4096];
  snprintf(tmp, sizeof tmp, "%s/cache/.tmp-%s-%ld", cfg->out_dir, s->hash, (long)getpid());
  snprintf(final, sizeof final, "%s/cache/%s", cfg->out_dir, s->hash);
  double t0 = now();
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
  double el = now() - t0;
  one_line(msg);
  one_line(st.solver_status);
  char sum[65] = "", why[256] = "";
  if ((rc == RUN_OK || rc == RUN_FAILED) && entry_digest(tmp, sum, why, sizeof why)) {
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
    int bad = fdj < 0 || write_all(fdj, b.s, b.n);
    if (fdj >= 0) close(fdj);
    runbuf_free(&b);
    /* placed: 1 ours is the entry, 2 an equal valid entry (the same job, written meanwhile)
     * was in the way and is kept; a damaged one in the way is moved aside, never ignored. */
    int placed = 0;
    if (!bad && !fsync_flat_dir(tmp)) {
      if (rename(tmp, final) == 0) {
        placed = 1;
      } else if (errno == EEXIST || errno == ENOTEMPTY) {
        RunStatus est;
        char aside[4096];
        if (entry_check(cfg->out_dir, s->hash, 1, &est, why, sizeof why) == ENTRY_VALID) placed = 2;
        else if (entry_move_aside(cfg->out_dir, s->hash, aside, sizeof aside) >= 0 && rename(tmp, final) == 0)
          placed = 1;
      }
    }
    if (!placed) {
      snprintf(msg, sizeof msg, "%s: cannot write the cache entry: %s", final, strerror(errno));
      rc = RUN_ERROR;
      rm_flat_dir(tmp);
    } else if (placed == 2) {
      rm_flat_dir(tmp);
    } else {
      char cache[4096];
      snprintf(cache, sizeof cache, "%s/cache", cfg->out_dir);
      run_fsync_dir(cache);
    }
  } else {
    rm_flat_dir(tmp);
  }
  char line[512];
  int n = snprintf(line, sizeof line, "D %d %d %.9g %.9g %.6f %s\t%s\n", (int)rc, st.iterations,
                   st.objective, st.inf_pr, el, st.solver_status[0] ? st.solver_status : "-", msg);
  if (n > 0) write_all(fd, line, (size_t)n < sizeof line ? (size_t)n : sizeof line - 1);
  close(fd);
}

/* ---- display ------------------------------------------------------------------------------ */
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

static void fmt_time(double s, char *out, size_t cap) {
  if (!isfinite(s) || s < 0) { snprintf(out, cap, "--:--"); return; }
  long t = (long)(s + 0.5);
  if (t >= 3600) snprintf(out, cap, "%ld:%02ld:%02ld", t / 3600, t / 60 % 60, t % 60);
  else snprintf(out, cap, "%ld:%02ld", t / 60, t % 60);
}

static void bar_text(Run *r, char *out, size_t cap) {
  double frac = r->total ? (double)r->finished / (double)r->total : 1;
  int w = 24, fill = (int)(frac * w + 0.5);
  char bar[32], eta[32], el[32];
  for (int i = 0; i < w; i++) bar[i] = i < fill ? '#' : '.';
  bar[w] = 0;
  /* Left: unfinished jobs times the mean job time, spread over the workers in use. */
  double left = NAN;
  if (r->finished > 0 && r->work > 0) {
    int w2 = r->cfg->workers < 1 ? 1 : r->cfg->workers;
    left = (double)(r->total - r->finished) * (r->work / (double)r->finished) / w2;
  }
  fmt_time(left, eta, sizeof eta);
  fmt_time(now() - r->t0, el, sizeof el);
  snprintf(out, cap, "[%s] %zu/%zu jobs  %3.0f%%  elapsed %s  left ~%s", bar, r->finished, r->total,
           100 * frac, el, eta);
}

static void prog_text(Run *r, const Slot *s, char *out, size_t cap) {
  char it[32] = "-", obj[32] = "-", inf[32] = "-";
  if (s->prog.iter >= 0) snprintf(it, sizeof it, "%d", s->prog.iter);
  if (isfinite(s->prog.objective)) snprintf(obj, sizeof obj, "%.6e", s->prog.objective);
  if (isfinite(s->prog.inf_pr)) snprintf(inf, sizeof inf, "%.2e", s->prog.inf_pr);
  char key[400]; /* the job key holds study names: no control characters on the terminal */
  snprintf(out, cap, "  %s  iter %s  obj %s  inf %s  %.1f s", term_safe(r->p->jobs[s->index].key, key, sizeof key), it, obj,
           inf, now() - s->t0);
}

static void clear_area(Run *r) {
  if (r->cfg->tty && r->drawn) printf("\033[%dA\033[J", r->drawn);
  r->drawn = 0;
}

static void draw_area(Run *r) {
  if (!r->cfg->tty) return;
  char line[600];
  for (size_t i = 0; i < r->nslots; i++) {
    if (!r->slots[i].pid) continue;
    prog_text(r, &r->slots[i], line, sizeof line);
    printf("%.*s\n", 150, line);
    r->drawn++;
  }
  bar_text(r, line, sizeof line);
  printf("%s\n", line);
  r->drawn++;
  fflush(stdout);
}

/* An event line (start, end): above the live area on a terminal, a plain line otherwise. */
static void event(Run *r, const char *text) {
  clear_area(r);
  if (r->cfg->nranks > 1) printf("rank %d: ", r->cfg->rank);
  printf("%s\n", text);
  draw_area(r);
  if (!r->cfg->tty) fflush(stdout);
}

/* ---- parent side of a worker -------------------------------------------------------------- */
static void handle_line(Run *r, Slot *s, char *line) {
  if (line[0] == 'P') {
    int it;
    double obj, inf;
    if (sscanf(line + 1, "%d %lf %lf", &it, &obj, &inf) == 3) {
      s->prog = (RunProgress){it, obj, inf};
      double t = now();
      if (r->cfg->tty) { clear_area(r); draw_area(r); }
      else if (!r->cfg->quiet && t - s->last_print >= 2.0) {
        char txt[600];
        s->last_print = t;
        prog_text(r, s, txt, sizeof txt);
        event(r, txt);
      }
    }
  } else if (line[0] == 'D') {
    int st, it, off = 0;
    double obj, inf, el;
    char solver[64];
    if (sscanf(line + 1, "%d %d %lf %lf %lf %63s %n", &st, &it, &obj, &inf, &el, solver, &off) >= 6) {
      s->done_seen = 1;
      s->status = (RunStatus)st;
      s->stats.iterations = it;
      s->stats.objective = obj;
      s->stats.inf_pr = inf;
      s->elapsed = el;
      snprintf(s->stats.solver_status, sizeof s->stats.solver_status, "%s", strcmp(solver, "-") ? solver : "");
      const char *m = strchr(line, '\t');
      snprintf(s->msg, sizeof s->msg, "%s", m ? m + 1 : "");
    }
  }
}

static void drain(Run *r, Slot *s) {
  char buf[1024];
  ssize_t n = read(s->fd, buf, sizeof buf);
  if (n <= 0) {
    if (n < 0 && errno == EINTR) return;
    close(s->fd);
    s->fd = -1;
    return;
  }
  for (ssize_t i = 0; i < n; i++) {
    if (buf[i] == '\n') {
      s->line[s->nline] = 0;
      handle_line(r, s, s->line);
      s->nline = 0;
    } else if (s->nline + 1 < sizeof s->line) {
      s->line[s->nline++] = buf[i];
    }
  }
}

/* The worker of s has exited with wait status ws. */
static void reap(Run *r, Slot *s, int ws) {
  while (s->fd >= 0) drain(r, s);
  if (!s->done_seen) {
    char tmp[4096];
    snprintf(tmp, sizeof tmp, "%s/cache/.tmp-%s-%ld", r->cfg->out_dir, s->hash, (long)s->pid);
    rm_flat_dir(tmp);
    s->elapsed = now() - s->t0;
    if (WIFSIGNALED(ws) && stop_signal && (WTERMSIG(ws) == SIGINT || WTERMSIG(ws) == SIGTERM)) {
      s->status = RUN_INTERRUPTED;
      snprintf(s->msg, sizeof s->msg, "interrupted");
    } else if (WIFSIGNALED(ws)) {
      s->status = RUN_CRASHED;
      snprintf(s->msg, sizeof s->msg, "worker killed by signal %d (%s)", WTERMSIG(ws), strsignal(WTERMSIG(ws)));
    } else {
      s->status = RUN_CRASHED;
      snprintf(s->msg, sizeof s->msg, "worker exited with status %d without a result", WEXITSTATUS(ws));
    }
  }
  s->pid = 0;
  r->running--;
  r->finished++;
  r->work += s->elapsed;
  char txt[900], key[400];
  snprintf(txt, sizeof txt, "[%zu/%zu] %-7s %s  (%d iter, %.1f s)%s%s", r->finished, r->total,
           run_status_name(s->status), term_safe(r->p->jobs[s->index].key, key, sizeof key), s->stats.iterations, s->elapsed,
           s->msg[0] ? "  " : "", s->msg);
  event(r, txt);
  if (!r->cfg->tty && !r->cfg->quiet) {
    bar_text(r, txt, sizeof txt);
    event(r, txt);
  }
}

static int start(Run *r, Slot *s) {
  int pfd[2];
  if (pipe(pfd)) return -1;
  fflush(stdout);
  fflush(stderr);
  pid_t pid = fork();
  if (pid < 0) { close(pfd[0]); close(pfd[1]); return -1; }
  if (pid == 0) {
    close(pfd[0]);
    for (size_t i = 0; i < r->nslots; i++) if (r->slots[i].fd >= 0) close(r->slots[i].fd);
    child_main(r->p, r->cfg, s, pfd[1]);
    _exit(0);
  }
  close(pfd[1]);
  s->pid = pid;
  s->fd = pfd[0];
  s->t0 = now();
  s->last_print = s->t0;
  s->prog = (RunProgress){-1, NAN, NAN};
  s->stats = (RunStats){.iterations = -1, .objective = NAN, .inf_pr = NAN};
  r->running++;
  return 0;
}

/* Run the jobs of this rank on cfg->workers processes. */
static void pool(Run *r) {
  size_t next = 0;
  int workers = r->cfg->workers;
  struct pollfd *pf = hl_calloc(r->nslots + 1, sizeof *pf);
  Slot **who = hl_calloc(r->nslots + 1, sizeof *who);
  int stopping = 0;
  while (pf && who) {
    if (stop_signal && !stopping) {
      stopping = 1;
      clear_area(r);
      fprintf(stderr, "hypoload run: stopping (signal %d); finished jobs are kept, a rerun resumes\n",
              (int)stop_signal);
      for (size_t i = 0; i < r->nslots; i++) if (r->slots[i].pid) kill(r->slots[i].pid, SIGTERM);
    }
    while (!stopping && r->running < workers && next < r->nslots) {
      Slot *s = &r->slots[next++];
      if (!s->mine || s->status != RUN_PENDING) continue;
      if (start(r, s)) {
        s->status = RUN_ERROR;
        snprintf(s->msg, sizeof s->msg, "cannot start a worker: %s", strerror(errno));
        continue;
      }
      char txt[600], key[400];
      snprintf(txt, sizeof txt, "start   %s", term_safe(r->p->jobs[s->index].key, key, sizeof key));
      if (!r->cfg->quiet) event(r, txt);
    }
    if (r->running == 0) break;
    nfds_t n = 0;
    for (size_t i = 0; i < r->nslots; i++)
      if (r->slots[i].pid && r->slots[i].fd >= 0) { pf[n] = (struct pollfd){r->slots[i].fd, POLLIN, 0}; who[n++] = &r->slots[i]; }
    int pr = poll(pf, n, 250);
    if (pr > 0)
      for (nfds_t i = 0; i < n; i++) {
        if (!pf[i].revents) continue;
        drain(r, who[i]);
        /* End of file: the worker closes its pipe just before _exit, so wait for it now rather
         * than at the next poll timeout. */
        int ws;
        if (who[i]->fd < 0 && waitpid(who[i]->pid, &ws, 0) == who[i]->pid) reap(r, who[i], ws);
      }
    int ws;
    pid_t pid;
    while ((pid = waitpid(-1, &ws, WNOHANG)) > 0)
      for (size_t i = 0; i < r->nslots; i++) if (r->slots[i].pid == pid) { reap(r, &r->slots[i], ws); break; }
    if (r->cfg->tty) { clear_area(r); draw_area(r); }
  }
  hl_free(pf);
  hl_free(who);
  clear_area(r);
}

/* ---- manifest ----------------------------------------------------------------------------- */
static void put_input(RunBuf *b, const char *path, int *first) {
  char hex[65];
  if (!path || run_sha256_file(path, hex, NULL)) return;
  runbuf_puts(b, *first ? "\n    {\"path\": " : ",\n    {\"path\": ");
  *first = 0;
  runbuf_json_str(b, path);
  runbuf_printf(b, ", \"sha256\": \"%s\"}", hex);
}

static int write_manifest(Run *r) {
  const HlPlan *p = r->p;
  const RunConfig *cfg = r->cfg;
  RunBuf b = {0};
  char hex[65];
  runbuf_puts(&b, "{\n  \"format\": \"hypoload-run-manifest-1\",\n  \"hypoload_version\": ");
  runbuf_json_str(&b, HYPOLOAD_VERSION);
  runbuf_puts(&b, ",\n  \"ipopt_version\": "); runbuf_json_str(&b, IPOPT_VERSION);
  runbuf_puts(&b, ",\n  \"mumps_version\": "); runbuf_json_str(&b, MUMPS_VERSION);
  runbuf_puts(&b, ",\n  \"study\": {\"path\": "); runbuf_json_str(&b, cfg->study);
  if (run_sha256_file(cfg->study, hex, NULL) == HL_OK) runbuf_printf(&b, ", \"sha256\": \"%s\"", hex);
  runbuf_puts(&b, "},\n  \"inputs\": [");
  int first = 1;
  for (size_t i = 0; i < p->nmodels; i++)
    put_input(&b, p->models[i].resolved, &first);
  for (size_t i = 0; i < p->ntrials; i++) {
    put_input(&b, p->trials[i].motion, &first);
    put_input(&b, p->trials[i].grf, &first);
  }
  runbuf_puts(&b, "\n  ],\n  \"options\": {\"executor\": ");
  runbuf_json_str(&b, cfg->executor->name);
  runbuf_puts(&b, ", \"executor_version\": ");
  runbuf_json_str(&b, cfg->executor->version ? cfg->executor->version : "");
  runbuf_printf(&b, ", \"workers\": %d, \"mpi_ranks\": %d, \"only\": [", cfg->workers, cfg->nranks);
  for (size_t i = 0; i < cfg->nonly; i++) { if (i) runbuf_puts(&b, ", "); runbuf_json_str(&b, cfg->only[i]); }
  runbuf_puts(&b, "]},\n  \"jobs\": [");
  size_t counts[8] = {0};
  for (size_t i = 0; i < r->nslots; i++) {
    Slot *s = &r->slots[i];
    char path[4096];
    snprintf(path, sizeof path, "%s/cache/%s/job.json", cfg->out_dir, s->hash);
    size_t len = 0;
    char *rec = read_file(path, &len);
    if (rec && !run_json_valid(rec, len)) { hl_free(rec); rec = NULL; } /* embed records that parse */
    RunStatus st = s->status;
    if (rec && (st == RUN_PENDING || !s->mine)) st = cached_status(cfg->out_dir, s->hash);
    if (!rec && !s->mine) st = RUN_PENDING;
    counts[st < 8 ? st : 7]++;
    runbuf_puts(&b, i ? ",\n    {\"key\": " : "\n    {\"key\": ");
    runbuf_json_str(&b, p->jobs[s->index].key);
    runbuf_printf(&b, ", \"hash\": \"%s\", \"status\": ", s->hash);
    runbuf_json_str(&b, run_status_name(st));
    runbuf_printf(&b, ", \"cached\": %s", s->cached ? "true" : "false");
    if (!rec && s->msg[0]) { runbuf_puts(&b, ", \"message\": "); runbuf_json_str(&b, s->msg); }
    runbuf_puts(&b, ", \"record\": ");
    if (rec) {
      while (len && (rec[len - 1] == '\n')) len--;
      runbuf_put(&b, rec, len);
    } else {
      runbuf_puts(&b, "null");
    }
    runbuf_puts(&b, "}");
    hl_free(rec);
  }
  runbuf_printf(&b, "\n  ],\n  \"summary\": {\"jobs\": %zu, \"solved\": %zu, \"failed\": %zu, "
                "\"error\": %zu, \"crashed\": %zu, \"interrupted\": %zu, \"pending\": %zu}\n}\n",
                r->nslots, counts[RUN_OK], counts[RUN_FAILED], counts[RUN_ERROR], counts[RUN_CRASHED],
                counts[RUN_INTERRUPTED], counts[RUN_PENDING]);
  char mp[4096];
  snprintf(mp, sizeof mp, "%s/manifest.json", cfg->out_dir);
  int rc = b.oom ? -1 : run_write_atomic(mp, b.s, b.n);
  runbuf_free(&b);
  return rc;
}

/* The pid of a worker's temporary name, exactly as child_main makes it: ".tmp-" + 64 lowercase
 * hex digits + "-" + the decimal pid; 0 for any other name (never swept). */
static long tmp_name_pid(const char *name) {
  if (strncmp(name, ".tmp-", 5)) return 0;
  const char *p = name + 5;
  for (int i = 0; i < 64; i++, p++)
    if (!((*p >= '0' && *p <= '9') || (*p >= 'a' && *p <= 'f'))) return 0;
  if (*p++ != '-' || !*p || *p == '0') return 0;
  long pid = 0;
  for (; *p; p++) {
    if (*p < '0' || *p > '9' || pid > 100000000L) return 0;
    pid = pid * 10 + (*p - '0');
  }
  return pid;
}

/* Does process pid run? A zombie (a worker killed with its parent, not yet reaped by whoever
 * inherited it) does not: kill(pid, 0) alone would keep its temporary forever. */
static int pid_alive(long pid) {
  if (kill((pid_t)pid, 0) != 0 && errno != EPERM) return 0;
  char p[64], buf[512];
  snprintf(p, sizeof p, "/proc/%ld/stat", pid);
  FILE *f = fopen(p, "r");
  if (!f) return 1; /* no /proc: trust kill */
  size_t n = fread(buf, 1, sizeof buf - 1, f);
  fclose(f);
  buf[n] = 0;
  const char *q = strrchr(buf, ')'); /* "pid (comm) S ...": comm may hold spaces and parens */
  return !(q && q[1] == ' ' && (q[2] == 'Z' || q[2] == 'X'));
}

/* Remove temporaries of workers that no longer exist (a run killed with SIGKILL or a power cut
 * leaves them; they are never read as results). Only names hypoload makes, only real
 * directories: a symbolic link or a file of that name is left alone, and nothing is followed.
 * Local runs only: under MPI the pids of other machines mean nothing here. */
static void sweep_temporaries(const char *cache) {
  int cfd = open(cache, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
  if (cfd < 0) return;
  DIR *d = fdopendir(cfd);
  if (!d) { close(cfd); return; }
  struct dirent *e;
  while ((e = readdir(d))) {
    long pid = tmp_name_pid(e->d_name);
    if (pid <= 0) continue;
    if (pid_alive(pid)) continue; /* still being written */
    struct stat st;
    if (fstatat(cfd, e->d_name, &st, AT_SYMLINK_NOFOLLOW) || !S_ISDIR(st.st_mode)) continue;
    rm_flat_dir_at(cfd, e->d_name);
  }
  closedir(d);
}

/* Look at every selected job's entry: a damaged one is moved aside, reported, and its job is
 * pending again. */
static void heal_entries(Run *r) {
  for (size_t i = 0; i < r->nslots; i++) {
    Slot *s = &r->slots[i];
    RunStatus st;
    char why[320], aside[4096];
    if (entry_check(r->cfg->out_dir, s->hash, 1, &st, why, sizeof why) != ENTRY_DAMAGED) continue;
    int mv = entry_move_aside(r->cfg->out_dir, s->hash, aside, sizeof aside);
    if (mv == 0)
      fprintf(stderr, "hypoload run: damaged cache entry of %s (%s/cache/%s): %s; moved to %s, solving it again\n",
              r->p->jobs[s->index].key, r->cfg->out_dir, s->hash, why, aside);
    else if (mv < 0)
      fprintf(stderr, "hypoload run: damaged cache entry of %s (%s/cache/%s): %s; cannot move it aside: %s\n",
              r->p->jobs[s->index].key, r->cfg->out_dir, s->hash, why, strerror(errno));
  }
}

/* ---- the run ------------------------------------------------------------------------------ */
/* The jobs of one trial are its guesses: a guess that ran without converging is no failure of
 * the run when another guess of the same trial converged (the trial keeps the converged guess
 * of lowest cost, Cowburn 2024 section 2.4). Returns the number of trials with a failed guess
 * and no converged one; *rescued counts the failed guesses whose trial has a converged one. */
static size_t failed_trials(const Run *r, size_t *rescued) {
  size_t unsolved = 0;
  *rescued = 0;
  RunStatus *st = hl_calloc(r->nslots ? r->nslots : 1, sizeof *st);
  if (!st) return r->nslots ? 1 : 0; /* out of memory: do not claim success */
  for (size_t i = 0; i < r->nslots; i++) {
    const Slot *s = &r->slots[i];
    st[i] = s->mine || s->cached ? s->status : cached_status(r->cfg->out_dir, s->hash);
  }
  for (size_t i = 0; i < r->nslots; i++) {
    if (st[i] != RUN_FAILED) continue;
    const HlJob *a = &r->p->jobs[r->slots[i].index];
    int first = 1, solved = 0; /* count a trial once, at its first failed guess */
    for (size_t k = 0; k < r->nslots; k++) {
      const HlJob *b = &r->p->jobs[r->slots[k].index];
      if (k == i || a->subject != b->subject || a->condition != b->condition || a->trial != b->trial || a->problem != b->problem) continue;
      if (st[k] == RUN_OK) solved = 1;
      if (st[k] == RUN_FAILED && k < i) first = 0;
    }
    if (solved) (*rescued)++;
    else if (first) unsolved++;
  }
  hl_free(st);
  return unsolved;
}

int run_plan(const HlPlan *p, const RunConfig *cfg0) {
  RunConfig cfgv = *cfg0;
  const RunConfig *cfg = &cfgv;
  if (cfgv.workers <= 0) {
    long nc = sysconf(_SC_NPROCESSORS_ONLN);
    cfgv.workers = nc > 0 ? (int)nc : 1;
  }
  if (cfgv.nranks < 1) cfgv.nranks = 1;
  HlError e;
  Run r = {p, cfg, NULL, 0, 0, 0, now(), 0, 0, 0};
  int rc = HL_OK;
  r.slots = hl_calloc(p->njobs ? p->njobs : 1, sizeof *r.slots);
  if (!r.slots) { fprintf(stderr, "hypoload run: out of memory\n"); return HL_ERR_NOMEM; }
  for (size_t i = 0; i < p->njobs; i++) {
    int m = run_job_matches(p, &p->jobs[i], cfg->only, cfg->nonly, &e);
    if (m == RUN_FILTER_BAD) { fprintf(stderr, "hypoload run: %s\n", e.msg); rc = HL_ERR_INPUT; goto done; }
    if (!m) continue;
    Slot *s = &r.slots[r.nslots++];
    s->index = i;
    s->fd = -1;
    s->status = RUN_PENDING;
    s->desc = run_job_describe(p, i, cfg->executor, s->hash, &s->desc_len, &e);
    if (!s->desc) { fprintf(stderr, "hypoload run: job %s: %s\n", p->jobs[i].key, e.msg); rc = HL_ERR_INPUT; goto done; }
  }
  if (r.nslots == 0) {
    fprintf(stderr, "hypoload run: no job matches%s (the study has %zu jobs)\n",
            cfg->nonly ? " the --only filters" : "", p->njobs);
    rc = HL_ERR_INPUT;
    goto done;
  }
  char cache[4096];
  snprintf(cache, sizeof cache, "%s/cache", cfg->out_dir);
  if (fs_mkdir_p(cache, 0755, NULL)) {
    fprintf(stderr, "hypoload run: %s: cannot create: %s\n", cache, strerror(errno));
    rc = HL_ERR_INPUT; /* the output folder the caller named is unusable */
    goto done;
  }
  if (cfg->nranks == 1) sweep_temporaries(cache);
  heal_entries(&r);
  size_t ncached = 0, k = 0;
  for (size_t i = 0; i < r.nslots; i++) {
    Slot *s = &r.slots[i];
    RunStatus st = cached_status(cfg->out_dir, s->hash);
    if (st != RUN_PENDING) { s->status = st; s->cached = 1; ncached++; continue; }
    s->mine = (int)(k++ % (size_t)cfg->nranks) == cfg->rank;
    if (s->mine) r.total++;
  }
  /* Every rank has looked at the cache before any rank adds to it. */
  if (cfg->mpi) cfg->mpi->barrier();
  if (cfg->rank == 0 || !cfg->quiet)
    printf("%s%zu jobs: %zu cached, %zu to run%s on %d worker%s\n",
           cfg->nranks > 1 ? "" : "", r.nslots, ncached, r.nslots - ncached,
           cfg->nranks > 1 ? " over the MPI ranks" : "", cfg->workers, cfg->workers == 1 ? "" : "s");
  fflush(stdout);
  struct sigaction sa, old_int, old_term;
  memset(&sa, 0, sizeof sa);
  sa.sa_handler = on_stop;
  sigemptyset(&sa.sa_mask);
  stop_signal = 0;
  sigaction(SIGINT, &sa, &old_int);
  sigaction(SIGTERM, &sa, &old_term);
  pool(&r);
  sigaction(SIGINT, &old_int, NULL);
  sigaction(SIGTERM, &old_term, NULL);
  int bad = 0, stopped = stop_signal != 0;
  for (size_t i = 0; i < r.nslots; i++) {
    Slot *s = &r.slots[i];
    if (!s->mine) continue;
    if (s->status == RUN_PENDING && stopped) s->status = RUN_INTERRUPTED;
    if (s->status == RUN_INTERRUPTED) stopped = 1;
    else if (s->status != RUN_OK && s->status != RUN_FAILED) bad = 1;
  }
  if (cfg->mpi) {
    bad = cfg->mpi->max_int(bad);
    stopped = cfg->mpi->max_int(stopped);
  }
  /* every rank has finished its jobs here (max_int is collective): the cache holds them all */
  size_t kept_other = 0, unsolved = stopped ? 0 : failed_trials(&r, &kept_other);
  if (cfg->rank == 0) {
    if (write_manifest(&r)) {
      fprintf(stderr, "hypoload run: %s/manifest.json: cannot write: %s\n", cfg->out_dir, strerror(errno));
      rc = HL_ERR_IO;
      goto done;
    }
    size_t c[8] = {0};
    for (size_t i = 0; i < r.nslots; i++) {
      Slot *s = &r.slots[i];
      RunStatus st = s->mine || s->cached ? s->status : cached_status(cfg->out_dir, s->hash);
      c[st < 8 ? st : 7]++;
    }
    printf("%zu jobs: %zu solved, %zu failed, %zu crashed, %zu errors, %zu interrupted, %zu not run "
           "(%zu from the cache); %.1f s\n", r.nslots, c[RUN_OK], c[RUN_FAILED], c[RUN_CRASHED],
           c[RUN_ERROR], c[RUN_INTERRUPTED], c[RUN_PENDING], ncached, now() - r.t0);
    printf("manifest: %s/manifest.json\n", cfg->out_dir);
  }
  if (stopped) {
    if (cfg->rank == 0) fprintf(stderr, "hypoload run: interrupted; rerun the same command to resume\n");
    rc = RUN_INTERRUPTED;
  } else if (bad || unsolved) {
    if (cfg->rank == 0) {
      if (bad) fprintf(stderr, "hypoload run: some jobs crashed or could not run (see %s/manifest.json)\n", cfg->out_dir);
      if (unsolved)
        fprintf(stderr, "hypoload run: %zu trial%s no converged guess (see %s/manifest.json)\n", unsolved,
                unsolved == 1 ? " has" : "s have", cfg->out_dir);
    }
    rc = RUN_FAILED;
  }
  if (!stopped && kept_other && cfg->rank == 0)
    printf("%zu guess%s did not converge; %s trial%s keep%s a converged guess (the lowest cost, as always)\n", kept_other,
           kept_other == 1 ? "" : "es", kept_other == 1 ? "its" : "their", kept_other == 1 ? "" : "s", kept_other == 1 ? "s" : "");
done:
  for (size_t i = 0; i < r.nslots; i++) hl_free(r.slots[i].desc);
  hl_free(r.slots);
  return rc;
}
