/* run_track.c: the tracking solver as the runner's default executor "track" (one job = one trial
 * from one guess), its per-job files, and the study's Results gathered from the cache (see
 * app/run_track.h and docs/RUNNER.md "The tracking executor"). */
#include "run_track.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "hypoload/adapt_study.h"
#include "hypoload/arena.h"
#include "hypoload/data.h"
#include "hypoload/fs.h"
#include "hypoload/muscle.h"
#include "hypoload/osim.h"
#include "hypoload/report.h"
#include "run.h"
#include "run_track_impl.h"
#include "hypoload/track.h"
#include "hypoload/trials.h"
#include "hypoload/version.h"

#define G_EARTH 9.81 /* body weight = mass x 9.81 N, as results.h and the spec */
enum { TRACK_RUN_MAX_OPTIONS = 64 };

/* ---- progress: track_solve's per-iteration hook -> the runner's progress ------------------- */
typedef struct {
  RunProgressFn fn;
  void *ud;
  RunProgress last;     /* the last iteration seen (iter -1: none) */
} Tap;

static int tap_iteration(void *ud, const NlpProgress *np) {
  Tap *t = ud;
  t->last.iter = np->iter, t->last.objective = np->obj, t->last.inf_pr = np->inf_pr;
  if (t->fn) t->fn(&t->last, t->ud);
  return 0;
}

/* ---- small helpers ------------------------------------------------------------------------ */
static int has_prefix(const char *s, const char *pre) { return strncmp(s, pre, strlen(pre)) == 0; }
static int has_suffix(const char *s, const char *suf) {
  size_t a = strlen(s), b = strlen(suf);
  return a >= b && strcmp(s + a - b, suf) == 0;
}

/* The analysed leg's hip, knee and ankle coordinates ("_r" or "_l") and the sign that makes
 * extension and plantarflexion positive (docs/FORMULATION.md 9): OpenSim's hip_flexion and ankle_angle
 * are positive in flexion and dorsiflexion; knee_angle is positive in flexion in most models
 * (range mostly positive), in extension in gait10dof18musc (range -120..10 deg). */
typedef struct {
  int n;
  const char *name[3];
  int coord[3];
  double sign[3];
} Legs;

static void find_legs(const OsimModel *m, const char *side, Legs *L) {
  static const char *const joint[3] = {"hip", "knee", "ankle"};
  static const char *const coord[3] = {"hip_flexion", "knee_angle", "ankle_angle"};
  L->n = 0;
  for (int k = 0; k < 3; k++) {
    int found = -1;
    for (int c = 0; c < m->ncoords && found < 0; c++)
      if (has_prefix(m->coords[c].name, coord[k]) && has_suffix(m->coords[c].name, side)) found = c;
    if (found < 0) continue;
    double s = -1;
    if (k == 1) s = m->coords[found].range[1] > -m->coords[found].range[0] ? -1 : 1;
    L->name[L->n] = joint[k], L->coord[L->n] = found, L->sign[L->n] = s, L->n++;
  }
}

/* Quadriceps muscles (indices into the spec's muscles): the plan's adaptation block's list
 * when there is one, else the analysed leg's rectus femoris and vasti (names starting
 * rect_fem, recfem, vas). */
static int find_quads(const HlPlan *p, const OsimModel *m, const TrackSpec *s, const char *side, int *q) {
  int n = 0;
  const HlAdaptation *ad = p->nadaptations ? &p->adaptations[0] : NULL;
  for (int j = 0; j < s->muscles.n && n < RESULTS_MAX_MUSCLES; j++) {
    const char *nm = m->muscles[s->muscles.index[j]].name;
    int take = 0;
    if (ad && ad->nmuscles) {
      for (size_t k = 0; k < ad->nmuscles; k++) take |= strcmp(ad->muscles[k], nm) == 0;
    } else {
      take = has_suffix(nm, side) && (has_prefix(nm, "rect_fem") || has_prefix(nm, "recfem") || has_prefix(nm, "vas"));
    }
    if (take) q[n++] = j;
  }
  return n;
}

/* ---- the job's files ---------------------------------------------------------------------- */
typedef struct {
  size_t n, cap;
  const char **names, **units;
  double **cols;
} Cols;

static int cols_add(Cols *c, Arena *a, const char *name, const char *unit, double *col) {
  if (c->n == c->cap) {
    size_t cap = c->cap ? 2 * c->cap : 64;
    const char **nn = arena_calloc(a, cap, sizeof *nn), **uu = arena_calloc(a, cap, sizeof *uu);
    double **cc = arena_calloc(a, cap, sizeof *cc);
    if (!nn || !uu || !cc) return HL_ERR_NOMEM;
    if (c->n) {
      memcpy(nn, c->names, c->n * sizeof *nn), memcpy(uu, c->units, c->n * sizeof *uu);
      memcpy(cc, c->cols, c->n * sizeof *cc);
    }
    c->names = nn, c->units = uu, c->cols = cc, c->cap = cap;
  }
  c->names[c->n] = name ? arena_strdup(a, name) : NULL;
  c->units[c->n] = unit, c->cols[c->n] = col;
  if (!c->names[c->n]) return HL_ERR_NOMEM;
  c->n++;
  return HL_OK;
}

/* Column from a row-major nt x stride array at offset off, times scale. */
static double *strided(Arena *a, const double *x, int nt, int stride, int off, double scale) {
  double *v = arena_calloc(a, (size_t)nt + 1, sizeof *v);
  if (v)
    for (int k = 0; k < nt; k++) v[k] = scale * x[(size_t)k * stride + off];
  return v;
}

static int write_table(const TrackResult *r, const Cols *c, const char *title, const char *dir,
                       const char *file, HlError *err) {
  DataTable *t = data_table_new((size_t)r->nt, c->n, c->names, c->units);
  if (!t) return hl_error(err, HL_ERR_NOMEM, "out of memory writing %s", file);
  t->title = title;
  memcpy(t->time, r->t, (size_t)r->nt * sizeof *t->time);
  for (size_t j = 0; j < c->n; j++) memcpy(data_table_col(t, j), c->cols[j], (size_t)r->nt * sizeof(double));
  char path[4200];
  snprintf(path, sizeof path, "%s/%s", dir, file);
  int st = data_table_write(t, path, 0, err);
  data_table_free(t);
  return st;
}

