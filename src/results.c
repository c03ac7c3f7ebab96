/* results.c: building a study's in-memory results (jobs, conditions, series). */
#include <math.h>
#include <string.h>

#include "hypoload/results.h"
#include "results_impl.h"
#include "hypoload/version.h"

static const char *const job_names[] = {
#define RESULTS_JOB_NAME(name, text) text,
  RESULTS_JOB_LIST(RESULTS_JOB_NAME)
#undef RESULTS_JOB_NAME
};

const char *results_job_status_name(ResultsJobStatus s) {
  return results_name_of(job_names, sizeof job_names / sizeof job_names[0], (size_t)s);
}

int results_job_status_parse(const char *name) {
  return results_name_parse(job_names, sizeof job_names / sizeof job_names[0], name);
}

Results *results_new(const char *study) {
  Results *r = hl_calloc(1, sizeof *r);
  if (!r) return NULL;
  arena_init(&r->arena);
  adapt_params_default(&r->adapt);
  r->study = results_strdup(r, study);
  r->version = results_strdup(r, HYPOLOAD_VERSION);
  r->adapt.law = results_strdup(r, r->adapt.law ? r->adapt.law : "wisdom2015");
  if (!r->study || !r->version || !r->adapt.law) return results_free(r);
  return r;
}

Results *results_free(Results *r) {
  if (!r) return NULL;
  hl_free(r->jobs);
  hl_free(r->conditions);
  arena_free(&r->arena);
  hl_free(r);
  return NULL;
}

const char *results_strdup(Results *r, const char *s) {
  return arena_strdup(&r->arena, s ? s : "");
}

static int set_names(Results *r, const char **dst, size_t *count, size_t max,
                     const char *const *names, size_t n) {
  if (n > max) return HL_ERR_INPUT;
  for (size_t i = 0; i < n; i++)
    if (!(dst[i] = results_strdup(r, names[i]))) return HL_ERR_NOMEM;
  *count = n;
  return HL_OK;
}

int results_set_joints(Results *r, const char *const *names, size_t n) {
  return set_names(r, r->joint_names, &r->njoints, RESULTS_MAX_JOINTS, names, n);
}

int results_set_muscles(Results *r, const char *const *names, size_t n) {
  return set_names(r, r->muscle_names, &r->nmuscles, RESULTS_MAX_MUSCLES, names, n);
}

static void nan_pi(ResultsPeakImpulse *p) { p->peak = p->impulse = NAN; }

ResultsJob *results_job_add(Results *r, const char *subject, const char *condition,
                            const char *trial, const char *guess) {
  if (r->njobs == r->cap_jobs) {
    size_t cap = r->cap_jobs ? 2 * r->cap_jobs : 8;
    ResultsJob *j = hl_realloc(r->jobs, cap * sizeof *j);
    if (!j) return NULL;
    r->jobs = j;
    r->cap_jobs = cap;
  }
  ResultsJob *j = &r->jobs[r->njobs];
  memset(j, 0, sizeof *j);
  j->subject = results_strdup(r, subject);
  j->condition = results_strdup(r, condition);
  j->trial = results_strdup(r, trial);
  j->guess = results_strdup(r, guess);
  j->ipopt_message = j->message = j->sto = results_strdup(r, "");
  if (!j->subject || !j->condition || !j->trial || !j->guess || !j->sto) return NULL;
  j->status = RESULTS_JOB_NOT_RUN;
  j->cost = j->solve_time = j->body_mass = j->t0 = j->t1 = NAN;
  nan_pi(&j->grf);
  for (size_t k = 0; k < RESULTS_MAX_JOINTS; k++) {
    nan_pi(&j->joints[k].njm);
    nan_pi(&j->joints[k].jrf);
    j->joints[k].njm_impulse_abs = j->joints[k].njm_impulse_raw = NAN;
  }
  for (size_t k = 0; k <= RESULTS_MAX_MUSCLES; k++) nan_pi(&j->quads[k]);
  r->njobs++;
  return j;
}

static ResultsStat nan_stat(void) { return (ResultsStat){NAN, NAN, 0}; }

ResultsCondition *results_condition_get(Results *r, const char *name, double gravity) {
  for (size_t i = 0; i < r->nconditions; i++)
    if (strcmp(r->conditions[i].name, name) == 0) return &r->conditions[i];
  if (r->nconditions == r->cap_conditions) {
    size_t cap = r->cap_conditions ? 2 * r->cap_conditions : 8;
    ResultsCondition *c = hl_realloc(r->conditions, cap * sizeof *c);
    if (!c) return NULL;
    r->conditions = c;
    r->cap_conditions = cap;
  }
  ResultsCondition *c = &r->conditions[r->nconditions];
  memset(c, 0, sizeof *c);
  if (!(c->name = results_strdup(r, name))) return NULL;
  c->gravity = gravity;
  c->grf_peak = c->grf_impulse = nan_stat();
  for (size_t k = 0; k < RESULTS_MAX_JOINTS; k++)
    c->njm_peak[k] = c->njm_impulse[k] = c->jrf_peak[k] = c->jrf_impulse[k] = nan_stat();
  for (size_t k = 0; k <= RESULTS_MAX_MUSCLES; k++) c->quad_peak[k] = nan_stat();
  r->nconditions++;
  return c;
}

