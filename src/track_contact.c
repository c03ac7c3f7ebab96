/* track_contact.c: contact spheres and their parameters, and the stance lock's bounds
 * (prescribed contact phases and flight). */
#include "track_impl.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Spheres, their feet and the static parameters K, c, centres with bounds (OPEN 8) and the
 * initial values of 6.7. Order: K, c (TRACK_FREE_KC), then x, y, z of every sphere that
 * mirrors none (TRACK_FREE_CENTRES). */
int track_contact_init(Build *b, HlError *err) {
  const TrackSpec *s = b->s;
  const OsimModel *m = b->m;
  b->pk = b->pc = -1;
  if (s->grf_mode != TRACK_GRF_CONTACT) return 0;
  if (s->contact.nspheres < 1 || s->contact.nspheres > TRACK_MAX_SPHERES)
    return hl_error(err, HL_ERR_INPUT, "track: grf_mode contact needs 1..%d contact spheres, got %d", TRACK_MAX_SPHERES, s->contact.nspheres);
  if (!(s->contact.k_bounds[0] > 0 && s->contact.k_bounds[1] > s->contact.k_bounds[0] && s->contact.c_bounds[0] > 0 && s->contact.c_bounds[1] > s->contact.c_bounds[0]))
    return hl_error(err, HL_ERR_INPUT, "track: contact bounds K [%g, %g], c [%g, %g]: expected 0 < lower < upper", s->contact.k_bounds[0], s->contact.k_bounds[1], s->contact.c_bounds[0], s->contact.c_bounds[1]);
  if (!(s->contact.k >= s->contact.k_bounds[0] && s->contact.k <= s->contact.k_bounds[1] && s->contact.c >= s->contact.c_bounds[0] && s->contact.c <= s->contact.c_bounds[1]))
    return hl_error(err, HL_ERR_INPUT, "track: contact K = %g, c = %g outside their bounds", s->contact.k, s->contact.c);
  if (!(s->contact.centre_bound > 0)) return hl_error(err, HL_ERR_INPUT, "track: centre_bound %g must be > 0", s->contact.centre_bound);
  b->ns = s->contact.nspheres;
  b->ncr = 3 * s->ngrf;
  int np = 0;
  if (s->contact.free & TRACK_FREE_KC) b->pk = np++, b->pc = np++;
  for (int i = 0; i < b->ns; i++) {
    const TrackSphere *sp = &s->contact.sphere[i];
    if (sp->body < 1 || sp->body >= m->nbodies) return hl_error(err, HL_ERR_INPUT, "track: contact sphere %d: bad body %d", i, sp->body);
    if (!(sp->radius > 0) || !isfinite(sp->radius)) return hl_error(err, HL_ERR_INPUT, "track: contact sphere %d: radius %g must be > 0", i, sp->radius);
    for (int a = 0; a < 3; a++)
      if (!isfinite(sp->centre[a])) return hl_error(err, HL_ERR_INPUT, "track: contact sphere %d: centre is not finite", i);
    if (sp->mirror >= 0 && (sp->mirror >= b->ns || s->contact.sphere[sp->mirror].mirror >= 0))
      return hl_error(err, HL_ERR_INPUT, "track: contact sphere %d mirrors %d, which is not a sphere with its own centre", i, sp->mirror);
    b->pcen[i] = -1;
    if ((s->contact.free & TRACK_FREE_CENTRES) && sp->mirror < 0) b->pcen[i] = np, np += 3;
    /* its foot: the first GRF load on the sphere's body or an ancestor */
    b->foot[i] = -1;
    for (int k = 0; k < s->ngrf && b->foot[i] < 0; k++)
      if (track_in_subtree(m, sp->body, s->grf[k].body)) b->foot[i] = k;
  }
  b->np = np;
  b->plb = arena_calloc(&b->a, (size_t)np + 1, sizeof(double));
  b->pub = arena_calloc(&b->a, (size_t)np + 1, sizeof(double));
  b->p0 = arena_calloc(&b->a, (size_t)np + 1, sizeof(double));
  if (!b->plb || !b->pub || !b->p0) return hl_error(err, HL_ERR_NOMEM, "track: out of memory");
  if (b->pk >= 0) {
    b->plb[b->pk] = s->contact.k_bounds[0], b->pub[b->pk] = s->contact.k_bounds[1], b->p0[b->pk] = s->contact.k;
    b->plb[b->pc] = s->contact.c_bounds[0], b->pub[b->pc] = s->contact.c_bounds[1], b->p0[b->pc] = s->contact.c;
  }
  for (int i = 0; i < b->ns; i++)
    for (int a = 0; b->pcen[i] >= 0 && a < 3; a++) {
      double c = s->contact.sphere[i].centre[a];
      b->plb[b->pcen[i] + a] = c - s->contact.centre_bound, b->pub[b->pcen[i] + a] = c + s->contact.centre_bound, b->p0[b->pcen[i] + a] = c;
    }
  return 0;
}