/* states, controls, muscle forces, joint reactions as OpenSim Storage files (SI, radians). */
static int write_stos(const OsimModel *m, const TrackSpec *s, const TrackResult *r, const char *dir, HlError *err) {
  Arena a;
  arena_init(&a);
  int nc = r->ncoords, nm = r->nmuscles, nt = r->nt, bad = 0;
  char nm_buf[256];
  Cols st = {0}, ct = {0}, mf = {0}, jr = {0};
  for (int c = 0; c < nc; c++) {
    const OsimCoordinate *co = &m->coords[c];
    const char *u = co->motion == OSIM_MOTION_TRANSLATIONAL ? "m" : "rad";
    bad |= cols_add(&st, &a, co->name, u, strided(&a, r->q, nt, nc, c, 1));
    snprintf(nm_buf, sizeof nm_buf, "%s_u", co->name);
    bad |= cols_add(&st, &a, nm_buf, "", strided(&a, r->qd, nt, nc, c, 1));
    snprintf(nm_buf, sizeof nm_buf, "%s_acc", co->name);
    bad |= cols_add(&ct, &a, nm_buf, "", strided(&a, r->qdd, nt, nc, c, 1));
    if (s->role[c] == TRACK_MUSCLE && nm) {
      snprintf(nm_buf, sizeof nm_buf, "%s_reserve", co->name);
      bad |= cols_add(&ct, &a, nm_buf, "N*m", strided(&a, r->reserve, nt, nc, c, 1));
      bad |= cols_add(&mf, &a, nm_buf, "N*m", strided(&a, r->reserve, nt, nc, c, 1));
    } else if (s->role[c] != TRACK_UNACTUATED && s->role[c] != TRACK_COUPLED) {
      snprintf(nm_buf, sizeof nm_buf, "%s_actuator", co->name);
      bad |= cols_add(&mf, &a, nm_buf, co->motion == OSIM_MOTION_TRANSLATIONAL ? "N" : "N*m",
                      strided(&a, r->act, nt, nc, c, 1));
    }
  }
  for (int j = 0; j < nm; j++) {
    const char *name = m->muscles[s->muscles.index[j]].name;
    snprintf(nm_buf, sizeof nm_buf, "%s.activation", name);
    bad |= cols_add(&st, &a, nm_buf, "", strided(&a, r->a, nt, nm, j, 1));
    snprintf(nm_buf, sizeof nm_buf, "%s.normalized_tendon_force", name);
    bad |= cols_add(&st, &a, nm_buf, "", strided(&a, r->ft, nt, nm, j, 1));
    bad |= cols_add(&mf, &a, name, "N", strided(&a, r->f_tendon, nt, nm, j, 1));
  }
  for (int j = 0; j < nm; j++) {
    const char *name = m->muscles[s->muscles.index[j]].name;
    snprintf(nm_buf, sizeof nm_buf, "%s.active_fiber_force", name);
    bad |= cols_add(&mf, &a, nm_buf, "N", strided(&a, r->f_active, nt, nm, j, 1));
    snprintf(nm_buf, sizeof nm_buf, "%s.passive_fiber_force", name);
    bad |= cols_add(&mf, &a, nm_buf, "N", strided(&a, r->f_passive, nt, nm, j, 1));
  }
  static const char *const axis[3] = {"x", "y", "z"};
  for (int g = 0; g < r->ngrf; g++) {
    const char *body = s->grf[g].body >= 0 && s->grf[g].body < m->nbodies ? m->bodies[s->grf[g].body].name : "?";
    for (int k = 0; k < 3; k++) {
      snprintf(nm_buf, sizeof nm_buf, "grf_%s_f%s", body, axis[k]);
      bad |= cols_add(&ct, &a, nm_buf, "N", strided(&a, r->grf, nt, 3 * r->ngrf, 3 * g + k, 1));
    }
  }
  for (int jn = 0; jn < r->njoints && jn < m->njoints; jn++) {
    const OsimJoint *J = &m->joints[jn];
    const char *child = J->child >= 0 && J->child < m->nbodies ? m->bodies[J->child].name : "?";
    for (int k = 0; k < 6; k++) {
      snprintf(nm_buf, sizeof nm_buf, "%s_on_%s_in_ground_%s%s", J->name, child, k < 3 ? "f" : "m", axis[k % 3]);
      bad |= cols_add(&jr, &a, nm_buf, k < 3 ? "N" : "N*m", strided(&a, r->jrf, nt, 6 * r->njoints, 6 * jn + k, 1));
    }
  }
  for (size_t i = 0; i < st.n + ct.n + mf.n + jr.n && !bad; i++) {
    const Cols *c = i < st.n ? &st : i < st.n + ct.n ? &ct : i < st.n + ct.n + mf.n ? &mf : &jr;
    size_t k = i - (c == &st ? 0 : c == &ct ? st.n : c == &mf ? st.n + ct.n : st.n + ct.n + mf.n);
    bad |= c->cols[k] == NULL;
  }
  int rc = 0;
  if (bad) rc = hl_error(err, HL_ERR_NOMEM, "out of memory writing the job's .sto files");
  if (!rc) rc = write_table(r, &st, "states", dir, "states.sto", err);
  if (!rc) rc = write_table(r, &ct, "controls", dir, "controls.sto", err);
  if (!rc) rc = write_table(r, &mf, "muscle_forces", dir, "muscle_forces.sto", err);
  if (!rc && jr.n) rc = write_table(r, &jr, "joint_reactions", dir, "joint_reactions.sto", err);
  arena_free(&a);
  return rc;
}

/* The solve's credibility checks (TrackResult.check) into the job's (results.h); the light is
 * results_analyse_job's. */
static int copy_findings(Results *R, ResultsFinding **dst, size_t *n, const TrackFinding *f, int nf) {
  ResultsFinding v[TRACK_CHECK_MAX];
  for (int i = 0; i < nf && i < TRACK_CHECK_MAX; i++)
    v[i] = (ResultsFinding){f[i].name, f[i].where, f[i].interval, f[i].count, f[i].t0, f[i].t1, f[i].value, f[i].warn};
  return results_findings_set(R, dst, n, v, (size_t)(nf < TRACK_CHECK_MAX ? nf : TRACK_CHECK_MAX));
}

static int job_checks(Results *R, ResultsJob *j, const TrackResult *r) {
  const TrackCheck *c = &r->check;
  ResultsChecks *k = &j->check;
  k->done = c->done;
  if (!c->done) return 0;
  k->bounds_total = c->bounds_total;
  k->seconds = c->cpu_s;
  k->mesh_seconds = NAN;
  k->sens_seconds = NAN;
  k->max_residual = r->max_residual;
  k->residual_at = results_strdup(R, r->worst);
  if (!k->residual_at || copy_findings(R, &k->bounds, &k->nbounds, c->bound, c->nbounds) < 0 ||
      copy_findings(R, &k->rows, &k->nrows, c->row, c->nrows) < 0 ||
      copy_findings(R, &k->integ, &k->ninteg, c->integ, c->ninteg) < 0)
    return HL_ERR_NOMEM;
  return 0;
}

