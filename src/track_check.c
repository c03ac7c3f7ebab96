/* track_check.c: how far a kept solution can be trusted: variables on their bounds, the worst
 * constraint rows by name, and the dynamics re-integrated between mesh points (CVODES). */
#include "track_impl.h"

#include "hypoload/results.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

/* ---- constraint rows ------------------------------------------------------------------------ */

/* The path rows of one interval: dynamics ndyn, hill nm, activation 2 nm, contact, constraints, stance. */
static void row_layout(const Build *b, const OcpSolution *sol, OcpProblem *O, OcpLayout *L) {
  ocp_layout_init(L, sol->N, sol->d, ocp_nx(O), ocp_nu(O), ocp_np(O), 0, b->ndyn + 3 * b->nm + b->ncr + b->npc + b->nlock);
}

/* Name of row `at` (OcpPlace of the layout). named = 0 keeps the message's historical labels
 * for collocation and continuity rows ("collocation state 12"); 1 names the state. */
static void row_name(const Build *b, const OcpPlace *at, int named, char *buf, size_t len) {
  int n = b->ndyn, nm = b->nm, r = at->i; /* dynamics rows: one per coordinate but the coupled ones */
  if (at->kind == OCP_ROW_BOUNDARY) snprintf(buf, len, "periodicity %s", b->xname[b->bnd_state[at->i]]);
  else if (at->kind != OCP_ROW_PATH) {
    const char *what = at->kind == OCP_ROW_COLLOCATION ? "collocation" : "continuity";
    if (named) snprintf(buf, len, "%s %s", what, b->xname[at->i]);
    else snprintf(buf, len, "%s state %d", what, at->i);
  } else if (r < n) snprintf(buf, len, "dynamics %s", b->m->coords[b->dyn_coord[r]].name);
  else if (r < n + nm) snprintf(buf, len, "hill %s", b->m->muscles[b->s->muscles.index[r - n]].name);
  else if (r < n + 3 * nm) snprintf(buf, len, "activation%d %s", (r - n - nm) % 2 + 1, b->m->muscles[b->s->muscles.index[(r - n - nm) / 2]].name);
  else if (r < n + 3 * nm + b->ncr) snprintf(buf, len, "contact grf%d_%c", (r - n - 3 * nm) / 3, 'x' + (r - n - 3 * nm) % 3);
  else if (r < n + 3 * nm + b->ncr + b->npc) snprintf(buf, len, "problem constraint %d", r - n - 3 * nm - b->ncr);
  else snprintf(buf, len, "stance grf%d %s", (r - n - 3 * nm - b->ncr - b->npc) / 3,
                (const char *[]){"heel x", "heel y", "toe y"}[(r - n - 3 * nm - b->ncr - b->npc) % 3]);
}

