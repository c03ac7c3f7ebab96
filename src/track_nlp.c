/* track_nlp.c: building the tracking OCP of docs/FORMULATION.md section 6: the data vector, the
 * implicit dynamics, the cost and its terms, the path and boundary constraints. */
#include "track_impl.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void ref_eval(const DataReference *r, long c, double t, int nd, double *v) {
  if (!r || c < 0) {
    v[0] = v[1] = v[2] = 0;
    return;
  }
  data_reference_eval(r, (size_t)c, t, nd, v);
}

/* the data vector at time t */
void track_data_at(const Build *b, double t, double *d) {
  const TrackSpec *s = b->s;
  const DataTrial *tr = s->trial;
  double v[3];
  for (int c = 0; c < b->n; c++) {
    ref_eval(tr->angles, b->qcol[c], t, 0, v);
    d[b->d_q + c] = b->qcol[c] >= 0 ? v[0] : b->m->coords[c].default_value;
    ref_eval(tr->moments, b->tcol[c], t, 0, v);
    d[b->d_tau + c] = v[0] * b->tscale[c];
  }
  for (int k = 0; k < s->ngrf; k++)
    for (int i = 0; i < 9; i++) {
      ref_eval(tr->grf, b->gcol[k][i], t, 0, v);
      d[b->d_grf + 9 * k + i] = v[0] * b->gscale[k][i];
    }
  if (b->d_sup >= 0) {
    ref_eval(tr->support, 0, t, 0, v);
    d[b->d_sup] = v[0] * b->sup_scale;
  }
  if (b->lockf) { /* heel and toe where the reference kinematics put them */
    for (int c = 0; c < b->n; c++) b->lock_x[c] = d[b->d_q + c];
    const double *in = b->lock_x;
    double *out = d + b->d_lock;
    sx_func_eval(b->lockf, &in, &out, b->lock_w);
  }
}

static long moment_col(const DataReference *r, const char *coord, int trans) {
  if (!r) return -1;
  char nm[256];
  snprintf(nm, sizeof nm, "%s_%s", coord, trans ? "force" : "moment");
  long c = data_reference_find(r, nm);
  return c >= 0 ? c : data_reference_find(r, coord);
}
void track_couple_values(const OsimModel *m, double *q, double *qd, double *qdd) {
  for (int k = 0; k < m->ncouplers; k++) {
    const OsimCoupler *cp = &m->couplers[k];
    if (!cp->enforced || cp->dependent < 0 || cp->independent < 0) continue;
    int i = cp->independent, d = cp->dependent;
    double f1 = 0, f2 = 0, f = osim_function_eval(cp->fn, q[i], &f1, &f2), sc = cp->scale_factor;
    q[d] = sc * f, qd[d] = sc * f1 * qd[i], qdd[d] = sc * (f2 * qd[i] * qd[i] + f1 * qdd[i]);
  }
}

void track_build_free(Build *b) {
  sx_func_free(b->lockf);
  model_tree_free(b->tree);
  arena_free(&b->a);
}