/* The contact of every sphere at kinematics kin (level >= 1), K, c and centres from the
 * parameters p (NULL or fixed: the spec's values). */
void track_sphere_forces(const Build *b, SxGraph *g, const ModelKin *kin, const Sx *p, ContactOut *out) {
  const TrackSpec *s = b->s;
  Sx K = b->pk >= 0 ? p[b->pk] : sx_num(g, s->contact.k);
  Sx C = b->pc >= 0 ? p[b->pc] : sx_num(g, s->contact.c);
  for (int i = 0; i < b->ns; i++) {
    const TrackSphere *sp = &s->contact.sphere[i];
    int src = sp->mirror >= 0 ? sp->mirror : i;
    SxV3 cen = sx_v3_num(g, sp->centre[0], sp->centre[1], sp->centre[2]);
    if (b->pcen[src] >= 0) {
      const Sx *c = p + b->pcen[src];
      cen = sx_v3(c[0], c[1], sp->mirror >= 0 ? sx_neg(c[2]) : c[2]);
    }
    ContactSphere cs = {K, C, sx_num(g, sp->radius), cen};
    const ModelBodyKin *bk = &kin->body[sp->body];
    ContactBody cb = {bk->R, bk->o, bk->v, bk->w};
    contact_sphere(&s->contact.consts, &cs, &cb, &out[i]);
  }
}

/* The heel and toe sphere centres of every locked foot (4 per load: heel x, heel y, toe y,
 * toe x, ground frame) at kinematics kin, into e. */
void track_lock_points(const Build *b, SxGraph *g, const ModelKin *kin, Sx *e) {
  for (int k = 0; k < b->s->ngrf; k++) {
    if (b->lock[k][0] < 0) continue;
    SxV3 p[2];
    for (int h = 0; h < 2; h++) {
      const TrackSphere *sp = &b->s->contact.sphere[b->lock[k][h]];
      p[h] = model_station_pos(kin, sp->body, sx_v3_num(g, sp->centre[0], sp->centre[1], sp->centre[2]));
    }
    *e++ = p[0].x, *e++ = p[0].y, *e++ = p[1].y, *e++ = p[1].x;
  }
}

/* stance_lock: per GRF load the two spheres of its foot farthest apart (heel: lower body x);
 * the rows' data (reference positions) come from lockf at the reference kinematics. */