int track_check_rows(const Build *b, OcpProblem *O, const OcpSolution *sol, int named, TrackFinding *out, int max) {
  int n = b->ndyn, nm = b->nm, nc = b->ncr + b->npc + b->nlock;
  OcpLayout L;
  row_layout(b, sol, O, &L);
  int nrow = ocp_layout_n_interval_rows(&L) + b->nbnd;
  if (!sol->nlp.g || nlp_m(ocp_nlp(O)) != nrow || max <= 0) return 0;
  double lb1[2], ub1[2];
  muscle_activation_constraint_bounds(lb1, ub1);
  const double *gl = nlp_gl(ocp_nlp(O)), *gu = nlp_gu(ocp_nlp(O));
  enum { MAXK = 16 };
  double top[MAXK] = {0};
  int row[MAXK], K = max < MAXK ? max : MAXK;
  for (int t = 0; t < K; t++) row[t] = -1;
  for (int i = 0; i < nrow; i++) {
    OcpPlace at;
    ocp_layout_row(&L, i, b->nbnd, &at);
    int r = at.i;
    double g = sol->nlp.g[i], v;
    if (at.kind != OCP_ROW_PATH) {
      v = fabs(g); /* periodicity, collocation, continuity */
    } else if (r >= n + nm && r < n + 3 * nm) {
      int q = (r - n - nm) % 2;
      v = fmax(fmax(lb1[q] - g, g - ub1[q]), 0);
    } else if (r >= n + 3 * nm + b->ncr && r < n + 3 * nm + nc) {
      v = fmax(fmax(gl[i] - g, g - gu[i]), 0); /* a problem block's or stance row */
    } else {
      v = fabs(g);
    }
    for (int t = 0; t < K; t++)
      if (v > top[t]) {
        for (int u = K - 1; u > t; u--) top[u] = top[u - 1], row[u] = row[u - 1];
        top[t] = v, row[t] = i;
        break;
      }
  }
  int cnt = 0;
  for (int t = 0; t < K && row[t] >= 0; t++, cnt++) {
    OcpPlace at;
    ocp_layout_row(&L, row[t], b->nbnd, &at);
    TrackFinding *f = &out[t];
    memset(f, 0, sizeof *f);
    row_name(b, &at, named, f->name, sizeof f->name);
    static const char *const kind[] = {"path", "collocation", "continuity", "periodicity"};
    int kd = at.kind == OCP_ROW_PATH ? 0 : at.kind == OCP_ROW_COLLOCATION ? 1 : at.kind == OCP_ROW_CONTINUITY ? 2 : 3;
    snprintf(f->where, sizeof f->where, "%s", kind[kd]);
    f->interval = at.kind == OCP_ROW_BOUNDARY ? sol->N - 1 : at.k;
    int pt = at.kind == OCP_ROW_BOUNDARY ? sol->N * sol->d
             : at.kind == OCP_ROW_COLLOCATION ? at.k * sol->d + at.j
             : at.kind == OCP_ROW_CONTINUITY ? (at.k + 1) * sol->d : at.k * sol->d;
    f->t0 = f->t1 = sol->t[pt];
    f->value = top[t];
    f->count = 1;
  }
  return cnt;
}

/* ---- bounds --------------------------------------------------------------------------------- */

/* 1 when bound `side` (0 lower, 1 upper) of state (kind 0) / control (1) / parameter (2) i is a
 * physical limit rather than an assumption (docs/RESULTS.md "Credibility checks"). */
static int physical_bound(const Build *b, int kind, int i, int side, double bound) {
  if (kind == 0) {
    if (b->nm && i >= b->xa && i < b->xa + b->nm) return side == 0; /* a = 0: a muscle at rest */
    if (b->nm && i >= b->xf && i < b->xf + b->nm) return side == 0; /* no tendon force */
    return 0;
  }
  if (kind == 1) {
    if (b->nm && i >= b->uda && i < b->uda + b->nm) return 1;        /* the activation time constants */
    if (b->ncop && i >= b->ucop && i < b->ucop + b->ncop) return 1;  /* the CoP at the heel or the toe */
    int g0 = b->n + b->na;
    if (b->ngc && i >= g0 && i < g0 + b->ngc && bound == 0) return 1; /* no pull, or no force in flight */
  }
  return 0;
}

static void var_name(const Build *b, int kind, int i, char *buf, size_t len) {
  if (kind == 0) snprintf(buf, len, "%s", b->xname[i]);
  else if (kind == 1) snprintf(buf, len, "%s", b->uname[i]);
  else if (i == b->pk) snprintf(buf, len, "contact stiffness K");
  else if (i == b->pc) snprintf(buf, len, "contact dissipation c");
  else {
    for (int k = 0; k < b->ns; k++)
      if (b->s->contact.sphere[k].mirror < 0 && b->pcen[k] >= 0 && i >= b->pcen[k] && i < b->pcen[k] + 3) {
        int body = b->s->contact.sphere[k].body;
        snprintf(buf, len, "contact sphere %d centre %c (%s)", k + 1, 'x' + (i - b->pcen[k]),
                 body >= 0 && body < b->m->nbodies ? b->m->bodies[body].name : "?");
        return;
      }
    snprintf(buf, len, "contact parameter %d", i);
  }
}