int track_build_init(Build *b, const TrackSpec *s, HlError *err) {
  memset(b, 0, sizeof *b);
  arena_init(&b->a);
  b->s = s;
  b->m = s->model;
  const OsimModel *m = s->model;
  const DataTrial *tr = s->trial;
  if (s->solver.N < 1 || s->solver.degree < 1 || s->solver.degree > OCP_MAX_DEGREE)
    return hl_error(err, HL_ERR_INPUT, "track: mesh N = %d and degree %d: expected N >= 1, degree 1..%d", s->solver.N, s->solver.degree, OCP_MAX_DEGREE);
  if (!(s->t1 > s->t0)) return hl_error(err, HL_ERR_INPUT, "track: empty window [%g, %g] s", s->t0, s->t1);
  if (s->t0 < tr->angles->t0 - 1e-9 || s->t1 > tr->angles->t1 + 1e-9)
    return hl_error(err, HL_ERR_INPUT, "track: window [%g, %g] s outside the trial's [%g, %g] s", s->t0, s->t1, tr->angles->t0, tr->angles->t1);
  HlError me;
  if (model_tree_new(m, &b->tree, &me)) return hl_error(err, HL_ERR_INPUT, "%s: %s", m->file, me.msg);
  if (!(s->fn_smooth >= 0)) return hl_error(err, HL_ERR_INPUT, "track: fn_smooth = %g: expected >= 0", s->fn_smooth);
  if (!(s->acc_weight >= 0)) return hl_error(err, HL_ERR_INPUT, "track: acc_weight = %g: expected >= 0", s->acc_weight);
  if (s->periodicity.on != 0 && s->periodicity.on != 1) return hl_error(err, HL_ERR_INPUT, "track: periodic = %d: expected 0 or 1", s->periodicity.on);
  for (int c = 0; !s->periodicity.on && s->periodicity.free && c < m->ncoords; c++)
    if (s->periodicity.free[c])
      return hl_error(err, HL_ERR_INPUT, "track: coordinate '%s' is marked periodic_free but the problem is not periodic", m->coords[c].name);
  b->tree->fn_smooth = s->fn_smooth;
  int n = b->n = m->ncoords;
  b->dyn_coord = arena_calloc(&b->a, (size_t)n + 1, sizeof(int));
  if (!b->dyn_coord) return hl_error(err, HL_ERR_NOMEM, "track: out of memory");
  for (int c = 0; c < n; c++) {
    if ((s->role[c] == TRACK_COUPLED) != (b->tree->coupled[c] >= 0))
      return hl_error(err, HL_ERR_INPUT, "%s: coordinate '%s' %s; its role must be %s", m->file, m->coords[c].name,
                      b->tree->coupled[c] >= 0 ? "is coupled" : "is coupled to none", b->tree->coupled[c] >= 0 ? "coupled" : "another");
    if (s->role[c] != TRACK_COUPLED) b->dyn_coord[b->ndyn++] = c;
  }
  b->act_of = arena_calloc(&b->a, (size_t)n + 1, sizeof(int));
  b->act_coord = arena_calloc(&b->a, (size_t)n + 1, sizeof(int));
  b->res_of = arena_calloc(&b->a, (size_t)n + 1, sizeof(int));
  b->res_coord = arena_calloc(&b->a, (size_t)n + 1, sizeof(int));
  if (!b->res_of || !b->res_coord) return hl_error(err, HL_ERR_NOMEM, "track: out of memory");
  b->nm = s->muscles.n;
  b->qcol = arena_calloc(&b->a, (size_t)n + 1, sizeof(long));
  b->tcol = arena_calloc(&b->a, (size_t)n + 1, sizeof(long));
  b->tscale = arena_calloc(&b->a, (size_t)n + 1, sizeof(double));
  if (!b->tscale || !b->act_of || !b->act_coord || !b->qcol || !b->tcol) return hl_error(err, HL_ERR_NOMEM, "track: out of memory");
  for (int c = 0; c < n; c++) {
    b->act_of[c] = -1, b->res_of[c] = -1;
    if (s->role[c] == TRACK_MUSCLE && b->nm > 0) {
      b->res_of[c] = b->nr, b->res_coord[b->nr++] = c;
    } else if (s->role[c] != TRACK_UNACTUATED && s->role[c] != TRACK_COUPLED) {
      if (!(s->tmax[c] > 0)) return hl_error(err, HL_ERR_INPUT, "track: coordinate '%s': T_max %g must be > 0", m->coords[c].name, s->tmax[c]);
      b->act_of[c] = b->na, b->act_coord[b->na++] = c;
    }
    b->tcol[c] = moment_col(tr->moments, m->coords[c].name, is_trans(m, c));
    b->tscale[c] = b->tcol[c] >= 0 && strcmp(tr->moments->units[b->tcol[c]], "BW") == 0 ? tr->body_weight : 1;
  }
  int rc = track_coord_columns(m, tr, b->qcol, err);
  if (!rc) rc = track_grf_columns(s, s->grf_mode != TRACK_GRF_CONTACT, b->gcol, b->gscale, err);
  if (rc) return rc;
  b->sup_scale = 1;
  if (s->support_body >= 0 && tr->support && strcmp(tr->support->units[0], "BW") == 0) b->sup_scale = tr->body_weight;
  b->ngc = s->grf_mode != TRACK_GRF_DATA ? 3 * s->ngrf : 0;
  rc = track_contact_init(b, err);
  if (rc) return rc;
  b->xa = 2 * n + b->na, b->xf = b->xa + b->nm;
  b->nx = b->xf + b->nm;
  rc = track_lock_init(b, err);
  if (rc) return rc;
  b->ucop = n + b->na + b->ngc;
  b->uda = b->ucop + b->ncop, b->udf = b->uda + b->nm, b->ur = b->udf + b->nm;
  b->nu = b->ur + b->nr;
  b->d_q = 0, b->d_tau = n, b->d_grf = 2 * n;
  b->nd = 2 * n + 9 * s->ngrf;
  b->d_sup = -1;
  if (s->support_body >= 0 && tr->support) b->d_sup = b->nd++;
  if (b->nlocked) b->d_lock = b->nd, b->nd += 4 * b->nlocked;
  /* bounds from the reference (docs/FORMULATION.md 6.5) */
  b->xlb = arena_calloc(&b->a, (size_t)b->nx, sizeof(double));
  b->xub = arena_calloc(&b->a, (size_t)b->nx, sizeof(double));
  b->ulb = arena_calloc(&b->a, (size_t)b->nu, sizeof(double));
  b->uub = arena_calloc(&b->a, (size_t)b->nu, sizeof(double));
  if (!b->xlb || !b->xub || !b->ulb || !b->uub) return hl_error(err, HL_ERR_NOMEM, "track: out of memory");
  for (int c = 0; c < n; c++) {
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (int i = 0; i < NSAMPLE; i++) {
      double t = s->t0 + (s->t1 - s->t0) * i / (NSAMPLE - 1), v[3];
      if (b->qcol[c] >= 0) data_reference_eval(tr->angles, (size_t)b->qcol[c], t, 2, v);
      else v[0] = m->coords[c].default_value, v[1] = v[2] = 0;
      for (int r = 0; r < 3; r++) lo[r] = fmin(lo[r], v[r]), hi[r] = fmax(hi[r], v[r]);
    }
    double lb[3], ub[3];
    for (int r = 0; r < 3; r++) {
      double range = hi[r] - lo[r];
      if (range < s->bound_floor[r]) range = s->bound_floor[r] + fabs(hi[r]) * 0.1;
      lb[r] = lo[r] - range, ub[r] = hi[r] + range;
    }
    if (s->role[c] == TRACK_COUPLED) /* the kinematics take s f(q_indep); these variables are unused */
      for (int r = 0; r < 3; r++) lb[r] = ub[r] = 0;
    b->xlb[c] = lb[0], b->xub[c] = ub[0];
    b->xlb[n + c] = lb[1], b->xub[n + c] = ub[1];
    b->ulb[c] = lb[2], b->uub[c] = ub[2];
  }
  for (int a = 0; a < b->na; a++) {
    b->xlb[2 * n + a] = -1, b->xub[2 * n + a] = 1;
    b->ulb[n + a] = -1, b->uub[n + a] = 1;
  }
  for (int j = 0; j < b->nm; j++) {
    b->xlb[b->xa + j] = 0, b->xub[b->xa + j] = 1;
    b->xlb[b->xf + j] = 0, b->xub[b->xf + j] = 5;
    muscle_activation_rate_bounds(&b->ulb[b->uda + j], &b->uub[b->uda + j]);
    b->ulb[b->udf + j] = -100, b->uub[b->udf + j] = 100;
  }
  for (int r = 0; r < b->nr; r++) b->ulb[b->ur + r] = -s->res_bound, b->uub[b->ur + r] = s->res_bound;
  for (int k = 0; k < b->ngc / 3; k++) {
    double bw = tr->body_weight > 0 ? tr->body_weight : 9.81 * osim_total_mass(m);
    for (int a = 0; a < 3; a++) {
      double lo = INFINITY, hi = -INFINITY, v[3];
      for (int i = 0; i < NSAMPLE; i++) {
        double t = s->t0 + (s->t1 - s->t0) * i / (NSAMPLE - 1);
        data_reference_eval(tr->grf, (size_t)b->gcol[k][a], t, 0, v);
        v[0] *= b->gscale[k][a];
        lo = fmin(lo, v[0]), hi = fmax(hi, v[0]);
      }
      double r = fmax(hi - lo, 0.1 * bw);
      b->ulb[n + b->na + 3 * k + a] = lo - r, b->uub[n + b->na + 3 * k + a] = hi + r;
    }
  }
  /* CoP x of a locked foot: within the heel-toe span at every time (narrowed per interval) */
  if (b->ncop) {
    double *dv = arena_calloc(&b->a, (size_t)b->nd + 1, sizeof(double));
    if (!dv) return hl_error(err, HL_ERR_NOMEM, "track: out of memory");
    for (int j = 0; j < b->ncop; j++) b->ulb[b->ucop + j] = INFINITY, b->uub[b->ucop + j] = -INFINITY;
    for (int i = 0; i < NSAMPLE; i++) {
      track_data_at(b, s->t0 + (s->t1 - s->t0) * i / (NSAMPLE - 1), dv);
      for (int j = 0; j < b->ncop; j++) {
        const double *L = dv + b->d_lock + 4 * j;
        b->ulb[b->ucop + j] = fmin(b->ulb[b->ucop + j], fmin(L[0], L[3]) - 0.01);
        b->uub[b->ucop + j] = fmax(b->uub[b->ucop + j], fmax(L[0], L[3]) + 0.01);
      }
    }
  }
  return 0;
}