/* The job as a Results with one job (results.h), analyses filled. */
static int job_results(const JobCtx *x, Results **out, HlError *err) {
  const TrackResult *r = x->r;
  const OsimModel *m = x->m;
  const HlPlan *p = x->p;
  int g = r->guess, nt = r->nt, nc = r->ncoords;
  Results *R = results_new(p->file);
  if (!R) return hl_error(err, HL_ERR_NOMEM, "out of memory");
  Arena *a = &R->arena;
  Legs L;
  find_legs(m, x->side, &L);
  int q[RESULTS_MAX_MUSCLES], nq = find_quads(p, m, x->s, x->side, q);
  const char *qn[RESULTS_MAX_MUSCLES];
  for (int k = 0; k < nq; k++) qn[k] = m->muscles[x->s->muscles.index[q[k]]].name;
  int bad = results_set_joints(R, L.name, (size_t)L.n) < 0 || results_set_muscles(R, qn, (size_t)nq) < 0;
  const HlSubject *sub = &p->subjects[x->hj->subject];
  ResultsJob *j = results_job_add(R, sub->name, p->conditions[x->hj->condition].name,
                                  p->trials[x->hj->trial].name, x->hj->guess);
  if (bad || !j) goto oom;
  j->status = x->converged ? RESULTS_JOB_CONVERGED : RESULTS_JOB_FAILED;
  j->ipopt_status = r->ipopt_status[g];
  j->ipopt_message = results_strdup(R, r->ipopt_message[g][0] ? r->ipopt_message[g] : nlp_status_message(r->nlp_status[g]));
  j->iterations = r->iters[g];
  j->solve_time = r->solve_s[g];
  j->message = results_strdup(R, x->converged ? "" : r->message);
  j->cost = r->obj[g];
  j->body_mass = x->mass;
  double ta = r->t[0], tb = r->t[nt - 1];
  j->t0 = ta, j->t1 = tb;
  if (x->tr->summary.analysis0 >= ta && x->tr->summary.analysis1 <= tb && x->tr->summary.analysis0 < x->tr->summary.analysis1)
    j->t0 = x->tr->summary.analysis0, j->t1 = x->tr->summary.analysis1;
  double td[64];
  size_t ntd = 0;
  for (size_t k = 0; k < x->tr->events.ntd && ntd < 64; k++)
    if (x->tr->events.td[k] >= ta && x->tr->events.td[k] <= tb) td[ntd++] = x->tr->events.td[k];
  if (!j->ipopt_message || !j->message || results_touchdowns_set(R, j, td, ntd) < 0) goto oom;
  if (x->ik->solved) {
    const TrialsIk *ik = x->ik;
    j->marker_errors = (ResultsMarkerErrors){1, (long)ik->nframes, ik->nmarkers, ik->rms, ik->max,
                                             results_strdup(R, ik->max_marker), ik->max_time};
    if (!j->marker_errors.max_marker) goto oom;
  }
  /* the cost's terms at the kept solution (they add up to cost) */
  ResultsTerm *terms = arena_calloc(a, (size_t)r->nterms + 1, sizeof *terms);
  if (!terms) goto oom;
  for (int i = 0; i < r->nterms; i++) terms[i] = (ResultsTerm){r->term_name[i], r->term[i]};
  if (results_terms_set(R, j, terms, (size_t)r->nterms) < 0) goto oom;
  /* tracking: every coordinate (the strict ends of Hicks et al. 2015: RESULTS_RMS_ROTATION_STRICT,
   * RESULTS_RMS_TRANSLATION), each GRF's
   * vertical component (BW), the moments where the trial has inverse dynamics (N m/kg) */
  ResultsTracking *tk = arena_calloc(a, (size_t)(2 * nc + r->ngrf + 1), sizeof *tk);
  ResultsReserve *rv = arena_calloc(a, (size_t)nc + 1, sizeof *rv);
  if (!tk || !rv) goto oom;
  size_t ntk = 0, nrv = 0;
  for (int c = 0; c < nc; c++) {
    if (x->s->role[c] == TRACK_COUPLED) continue; /* moved by its coupler, not tracked */
    int tr_ = m->coords[c].motion == OSIM_MOTION_TRANSLATIONAL;
    double sc = tr_ ? 1 : 180 / M_PI, mx = 0;
    for (int k = 0; k < nt; k++) mx = fmax(mx, fabs(r->q[k * nc + c] - r->q_ref[k * nc + c]));
    tk[ntk++] = (ResultsTracking){m->coords[c].name, tr_ ? "translation" : "rotation", tr_ ? "m" : "deg",
                                  r->rmse[c] * sc, mx * sc,
                                  tr_ ? RESULTS_RMS_TRANSLATION : RESULTS_RMS_ROTATION_STRICT, 0};
  }
  for (int gi = 0; gi < r->ngrf; gi++) {
    double e = 0, mx = 0;
    for (int k = 0; k < nt; k++) {
      double d = (r->grf[k * 3 * r->ngrf + 3 * gi + 1] - r->grf_ref[k * 3 * r->ngrf + 3 * gi + 1]) / (x->mass * G_EARTH);
      e += d * d, mx = fmax(mx, fabs(d));
    }
    int b = x->s->grf[gi].body;
    char nm[160];
    snprintf(nm, sizeof nm, "grf_%s_vertical", b >= 0 && b < m->nbodies ? m->bodies[b].name : "?");
    tk[ntk++] = (ResultsTracking){results_strdup(R, nm), "grf", "BW", sqrt(e / nt), mx, NAN, 0};
  }
  for (int c = 0; c < nc; c++) {
    if (isnan(r->rmse_tau[c]) || x->s->role[c] == TRACK_UNACTUATED || x->s->role[c] == TRACK_COUPLED) continue;
    double mx = 0;
    for (int k = 0; k < nt; k++) mx = fmax(mx, fabs(r->tau[k * nc + c] - r->tau_ref[k * nc + c]));
    if (isnan(mx)) continue;
    char nm[160];
    snprintf(nm, sizeof nm, "%s_moment", m->coords[c].name);
    tk[ntk++] = (ResultsTracking){results_strdup(R, nm), "moment", "N*m/kg", r->rmse_tau[c] / x->mass, mx / x->mass, NAN, 0};
  }
  for (int c = 0; c < nc; c++) {
    if (x->s->role[c] != TRACK_MUSCLE || !r->nmuscles) continue;
    double pr = 0, pt = 0;
    for (int k = 0; k < nt; k++) pr = fmax(pr, fabs(r->reserve[k * nc + c])), pt = fmax(pt, fabs(r->tau[k * nc + c]));
    rv[nrv++] = (ResultsReserve){m->coords[c].name, pr, pt, NAN, 0};
  }
  for (size_t k = 0; k < ntk; k++)
    if (!tk[k].name) goto oom;
  if (results_tracking_set(R, j, tk, ntk) < 0 || results_reserves_set(R, j, rv, nrv) < 0) goto oom;
  /* series: the analysed leg's angles, moments and vertical joint reactions, the vertical GRF
   * of that leg, activations, quadriceps fibre forces and their normalised sum */
  size_t ncol_max = (size_t)(3 * L.n + 2 + r->nmuscles + nq + 1 + 2 * nc);
  const char **names = arena_calloc(a, ncol_max, sizeof *names), **groups = arena_calloc(a, ncol_max, sizeof *groups);
  const char **units = arena_calloc(a, ncol_max, sizeof *units);
  double *data = arena_calloc(a, ncol_max * (size_t)nt, sizeof *data);
  if (!names || !groups || !units || !data) goto oom;
  size_t ncol = 0;
#define COL(nm_, gr_, un_) (names[ncol] = (nm_), groups[ncol] = (gr_), units[ncol] = (un_), data + (size_t)nt * ncol++)
  for (int k = 0; k < L.n; k++) {
    double *v = COL(L.name[k], "angle", "rad");
    for (int i = 0; i < nt; i++) v[i] = L.sign[k] * r->q[i * nc + L.coord[k]];
  }
  for (int k = 0; k < L.n; k++) {
    double *v = COL(L.name[k], "moment", "N*m");
    for (int i = 0; i < nt; i++) v[i] = L.sign[k] * r->tau[i * nc + L.coord[k]];
  }
  if (r->njoints > 0)
    for (int k = 0; k < L.n; k++) {
      int jn = m->coords[L.coord[k]].joint;
      if (jn < 0 || jn >= r->njoints) continue;
      double *v = COL(L.name[k], "jrf", "BW");
      for (int i = 0; i < nt; i++) v[i] = -r->jrf[(size_t)i * 6 * r->njoints + 6 * jn + 1] / (x->mass * G_EARTH);
    }
  if (r->ngrf) {
    double *v = COL("vertical", "grf", "BW"), *w = COL("vertical_ref", "grf_ref", "BW");
    for (int gi = 0; gi < r->ngrf; gi++) {
      int b = x->s->grf[gi].body;
      const char *bn = b >= 0 && b < m->nbodies ? m->bodies[b].name : "";
      if (r->ngrf > 1 && !has_suffix(bn, x->side)) continue; /* the analysed leg's loads */
      for (int i = 0; i < nt; i++) {
        v[i] += r->grf[i * 3 * r->ngrf + 3 * gi + 1] / (x->mass * G_EARTH);
        w[i] += r->grf_ref[i * 3 * r->ngrf + 3 * gi + 1] / (x->mass * G_EARTH);
      }
    }
  }
  for (int mu = 0; mu < r->nmuscles; mu++) {
    double *v = COL(m->muscles[x->s->muscles.index[mu]].name, "activation", "");
    for (int i = 0; i < nt; i++) v[i] = r->a[i * r->nmuscles + mu];
  }
  if (nq) {
    double fsum = 0;
    for (int k = 0; k < nq; k++) fsum += x->s->muscles.mp[q[k]].f_max;
    double *sum = data + (size_t)nt * (ncol + (size_t)nq);
    for (int k = 0; k < nq; k++) {
      double *v = COL(qn[k], "quad", "N");
      for (int i = 0; i < nt; i++) {
        v[i] = r->f_active[i * r->nmuscles + q[k]] + r->f_passive[i * r->nmuscles + q[k]];
        sum[i] += v[i] / fsum;
      }
    }
    (void)COL("quadriceps_normalised", "adapt", ""); /* F(t) of docs/FORMULATION.md 8.2, fraction of sum F_M0 */
  }
  for (int c = 0; c < nc; c++) {
    if (x->s->role[c] == TRACK_COUPLED) continue; /* moved by its coupler, not tracked */
    int tr_ = m->coords[c].motion == OSIM_MOTION_TRANSLATIONAL;
    double *v = COL(m->coords[c].name, "coordinate", tr_ ? "m" : "rad");
    double *w = COL(m->coords[c].name, "coordinate_ref", tr_ ? "m" : "rad");
    for (int i = 0; i < nt; i++) v[i] = r->q[i * nc + c], w[i] = r->q_ref[i * nc + c];
  }
#undef COL
  if (results_series_set(R, j, (size_t)nt, r->t, ncol, names, groups, units, data) < 0) goto oom;
  if (job_checks(R, j, r) < 0) goto oom;
  if (results_analyse_job(R, j, err) < 0) {
    results_free(R);
    return hl_error_prefix(err, "analyses: ");
  }
  j->kept = x->converged;
  *out = R;
  return 0;
oom:
  results_free(R);
  return hl_error(err, HL_ERR_NOMEM, "out of memory building the job's results");
}