static void *dup_array(Results *r, const void *src, size_t count, size_t size) {
  if (count == 0) return NULL;
  void *p = arena_calloc(&r->arena, count, size);
  if (p && src) memcpy(p, src, count * size);
  return p;
}

int results_series_set(Results *r, ResultsJob *j, size_t nrows, const double *time, size_t ncols,
                       const char *const *names, const char *const *groups,
                       const char *const *units, const double *data) {
  ResultsSeries s = {nrows, ncols, NULL, NULL, NULL, NULL, NULL};
  if (nrows && ncols && nrows > (size_t)-1 / ncols / sizeof(double)) return HL_ERR_INPUT;
  for (size_t i = 1; i < nrows; i++)
    if (!(time[i] > time[i - 1])) return HL_ERR_INPUT;
  s.time = dup_array(r, time, nrows, sizeof *time);
  s.data = dup_array(r, data, nrows * ncols, sizeof *data);
  s.names = dup_array(r, NULL, ncols, sizeof *s.names);
  s.groups = dup_array(r, NULL, ncols, sizeof *s.groups);
  s.units = dup_array(r, NULL, ncols, sizeof *s.units);
  if ((nrows && !s.time) || (nrows && ncols && !s.data) || (ncols && (!s.names || !s.groups || !s.units)))
    return HL_ERR_NOMEM;
  for (size_t c = 0; c < ncols; c++) {
    s.names[c] = results_strdup(r, names[c]);
    s.groups[c] = results_strdup(r, groups ? groups[c] : "");
    s.units[c] = results_strdup(r, units ? units[c] : "");
    if (!s.names[c] || !s.groups[c] || !s.units[c]) return HL_ERR_NOMEM;
  }
  j->series = s;
  return HL_OK;
}

int results_terms_set(Results *r, ResultsJob *j, const ResultsTerm *terms, size_t n) {
  ResultsTerm *t = dup_array(r, terms, n, sizeof *t);
  if (n && !t) return HL_ERR_NOMEM;
  for (size_t i = 0; i < n; i++)
    if (!(t[i].name = results_strdup(r, terms[i].name))) return HL_ERR_NOMEM;
  j->terms = t;
  j->nterms = n;
  return HL_OK;
}

int results_touchdowns_set(Results *r, ResultsJob *j, const double *td, size_t n) {
  double *t = dup_array(r, td, n, sizeof *t);
  if (n && !t) return HL_ERR_NOMEM;
  for (size_t i = 1; i < n; i++)
    if (!(td[i] > td[i - 1])) return HL_ERR_INPUT;
  j->touchdowns = t;
  j->ntouchdowns = n;
  return HL_OK;
}

int results_tracking_set(Results *r, ResultsJob *j, const ResultsTracking *t, size_t n) {
  ResultsTracking *c = dup_array(r, t, n, sizeof *c);
  if (n && !c) return HL_ERR_NOMEM;
  for (size_t i = 0; i < n; i++) {
    c[i].name = results_strdup(r, t[i].name);
    c[i].kind = results_strdup(r, t[i].kind);
    c[i].unit = results_strdup(r, t[i].unit);
    if (!c[i].name || !c[i].kind || !c[i].unit) return HL_ERR_NOMEM;
  }
  j->tracking = c;
  j->ntracking = n;
  return HL_OK;
}

int results_reserves_set(Results *r, ResultsJob *j, const ResultsReserve *v, size_t n) {
  ResultsReserve *c = dup_array(r, v, n, sizeof *c);
  if (n && !c) return HL_ERR_NOMEM;
  for (size_t i = 0; i < n; i++)
    if (!(c[i].name = results_strdup(r, v[i].name))) return HL_ERR_NOMEM;
  j->reserves = c;
  j->nreserves = n;
  return HL_OK;
}

long results_series_find(const ResultsSeries *s, const char *group, const char *name) {
  for (size_t c = 0; c < s->ncols; c++)
    if ((!group || strcmp(s->groups[c], group) == 0) && strcmp(s->names[c], name) == 0)
      return (long)c;
  return -1;
}

ResultsScaling *results_scaling_add(Results *r, const char *subject, size_t nbodies) {
  ResultsScaling *a = arena_alloc(&r->arena, sizeof *a * (r->nscalings + 1));
  if (!a) return NULL;
  if (r->nscalings) memcpy(a, r->scalings, sizeof *a * r->nscalings);
  r->scalings = a; /* the old array stays in the arena: a few entries per study */
  ResultsScaling *x = &a[r->nscalings];
  memset(x, 0, sizeof *x);
  x->subject = results_strdup(r, subject);
  x->bodies = arena_calloc(&r->arena, nbodies ? nbodies : 1, sizeof *x->bodies);
  x->factors = arena_calloc(&r->arena, 3 * (nbodies ? nbodies : 1), sizeof *x->factors);
  if (!x->subject || !x->bodies || !x->factors) return NULL;
  x->nbodies = nbodies;
  x->max_marker = "";
  r->nscalings++;
  return x;
}