int track_lock_init(Build *b, HlError *err) {
  const TrackSpec *s = b->s;
  const OsimModel *m = b->m;
  b->nlock = 0, b->d_lock = -1;
  for (int k = 0; k < TRACK_MAX_LOADS; k++) b->lock[k][0] = b->lock[k][1] = b->cop_of[k] = b->lock_of[k] = -1;
  b->ncop = b->nlocked = 0;
  if (!s->stance.lock || (s->grf_mode != TRACK_GRF_CONTROL && s->grf_mode != TRACK_GRF_CONTACT)) return 0;
  if (!(s->stance.threshold >= 0)) return hl_error(err, HL_ERR_INPUT, "track: stance_threshold %g must be >= 0 N", s->stance.threshold);
  if (!(s->stance.flight_clearance >= 0) || !isfinite(s->stance.flight_clearance))
    return hl_error(err, HL_ERR_INPUT, "track: flight_clearance %g must be >= 0 m", s->stance.flight_clearance);
  if (s->stance.flight_margin < 0 || s->stance.flight_margin > s->solver.N)
    return hl_error(err, HL_ERR_INPUT, "track: flight_margin %d must be 0..%d intervals (the mesh)", s->stance.flight_margin, s->solver.N);
  for (int k = 0; k < s->ngrf; k++) {
    double best = 0;
    for (int i = 0; i < s->contact.nspheres; i++)
      for (int j = i + 1; j < s->contact.nspheres; j++) {
        const TrackSphere *a = &s->contact.sphere[i], *c = &s->contact.sphere[j];
        if (!track_in_subtree(m, a->body, s->grf[k].body) || !track_in_subtree(m, c->body, s->grf[k].body)) continue;
        double d = 0;
        for (int x = 0; x < 3; x++) d += (a->centre[x] - c->centre[x]) * (a->centre[x] - c->centre[x]);
        if (a->body != c->body) d += 1; /* heel and toe on two bodies: take them when there are */
        if (d > best) best = d, b->lock[k][0] = i, b->lock[k][1] = j;
      }
    if (b->lock[k][0] < 0)
      return hl_error(err, HL_ERR_INPUT, "track: stance_lock: GRF load %d (body '%s') has fewer than two contact spheres", k,
                     m->bodies[s->grf[k].body].name);
    /* the heel: the lower body x on one body; the sphere on the parent body across two (the
     * toe sits on the child, toes under calcn) */
    const TrackSphere *h = &s->contact.sphere[b->lock[k][0]], *t = &s->contact.sphere[b->lock[k][1]];
    if (h->body == t->body ? t->centre[0] < h->centre[0] : track_in_subtree(m, h->body, t->body)) {
      int i = b->lock[k][0];
      b->lock[k][0] = b->lock[k][1], b->lock[k][1] = i;
    }
    b->lock_of[k] = b->nlocked++;
    if (s->grf_mode == TRACK_GRF_CONTROL) b->cop_of[k] = b->ncop++; /* contact spheres: no CoP control */
    b->nlock += 3;
  }
  /* numeric positions at a state x (q only is read) */
  int no = 4 * b->nlocked;
  if (!no) return 0;
  SxGraph *g = sx_graph_new();
  Arena A;
  arena_init(&A);
  Sx *x = arena_calloc(&A, (size_t)b->nx + 1, sizeof(Sx)), *o = arena_calloc(&A, (size_t)no + 1, sizeof(Sx));
  ModelKin kin;
  HlError me;
  int rc = 0;
  if (!g || !x || !o) {
    rc = hl_error(err, HL_ERR_NOMEM, "track: out of memory");
  } else {
    sx_sym_vec(g, "x", (uint32_t)b->nx, x);
    if (model_kin(b->tree, g, x, NULL, NULL, &A, &kin, &me)) {
      rc = hl_error(err, HL_ERR_INPUT, "track: kinematics: %s", me.msg);
    } else {
      track_lock_points(b, g, &kin, o);
      SxVec in = {"x", (uint32_t)b->nx, x}, out = {"lock", (uint32_t)no, o};
      HlError se;
      b->lockf = sx_func_new("track_lock", 1, &in, 1, &out, &se);
      if (!b->lockf) rc = hl_error(err, HL_ERR_INPUT, "track: stance lock function: %s", se.msg);
      b->lock_x = arena_calloc(&b->a, (size_t)b->nx + 1, sizeof(double));
      b->lock_w = b->lockf ? arena_calloc(&b->a, sx_func_work(b->lockf) + 1, sizeof(double)) : NULL;
      if (!rc && (!b->lock_x || !b->lock_w)) rc = hl_error(err, HL_ERR_NOMEM, "track: out of memory");
    }
  }
  arena_free(&A);
  sx_graph_free(g);
  return rc;
}
/* stance_lock after transcription. Interval i is a contact interval of a locked load when the
 * load's measured vertical force at the interval's midpoint exceeds the threshold: its u_GRF
 * (a control, constant over the interval) is free with vertical u_GRF >= 0 and the CoP between
 * heel and toe, and the foot is held (equality rows) at *both* mesh points of the interval, so
 * that no force acts on a foot that is landing or leaving the ground. Elsewhere u_GRF is 0 and
 * the rows are free. The foot is held where the reference puts it at the midpoint of the
 * contact interval next to the mesh point (in stance the reference foot is still). */