typedef struct {
  long count;
  double t0, t1, bound;
} Hit;

static int cmp_find(const void *a, const void *b) {
  const TrackFinding *x = a, *y = b;
  if (x->warn != y->warn) return y->warn - x->warn;
  return x->count < y->count ? 1 : x->count > y->count ? -1 : 0;
}

static int check_bounds(const Build *b, OcpProblem *O, const OcpSolution *sol, TrackCheck *c, HlError *err) {
  NlpProblem *P = ocp_nlp(O);
  int nz = nlp_n(P), nx = b->nx, nu = b->nu, np = b->np, d = sol->d;
  const double *zl = nlp_zl(P), *zu = nlp_zu(P), *z = sol->nlp.z;
  if (!z) return 0;
  int nv = nx + nu + np;
  Hit *h = hl_calloc(2 * (size_t)nv + 1, sizeof *h);
  TrackFinding *all = hl_calloc(2 * (size_t)nv + 1, sizeof *all);
  if (!h || !all) {
    hl_free(h), hl_free(all);
    return hl_error(err, HL_ERR_NOMEM, "track: out of memory");
  }
  OcpLayout L;
  ocp_layout_init(&L, sol->N, d, nx, nu, np, 0, 0);
  for (int v = 0; v < nz; v++) {
    double lo = zl[v], hi = zu[v];
    int flo = lo > -NLP_INF, fhi = hi < NLP_INF;
    if ((!flo && !fhi) || (flo && fhi && hi - lo <= 1e-12 * fmax(1, fabs(lo)))) continue; /* free or fixed */
    double dl = flo ? (z[v] - lo) / (fhi ? hi - lo : fmax(1, fabs(lo))) : INFINITY;
    double du = fhi ? (hi - z[v]) / (flo ? hi - lo : fmax(1, fabs(hi))) : INFINITY;
    int side = dl <= du ? 0 : 1;
    if (fmin(dl, du) > RESULTS_CHECK_BOUND_MARGIN) continue;
    OcpPlace at;
    if (ocp_layout_var(&L, v, &at)) continue;
    if (at.kind == OCP_VAR_TF) continue;
    int kind = at.kind == OCP_VAR_X ? 0 : at.kind == OCP_VAR_U ? 1 : 2, slot;
    double t;
    if (kind == 0) slot = at.i, t = sol->t[at.k * d + at.j];
    else if (kind == 1) slot = nx + at.i, t = sol->t[at.k * d];
    else slot = nx + nu + at.i, t = sol->t0;
    /* the bound in the variable's own units: the solution's value and its scaled distance */
    double val = kind == 0 ? sol->x[(size_t)(at.k * d + at.j) * nx + at.i] : kind == 1 ? sol->u[(size_t)at.k * nu + at.i] : sol->p[at.i];
    double sz = z[v] != 0 ? val / z[v] : 1; /* the variable's scale factor (z = value / scale) */
    if (kind == 2 && z[v] == 0) sz = 1;
    double bound = (side ? hi : lo) * sz;
    if (kind == 2) bound = val; /* affine parameters: report the value, which sits on the bound */
    Hit *e = &h[2 * slot + side];
    if (!e->count) e->t0 = t, e->bound = bound;
    e->count += kind != 2, e->t1 = t; /* a static parameter counts no points */
    if (kind == 2) e->t0 = e->t1 = NAN, e->count = -1;
  }
  int na = 0;
  for (int s = 0; s < nv; s++)
    for (int side = 0; side < 2; side++) {
      Hit *e = &h[2 * s + side];
      if (!e->count) continue;
      if (e->count < 0) e->count = 0; /* a parameter */
      int kind = s < nx ? 0 : s < nx + nu ? 1 : 2, i = kind == 0 ? s : kind == 1 ? s - nx : s - nx - nu;
      TrackFinding *f = &all[na++];
      var_name(b, kind, i, f->name, sizeof f->name);
      snprintf(f->where, sizeof f->where, "%s", side ? "upper" : "lower");
      f->interval = -1;
      f->count = e->count, f->t0 = e->t0, f->t1 = e->t1, f->value = e->bound;
      f->warn = !physical_bound(b, kind, i, side, e->bound);
    }
  qsort(all, (size_t)na, sizeof *all, cmp_find);
  c->bounds_total = na;
  c->nbounds = na < TRACK_CHECK_MAX ? na : TRACK_CHECK_MAX;
  memcpy(c->bound, all, sizeof *all * (size_t)c->nbounds);
  hl_free(h), hl_free(all);
  return 0;
}

