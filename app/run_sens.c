/* run_sens.c: how a job's outputs and the prescription move with the assumptions a user cannot
 * measure (a condition's check.sensitivity; docs/RESULTS.md "Sensitivity to the assumptions"):
 * warm-started re-solves of each converged job, and the band over the assumptions per level. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "hypoload/arena.h"
#include "run_impl.h"
#include "run_track_impl.h"

enum { SENS_MAX_TRIES = 2 * PLAN_SENS_N, TRACK_SENS_MIN_ITER = 300, SENS_MAX_OPTIONS = 64 };

/* The track module's name of each model assumption; the threshold needs no re-solve (-1). */
static int track_param(int plan_param) {
  switch (plan_param) {
  case PLAN_SENS_F_MAX: return TRACK_SENS_F_MAX;
  case PLAN_SENS_K_TENDON: return TRACK_SENS_K_TENDON;
  case PLAN_SENS_K_CONTACT: return TRACK_SENS_K_CONTACT;
  default: return -1;
  }
}

void track_sens_label(char *buf, size_t cap, int param, int sign, double change) {
  snprintf(buf, cap, "%s %+.4g%%", plan_sens_name(param), 100 * sign * change);
}

static long knee_of(const Results *R) {
  for (size_t k = 0; k < R->njoints; k++)
    if (!strcmp(R->joint_names[k], "knee")) return (long)k;
  return -1;
}

/* The four outputs compared: knee JRF peak and impulse, quadriceps (sum) peak, stimulus S. */
static void outputs(const Results *R, const ResultsJob *j, double f0, double v[4]) {
  long kn = knee_of(R);
  v[0] = kn >= 0 ? j->joints[kn].jrf.peak : NAN;
  v[1] = kn >= 0 ? j->joints[kn].jrf.impulse : NAN;
  v[2] = R->nmuscles ? j->quads[R->nmuscles].peak : NAN;
  v[3] = track_run_job_stimulus(j, "adapt", "quadriceps_normalised", f0);
}

/* One re-solve of job x with assumption param moved by sign * change: its findings into f
 * (*nf grows), its quadriceps curve into curve (nrows values; *has_curve = 1) when it converged. */
static int resolve_one(const JobCtx *x, const TrackSpec *s, const RunJob *job, const Results *R, int param, int sign,
                       double change, const char *label, ResultsFinding *f, size_t *nf, double *curve, int *has_curve,
                       double *cpu, HlError *err) {
  static const char *const out_name[4] = {"knee JRF peak", "knee JRF impulse", "quadriceps peak", "stimulus"};
  *has_curve = 0;
  TrackSens ts;
  HlError e = {0};
  int rc = track_sens_spec(s, x->r, (TrackSensParam)track_param(param), sign * change, &ts, &e);
  if (rc == TRACK_SENS_NOT_APPLICABLE) return rc;
  if (rc < 0) {
    track_sens_free(&ts);
    return hl_error(err, e.code, "sensitivity (%s): %s", label, e.msg);
  }
  /* a bounded cost, as the mesh check's: twice the kept solve's iterations, at least 300 */
  int cap = 2 * x->r->iters[x->r->guess];
  ts.spec.solver.max_iter = cap < TRACK_SENS_MIN_ITER ? TRACK_SENS_MIN_ITER : cap < s->solver.max_iter ? cap : s->solver.max_iter;
  NlpOption extra[SENS_MAX_OPTIONS];
  int nextra = 0;
  char path[4200];
  snprintf(path, sizeof path, "%s/ipopt_sens_%s_%s.txt", job->out_dir, plan_sens_name(param), sign < 0 ? "minus" : "plus");
  for (int i = 0; i < s->solver.n_ipopt_options && nextra < SENS_MAX_OPTIONS; i++) {
    extra[nextra] = s->solver.ipopt_options[i];
    if (!strcmp(extra[nextra].key, "output_file")) extra[nextra].value = path;
    nextra++;
  }
  ts.spec.solver.ipopt_options = extra, ts.spec.solver.n_ipopt_options = nextra;
  TrackResult rp;
  rc = track_solve(&ts.spec, &rp, &e);
  if (rc < 0) {
    track_result_free(&rp);
    track_sens_free(&ts);
    return hl_error(err, e.code, "sensitivity (%s): %s", label, e.msg);
  }
  *cpu += rp.cpu_s[rp.guess];
  if (rc != 0) { /* not converged in the cap: the band leaves this assumption out (a warning) */
    f[(*nf)++] = (ResultsFinding){"re-solve", label, -1, rp.iters[rp.guess], NAN, NAN, NAN, 1};
  } else {
    JobCtx xp = *x;
    xp.s = &ts.spec, xp.r = &rp, xp.converged = 1;
    Results *Rp = NULL;
    if ((rc = track_run_job_results(&xp, &Rp, err)) < 0) {
      track_result_free(&rp);
      track_sens_free(&ts);
      return rc;
    }
    double f0 = track_run_plan_threshold(x->p), v1[4], v2[4];
    const ResultsJob *j = &R->jobs[0], *jp = &Rp->jobs[0];
    outputs(R, j, f0, v1);
    outputs(Rp, jp, f0, v2);
    for (int i = 0; i < 4; i++) {
      if (!isfinite(v1[i]) || !isfinite(v2[i])) continue;
      double ch = (v2[i] - v1[i]) / fmax(fabs(v1[i]), 1e-12);
      f[(*nf)++] = (ResultsFinding){out_name[i], label, -1, rp.iters[rp.guess], v1[i], v2[i], ch, 0};
    }
    /* the same mesh, so the same times: the curve is a column of the nominal job's series */
    long c = results_series_find(&jp->series, "adapt", "quadriceps_normalised");
    int same = c >= 0 && jp->series.nrows == j->series.nrows;
    for (size_t k = 0; same && k < j->series.nrows; k++) same = fabs(jp->series.time[k] - j->series.time[k]) < 1e-9;
    if (same) {
      memcpy(curve, jp->series.data + (size_t)c * jp->series.nrows, j->series.nrows * sizeof *curve);
      *has_curve = 1;
    }
    results_free(Rp);
  }
  track_result_free(&rp);
  track_sens_free(&ts);
  return 0;
}

