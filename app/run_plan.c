/* run_plan.c: run a plan's jobs: select them, look them up in the cache, run the rest on the
 * pool, write the manifest, sum up. */
#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "hypoload/arena.h"
#include "hypoload/error.h"
#include "hypoload/fs.h"
#include "run_state.h"

const char *run_status_name(RunStatus s) {
  switch (s) {
#define RUN_STATUS_CASE(name, code, text) case name: return text;
    RUN_STATUS_LIST(RUN_STATUS_CASE)
#undef RUN_STATUS_CASE
  }
  return "unknown";
}

double run_now(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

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
    st[i] = s->mine || s->cached ? s->status : run_cached_status(r->cfg->out_dir, s->hash);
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
  Run r = {p, cfg, NULL, 0, 0, 0, run_now(), 0, 0, 0};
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
  if (cfg->nranks == 1) run_sweep_temporaries(cache);
  run_heal_entries(&r);
  size_t ncached = 0, k = 0;
  for (size_t i = 0; i < r.nslots; i++) {
    Slot *s = &r.slots[i];
    RunStatus st = run_cached_status(cfg->out_dir, s->hash);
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
  int bad = 0, stopped = run_pool(&r) != 0;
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
    if (run_write_manifest(&r)) {
      fprintf(stderr, "hypoload run: %s/manifest.json: cannot write: %s\n", cfg->out_dir, strerror(errno));
      rc = HL_ERR_IO;
      goto done;
    }
    size_t c[8] = {0};
    for (size_t i = 0; i < r.nslots; i++) {
      Slot *s = &r.slots[i];
      RunStatus st = s->mine || s->cached ? s->status : run_cached_status(cfg->out_dir, s->hash);
      c[st < 8 ? st : 7]++;
    }
    printf("%zu jobs: %zu solved, %zu failed, %zu crashed, %zu errors, %zu interrupted, %zu not run "
           "(%zu from the cache); %.1f s\n", r.nslots, c[RUN_OK], c[RUN_FAILED], c[RUN_CRASHED],
           c[RUN_ERROR], c[RUN_INTERRUPTED], c[RUN_PENDING], ncached, run_now() - r.t0);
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