/* Expressions on the problem's graph: generalized forces tau (n) from ID at (x, u, d). */
static int build_id(const Build *b, SxGraph *g, const OcpSyms *S, Arena *ar, Sx *tau, ModelKin *kin, ModelLoad *loads,
                    int *nloads, ContactOut *co, HlError *err) {
  const TrackSpec *s = b->s;
  int n = b->n;
  HlError me;
  Sx *q = arena_calloc(ar, 3 * (size_t)n + 1, sizeof(Sx));
  if (!q) return hl_error(err, HL_ERR_NOMEM, "track: out of memory");
  for (int c = 0; c < n; c++) q[c] = S->x[c], q[n + c] = S->x[n + c], q[2 * n + c] = S->u[c];
  model_couple(b->tree, q, q + n, q + 2 * n); /* TRACK_COUPLED coordinates from their couplers */
  if (model_kin(b->tree, g, q, q + n, q + 2 * n, ar, kin, &me)) return hl_error(err, HL_ERR_INPUT, "track: kinematics: %s", me.msg);
  int nl = 0;
  for (int k = 0; k < s->ngrf && !b->ns; k++) {
    const Sx *D = S->d + b->d_grf + 9 * k;
    SxV3 F = b->ngc ? sx_v3(S->u[n + b->na + 3 * k], S->u[n + b->na + 3 * k + 1], S->u[n + b->na + 3 * k + 2])
                    : sx_v3(D[0], D[1], D[2]);
    SxV3 P = sx_v3(b->cop_of[k] >= 0 ? S->u[b->ucop + b->cop_of[k]] : D[3], D[4], D[5]);
    SxV3 T = b->gcol[k][6] >= 0 ? sx_v3(D[6], D[7], D[8]) : sx_v3_zero(g);
    loads[nl++] = (ModelLoad){s->grf[k].body, P, F, T};
  }
  /* contact: each sphere's force at its contact point (OPEN 6 default) */
  track_sphere_forces(b, g, kin, S->p, co);
  for (int i = 0; i < b->ns; i++) loads[nl++] = (ModelLoad){s->contact.sphere[i].body, co[i].point, co[i].force, sx_v3_zero(g)};
  if (b->d_sup >= 0) {
    const OsimBody *B = &b->m->bodies[s->support_body];
    SxV3 P = model_station_pos(kin, s->support_body, sx_v3_num(g, B->com[0], B->com[1], B->com[2]));
    loads[nl++] = (ModelLoad){s->support_body, P, sx_v3(sx_num(g, 0), S->d[b->d_sup], sx_num(g, 0)), sx_v3_zero(g)};
  }
  *nloads = nl;
  if (model_id(kin, sx_v3_num(g, 0, -s->gravity, 0), nl, loads, tau, NULL, &me)) return hl_error(err, HL_ERR_INPUT, "track: inverse dynamics: %s", me.msg);
  return 0;
}