int track_sens_job(const JobCtx *x, const TrackSpec *s, const RunJob *job, const PlanSensitivity *ps, Results *R,
                   HlError *err) {
  ResultsJob *j = &R->jobs[0];
  size_t nrows = j->series.nrows, ncols = j->series.ncols;
  ResultsFinding f[4 * SENS_MAX_TRIES];
  size_t nf = 0, ncurves = 0;
  char label[SENS_MAX_TRIES][64];
  const char *names[SENS_MAX_TRIES];
  double *curves = hl_calloc((size_t)SENS_MAX_TRIES * nrows + 1, sizeof *curves), cpu = 0;
  if (!curves) return hl_error(err, HL_ERR_NOMEM, "out of memory");
  int rc = 0;
  for (int k = 0; k < PLAN_SENS_N && rc >= 0; k++) {
    if (track_param(k) < 0 || !(ps->change[k] > 0)) continue;
    for (int sign = -1; sign <= 1 && rc >= 0; sign += 2) {
      char *lab = label[ncurves];
      track_sens_label(lab, sizeof label[0], k, sign, ps->change[k]);
      int has = 0;
      rc = resolve_one(x, s, job, R, k, sign, ps->change[k], lab, f, &nf, curves + ncurves * nrows, &has, &cpu, err);
      if (rc == TRACK_SENS_NOT_APPLICABLE) { /* no muscles / no spheres: nothing to try */
        rc = 0;
        break;
      }
      if (rc >= 0 && has) names[ncurves++] = lab;
    }
  }
  if (rc >= 0 && nf) {
    j->check.sens_seconds = cpu;
    if (results_findings_set(R, &j->check.sens, &j->check.nsens, f, nf) < 0) rc = HL_ERR_NOMEM;
  }
  if (rc >= 0 && ncurves) { /* the nominal series plus one column per converged re-solve */
    size_t n = ncols + ncurves;
    const char **nm = hl_calloc(n, sizeof *nm), **gr = hl_calloc(n, sizeof *gr), **un = hl_calloc(n, sizeof *un);
    double *data = hl_calloc(n * nrows + 1, sizeof *data);
    if (nm && gr && un && data) {
      memcpy(nm, j->series.names, ncols * sizeof *nm), memcpy(gr, j->series.groups, ncols * sizeof *gr);
      memcpy(un, j->series.units, ncols * sizeof *un);
      memcpy(data, j->series.data, ncols * nrows * sizeof *data);
      for (size_t i = 0; i < ncurves; i++) nm[ncols + i] = names[i], gr[ncols + i] = TRACK_SENS_GROUP, un[ncols + i] = "";
      memcpy(data + ncols * nrows, curves, ncurves * nrows * sizeof *data);
      if (results_series_set(R, j, nrows, j->series.time, n, nm, gr, un, data) < 0) rc = HL_ERR_NOMEM;
    } else {
      rc = HL_ERR_NOMEM;
    }
    hl_free(nm), hl_free(gr), hl_free(un), hl_free(data);
  }
  hl_free(curves);
  if (rc == HL_ERR_NOMEM) return hl_error(err, HL_ERR_NOMEM, "out of memory (sensitivity)");
  if (rc < 0) return rc;
  return results_check_light(R, j) < 0 ? hl_error(err, HL_ERR_NOMEM, "out of memory") : 0;
}

/* ---- the band over the assumptions, per condition ------------------------------------------- */
typedef struct {
  char label[64];
  int param, sign;
  double change;
} Try;

/* The plan's check.sensitivity of the condition named name (off when absent or invalid: the
 * study's check has reported an invalid one). */
static void asked(const HlPlan *p, const char *name, PlanSensitivity *ps) {
  memset(ps, 0, sizeof *ps);
  for (size_t k = 0; k < p->nconditions; k++)
    if (!strcmp(p->conditions[k].name, name)) {
      const char *field;
      HlError e;
      if (plan_read_check_sensitivity(name, plan_field_path(p->conditions[k].fields, "check.sensitivity"), ps, &field, &e))
        memset(ps, 0, sizeof *ps);
      return;
    }
}

