/* run_cache.c: the cache's entries: their checksum, their validity, moving a damaged one aside,
 * healing the selected jobs' entries, sweeping the temporaries of dead workers. */
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "hypoload/arena.h"
#include "hypoload/error.h"
#include "hypoload/fs.h"
#include "hypoload/term.h"
#include "run_state.h"

/* An entry DIR/cache/<hash>/ is the executor's result files plus the runner's job.json, which
 * records "result_sha256": the SHA-256 of the lines "NAME\0SHA256-OF-ITS-BYTES\n" of every other
 * file of the entry, in byte order of the names. An entry is valid only when job.json parses,
 * names a final status and its checksum matches the files (a file deleted, truncated, edited or
 * added breaks it), and every *.json result parses. Entries of an older hypoload, whose job.json
 * has no checksum, are treated as damaged: nothing vouches for their files. A damaged entry is
 * moved aside (cache/.damaged-<hash>-<n>/, kept for inspection) and its job solved again. */
enum { RUN_RECORD_MAX = 1 << 20, RUN_ENTRY_MAX_FILES = 4096 };

static int cmp_names(const void *a, const void *b) {
  return strcmp(*(char *const *)a, *(char *const *)b);
}

/* The checksum of the result files of the entry directory dir (all but job.json); 0, or -1
 * with the reason in why. */
int run_entry_digest(const char *dir, char hex[65], char *why, size_t cap) {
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
RunEntryState run_entry_check(const char *out, const char *hash, int deep, RunStatus *st, char *why,
                              size_t cap) {
  char dir[4096], p[4096];
  struct stat sb;
  *st = RUN_PENDING;
  snprintf(dir, sizeof dir, "%s/cache/%s", out, hash);
  if (lstat(dir, &sb)) {
    if (errno == ENOENT) return RUN_ENTRY_NONE;
    snprintf(why, cap, "cannot inspect: %s", strerror(errno));
    return RUN_ENTRY_DAMAGED;
  }
  if (!S_ISDIR(sb.st_mode)) { snprintf(why, cap, "not a directory"); return RUN_ENTRY_DAMAGED; }
  snprintf(p, sizeof p, "%s/job.json", dir);
  char *rec = NULL;
  size_t len = 0;
  FsReadOpts o = {RUN_RECORD_MAX, true};
  int rr = fs_read_file(p, &o, &rec, &len, NULL);
  if (rr != HL_OK) {
    snprintf(why, cap, errno == ENOENT ? "job.json is missing" : "job.json cannot be read");
    return RUN_ENTRY_DAMAGED;
  }
  RunEntryState es = RUN_ENTRY_DAMAGED;
  char status[16], sum[72], have[65];
  if (!run_json_valid(rec, len)) snprintf(why, cap, "job.json is not valid JSON");
  else if (record_str(rec, "status", status, sizeof status) ||
           (strcmp(status, "solved") && strcmp(status, "failed")))
    snprintf(why, cap, "job.json names no final status");
  else if (record_str(rec, "result_sha256", sum, sizeof sum) || strlen(sum) != 64)
    snprintf(why, cap, "job.json has no result checksum (an entry of an older hypoload)");
  else if (deep && run_entry_digest(dir, have, why, cap)) { /* why set */ }
  else if (deep && strcmp(have, sum))
    snprintf(why, cap, "the result files do not match job.json's checksum (a file was deleted, truncated or edited)");
  else if (deep && entry_json_parse(dir, why, cap)) { /* why set */ }
  else {
    es = RUN_ENTRY_VALID;
    *st = !strcmp(status, "solved") ? RUN_OK : RUN_FAILED;
  }
  hl_free(rec);
  return es;
}

/* The status of a valid entry, RUN_PENDING when there is none or it is damaged. */
RunStatus run_cached_status(const char *out, const char *hash) {
  RunStatus st;
  char why[256];
  return run_entry_check(out, hash, 0, &st, why, sizeof why) == RUN_ENTRY_VALID ? st : RUN_PENDING;
}

/* Move the damaged entry DIR/cache/<hash> aside to DIR/cache/.damaged-<hash>-<n> (the first n
 * free; a rename never replaces an existing one). 0 (aside names the place), 1 when the entry
 * has gone already (another rank moved it), -1 on failure. */
int run_entry_move_aside(const char *out, const char *hash, char *aside, size_t cap) {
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

void run_worker_tmp(char *out, size_t cap, const char *out_dir, const char *hash, long pid) {
  snprintf(out, cap, "%s/cache/.tmp-%s-%ld", out_dir, hash, pid);
}

/* The pid of a worker's temporary name, exactly as run_worker_tmp makes it: ".tmp-" + 64 lowercase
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
void run_sweep_temporaries(const char *cache) {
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
    run_rm_flat_dir_at(cfd, e->d_name);
  }
  closedir(d);
}

/* Look at every selected job's entry: a damaged one is moved aside, reported, and its job is
 * pending again. */
void run_heal_entries(Run *r) {
  for (size_t i = 0; i < r->nslots; i++) {
    Slot *s = &r->slots[i];
    RunStatus st;
    char why[320], aside[4096];
    if (run_entry_check(r->cfg->out_dir, s->hash, 1, &st, why, sizeof why) != RUN_ENTRY_DAMAGED) continue;
    int mv = run_entry_move_aside(r->cfg->out_dir, s->hash, aside, sizeof aside);
    char key[400]; /* the job key holds study names: no control characters on the terminal */
    term_safe(r->p->jobs[s->index].key, key, sizeof key);
    if (mv == 0)
      fprintf(stderr, "hypoload run: damaged cache entry of %s (%s/cache/%s): %s; moved to %s, solving it again\n",
              key, r->cfg->out_dir, s->hash, why, aside);
    else if (mv < 0)
      fprintf(stderr, "hypoload run: damaged cache entry of %s (%s/cache/%s): %s; cannot move it aside: %s\n",
              key, r->cfg->out_dir, s->hash, why, strerror(errno));
  }
}