int track_run_job_results(const JobCtx *x, Results **out, HlError *err) { return job_results(x, out, err); }

/* ---- the executor ------------------------------------------------------------------------- */
static int job_curve(const ResultsJob *j, const char *group, const char *name, Arena *a, AdaptCurve *c);

/* ---- the mesh check: the kept solution re-solved on 2N, warm-started (docs/RESULTS.md) ------ */
/* Default of a condition's check.mesh: on (the warm-started 2N re-solve costs about half an N
 * solve on the default study, docs/PERFORMANCE.md "Mesh check"); the least iteration cap of the
 * re-solve. */
enum { TRACK_RUN_MESH_CHECK = 1, TRACK_RUN_MESH_MIN_ITER = 100 };

static long joint_of(const Results *R, const char *name) {
  for (size_t k = 0; k < R->njoints; k++)
    if (!strcmp(R->joint_names[k], name)) return (long)k;
  return -1;
}

/* The quadriceps stimulus S = integral (F - F0)+ over the job's analysis window (NaN: none). */
double track_run_job_stimulus(const ResultsJob *j, const char *group, const char *name, double f0) {
  Arena a;
  arena_init(&a);
  AdaptCurve c;
  int k = job_curve(j, group, name, &a, &c);
  double S = k > 0 ? adapt_curve_stimulus(&c, f0) : NAN;
  arena_free(&a);
  return S;
}

static double job_stimulus(const ResultsJob *j, double f0) {
  return track_run_job_stimulus(j, "adapt", "quadriceps_normalised", f0);
}

/* F0 of the plan's first adaptation block (the default when it has none). */
double track_run_plan_threshold(const HlPlan *p) {
  AdaptParams ap;
  adapt_params_default(&ap);
  if (p->nadaptations) {
    Arena a;
    arena_init(&a);
    AdaptCalibSetup cs;
    adapt_calib_default(&cs);
    int cal;
    HlError ae;
    double f0 = ap.threshold;
    if (adapt_study_params(&p->adaptations[0], &a, &ap, &cs, &cal, &ae) == 0) f0 = ap.threshold;
    arena_free(&a);
    return f0;
  }
  return ap.threshold;
}

/* Re-solves the spec on twice its mesh from r's solution and puts into R's job the relative
 * change of the knee JRF peak and impulse, the quadriceps peak and the repetitions (under the
 * anchored assumption the repetitions are sigma* / S, so their change is S_N / S_2N - 1). A 2N
 * solve that does not converge is one finding with value NaN. */
static int mesh_check(const JobCtx *x, const TrackSpec *s, const RunJob *job, Results *R, HlError *err) {
  TrackSpec s2 = *s; /* borrowed arrays; s2 is not freed */
  s2.solver.N = 2 * s->solver.N;
  s2.solver.warm = x->r;
  /* a bounded cost: the N solve's iterations, at least TRACK_RUN_MESH_MIN_ITER (the warm start
   * with the exact Hessian took 20-80 on the default study, docs/PERFORMANCE.md "Mesh check";
   * one that needs more has found no nearby optimum, and the finding says the mesh was not
   * checked) */
  int cap = x->r->iters[x->r->guess];
  s2.solver.max_iter = cap < TRACK_RUN_MESH_MIN_ITER ? TRACK_RUN_MESH_MIN_ITER : cap < s->solver.max_iter ? cap : s->solver.max_iter;
  NlpOption extra[TRACK_RUN_MAX_OPTIONS];
  int nextra = 0;
  char path[4200];
  snprintf(path, sizeof path, "%s/ipopt_2n.txt", job->out_dir);
  for (int i = 0; i < s->solver.n_ipopt_options && nextra < TRACK_RUN_MAX_OPTIONS - 1; i++) {
    extra[nextra] = s->solver.ipopt_options[i];
    if (!strcmp(extra[nextra].key, "output_file")) extra[nextra].value = path;
    nextra++;
  }
  s2.solver.ipopt_options = extra, s2.solver.n_ipopt_options = nextra;
  TrackResult r2;
  HlError e2 = {0};
  int rc = track_solve(&s2, &r2, &e2);
  ResultsJob *j = &R->jobs[0];
  ResultsFinding f[4];
  size_t nf = 0;
  char what[200];
  if (rc < 0) return hl_error(err, e2.code, "mesh check: %s", e2.msg);
  if (rc != 0) {
    snprintf(what, sizeof what, "the %d-interval re-solve (IPOPT status %d: %.100s)", s2.solver.N, r2.ipopt_status[r2.guess],
             r2.ipopt_message[r2.guess]);
    f[nf++] = (ResultsFinding){what, "", -1, s2.solver.N, NAN, NAN, NAN, 1};
  } else {
    JobCtx x2 = *x;
    x2.r = &r2;
    Results *R2 = NULL;
    if ((rc = job_results(&x2, &R2, err)) < 0) {
      track_result_free(&r2);
      return rc;
    }
    const ResultsJob *j2 = &R2->jobs[0];
    long kn = joint_of(R, "knee");
    double f0 = track_run_plan_threshold(x->p);
    double v1[4] = {kn >= 0 ? j->joints[kn].jrf.peak : NAN, kn >= 0 ? j->joints[kn].jrf.impulse : NAN,
                    R->nmuscles ? j->quads[R->nmuscles].peak : NAN, job_stimulus(j, f0)};
    double v2[4] = {kn >= 0 ? j2->joints[kn].jrf.peak : NAN, kn >= 0 ? j2->joints[kn].jrf.impulse : NAN,
                    R->nmuscles ? j2->quads[R->nmuscles].peak : NAN, job_stimulus(j2, f0)};
    static const char *const name[4] = {"knee JRF peak", "knee JRF impulse", "quadriceps peak", "repetitions"};
    for (int i = 0; i < 4; i++) {
      if (!isfinite(v1[i]) || !isfinite(v2[i])) continue;
      /* no supra-threshold stimulus on either mesh: no repetitions count on either, nothing changes */
      double ch = i == 3 ? (v2[i] > 0 ? v1[i] / v2[i] - 1 : v1[i] > 0 ? INFINITY : 0) : (v2[i] - v1[i]) / fmax(fabs(v1[i]), 1e-12);
      /* t0, t1: the N and 2N values (repetitions: the stimuli S, s) */
      f[nf++] = (ResultsFinding){name[i], i == 3 ? "stimulus" : "", -1, s2.solver.N, v1[i], v2[i], ch, 0};
    }
    results_free(R2);
  }
  j->check.mesh_seconds = r2.cpu_s[r2.guess]; /* IPOPT solve, CPU s (the 2N build not counted) */
  track_result_free(&r2);
  if (results_findings_set(R, &j->check.mesh, &j->check.nmesh, f, nf) < 0) return hl_error(err, HL_ERR_NOMEM, "out of memory");
  return results_check_light(R, j) < 0 ? hl_error(err, HL_ERR_NOMEM, "out of memory") : 0;
}