/* The built-in cost's terms (TrackResult.term_name). ORDER TERM_BUILTIN */
enum {
  TERM_EFFORT, TERM_ROTATIONS, TERM_TRANSLATIONS, TERM_GRF, TERM_MOMENTS, TERM_ACCELERATIONS,
  TERM_TENDON_FORCE_RATES, TERM_ACTIVATION_RATES, TERM_RESERVES, TERM_TORQUE_ACTIVATION, TERM_BUILTIN
};
static const char *builtin_term_name[TERM_BUILTIN] = {
    "effort", "rotations", "translations", "grf", "moments", "accelerations",
    "tendon_force_rates", "activation_rates", "reserves", "torque_activation"};

/* v added to the Lagrange integrand and to its term */
static void cost_add(Sx *L, Sx *term, Sx v) {
  *L = sx_add(*L, v);
  *term = sx_add(*term, v);
}

/* bound_scale(x) of a problem's cost terms: max(|lb|, |ub|) of state or control x */
static int plan_bound_scale(void *ud, Sx x, double *scale) {
  const Build *b = ((const void **)ud)[0];
  const OcpSyms *S = ((const void **)ud)[1];
  for (int i = 0; i < b->nx + b->nu; i++)
    if (sx_equal(x, i < b->nx ? S->x[i] : S->u[i - b->nx])) {
      *scale = i < b->nx ? fmax(fabs(b->xlb[i]), fabs(b->xub[i])) : fmax(fabs(b->ulb[i - b->nx]), fabs(b->uub[i - b->nx]));
      return 0;
    }
  return -1;
}

/* The problem block's terms at one point (track_expr.h): *L = their sum + w_act sum a_tau^2 when
 * it has cost terms; its constraints in pg/pl/pu (npc rows). GRF components 0..5 are the right
 * foot's (x, y, z) then the left's: a load on a body named "*_l" is the left foot (two loads on
 * one side: load order); more than two loads: 3 per load in load order. */