/* ---- re-integration --------------------------------------------------------------------------- */

static int check_integration(const Build *b, OcpProblem *O, const OcpSolution *sol, TrackCheck *c, HlError *err) {
  int nx = b->nx, n = b->n;
  double *dev = hl_calloc((size_t)nx + 1, sizeof(double));
  int *at = hl_calloc((size_t)nx + 1, sizeof(int));
  if (!dev || !at) {
    hl_free(dev), hl_free(at);
    return hl_error(err, HL_ERR_NOMEM, "track: out of memory");
  }
  int rc = ocp_verify_local(O, sol, dev, at);
  if (rc) {
    hl_error(err, rc, "track: re-integration: %s", ocp_error(O));
  } else {
    /* groups: rotations (rad), translations (m), speeds and every other state (relative to
     * the state's bound scale max(|lb|, |ub|)) */
    static const char *const unit[4] = {"rad", "m", "", ""};
    double worst[4] = {-1, -1, -1, -1};
    int wi[4] = {-1, -1, -1, -1};
    for (int i = 0; i < nx; i++) {
      int grp;
      double e = dev[i];
      if (i < n) grp = is_trans(b->m, i) ? 1 : 0;
      else {
        grp = i < 2 * n ? 2 : 3;
        double sc = fmax(fabs(b->xlb[i]), fabs(b->xub[i]));
        e /= isfinite(sc) && sc > 0 ? sc : 1;
      }
      if (e > worst[grp]) worst[grp] = e, wi[grp] = i;
    }
    c->ninteg = 0;
    for (int g = 0; g < 4; g++) {
      if (wi[g] < 0) continue;
      TrackFinding *f = &c->integ[c->ninteg++];
      memset(f, 0, sizeof *f);
      snprintf(f->name, sizeof f->name, "%s", b->xname[wi[g]]);
      snprintf(f->where, sizeof f->where, "%s", unit[g]);
      f->interval = at[wi[g]] / sol->d;
      f->t0 = f->t1 = sol->t[at[wi[g]]];
      f->value = worst[g];
      f->count = 1;
    }
  }
  hl_free(dev), hl_free(at);
  return rc;
}

int track_check(const Build *b, OcpProblem *O, const OcpSolution *sol, TrackResult *r, HlError *err) {
  TrackCheck *c = &r->check;
  memset(c, 0, sizeof *c);
  clock_t c0 = clock();
  c->nrows = track_check_rows(b, O, sol, 1, c->row, TRACK_CHECK_ROWS);
  int rc = check_bounds(b, O, sol, c, err);
  if (!rc) {
    rc = check_integration(b, O, sol, c, err);
    if (rc < 0 && rc != HL_ERR_NOMEM) { /* CVODES could not integrate: a finding, not a failed job */
      TrackFinding *f = &c->integ[0];
      memset(f, 0, sizeof *f);
      snprintf(f->name, sizeof f->name, "re-integration failed (%.70s)", err ? err->msg : "CVODES");
      f->value = INFINITY, f->t0 = f->t1 = sol->t0;
      c->ninteg = 1, rc = 0;
    }
  }
  c->done = rc == 0;
  c->cpu_s = (double)(clock() - c0) / CLOCKS_PER_SEC;
  return rc;
}