/* The job's messages go to err: the runner keeps them as one line (run.h, RunJobFn), an error
 * located in the study as "file:line:col: message". */

/* The place of a plan item (its block in the study file). */
static HlLoc study_loc(const HlPlan *p, HlLoc at) {
  return (HlLoc){p->file, at.line, at.col};
}

/* A setting's error e placed where the field was written (at, else the condition's block). */
static void located_error(HlError *e, const HlLoc *at, const HlCondition *cond, const HlPlan *p) {
  HlLoc l = at ? *at : cond->loc;
  if (!l.file || !l.file[0]) l.file = p->file;
  hl_error_locate(e, l);
}

/* Where the subject's muscle_strength field was written (the subject's own place if unknown). */
static const HlLoc *strength_loc(const HlSubject *sub) {
  const HlLoc *at = plan_field_loc(sub->fields, "muscle_strength");
  return at ? at : &sub->loc;
}

static RunStatus track_job(const RunJob *job, RunProgressFn progress, void *pud, RunStats *st, HlError *err,
                           void *ud) {
  (void)ud;
  const HlPlan *p = job->plan;
  const HlJob *hj = job->job;
  RunStatus rc = RUN_ERROR;
  OsimModel *m = NULL;
  TrialsSet *ts = NULL;
  OsimExternalLoads *loads = NULL;
  Results *R = NULL;
  TrackSpec s;
  TrackResult r;
  int have_spec = 0, have_res = 0;
  char path[4200];
  const HlSubject *sub = hj->subject >= 0 && (size_t)hj->subject < p->nsubjects ? &p->subjects[hj->subject] : NULL;
  const HlModel *hm = sub && sub->model >= 0 ? &p->models[sub->model] : NULL;
  const HlProblem *pr = &p->problems[hj->problem];
  const HlCondition *cond = &p->conditions[hj->condition];
  const HlTrial *trial = &p->trials[hj->trial];
  if (!hm || !hm->resolved) {
    hl_error(err, HL_ERR_INPUT, "job %s: the subject has no model (give it `model = osim(\"...\")`)", hj->key);
    goto done;
  }
  HlError oe; /* the model's and the loads' errors travel without their place, as before */
  if (osim_read_file(hm->resolved, &m, &oe)) {
    hl_error(err, oe.code, "%s", oe.msg);
    goto done;
  }
  /* a marker trial's IK goes into the job's folder: cached with the job (its key hashes the
   * .trc, the model and the IK setup) */
  int dst = trials_load_one_in(p, (size_t)hj->trial, hj->subject, job->out_dir, &ts);
  if (dst || ts->e[0].state != TRIALS_LOADED) {
    if (ts) *err = ts->e[0].err;
    else hl_error(err, HL_ERR_NOMEM, "out of memory loading the trial");
    goto done;
  }
  const DataTrial *tr = ts->e[0].data;
  if (track_spec_defaults(&s, m, tr, err)) {
    goto done;
  }
  have_spec = 1;
  int hl = trials_condition_file(p, (size_t)hj->trial, "external_loads", path, sizeof path);
  if (hl < 0) {
    hl_error_at(err, HL_ERR_INPUT, study_loc(p, cond->loc),
                "condition '%s': external_loads must be a file name (an OpenSim ExternalLoads .xml)", cond->name);
    goto done;
  }
  if (hl > 0) {
    if (osim_loads_read_file(path, &loads, &oe)) {
      hl_error(err, oe.code, "%s", oe.msg);
      goto done;
    }
    if (track_spec_set_loads(&s, loads, err)) {
      goto done;
    }
  }
  /* run settings of the condition (the problem block's fields are track_spec_from_plan's) */
  const HlPVal *mus = plan_field(cond->fields, "muscles");
  int use_muscles = m->nmuscles > 0 && !(mus && mus->kind == HL_PV_BOOL && !mus->boolean);
  int samples;
  if (plan_read_samples(cond->name, plan_field_path(cond->fields, "surrogate.samples"), &samples, err)) {
    located_error(err, plan_field_loc(cond->fields, "surrogate.samples"), cond, p);
    goto done;
  }
  if (use_muscles && track_spec_add_muscles(&s, samples, err)) {
    goto done;
  }
  HlError se;
  if (use_muscles && !isnan(sub->specific_tension) &&
      track_spec_strength_by_volume(&s, sub->height, sub->mass, sub->specific_tension, &se)) {
    const HlLoc *at = strength_loc(sub);
    hl_error_at(err, se.code, (HlLoc){at->file ? at->file : p->file, at->line, at->col},
                "subject '%s': muscle_strength = by_volume(...): %s", sub->name, se.msg);
    goto done;
  }
  if (track_spec_from_plan(&s, p, hj->problem, hj->condition, err)) {
    goto done;
  }
  PlanWindow win;
  if (plan_read_window(cond->name, plan_field(cond->fields, "window"), &win, err)) {
    located_error(err, plan_field_loc(cond->fields, "window"), cond, p);
    goto done;
  }
  if (win.kind == PLAN_WINDOW_CYCLE) {
    if (!(tr->summary.analysis0 < tr->summary.analysis1)) {
      hl_error_at(err, HL_ERR_INPUT, study_loc(p, cond->loc),
                  "condition '%s': window = \"cycle\": expected \"cycle\" (touchdown to touchdown, for a trial "
                  "with a crop rule) or [start, end]", cond->name);
      goto done;
    }
    s.t0 = tr->summary.analysis0, s.t1 = tr->summary.analysis1;
  } else if (win.kind == PLAN_WINDOW_SPAN) {
    s.t0 = win.t0, s.t1 = win.t1;
  }
  if (!strcmp(hj->guess, "data_informed")) s.solver.guesses = TRACK_GUESS_DATA;
  else if (!strcmp(hj->guess, "zero")) s.solver.guesses = TRACK_GUESS_ZERO;
  else {
    hl_error_at(err, HL_ERR_INPUT, study_loc(p, pr->loc),
                "problem '%s': unknown guess '%s' (expected \"data_informed\" or \"zero\")", pr->name, hj->guess);
    goto done;
  }
  /* IPOPT's iteration table goes to the job's ipopt.txt (for the curious), never to stdout. */
  Tap tap = {progress, pud, {-1, NAN, NAN}};
  snprintf(path, sizeof path, "%s/ipopt.txt", job->out_dir);
  NlpOption extra[TRACK_RUN_MAX_OPTIONS];
  int nextra = 0;
  for (int i = 0; i < s.solver.n_ipopt_options && nextra < TRACK_RUN_MAX_OPTIONS - 2; i++) extra[nextra++] = s.solver.ipopt_options[i];
  extra[nextra++] = (NlpOption){"output_file", path};
  extra[nextra++] = (NlpOption){"file_print_level", "5"};
  s.solver.ipopt_options = extra, s.solver.n_ipopt_options = nextra;
  s.solver.progress = tap_iteration, s.solver.progress_ud = &tap;
  int trc = track_solve(&s, &r, err);
  if (trc < 0) {
    goto done;
  }
  have_res = 1;
  int g = r.guess;
  st->iterations = r.iters[g];
  st->objective = r.obj[g];
  st->inf_pr = tap.last.inf_pr;
  snprintf(st->solver_status, sizeof st->solver_status, "%s", nlp_status_name(r.nlp_status[g]));
  const char *side = trial->crop.foot && !strcmp(trial->crop.foot, "left") ? "_l" : "_r";
  JobCtx x = {p, hj, m, tr, &s, &r, trc == 0, sub->mass > 0 ? sub->mass : tr->body_weight / G_EARTH, side, &ts->e[0].ik};
  if (job_results(&x, &R, err) || write_stos(m, &s, &r, job->out_dir, err) || track_write_opensim(&s, &r, job->out_dir, err)) {
    goto done;
  }
  int want_mesh;
  if (plan_read_check_mesh(cond->name, plan_field_path(cond->fields, "check.mesh"), TRACK_RUN_MESH_CHECK, &want_mesh, err)) {
    located_error(err, plan_field_loc(cond->fields, "check.mesh"), cond, p);
    goto done;
  }
  if (want_mesh && trc == 0 && mesh_check(&x, &s, job, R, err) < 0) {
    goto done;
  }
  PlanSensitivity sens; /* check.sensitivity: the re-solves with the assumptions changed (run_sens.c) */
  const char *sfield;
  if (plan_read_check_sensitivity(cond->name, plan_field_path(cond->fields, "check.sensitivity"), &sens, &sfield, err)) {
    located_error(err, plan_field_loc(cond->fields, sfield), cond, p);
    goto done;
  }
  if (sens.on && trc == 0 && track_sens_job(&x, &s, job, &sens, R, err) < 0) {
    goto done;
  }
  snprintf(path, sizeof path, "%s/series.sto", job->out_dir);
  R->jobs[0].sto = "series.sto";
  if (results_write_sto(&R->jobs[0], path, err) < 0) {
    goto done;
  }
  snprintf(path, sizeof path, "%s/" TRACK_RUN_RECORD, job->out_dir);
  if (results_write_json(R, path, err) < 0) {
    goto done;
  }
  if (trc == 0) {
    rc = RUN_OK;
    hl_error(err, HL_OK, "converged in %d iterations, cost %.6g", r.iters[g], r.obj[g]);
  } else {
    rc = RUN_FAILED;
    hl_error(err, HL_ERR_SOLVER, "%s", r.message);
  }
done:
  results_free(R);
  if (have_res) track_result_free(&r);
  if (have_spec) track_spec_free(&s);
  osim_loads_free(loads);
  trials_free(ts);
  osim_free(m);
  return rc;
}