static int plan_terms(Build *b, SxGraph *g, const OcpSyms *S, const Sx *tau, const Sx *ftf, Sx *L, int *npc, Sx **pg,
                      double **pl, double **pu, HlError *err) {
  const TrackSpec *s = b->s;
  const OsimModel *m = b->m;
  const HlProblem *P = s->problem;
  int n = b->n, nm = b->nm, nl = b->ngc / 3;
  const char **cn = arena_calloc(&b->a, (size_t)n + 1, sizeof(char *)), **mn = arena_calloc(&b->a, (size_t)nm + 1, sizeof(char *));
  const char **rn = arena_calloc(&b->a, (size_t)b->nr + 1, sizeof(char *));
  int *tr = arena_calloc(&b->a, (size_t)n + 1, sizeof(int)), *pel = arena_calloc(&b->a, (size_t)n + 1, sizeof(int));
  Sx *qr = arena_calloc(&b->a, (size_t)n + 1, sizeof(Sx)), *qdr = arena_calloc(&b->a, (size_t)n + 1, sizeof(Sx));
  Sx *tr_ref = arena_calloc(&b->a, (size_t)n + 1, sizeof(Sx)), gf[3 * TRACK_MAX_LOADS], gr[3 * TRACK_MAX_LOADS];
  TrackExprTerm *terms = arena_calloc(&b->a, P->ncosts + 1, sizeof *terms);
  TrackExprPath *paths = arena_calloc(&b->a, P->nconstraints + 1, sizeof *paths);
  *pg = arena_calloc(&b->a, P->nconstraints + 1, sizeof(Sx));
  *pl = arena_calloc(&b->a, P->nconstraints + 1, sizeof(double)), *pu = arena_calloc(&b->a, P->nconstraints + 1, sizeof(double));
  if (!cn || !mn || !rn || !tr || !pel || !qr || !qdr || !tr_ref || !terms || !paths || !*pg || !*pl || !*pu)
    return hl_error(err, HL_ERR_NOMEM, "track: out of memory");
  const Sx none = {NULL, SX_NONE};
  Sx *qv = arena_calloc(&b->a, 3 * (size_t)n + 1, sizeof(Sx)), *mv = arena_calloc(&b->a, (size_t)n + 1, sizeof(Sx));
  if (!qv || !mv) return hl_error(err, HL_ERR_NOMEM, "track: out of memory");
  for (int c = 0; c < n; c++) {
    /* a coupled coordinate has no quantities of its own: sums over coordinates drop it */
    int cp = s->role[c] == TRACK_COUPLED;
    cn[c] = m->coords[c].name, tr[c] = is_trans(m, c), pel[c] = s->role[c] == TRACK_UNACTUATED;
    qr[c] = b->qcol[c] >= 0 && !cp ? S->d[b->d_q + c] : none, qdr[c] = none;
    tr_ref[c] = b->tcol[c] >= 0 && !cp ? S->d[b->d_tau + c] : none;
    qv[c] = cp ? none : S->x[c], qv[n + c] = cp ? none : S->x[n + c], qv[2 * n + c] = cp ? none : S->u[c];
    mv[c] = cp ? none : tau[c];
  }
  for (int j = 0; j < nm; j++) mn[j] = m->muscles[s->muscles.index[j]].name;
  for (int r = 0; r < b->nr; r++) rn[r] = m->coords[b->res_coord[r]].name;
  int side[TRACK_MAX_LOADS], left = 0;
  for (int k = 0; k < nl; k++) {
    const char *bn = m->bodies[s->grf[k].body].name;
    size_t l = strlen(bn);
    side[k] = nl > 2 ? k : l > 2 && strcmp(bn + l - 2, "_l") == 0;
  }
  if (nl == 2 && side[0] == side[1]) side[0] = 0, side[1] = 1;
  for (int k = 0; k < 3 * TRACK_MAX_LOADS; k++) gf[k] = gr[k] = none;
  for (int k = 0; k < nl; k++) {
    left |= side[k];
    for (int a = 0; a < 3; a++)
      gf[3 * side[k] + a] = S->u[n + b->na + 3 * k + a], gr[3 * side[k] + a] = S->d[b->d_grf + 9 * k + a];
  }
  const void *ud[2] = {b, S};
  TrackExprVars v = {.g = g, .ncoords = n, .coord_name = cn, .coord_translational = tr, .coord_pelvis = pel,
                     .q = qv, .qdot = qv + n, .qddot = qv + 2 * n, .q_ref = qr, .qdot_ref = qdr, .moment = mv, .moment_ref = tr_ref,
                     .nmuscles = nm, .muscle_name = mn, .activation = S->x + b->xa, .activation_dot = S->u + b->uda,
                     .tendon_force = ftf, .tendon_force_norm = S->x + b->xf, .tendon_force_norm_dot = S->u + b->udf,
                     .volume_fraction = s->muscles.effort_w, .ngrf = nl > 2 ? 3 * nl : nl ? 3 + 3 * left : 0, .grf = gf, .grf_ref = gr,
                     .nreserves = b->nr, .reserve_name = rn, .reserve = S->u + b->ur, .bound_scale = plan_bound_scale, .ud = (void *)ud};
  int nt = track_expr_cost(P, &v, terms, err), np = nt < 0 ? nt : track_expr_path(P, &v, paths, err);
  if (nt < 0 || np < 0) return nt < 0 ? nt : np;
  if (nt) {
    /* the study's terms, then the builder's w_act sum a_tau^2 as "torque_activation" (renamed
     * when a study term has that name) */
    int nterm = nt + (b->na > 0);
    const char **tn = arena_calloc(&b->a, (size_t)nterm, sizeof(char *));
    Sx *tl = arena_calloc(&b->a, (size_t)nterm, sizeof(Sx));
    if (!tn || !tl) return hl_error(err, HL_ERR_NOMEM, "track: out of memory");
    *L = sx_num(g, 0);
    for (int i = 0; i < nt; i++) *L = sx_add(*L, terms[i].integrand), tn[i] = terms[i].name, tl[i] = terms[i].integrand;
    if (b->na) {
      int taken = 0;
      for (int i = 0; i < nt; i++) taken |= tn[i] && strcmp(tn[i], "torque_activation") == 0;
      tn[nt] = taken ? "builder.torque_activation" : "torque_activation", tl[nt] = sx_num(g, 0);
    }
    for (int a = 0; a < b->na; a++) cost_add(L, &tl[nt], sx_mulc(sx_sq(S->x[2 * n + a]), s->w_act));
    b->nterms = nterm, b->term_name = tn, b->term_L = tl;
  }
  for (int i = 0; i < np; i++)
    (*pg)[i] = paths[i].g, (*pl)[i] = fmax(paths[i].lb, -NLP_INF), (*pu)[i] = fmin(paths[i].ub, NLP_INF);
  *npc = np;
  return 0;
}

/* Contact consistency u_GRF,foot - sum of its spheres' forces = 0 (docs/FORMULATION.md 6.4.4; rows
 * divided by s_GRF) and the parameters' bounds with 6.6's affine scaling. */
static int add_contact(Build *b, OcpProblem *O, const ContactOut *co) {
  const TrackSpec *s = b->s;
  const OcpSyms *S = ocp_sym(O);
  int ncr = b->ncr;
  Sx *gc = arena_calloc(&b->a, (size_t)ncr + 1, sizeof(Sx));
  double *z = arena_calloc(&b->a, (size_t)ncr + 1, sizeof(double)), *sc = arena_calloc(&b->a, (size_t)ncr + 1, sizeof(double));
  if (!gc || !z || !sc) return HL_ERR_NOMEM;
  for (int k = 0; k < ncr / 3; k++)
    for (int a = 0; a < 3; a++) {
      Sx e = S->u[b->n + b->na + 3 * k + a];
      for (int i = 0; i < b->ns; i++)
        if (b->foot[i] == k) e = sx_sub(e, a == 0 ? co[i].force.x : a == 1 ? co[i].force.y : co[i].force.z);
      /* an infinite GRF scale takes the GRF term out of the cost (synth's predicted GRF), not
       * these rows: they keep the paper's scale then */
      double sv = isfinite(s->s_grf_v) ? s->s_grf_v : GRF_SCALE_V, sh = isfinite(s->s_grf_h) ? s->s_grf_h : GRF_SCALE_H;
      gc[3 * k + a] = e, sc[3 * k + a] = a == 1 ? sv : sh;
    }
  if (ncr && ocp_add_path(O, ncr, gc, z, z, sc, "contact")) return HL_ERR_INPUT;
  if (b->np && (ocp_bound_p(O, b->plb, b->pub) || ocp_set_param_affine(O, 1))) return HL_ERR_INPUT;
  return 0;
}