/* Is load k in contact at time t (the reference's vertical force above the threshold)? d is
 * scratch for one data sample and keeps it. */
static int contact_at(const Build *b, double t, int k, double *d) {
  track_data_at(b, t, d);
  return d[b->d_grf + 9 * k + 1] > b->s->stance.threshold;
}

void track_lock_bounds(const Build *b, OcpProblem *O, const TrackProblem *P, double *dv) {
  NlpProblem *nlp = ocp_nlp(O);
  double *gl = nlp_gl(nlp), *gu = nlp_gu(nlp), *zl = nlp_zl(nlp), *zu = nlp_zu(nlp);
  int N = b->s->solver.N, d = b->s->solver.degree;
  size_t nd1 = (size_t)b->nd + 1;
  double *dm = dv + nd1, *dp = dv + 2 * nd1; /* the midpoints before and after mesh point i */
  double *dx = dv + 3 * nd1;                  /* scratch for the flight margin's samples */
  for (int i = 0; i < N; i++) {
    int cnt, row = track_problem_rows(P, "stance", i, &cnt);
    double ti = ocp_point_time(O, i * d), h = ocp_point_time(O, (i + 1) * d) - ti;
    track_data_at(b, ti - h / 2, dm);
    track_data_at(b, ti + h / 2, dp);
    track_data_at(b, ti, dv); /* the data of the mesh point itself (the rows subtract them) */
    for (int k = 0; k < b->s->ngrf; k++) {
      int j = b->lock_of[k];
      if (j < 0) continue;
      /* this interval and the one before: contact at their midpoints? */
      int before = i > 0 && dm[b->d_grf + 9 * k + 1] > b->s->stance.threshold;
      int contact = dp[b->d_grf + 9 * k + 1] > b->s->stance.threshold;
      if (b->s->grf_mode == TRACK_GRF_CONTACT) { /* flight clearance: heel and toe above the ground */
        const double *Li = dv + b->d_lock + 4 * j;
        int near = contact || before; /* a contact interval within flight_margin intervals */
        for (int m = 1; m <= b->s->stance.flight_margin && !near; m++)
          near = contact_at(b, ti - (m + 0.5) * h, k, dx) || contact_at(b, ti + (m + 0.5) * h, k, dx);
        for (int a = 0; a < 3 && row >= 0; a++) {
          const TrackSphere *sp = &b->s->contact.sphere[b->lock[k][a == 2]];
          int flight = !near && a > 0;
          gl[row + 3 * j + a] = flight ? sp->radius + b->s->stance.flight_clearance - Li[a] : -1e20, gu[row + 3 * j + a] = 1e20;
        }
        continue;
      }
      const double *Lb = dm + b->d_lock + 4 * j, *L = dp + b->d_lock + 4 * j;
      const double *hold = contact ? L : Lb; /* the foot's place in the adjacent contact interval */
      const double *Li = dv + b->d_lock + 4 * j;
      int held = contact || before;
      for (int a = 0; a < 3 && row >= 0; a++) {
        double off = held ? hold[a] - Li[a] : 0;
        gl[row + 3 * j + a] = held ? off : -1e20, gu[row + 3 * j + a] = held ? off : 1e20;
      }
      for (int a = 0; a < 3; a++) {
        int v = ocp_control_index(O, i, b->n + b->na + 3 * k + a);
        if (v < 0) continue;
        if (!contact) zl[v] = zu[v] = 0;
        else if (a == 1 && zl[v] < 0) zl[v] = 0;
      }
      /* the CoP between heel and toe in contact; at the heel otherwise (no force there) */
      int c = b->ucop + j, v = ocp_control_index(O, i, c);
      double us = ocp_control_scale(O, c);
      if (v >= 0 && us > 0) {
        zl[v] = (contact ? fmin(L[0], L[3]) : L[0]) / us;
        zu[v] = (contact ? fmax(L[0], L[3]) : L[0]) / us;
      }
    }
  }
}