const RunExecutor *run_track_executor(void) {
  static const RunExecutor ex = {"track", TRACK_RUN_VERSION, track_job, NULL};
  return &ex;
}

/* ---- the study's results from the cache ----------------------------------------------------- */
/* Copies job sj of src into r under the plan's labels; series file relative to results.json. */
static int copy_job(Results *r, const ResultsJob *sj, const char *sto, HlError *err) {
  ResultsJob *j = results_job_add(r, sj->subject, sj->condition, sj->trial, sj->guess);
  if (!j) goto oom;
  j->status = sj->status;
  j->ipopt_status = sj->ipopt_status;
  j->ipopt_message = results_strdup(r, sj->ipopt_message);
  j->iterations = sj->iterations;
  j->solve_time = sj->solve_time;
  j->message = results_strdup(r, sj->message);
  j->cost = sj->cost;
  j->body_mass = sj->body_mass;
  j->t0 = sj->t0, j->t1 = sj->t1;
  j->sto = results_strdup(r, sto);
  j->marker_errors = sj->marker_errors;
  if (sj->marker_errors.present && !(j->marker_errors.max_marker = results_strdup(r, sj->marker_errors.max_marker)))
    goto oom;
  const ResultsSeries *s = &sj->series;
  if (!j->ipopt_message || !j->message || !j->sto || results_terms_set(r, j, sj->terms, sj->nterms) < 0 ||
      results_touchdowns_set(r, j, sj->touchdowns, sj->ntouchdowns) < 0 ||
      results_tracking_set(r, j, sj->tracking, sj->ntracking) < 0 ||
      results_reserves_set(r, j, sj->reserves, sj->nreserves) < 0 ||
      (s->nrows && results_series_set(r, j, s->nrows, s->time, s->ncols, s->names, s->groups, s->units, s->data) < 0) ||
      results_checks_copy(r, j, &sj->check) < 0)
    goto oom;
  if (j->series.nrows >= 2 && j->t0 < j->t1) {
    int st = results_analyse_job(r, j, err);
    if (st < 0) return st;
  }
  return 0;
oom:
  return hl_error(err, HL_ERR_NOMEM, "out of memory collecting the results");
}

/* Gravity as a fraction of Earth's, with a vertical support force counted as reduced gravity
 * (the BWSS emulation: g_eff = g - F / m). The condition's gravity as written: 0 g0 is 0. */
static double effective_gravity(const HlPlan *p, const HlCondition *c) {
  double g = c->gravity, mass = p->nsubjects ? p->subjects[0].mass : 0;
  if (c->support.kind == HL_SUPPORT_VERTICAL_FORCE && mass > 0) g -= c->support.force / mass;
  return g / 9.80665;
}

/* The normalised quadriceps force of job j over its analysis window (the series column group,
 * name) as an AdaptCurve (ends interpolated; arrays from a): 1; 0 when the job has no such
 * column; HL_ERR_NOMEM. */
