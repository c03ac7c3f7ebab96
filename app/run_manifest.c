/* run_manifest.c: the run manifest, DIR/manifest.json: versions, inputs and their hashes,
 * options, every selected job's status and record, a summary. */
#include <stdio.h>

#include <IpoptConfig.h>
#include <dmumps_c.h>

#include "hypoload/arena.h"
#include "hypoload/error.h"
#include "hypoload/fs.h"
#include "hypoload/version.h"
#include "run_state.h"

/* The file's bytes (hl_malloc'd, NUL-terminated), NULL if it cannot be read. */
static char *read_file(const char *path, size_t *len) {
  char *s;
  return fs_read_file(path, NULL, &s, len, NULL) == HL_OK ? s : NULL;
}

static void put_input(RunBuf *b, const char *path, int *first) {
  char hex[65];
  if (!path || run_sha256_file(path, hex, NULL)) return;
  runbuf_puts(b, *first ? "\n    {\"path\": " : ",\n    {\"path\": ");
  *first = 0;
  runbuf_json_str(b, path);
  runbuf_printf(b, ", \"sha256\": \"%s\"}", hex);
}

int run_write_manifest(Run *r) {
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
    if (rec && (st == RUN_PENDING || !s->mine)) st = run_cached_status(cfg->out_dir, s->hash);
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
