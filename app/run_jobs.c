/* run_jobs.c: a study plan's jobs, one per subject x trial x guess of the trial's problem. */
#include <stdio.h>
#include <string.h>

#include "hypoload/arena.h"
#include "hypoload/plan.h"
#include "run.h"

int run_jobs_expand(HlPlan *p, Arena *a, HlError *err) {
  size_t njobs = 0;
  for (size_t t = 0; t < p->ntrials; t++) {
    int pr = p->conditions[p->trials[t].condition].problem;
    if (pr >= 0) njobs += p->nsubjects * p->problems[pr].nguesses;
  }
  if (njobs > RUN_MAX_JOBS)
    return hl_error(err, HL_ERR_LIMIT, "%s: the study has too many jobs (%zu; limit %d)", p->file ? p->file : "",
                    njobs, RUN_MAX_JOBS);
  p->njobs = 0;
  p->jobs = arena_calloc(a, njobs ? njobs : 1, sizeof *p->jobs);
  if (!p->jobs) return hl_error(err, HL_ERR_NOMEM, "out of memory");
  for (size_t s = 0; s < p->nsubjects; s++)
    for (size_t t = 0; t < p->ntrials; t++) {
      int pr = p->conditions[p->trials[t].condition].problem;
      if (pr < 0) continue;
      for (size_t g = 0; g < p->problems[pr].nguesses; g++) {
        HlJob *j = &p->jobs[p->njobs++];
        j->subject = (int)s;
        j->trial = (int)t;
        j->condition = p->trials[t].condition;
        j->problem = pr;
        j->guess = p->problems[pr].guesses[g];
        const char *cn = p->conditions[j->condition].name;
        size_t n = strlen(p->subjects[s].name) + strlen(cn) + strlen(p->trials[t].name) +
                   strlen(p->problems[pr].name) + strlen(j->guess) + 8;
        char *key = arena_alloc(a, n);
        if (!key) return hl_error(err, HL_ERR_NOMEM, "out of memory");
        snprintf(key, n, "%s/%s/%s/%s/%s", p->subjects[s].name, cn, p->trials[t].name,
                 p->problems[pr].name, j->guess);
        j->key = key;
      }
    }
  return HL_OK;
}