static int job_curve(const ResultsJob *j, const char *group, const char *name, Arena *a, AdaptCurve *c) {
  const ResultsSeries *s = &j->series;
  long col = results_series_find(s, group, name);
  if (col < 0 || s->nrows < 2 || !(j->t0 < j->t1)) return 0;
  const double *f = s->data + (size_t)col * s->nrows;
  double *t = arena_calloc(a, s->nrows + 2, sizeof *t), *v = arena_calloc(a, s->nrows + 2, sizeof *v);
  if (!t || !v) return HL_ERR_NOMEM;
  size_t n = 0;
  for (size_t i = 0; i + 1 < s->nrows; i++) {
    double ta = s->time[i], tb = s->time[i + 1];
    if (tb < j->t0 || ta > j->t1) continue;
    if (n == 0) { /* first sample: the window's start */
      double t0 = fmax(ta, j->t0);
      t[n] = t0, v[n++] = f[i] + (f[i + 1] - f[i]) * (t0 - ta) / (tb - ta);
    }
    double t1 = fmin(tb, j->t1);
    if (t1 > t[n - 1]) t[n] = t1, v[n++] = f[i] + (f[i + 1] - f[i]) * (t1 - ta) / (tb - ta);
  }
  if (n < 2) return 0;
  *c = (AdaptCurve){t, v, n};
  return 1;
}

/* The prescription of each condition from the plan's (first) adaptation block: the block's
 * parameters (adapt_study_params), calibrated when the block asks for it (anchored on the
 * conditions at 1 g, docs/FORMULATION.md 8.4), then adapt_prescribe over the kept, converged jobs'
 * quadriceps curves (one repetition = one analysis window, TD to TD). A condition without
 * curves gets none. With another column than the nominal one (the sensitivity re-solves'), a
 * condition one of whose kept jobs lacks it gets none, and so does every condition when an
 * anchor job lacks it. note receives why a step was skipped ("" when none). Returns 1 when the
 * parameters were settled (*ap_out set), 0 when a step before was skipped, HL_ERR_NOMEM. */
int track_run_prescribe_with(const HlPlan *p, const Results *r, const char *group, const char *name, double f0_factor,
                             AdaptParams *ap_out, AdaptPrescription *rx, int *has, char *note, size_t cap) {
  note[0] = 0;
  size_t nc = r->nconditions;
  for (size_t c = 0; c < nc; c++) has[c] = 0;
  if (!p->nadaptations) return 0;
  const HlAdaptation *blk = &p->adaptations[0];
  AdaptParams ap;
  adapt_params_default(&ap);
  AdaptCalibSetup cs;
  adapt_calib_default(&cs);
  int calibrate = 1, rc = 0, anchor_missing = 0;
  Arena a;
  arena_init(&a);
  AdaptCurve *cv = arena_calloc(&a, r->njobs + 1, sizeof *cv), *anchor = arena_calloc(&a, r->njobs + 1, sizeof *anchor);
  size_t *first = arena_calloc(&a, nc + 1, sizeof *first), *count = arena_calloc(&a, nc + 1, sizeof *count);
  int *missing = arena_calloc(&a, nc + 1, sizeof *missing);
  if (!cv || !anchor || !first || !count || !missing) { rc = HL_ERR_NOMEM; goto done; }
  HlError ae = {0}; /* the adaptation library's reason, copied into the note */
  if (adapt_study_params(blk, &a, &ap, &cs, &calibrate, &ae) < 0) {
    if (ae.file[0]) snprintf(note, cap, "%.300s:%d:%d: %.639s", ae.file, ae.line, ae.col, ae.msg);
    else snprintf(note, cap, "%s", ae.msg);
    goto done;
  }
  ap.threshold *= f0_factor;
  size_t ncv = 0, nanchor = 0;
  for (size_t c = 0; c < nc; c++) {
    first[c] = ncv;
    int at_1g = fabs(r->conditions[c].gravity - 1) < 1e-3;
    for (size_t i = 0; i < r->njobs; i++) {
      const ResultsJob *j = &r->jobs[i];
      if (!j->kept || j->status != RESULTS_JOB_CONVERGED || strcmp(j->condition, r->conditions[c].name)) continue;
      int k = job_curve(j, group, name, &a, &cv[ncv]);
      if (k < 0) { rc = HL_ERR_NOMEM; goto done; }
      if (k) {
        if (at_1g) anchor[nanchor++] = cv[ncv];
        ncv++;
      } else if (results_series_find(&j->series, "adapt", "quadriceps_normalised") >= 0) {
        missing[c] = 1; /* a curve of the nominal solution, none of this one */
        anchor_missing |= at_1g;
      }
    }
    count[c] = ncv - first[c];
  }
  if (!ncv) {
    snprintf(note, cap, "adaptation '%s': no kept job has a quadriceps force curve; no prescription", blk->name);
    goto done;
  }
  if (calibrate) {
    if (cs.stimulus == ADAPT_STIM_ANCHORED) {
      if (!nanchor || anchor_missing) {
        snprintf(note, cap, "adaptation '%s': the calibration is anchored on 1 g hops, and no 1 g condition has a kept "
                 "job%s; no prescription", blk->name, anchor_missing ? " with this curve" : "");
        goto done;
      }
      cs.anchor_hops = anchor, cs.n_anchor_hops = nanchor;
    }
    AdaptCalibResult cr;
    AdaptParams fitted;
    int st = adapt_calibrate(&ap, &cs, &cr, &fitted, &ae);
    if (st < 0) {
      snprintf(note, cap, "adaptation '%s': calibration failed: %.639s; no prescription", blk->name, ae.msg);
      goto done;
    }
    ap = fitted;
  }
  for (size_t c = 0; c < nc; c++) {
    if (!count[c] || missing[c]) continue;
    int st = adapt_prescribe(&ap, cv + first[c], count[c], &rx[c], NULL, &ae);
    if (st < 0) {
      snprintf(note, cap, "adaptation '%s', condition '%s': %.639s", blk->name, r->conditions[c].name, ae.msg);
      continue;
    }
    has[c] = 1;
  }
  *ap_out = ap;
  const AdaptLaw *law = adapt_law_find(ap.law); /* ap.law lives in the arena freed below */
  ap_out->law = law ? law->name : "wisdom2015";
  rc = 1;
done:
  arena_free(&a);
  return rc;
}

/* The nominal prescription into r (track_run_prescribe_with on the solutions' own curves) and
 * the band over the assumptions when the study ran the sensitivity. e receives why a step was
 * skipped (a note: its code stays HL_OK; "" when none); HL_ERR_NOMEM when out of memory. */
static int prescribe(const HlPlan *p, Results *r, HlError *e) {
  hl_error_clear(e);
  if (!p->nadaptations) return 0;
  AdaptParams ap;
  AdaptPrescription *rx = hl_calloc(r->nconditions + 1, sizeof *rx);
  int *has = hl_calloc(r->nconditions + 1, sizeof *has);
  int got = !rx || !has ? HL_ERR_NOMEM
                        : track_run_prescribe_with(p, r, "adapt", "quadriceps_normalised", 1, &ap, rx, has, e->msg,
                                                   sizeof e->msg);
  int rc = got < 0 ? got : 0, any = 0;
  for (size_t c = 0; got > 0 && c < r->nconditions; c++)
    if (has[c]) r->conditions[c].rx = rx[c], r->conditions[c].has_prescription = 1, any = 1;
  hl_free(rx), hl_free(has);
  if (got > 0) {
    r->adapt = ap;
    r->adapt.law = results_strdup(r, ap.law ? ap.law : "wisdom2015");
    if (!r->adapt.law) rc = HL_ERR_NOMEM;
  }
  if (rc == 0 && any) { /* the band's note only when the nominal had none */
    char more[sizeof e->msg];
    rc = track_sens_band(p, r, more, sizeof more);
    if (!e->msg[0] && more[0]) snprintf(e->msg, sizeof e->msg, "%s", more);
  }
  if (rc == HL_ERR_NOMEM) return hl_error(e, HL_ERR_NOMEM, "out of memory computing the prescription");
  return HL_OK;
}