int track_sens_band(const HlPlan *p, Results *r, char *note, size_t cap) {
  note[0] = 0;
  size_t nc = r->nconditions;
  PlanSensitivity *ask = hl_calloc(nc + 1, sizeof *ask);
  AdaptPrescription *rx = hl_calloc(nc + 1, sizeof *rx);
  int *has = hl_calloc(nc + 1, sizeof *has);
  Try *tries = hl_calloc(nc * SENS_MAX_TRIES + 1, sizeof *tries);
  size_t ntries = 0;
  int rc = ask && rx && has && tries ? 0 : HL_ERR_NOMEM;
  for (size_t c = 0; rc == 0 && c < nc; c++) {
    asked(p, r->conditions[c].name, &ask[c]);
    if (!ask[c].on || !r->conditions[c].has_prescription) continue;
    const AdaptPrescription *x = &r->conditions[c].rx; /* the nominal is in the band */
    ResultsSensTry *tried = arena_calloc(&r->arena, SENS_MAX_TRIES, sizeof *tried);
    if (!tried) rc = HL_ERR_NOMEM;
    r->conditions[c].band = (ResultsSensBand){1, x->reps_mean, x->reps_mean, x->sets_per_session, x->sets_per_session,
                                              NULL, 0, tried};
    for (int k = 0; k < PLAN_SENS_N; k++)
      for (int sign = -1; sign <= 1 && ask[c].change[k] > 0; sign += 2) {
        Try t = {"", k, sign, ask[c].change[k]};
        track_sens_label(t.label, sizeof t.label, k, sign, t.change);
        size_t i = 0;
        while (i < ntries && strcmp(tries[i].label, t.label)) i++;
        if (i == ntries) tries[ntries++] = t;
      }
  }
  /* each distinct assumption once over the whole study: the calibration is anchored on the 1 g
   * hops, which move with the assumption too */
  for (size_t i = 0; rc == 0 && i < ntries; i++) {
    const Try *t = &tries[i];
    AdaptParams ap;
    char why[600];
    int th = t->param == PLAN_SENS_THRESHOLD;
    int got = track_run_prescribe_with(p, r, th ? "adapt" : TRACK_SENS_GROUP, th ? "quadriceps_normalised" : t->label,
                                       th ? 1 + t->sign * t->change : 1, &ap, rx, has, why, sizeof why);
    if (got < 0) { rc = got; break; }
    for (size_t c = 0; c < nc; c++) {
      ResultsSensBand *b = &r->conditions[c].band;
      if (!b->present || !(ask[c].change[t->param] == t->change)) continue;
      if (!has[c]) { /* a re-solve that did not converge, or no prescription under it */
        if (!note[0])
          snprintf(note, cap, "condition '%s': the band over the assumptions leaves out %s (%s)", r->conditions[c].name,
                   t->label, why[0] ? why : "a re-solve did not converge");
        continue;
      }
      ResultsSensTry *tr = &b->tried[b->ntried++];
      *tr = (ResultsSensTry){results_strdup(r, t->label), t->sign * t->change, rx[c].reps_mean, rx[c].sets_per_session};
      if (!tr->assumption) { rc = HL_ERR_NOMEM; break; }
    }
  }
  /* the band, and the assumption whose two changes move the repetitions most */
  for (size_t c = 0; rc == 0 && c < nc; c++) {
    ResultsSensBand *b = &r->conditions[c].band;
    if (!b->present) continue;
    double best = -1, lo[PLAN_SENS_N], hi[PLAN_SENS_N];
    double nominal = r->conditions[c].rx.reps_mean;
    for (int k = 0; k < PLAN_SENS_N; k++) lo[k] = hi[k] = nominal;
    for (size_t i = 0; i < b->ntried; i++) {
      const ResultsSensTry *tr = &b->tried[i];
      b->reps_low = fmin(b->reps_low, tr->reps), b->reps_high = fmax(b->reps_high, tr->reps);
      if (tr->sets > 0 && (b->sets_low < 0 || tr->sets < b->sets_low)) b->sets_low = tr->sets;
      if (tr->sets > 0 && tr->sets > b->sets_high) b->sets_high = tr->sets;
      for (int k = 0; k < PLAN_SENS_N; k++) {
        char pre[64];
        snprintf(pre, sizeof pre, "%s ", plan_sens_name(k));
        if (!strncmp(tr->assumption, pre, strlen(pre))) lo[k] = fmin(lo[k], tr->reps), hi[k] = fmax(hi[k], tr->reps);
      }
    }
    for (int k = 0; k < PLAN_SENS_N; k++)
      if (ask[c].change[k] > 0 && hi[k] - lo[k] > best) best = hi[k] - lo[k], b->dominant = plan_sens_name(k);
    if (floor(b->reps_low + 0.5) == floor(b->reps_high + 0.5)) b->dominant = NULL; /* nothing moves the count */
  }
  hl_free(ask), hl_free(rx), hl_free(has), hl_free(tries);
  return rc;
}