OcpProblem *track_build_ocp(Build *b, SxGraph *g, HlError *err) {
  const TrackSpec *s = b->s;
  const OsimModel *m = b->m;
  int n = b->n, na = b->na;
  if (s->solver.quadrature != OCP_QUAD_MESH && s->solver.quadrature != OCP_QUAD_RADAU)
    return hl_error(err, HL_ERR_INPUT, "track: quadrature %d: expected OCP_QUAD_MESH or OCP_QUAD_RADAU", s->solver.quadrature), NULL;
  b->quad = (OcpQuadrature)s->solver.quadrature;
  const char **xn = arena_calloc(&b->a, (size_t)b->nx, sizeof(char *));
  const char **un = arena_calloc(&b->a, (size_t)b->nu, sizeof(char *));
  if (!xn || !un) return hl_error(err, HL_ERR_NOMEM, "track: out of memory"), NULL;
  b->xname = xn, b->uname = un;
  char buf[256];
  for (int c = 0; c < n; c++) {
    xn[c] = m->coords[c].name;
    snprintf(buf, sizeof buf, "%s_speed", m->coords[c].name), xn[n + c] = arena_strdup(&b->a, buf);
    snprintf(buf, sizeof buf, "%s_acc", m->coords[c].name), un[c] = arena_strdup(&b->a, buf);
  }
  for (int a = 0; a < na; a++) {
    snprintf(buf, sizeof buf, "a_%s", m->coords[b->act_coord[a]].name), xn[2 * n + a] = arena_strdup(&b->a, buf);
    snprintf(buf, sizeof buf, "e_%s", m->coords[b->act_coord[a]].name), un[n + a] = arena_strdup(&b->a, buf);
  }
  for (int k = 0; k < b->ngc / 3; k++)
    for (int a = 0; a < 3; a++)
      snprintf(buf, sizeof buf, "grf%d_%c", k, 'x' + a), un[n + na + 3 * k + a] = arena_strdup(&b->a, buf);
  for (int k = 0; k < s->ngrf; k++)
    if (b->cop_of[k] >= 0) snprintf(buf, sizeof buf, "cop%d_x", k), un[b->ucop + b->cop_of[k]] = arena_strdup(&b->a, buf);
  for (int j = 0; j < b->nm; j++) {
    const char *mn = m->muscles[s->muscles.index[j]].name;
    snprintf(buf, sizeof buf, "a_%s", mn), xn[b->xa + j] = arena_strdup(&b->a, buf);
    snprintf(buf, sizeof buf, "ft_%s", mn), xn[b->xf + j] = arena_strdup(&b->a, buf);
    snprintf(buf, sizeof buf, "da_%s", mn), un[b->uda + j] = arena_strdup(&b->a, buf);
    snprintf(buf, sizeof buf, "dft_%s", mn), un[b->udf + j] = arena_strdup(&b->a, buf);
  }
  for (int r = 0; r < b->nr; r++)
    snprintf(buf, sizeof buf, "res_%s", m->coords[b->res_coord[r]].name), un[b->ur + r] = arena_strdup(&b->a, buf);
  HlError oe = {0};
  OcpProblem *O = ocp_new(g, b->nx, b->nu, b->np, b->nd, xn, un, &oe);
  if (!O) return hl_error(err, oe.code, "%s", oe.msg), NULL;
  const OcpSyms *S = ocp_sym(O);
  Sx *f = arena_calloc(&b->a, (size_t)b->nx, sizeof(Sx));
  Sx *tau = arena_calloc(&b->a, (size_t)n + 1, sizeof(Sx));
  Sx *res = arena_calloc(&b->a, (size_t)n + 1, sizeof(Sx));
  double *rl = arena_calloc(&b->a, (size_t)n + 1, sizeof(double)), *rs = arena_calloc(&b->a, (size_t)n + 1, sizeof(double));
  ModelLoad *loads = arena_calloc(&b->a, TRACK_MAX_LOADS + TRACK_MAX_SPHERES + 1, sizeof(ModelLoad));
  ContactOut *co = arena_calloc(&b->a, TRACK_MAX_SPHERES, sizeof(ContactOut));
  if (!f || !tau || !res || !rl || !rs || !loads || !co) return hl_error(err, HL_ERR_NOMEM, "track: out of memory"), ocp_free(O);
  /* explicit dynamics: q' = qd, qd' = qdd (interval control), a' = (e - a)/tau_act */
  for (int c = 0; c < n; c++) f[c] = S->x[n + c], f[n + c] = S->u[c];
  for (int a = 0; a < na; a++) f[2 * n + a] = sx_mulc(sx_sub(S->u[n + a], S->x[2 * n + a]), 1 / s->tau_act);
  for (int j = 0; j < b->nm; j++) f[b->xa + j] = S->u[b->uda + j], f[b->xf + j] = S->u[b->udf + j];
  ModelKin kin;
  int nl = 0;
  if (build_id(b, g, S, &b->a, tau, &kin, loads, &nl, co, err)) return ocp_free(O);
  /* muscles: surrogate geometry, Hill equilibrium, moments */
  int nm = b->nm;
  Sx *mom = arena_calloc(&b->a, (size_t)n + 1, sizeof(Sx));
  Sx *hill = arena_calloc(&b->a, (size_t)nm + 1, sizeof(Sx)), *act = arena_calloc(&b->a, 2 * (size_t)nm + 1, sizeof(Sx));
  Sx *ftf = arena_calloc(&b->a, (size_t)nm + 1, sizeof(Sx)); /* F_T, N (for a problem's cost terms) */
  double *hl = arena_calloc(&b->a, (size_t)nm + 1, sizeof(double));
  double *al = arena_calloc(&b->a, 2 * (size_t)nm + 1, sizeof(double)), *au = arena_calloc(&b->a, 2 * (size_t)nm + 1, sizeof(double));
  if (!mom || !hill || !act || !hl || !al || !au || !ftf) return hl_error(err, HL_ERR_NOMEM, "track: out of memory"), ocp_free(O);
  for (int c = 0; c < n; c++) mom[c] = sx_num(g, 0);
  for (int j = 0; j < nm; j++) {
    const PathSurrogate *P = &s->muscles.sur[j];
    Sx lmt, vmt, arm[PATH_POLY_MAX_DOF];
    path_surrogate_sx(P, S->x, S->x + n, &lmt, arm, &vmt);
    MuscleIn in = {S->x[b->xa + j], S->x[b->xf + j], S->u[b->udf + j], lmt, vmt};
    MuscleOut mo;
    muscle_hill(&s->muscles.mp[j], &in, &mo);
    hill[j] = mo.hill;
    ftf[j] = mo.force_tendon;
    for (int u = 0; u < P->n_dof; u++) mom[P->coord[u]] = sx_add(mom[P->coord[u]], sx_mul(arm[u], mo.force_tendon));
    double lb2[2], ub2[2];
    muscle_activation_constraints(S->x[b->xa + j], S->u[b->uda + j], &act[2 * j], &act[2 * j + 1]);
    muscle_activation_constraint_bounds(lb2, ub2);
    al[2 * j] = lb2[0], au[2 * j] = ub2[0], al[2 * j + 1] = lb2[1], au[2 * j + 1] = ub2[1];
  }
  /* path: residual generalized forces (unactuated: tau = 0; torque-actuated: tau - a T_max = 0;
   * muscle-driven: tau - sum d F_T - tau_res = 0) */
  /* a coupled coordinate's generalized force acts on its independent coordinate through the
   * coupler: tau_i + s f'(q_i) tau_dep (virtual work), and the dependent has no row */
  Sx *taue = arena_calloc(&b->a, (size_t)n + 1, sizeof(Sx));
  if (!taue) return hl_error(err, HL_ERR_NOMEM, "track: out of memory"), ocp_free(O);
  for (int c = 0; c < n; c++) taue[c] = tau[c];
  for (int k = 0; k < m->ncouplers; k++) {
    const OsimCoupler *cp = &m->couplers[k];
    if (!cp->enforced || s->role[cp->dependent] != TRACK_COUPLED) continue;
    Sx f, f1;
    model_fn_smooth(cp->fn, b->tree->fn_smooth, S->x[cp->independent], &f, &f1, NULL);
    taue[cp->independent] = sx_add(taue[cp->independent], sx_mul(sx_mulc(f1, cp->scale_factor), tau[cp->dependent]));
  }
  for (int i = 0; i < b->ndyn; i++) {
    int c = b->dyn_coord[i], a = b->act_of[c], r = b->res_of[c];
    if (a >= 0) res[i] = sx_sub(taue[c], sx_mulc(S->x[2 * n + a], s->tmax[c])), rs[i] = s->tmax[c];
    else if (r >= 0) res[i] = sx_sub(sx_sub(taue[c], mom[c]), S->u[b->ur + r]), rs[i] = 1;
    else res[i] = taue[c], rs[i] = 150;
  }
  /* cost at the mesh point (the code's convention, docs/FORMULATION.md 4); every component also goes
   * into its term (L's own sums are built exactly as before, so the NLP does not change) */
  Sx *T = arena_calloc(&b->a, TERM_BUILTIN, sizeof(Sx));
  if (!T) return hl_error(err, HL_ERR_NOMEM, "track: out of memory"), ocp_free(O);
  for (int i = 0; i < TERM_BUILTIN; i++) T[i] = sx_num(g, 0);
  b->nterms = TERM_BUILTIN, b->term_name = builtin_term_name, b->term_L = T;
  Sx L = sx_num(g, 0);
  for (int c = 0; c < n; c++) {
    if (s->role[c] == TRACK_COUPLED) continue; /* held at 0; the couplers move it */
    if (b->qcol[c] >= 0) {
      double sc = is_trans(m, c) ? s->s_tr : s->s_rot, w = is_trans(m, c) ? s->w1 : s->w2;
      cost_add(&L, &T[is_trans(m, c) ? TERM_TRANSLATIONS : TERM_ROTATIONS], sx_mulc(sx_sq(sx_sub(S->x[c], S->d[b->d_q + c])), w / (sc * sc)));
    }
    if (b->tcol[c] >= 0 && s->role[c] != TRACK_UNACTUATED)
      cost_add(&L, &T[TERM_MOMENTS], sx_mulc(sx_sq(sx_sub(tau[c], S->d[b->d_tau + c])), s->w3 / (s->s_tau * s->s_tau)));
    double sb = fmax(fabs(b->ulb[c]), fabs(b->uub[c]));
    cost_add(&L, &T[TERM_ACCELERATIONS], sx_mulc(sx_sq(S->u[c]), s->acc_weight * s->w2 / (sb * sb)));
  }
  for (int a = 0; a < na; a++) cost_add(&L, &T[TERM_TORQUE_ACTIVATION], sx_mulc(sx_sq(S->x[2 * n + a]), s->w_act));
  for (int j = 0; j < nm; j++) {
    double pv = s->muscles.effort_w[j], sa = fmax(fabs(b->ulb[b->uda + j]), fabs(b->uub[b->uda + j]));
    cost_add(&L, &T[TERM_EFFORT], sx_mulc(sx_sq(S->x[b->xa + j]), s->w2 * pv * pv));
    cost_add(&L, &T[TERM_ACTIVATION_RATES], sx_mulc(sx_sq(S->u[b->uda + j]), s->w3 / (sa * sa)));
    cost_add(&L, &T[TERM_TENDON_FORCE_RATES], sx_mulc(sx_sq(S->u[b->udf + j]), s->w3 / (100.0 * 100.0)));
  }
  for (int r = 0; r < b->nr; r++) cost_add(&L, &T[TERM_RESERVES], sx_mulc(sx_sq(S->u[b->ur + r]), s->w2 / (s->s_res * s->s_res)));
  for (int k = 0; k < b->ngc / 3; k++)
    for (int a = 0; a < 3; a++) {
      double sc = a == 1 ? s->s_grf_v : s->s_grf_h;
      cost_add(&L, &T[TERM_GRF], sx_mulc(sx_sq(sx_sub(S->u[n + na + 3 * k + a], S->d[b->d_grf + 9 * k + a])), s->w2 / (sc * sc)));
    }
  /* a study's problem block: its cost terms replace the built-in cost, its constraints are added */
  int npc = 0;
  Sx *pg = NULL;
  double *pl = NULL, *pu = NULL;
  if (s->problem && plan_terms(b, g, S, tau, ftf, &L, &npc, &pg, &pl, &pu, err)) return ocp_free(O);
  if (ocp_set_dynamics_explicit(O, f) || ocp_add_path(O, b->ndyn, res, rl, rl, rs, "dynamics") ||
      (nm && (ocp_add_path(O, nm, hill, hl, hl, NULL, "hill") || ocp_add_path(O, 2 * nm, act, al, au, NULL, "activation"))) ||
      ocp_set_lagrange(O, L, b->quad) || ocp_set_time(O, s->t0, s->t1) || ocp_bound_x(O, b->xlb, b->xub) ||
      ocp_bound_u(O, b->ulb, b->uub)) {
    hl_error(err, HL_ERR_INPUT, "track: %s", ocp_error(O));
    return ocp_free(O);
  }
  if ((b->ns && add_contact(b, O, co)) || (npc && ocp_add_path(O, npc, pg, pl, pu, NULL, "constraints"))) {
    hl_error(err, HL_ERR_INPUT, "track: %s", ocp_error(O));
    return ocp_free(O);
  }
  b->npc = npc;
  if (b->nlock) {
    Sx *e = arena_calloc(&b->a, 4 * (size_t)b->nlocked, sizeof(Sx));
    double *z0 = arena_calloc(&b->a, (size_t)b->nlock, sizeof(double));
    if (!e || !z0) return hl_error(err, HL_ERR_NOMEM, "track: out of memory"), ocp_free(O);
    track_lock_points(b, g, &kin, e);
    for (int j = 0; j < b->nlocked; j++) /* heel x, heel y, toe y (toe x is data for the CoP bounds) */
      for (int a = 0; a < 3; a++) e[3 * j + a] = sx_sub(e[4 * j + a], S->d[b->d_lock + 4 * j + a]);
    if (ocp_add_path(O, b->nlock, e, z0, z0, NULL, "stance")) {
      hl_error(err, HL_ERR_INPUT, "track: %s", ocp_error(O));
      return ocp_free(O);
    }
  }
  /* periodicity: x(t1) - x(t0) = 0 for every state but the values of the free coordinates */
  if (s->periodicity.on) {
    Sx *e = arena_calloc(&b->a, (size_t)b->nx, sizeof(Sx));
    b->bnd_state = arena_calloc(&b->a, (size_t)b->nx, sizeof(int));
    if (!e || !b->bnd_state) return hl_error(err, HL_ERR_NOMEM, "track: out of memory"), ocp_free(O);
    int ne = 0;
    for (int i = 0; i < b->nx; i++)
      if (i >= n || !s->periodicity.free || !s->periodicity.free[i]) b->bnd_state[ne] = i, e[ne++] = sx_sub(S->xf[i], S->x0[i]);
    if (ne && ocp_add_boundary(O, ne, e, NULL, NULL, "periodic")) {
      hl_error(err, HL_ERR_INPUT, "track: %s", ocp_error(O));
      return ocp_free(O);
    }
    b->nbnd = ne;
  }
  return O;
}