static const char *study_stem(const char *file, char *buf, size_t cap) {
  const char *b = strrchr(file, '/');
  b = b ? b + 1 : file;
  snprintf(buf, cap, "%s", b);
  char *dot = strrchr(buf, '.');
  if (dot && !strcmp(dot, ".study")) *dot = 0;
  return buf;
}

int track_run_check_subjects(const HlPlan *p, FILE *out) {
  int warnings = 0;
  for (size_t i = 0; i < p->nsubjects; i++) {
    const HlSubject *sub = &p->subjects[i];
    const HlModel *hm = sub->model >= 0 && (size_t)sub->model < p->nmodels ? &p->models[sub->model] : NULL;
    if (isnan(sub->specific_tension) || !hm || !hm->resolved) continue;
    OsimModel *m = NULL;
    HlError oe;
    if (osim_read_file(hm->resolved, &m, &oe)) continue; /* the jobs report an unreadable model */
    int bad = 0;
    char names[256] = "";
    size_t len = 0;
    for (int k = 0; k < m->nmuscles; k++) {
      if (muscle_volume_group(m->muscles[k].name) >= 0) continue;
      if (bad++ < 4 && len < sizeof names - 1)
        len += (size_t)snprintf(names + len, sizeof names - len, "%s%s", len ? ", " : "", m->muscles[k].name);
    }
    if (bad) {
      const HlLoc *at = strength_loc(sub);
      fprintf(out, "%s:%d:%d: warning: subject '%s': muscle_strength = by_volume(...): %d of the %d muscles of %s have no "
                   "Handsfield volume fraction (%s%s); a job that tracks one of them fails (Rajagopal-style names are "
                   "needed, e.g. recfem_r, vaslat_r)\n",
              at->file ? at->file : p->file, at->line, at->col, sub->name, bad, m->nmuscles, hm->resolved, names,
              bad > 4 ? ", ..." : "");
      warnings++;
    }
    osim_free(m);
  }
  return warnings;
}

int track_run_collect(const HlPlan *p, const char *out_dir, Results **out, HlError *err) {
  *out = NULL;
  hl_error_clear(err);
  const RunExecutor *ex = run_track_executor();
  char stem[256];
  Results *r = results_new(study_stem(p->file ? p->file : "study", stem, sizeof stem));
  if (!r) return hl_error(err, HL_ERR_NOMEM, "out of memory");
  r->version = results_strdup(r, HYPOLOAD_VERSION);
  int named = 0, rc = 0;
  for (size_t c = 0; c < p->nconditions; c++)
    if (!results_condition_get(r, p->conditions[c].name, effective_gravity(p, &p->conditions[c]))) goto oom;
  for (size_t i = 0; i < p->njobs; i++) {
    const HlJob *hj = &p->jobs[i];
    const char *sname = hj->subject >= 0 ? p->subjects[hj->subject].name : "";
    const char *cname = p->conditions[hj->condition].name, *tname = p->trials[hj->trial].name;
    char hash[65], path[4400];
    size_t len;
    HlError de;
    char *desc = run_job_describe(p, i, ex, hash, &len, &de);
    Results *one = NULL;
    if (desc) {
      hl_free(desc);
      snprintf(path, sizeof path, "%s/cache/%s/" TRACK_RUN_RECORD, out_dir, hash);
      int st = access(path, F_OK) == 0 ? results_read_json(path, &one, err) : HL_OK;
      if (st < 0) {
        rc = st;
        break;
      }
    }
    if (one && one->njobs == 1) {
      if (!named) {
        named = 1;
        if (results_set_joints(r, one->joint_names, one->njoints) < 0 ||
            results_set_muscles(r, one->muscle_names, one->nmuscles) < 0)
          goto oom;
      }
      ResultsJob sj = one->jobs[0];
      sj.subject = sname, sj.condition = cname, sj.trial = tname, sj.guess = hj->guess;
      snprintf(path, sizeof path, "cache/%s/%s", hash, one->jobs[0].sto && *one->jobs[0].sto ? one->jobs[0].sto : "series.sto");
      rc = copy_job(r, &sj, path, err);
    } else {
      ResultsJob *j = results_job_add(r, sname, cname, tname, hj->guess);
      if (!j) goto oom;
      j->status = RESULTS_JOB_NOT_RUN;
      j->ipopt_message = results_strdup(r, "not run");
      j->message = results_strdup(r, desc ? "no result in the cache (not run yet, or it could not run)" : de.msg);
      j->body_mass = hj->subject >= 0 ? p->subjects[hj->subject].mass : NAN;
      j->cost = NAN, j->solve_time = NAN, j->t0 = j->t1 = NAN;
      j->iterations = -1;
      if (!j->message || !j->ipopt_message) goto oom;
    }
    results_free(one);
    if (rc) break;
  }
  if (rc) {
    results_free(r);
    return rc;
  }
  /* each scaled subject's scaling, from its stage (run_stage_scale pointed the plan there) */
  for (size_t si = 0; si < p->nsubjects; si++) {
    int mi = p->subjects[si].model;
    if (mi < 0 || !p->models[mi].scaling) continue;
    HlError se;
    int st = run_stage_scaling_read(p->models[mi].resolved, p->subjects[si].name, r, &se);
    if (st == HL_ERR_NOMEM) goto oom;
  }
  results_select_kept(r);
  if (results_summarise(r) < 0) goto oom;
  HlError note;
  if (prescribe(p, r, &note) == HL_ERR_NOMEM) goto oom;
  if (err) *err = note; /* code HL_OK; msg a note when a prescription step was skipped */
  *out = r;
  return HL_OK;
oom:
  results_free(r);
  return hl_error(err, HL_ERR_NOMEM, "out of memory collecting the results");
}

/* trials/<subject>_<condition>_<trial>_<guess>.sto for each kept job with a series. */
static int write_trials(const Results *r, const char *out, HlError *err) {
  char dir[4096];
  snprintf(dir, sizeof dir, "%s/trials", out);
  if (fs_mkdir_p(dir, 0777, NULL)) return hl_error(err, HL_ERR_IO, "%s: cannot create directory", dir);
  for (size_t i = 0; i < r->njobs; i++) {
    const ResultsJob *j = &r->jobs[i];
    if (!j->kept || j->series.nrows == 0 || j->series.ncols == 0) continue;
    char name[1024], path[5200];
    snprintf(name, sizeof name, "%s_%s_%s_%s.sto", j->subject, j->condition, j->trial, j->guess);
    for (char *c = name; *c; c++)
      if (*c == '/' || *c == ' ' || *c == '\\') *c = '_';
    snprintf(path, sizeof path, "%s/%s", dir, name);
    int st = results_write_sto(j, path, err);
    if (st < 0) return st;
  }
  return 0;
}

int track_run_report(const Results *r, const ReportOptions *o, int sto, const char *dir, HlError *err) {
  ReportOptions d;
  if (!o) report_options_default(&d), o = &d;
  int st = report_write(r, o, dir, err);
  if (st < 0) return st;
  return sto ? write_trials(r, dir, err) : HL_OK;
}

int track_run_publish(const Results *r, const char *out_dir, const char *report_dir, HlError *err) {
  char path[4200];
  snprintf(path, sizeof path, "%s/results.json", out_dir);
  int st = results_write_json(r, path, err);
  if (st < 0) return st;
  return track_run_report(r, NULL, 1, report_dir, err);
}
