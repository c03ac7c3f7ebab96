/* track_post.c: post-processing a solution into a TrackResult (ID, muscles, joint reactions,
 * contact forces, errors, cost terms). */
#include "track_impl.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Joint reactions with the muscles at mesh point k: inverse dynamics on a graph of constants
 * (folded as it is built) with the ground loads ld (nl x 9: point, force, torque, ground; the
 * support load's point is in its body) plus each muscle's tension along its real path
 * (path_length vertices, model_path_loads). Writes 6 per joint (force on the child, moment
 * about the M origin, ground) to jrf. */
static int jrf_with_muscles(const Build *b, const PathSet *ps, PathModelFk *fk, PathFrame *frames, const double *x,
                            const double *u, const ModelLoadSpec *ls, const double *ld, int nl, const double *ft, double *jrf,
                            double *jrf_point, HlError *err) {
  const TrackSpec *s = b->s;
  const OsimModel *m = b->m;
  int n = b->n, rc = 0;
  SxGraph *g = sx_graph_new();
  Arena A;
  arena_init(&A);
  Sx *q = arena_calloc(&A, 3 * (size_t)n + 1, sizeof(Sx)), *tau = arena_calloc(&A, (size_t)n + 1, sizeof(Sx));
  ModelWrench *W = arena_calloc(&A, (size_t)m->njoints + 1, sizeof(ModelWrench));
  int maxl = nl + b->nm * PATH_MAX_VERTICES;
  ModelLoad *L = arena_calloc(&A, (size_t)maxl + 1, sizeof(ModelLoad));
  PathVertex *V = arena_calloc(&A, PATH_MAX_VERTICES, sizeof(PathVertex));
  int *vb = arena_calloc(&A, PATH_MAX_VERTICES, sizeof(int));
  SxV3 *vx = arena_calloc(&A, PATH_MAX_VERTICES, sizeof(SxV3));
  if (!g || !q || !tau || !W || !L || !V || !vb || !vx) {
    rc = hl_error(err, HL_ERR_NOMEM, "track: out of memory");
    goto out;
  }
  for (int c = 0; c < n; c++) q[c] = sx_num(g, x[c]), q[n + c] = sx_num(g, x[n + c]), q[2 * n + c] = sx_num(g, u[c]);
  ModelKin kin;
  HlError me;
  if (model_kin(b->tree, g, q, q + n, q + 2 * n, &A, &kin, &me)) {
    rc = hl_error(err, HL_ERR_INPUT, "track: %s", me.msg);
    goto out;
  }
  int k = 0;
  for (int l = 0; l < nl; l++) {
    const double *d = ld + 9 * l;
    int body = ls[l].body;
    SxV3 P = sx_v3_num(g, d[0], d[1], d[2]);
    if (ls[l].point_frame) P = model_station_pos(&kin, body, P);
    L[k++] = (ModelLoad){body, P, sx_v3_num(g, d[3], d[4], d[5]), sx_v3_num(g, d[6], d[7], d[8])};
  }
  if (path_model_fk(fk, x, frames)) {
    rc = hl_error(err, HL_ERR_NUMERIC, "track: body poses for the muscle paths failed");
    goto out;
  }
  for (int j = 0; j < b->nm; j++) {
    double len;
    int nv = 0;
    HlError pe = {0};
    if (path_length(ps, s->muscles.index[j], frames, x, &len, V, &nv, &pe)) {
      rc = hl_error(err, HL_ERR_INPUT, "track: %s", pe.msg);
      goto out;
    }
    for (int v = 0; v < nv; v++) vb[v] = V[v].body, vx[v] = sx_v3_num(g, V[v].ground[0], V[v].ground[1], V[v].ground[2]);
    model_path_loads(g, nv, vb, vx, sx_num(g, ft[j]), L + k);
    k += nv;
  }
  if (model_id(&kin, sx_v3_num(g, 0, -s->gravity, 0), k, L, tau, W, &me)) {
    rc = hl_error(err, HL_ERR_INPUT, "track: %s", me.msg);
    goto out;
  }
  for (int jn = 0; jn < m->njoints; jn++) {
    SxV3 f, mo, pt;
    model_reaction(&kin, W, jn, 1, 0, &f, &mo, &pt);
    Sx e[6] = {f.x, f.y, f.z, mo.x, mo.y, mo.z};
    for (int i = 0; i < 6; i++) {
      double v = NAN;
      sx_is_const(e[i], &v);
      jrf[6 * jn + i] = v;
    }
    Sx pe[3] = {pt.x, pt.y, pt.z};
    for (int i = 0; i < 3; i++) {
      double v = NAN;
      sx_is_const(pe[i], &v);
      jrf_point[3 * jn + i] = v;
    }
  }
out:
  arena_free(&A);
  sx_graph_free(g);
  return rc;
}

/* Numeric muscle quantities at (x, u): outputs ft, fce, fpe (N, nm each) and mom (n). */
static SxFunc *muscle_func(const Build *b, HlError *err) {
  const TrackSpec *s = b->s;
  int n = b->n, nm = b->nm;
  SxGraph *g = sx_graph_new();
  Sx *x = hl_calloc((size_t)b->nx, sizeof(Sx)), *u = hl_calloc((size_t)b->nu, sizeof(Sx));
  Sx *o = hl_calloc(3 * (size_t)nm + (size_t)n + 1, sizeof(Sx));
  SxFunc *F = NULL;
  if (g && x && u && o) {
    sx_sym_vec(g, "x", (uint32_t)b->nx, x);
    sx_sym_vec(g, "u", (uint32_t)b->nu, u);
    Sx *mom = o + 3 * nm;
    for (int c = 0; c < n; c++) mom[c] = sx_num(g, 0);
    for (int j = 0; j < nm; j++) {
      const PathSurrogate *P = &s->muscles.sur[j];
      Sx lmt, vmt, arm[PATH_POLY_MAX_DOF];
      path_surrogate_sx(P, x, x + n, &lmt, arm, &vmt);
      MuscleIn in = {x[b->xa + j], x[b->xf + j], u[b->udf + j], lmt, vmt};
      MuscleOut mo;
      muscle_hill(&s->muscles.mp[j], &in, &mo);
      o[j] = mo.force_tendon, o[nm + j] = mo.force_ce, o[2 * nm + j] = mo.force_pass;
      for (int k = 0; k < P->n_dof; k++) mom[P->coord[k]] = sx_add(mom[P->coord[k]], sx_mul(arm[k], mo.force_tendon));
    }
    SxVec in[2] = {{"x", (uint32_t)b->nx, x}, {"u", (uint32_t)b->nu, u}};
    SxVec out[4] = {{"ft", (uint32_t)nm, o}, {"fce", (uint32_t)nm, o + nm}, {"fpe", (uint32_t)nm, o + 2 * nm}, {"mom", (uint32_t)n, mom}};
    HlError se;
    F = sx_func_new("track_muscles", 2, in, 4, out, &se);
    if (!F) hl_error(err, HL_ERR_INPUT, "track: muscle function: %s", se.msg);
  } else {
    hl_error(err, HL_ERR_NOMEM, "track: out of memory");
  }
  hl_free(x), hl_free(u), hl_free(o);
  sx_graph_free(g);
  return F;
}

/* Numeric contact at (x, p): outputs "force" and "point" (3 per sphere, ground). */
static SxFunc *sphere_func(const Build *b, HlError *err) {
  int n = b->n, ns = b->ns;
  SxGraph *g = sx_graph_new();
  Arena A;
  arena_init(&A);
  Sx *x = arena_calloc(&A, (size_t)b->nx, sizeof(Sx)), *p = arena_calloc(&A, (size_t)b->np + 1, sizeof(Sx));
  Sx *o = arena_calloc(&A, 6 * (size_t)ns, sizeof(Sx));
  ContactOut *co = arena_calloc(&A, (size_t)ns, sizeof(ContactOut));
  SxFunc *F = NULL;
  ModelKin kin;
  HlError me;
  if (!g || !x || !p || !o || !co) {
    hl_error(err, HL_ERR_NOMEM, "track: out of memory");
  } else {
    sx_sym_vec(g, "x", (uint32_t)b->nx, x);
    sx_sym_vec(g, "p", (uint32_t)b->np, p);
    if (model_kin(b->tree, g, x, x + n, NULL, &A, &kin, &me)) {
      hl_error(err, HL_ERR_INPUT, "track: kinematics: %s", me.msg);
    } else {
      track_sphere_forces(b, g, &kin, p, co);
      for (int i = 0; i < ns; i++) {
        o[3 * i] = co[i].force.x, o[3 * i + 1] = co[i].force.y, o[3 * i + 2] = co[i].force.z;
        o[3 * (ns + i)] = co[i].point.x, o[3 * (ns + i) + 1] = co[i].point.y, o[3 * (ns + i) + 2] = co[i].point.z;
      }
      SxVec in[2] = {{"x", (uint32_t)b->nx, x}, {"p", (uint32_t)b->np, p}};
      SxVec out[2] = {{"force", 3 * (uint32_t)ns, o}, {"point", 3 * (uint32_t)ns, o + 3 * ns}};
      HlError se;
      F = sx_func_new("track_spheres", 2, in, 2, out, &se);
      if (!F) hl_error(err, HL_ERR_INPUT, "track: sphere function: %s", se.msg);
    }
  }
  arena_free(&A);
  sx_graph_free(g);
  return F;
}

/* Per foot: sum of its spheres' forces and the centre of pressure on y = 0 (the point where
 * the resultant's moment has no horizontal part), from force f and point pt (3 per sphere). */
static void foot_loads(const Build *b, const double *f, const double *pt, double *sum, double *cop) {
  int ng = b->s->ngrf;
  for (int k = 0; k < ng; k++) {
    double F[3] = {0, 0, 0}, M[3] = {0, 0, 0};
    for (int i = 0; i < b->ns; i++) {
      if (b->foot[i] != k) continue;
      const double *fi = f + 3 * i, *p = pt + 3 * i;
      for (int a = 0; a < 3; a++) F[a] += fi[a];
      M[0] += p[1] * fi[2] - p[2] * fi[1], M[1] += p[2] * fi[0] - p[0] * fi[2], M[2] += p[0] * fi[1] - p[1] * fi[0];
    }
    for (int a = 0; a < 3; a++) sum[3 * k + a] = F[a];
    /* p = (px, 0, pz) with p x F = M - T_y e_y: px = M_z / F_y, pz = -M_x / F_y */
    int ok = F[1] > 1;
    cop[3 * k] = ok ? M[2] / F[1] : NAN, cop[3 * k + 1] = ok ? 0 : NAN, cop[3 * k + 2] = ok ? -M[0] / F[1] : NAN;
  }
}

int track_post(const Build *b, const OcpSolution *sol, TrackResult *r, HlError *err) {
  const TrackSpec *s = b->s;
  const OsimModel *m = b->m;
  int n = b->n, na = b->na, N = sol->N, d = sol->d, ng = s->ngrf;
  Arena *A = &r->arena;
  r->N = N, r->nt = N, r->ncoords = n, r->ngrf = ng, r->njoints = m->njoints;
  /* the states at both ends and, when periodic, how far the constrained ones differ */
  r->nx = b->nx;
  r->x_start = arena_calloc(A, (size_t)b->nx, sizeof(double));
  r->x_end = arena_calloc(A, (size_t)b->nx, sizeof(double));
  if (!r->x_start || !r->x_end) return hl_error(err, HL_ERR_NOMEM, "track: out of memory");
  memcpy(r->x_start, sol->x, sizeof(double) * (size_t)b->nx);
  memcpy(r->x_end, sol->x + (size_t)N * (size_t)d * (size_t)b->nx, sizeof(double) * (size_t)b->nx);
  r->x0_periodic_err = NAN;
  if (s->periodicity.on) {
    r->x0_periodic_err = 0;
    for (int i = 0; i < b->nbnd; i++) {
      int j = b->bnd_state[i];
      r->x0_periodic_err = fmax(r->x0_periodic_err, fabs(r->x_end[j] - r->x_start[j]));
    }
  }
  size_t nn = (size_t)N * (size_t)n;
  r->t = arena_calloc(A, (size_t)N, sizeof(double));
  r->q = arena_calloc(A, nn, sizeof(double)), r->qd = arena_calloc(A, nn, sizeof(double));
  r->qdd = arena_calloc(A, nn, sizeof(double)), r->q_ref = arena_calloc(A, nn, sizeof(double));
  r->tau = arena_calloc(A, nn, sizeof(double)), r->tau_ref = arena_calloc(A, nn, sizeof(double));
  r->act = arena_calloc(A, nn, sizeof(double)), r->residual = arena_calloc(A, nn, sizeof(double));
  r->grf = arena_calloc(A, (size_t)N * 3 * (size_t)ng + 1, sizeof(double));
  r->grf_ref = arena_calloc(A, (size_t)N * 3 * (size_t)ng + 1, sizeof(double));
  r->jrf = arena_calloc(A, (size_t)N * 6 * (size_t)m->njoints + 1, sizeof(double));
  r->jrf_point = arena_calloc(A, (size_t)N * 3 * (size_t)m->njoints + 1, sizeof(double));
  r->rmse = arena_calloc(A, (size_t)n + 1, sizeof(double));
  r->rmse_tau = arena_calloc(A, (size_t)n + 1, sizeof(double));
  double *dv = arena_calloc(A, (size_t)b->nd + 1, sizeof(double));
  int nm = b->nm;
  size_t nmm = (size_t)N * (size_t)nm + 1;
  r->nmuscles = nm;
  r->a = arena_calloc(A, nmm, sizeof(double)), r->ft = arena_calloc(A, nmm, sizeof(double));
  r->f_tendon = arena_calloc(A, nmm, sizeof(double)), r->f_active = arena_calloc(A, nmm, sizeof(double));
  r->f_passive = arena_calloc(A, nmm, sizeof(double));
  r->reserve = arena_calloc(A, nn, sizeof(double)), r->muscle_moment = arena_calloc(A, nn, sizeof(double));
  double *mw = NULL, *mom = arena_calloc(A, (size_t)n + 1, sizeof(double));
  SxFunc *MF = NULL;
  if (nm) {
    if (!(MF = muscle_func(b, err))) return track_err_code(err);
    mw = arena_calloc(A, sx_func_work(MF) + 1, sizeof(double));
  }
  if ((nm && !mw) || !mom || !r->a || !r->ft || !r->f_tendon || !r->f_active || !r->f_passive || !r->reserve || !r->muscle_moment) {
    sx_func_free(MF);
    return hl_error(err, HL_ERR_NOMEM, "track: out of memory");
  }
  if (!r->t || !r->q || !r->qd || !r->qdd || !r->q_ref || !r->tau || !r->tau_ref || !r->act || !r->residual || !r->grf ||
      !r->grf_ref || !r->jrf || !r->jrf_point || !r->rmse || !r->rmse_tau || !dv) {
    sx_func_free(MF);
    return hl_error(err, HL_ERR_NOMEM, "track: out of memory");
  }
  /* numeric ID with reactions: loads in ground (support at the body's COM, given in body frame) */
  /* layout: GRF loads (zero in contact mode), spheres, support */
  ModelLoadSpec ls[TRACK_MAX_LOADS + TRACK_MAX_SPHERES + 1];
  int nl = 0, ns = b->ns;
  for (int k = 0; k < ng; k++) ls[nl++] = (ModelLoadSpec){s->grf[k].body, 0, 0};
  for (int i = 0; i < ns; i++) ls[nl++] = (ModelLoadSpec){s->contact.sphere[i].body, 0, 0};
  if (b->d_sup >= 0) ls[nl++] = (ModelLoadSpec){s->support_body, 0, s->support_body};
  HlError me;
  SxFunc *F = model_id_func_new(b->tree, nl, ls, &me);
  if (!F) {
    sx_func_free(MF);
    return hl_error(err, HL_ERR_INPUT, "track: %s", me.msg);
  }
  SxFunc *CF = NULL;
  double *cw = NULL, *cfo = NULL;
  r->nspheres = ns;
  if (b->ncop && !ns && !(r->cop = arena_calloc(A, (size_t)N * 3 * (size_t)ng + 1, sizeof(double)))) {
    sx_func_free(F);
    sx_func_free(MF);
    return hl_error(err, HL_ERR_NOMEM, "track: out of memory");
  }
  if (ns) {
    r->grf_spheres = arena_calloc(A, (size_t)N * 3 * (size_t)ng + 1, sizeof(double));
    r->cop = arena_calloc(A, (size_t)N * 3 * (size_t)ng + 1, sizeof(double));
    r->sphere_force = arena_calloc(A, (size_t)N * 3 * (size_t)ns, sizeof(double));
    r->sphere_centre = arena_calloc(A, 3 * (size_t)ns, sizeof(double));
    cfo = arena_calloc(A, 3 * (size_t)ns, sizeof(double));
    CF = sphere_func(b, err);
    if (CF) cw = arena_calloc(A, sx_func_work(CF) + 1, sizeof(double));
    if (!CF || !cw || !r->grf_spheres || !r->cop || !r->sphere_force || !r->sphere_centre || !cfo) {
      sx_func_free(CF);
      sx_func_free(F);
      sx_func_free(MF);
      return CF ? hl_error(err, HL_ERR_NOMEM, "track: out of memory") : track_err_code(err);
    }
    r->contact_k = b->pk >= 0 ? sol->p[b->pk] : s->contact.k;
    r->contact_c = b->pc >= 0 ? sol->p[b->pc] : s->contact.c;
    for (int i = 0; i < ns; i++) {
      const TrackSphere *sp = &s->contact.sphere[i];
      int src = sp->mirror >= 0 ? sp->mirror : i;
      for (int a = 0; a < 3; a++) r->sphere_centre[3 * i + a] = b->pcen[src] >= 0 ? sol->p[b->pcen[src] + a] : sp->centre[a];
      if (sp->mirror >= 0 && b->pcen[src] >= 0) r->sphere_centre[3 * i + 2] = -r->sphere_centre[3 * i + 2];
    }
  }
  double *w = arena_calloc(A, sx_func_work(F) + 1, sizeof(double));
  double *ld = arena_calloc(A, 9 * (size_t)nl + 1, sizeof(double));
  double *rx = arena_calloc(A, 6 * (size_t)m->njoints + 1, sizeof(double));
  double *xc = arena_calloc(A, (size_t)b->nx + 1, sizeof(double)), *uc = arena_calloc(A, (size_t)b->nu + 1, sizeof(double));
  double *taue = arena_calloc(A, (size_t)n + 1, sizeof(double));
  double grav[3] = {0, -s->gravity, 0};
  int iq = sx_func_in_index(F, "q"), iqd = sx_func_in_index(F, "qd"), iqdd = sx_func_in_index(F, "qdd");
  int igr = sx_func_in_index(F, "gravity"), il = sx_func_in_index(F, "loads");
  int otau = sx_func_out_index(F, "tau"), orx = sx_func_out_index(F, "reaction");
  if (!w || !ld || !rx || !xc || !uc || !taue) {
    sx_func_free(F);
    sx_func_free(MF);
    sx_func_free(CF);
    return hl_error(err, HL_ERR_NOMEM, "track: out of memory");
  }
  PathSet *ps = NULL;
  PathModelFk *fk = NULL;
  PathFrame *frames = arena_calloc(A, (size_t)m->nbodies + 1, sizeof(PathFrame));
  if (nm) {
    HlError pe = {0};
    if (!frames || path_set_new(m, PATH_SKIP_UNSUPPORTED_WRAPS, &ps, NULL, &pe) || path_model_fk_new(m, &fk, &pe)) {
      path_set_free(ps);
      sx_func_free(F);
      sx_func_free(MF);
      sx_func_free(CF);
      return hl_error(err, HL_ERR_INPUT, "track: %s", frames ? pe.msg : "out of memory");
    }
  }
  int jrc = 0;
  for (size_t i = 0; i < (size_t)N * 3 * (size_t)m->njoints; i++) r->jrf_point[i] = NAN; /* known with muscles only */
  r->max_residual = 0;
  r->worst[0] = 0;
  for (int k = 0; k < N; k++) {
    /* the solution with its coupled coordinates moved by their couplers (held at 0 in the NLP) */
    memcpy(xc, sol->x + (size_t)k * d * (size_t)sol->nx, sizeof(double) * (size_t)b->nx);
    memcpy(uc, sol->u + (size_t)k * (size_t)sol->nu, sizeof(double) * (size_t)b->nu);
    track_couple_values(m, xc, xc + n, uc);
    const double *x = xc, *u = uc;
    double t = sol->t[(size_t)k * d];
    r->t[k] = t;
    track_data_at(b, t, dv);
    for (int l = 0; l < ng; l++) {
      for (int i = 0; i < 9; i++) ld[9 * l + i] = dv[b->d_grf + 9 * l + i];
      /* layout: point, force, torque */
      double P[3] = {b->cop_of[l] >= 0 ? u[b->ucop + b->cop_of[l]] : dv[b->d_grf + 9 * l + 3], dv[b->d_grf + 9 * l + 4],
                     dv[b->d_grf + 9 * l + 5]};
      double Fv[3];
      for (int a = 0; a < 3; a++) Fv[a] = b->ngc ? u[n + na + 3 * l + a] : dv[b->d_grf + 9 * l + a];
      for (int a = 0; a < 3; a++) {
        ld[9 * l + a] = P[a], ld[9 * l + 3 + a] = ns ? 0 : Fv[a];
        ld[9 * l + 6 + a] = b->gcol[l][6] >= 0 ? dv[b->d_grf + 9 * l + 6 + a] : 0;
        r->grf[(size_t)k * 3 * ng + 3 * l + a] = Fv[a];
        if (b->ncop && !ns) r->cop[(size_t)k * 3 * ng + 3 * l + a] = b->cop_of[l] < 0 ? NAN : a == 1 ? 0 : P[a];
        r->grf_ref[(size_t)k * 3 * ng + 3 * l + a] = dv[b->d_grf + 9 * l + a];
      }
    }
    if (ns) {
      const double *cin[2] = {x, sol->p};
      double *cout[2] = {r->sphere_force + (size_t)k * 3 * ns, cfo};
      sx_func_eval(CF, cin, cout, cw);
      for (int i = 0; i < ns; i++) {
        double *L = ld + 9 * (ng + i);
        for (int a = 0; a < 3; a++) L[a] = cfo[3 * i + a], L[3 + a] = cout[0][3 * i + a], L[6 + a] = 0;
      }
      foot_loads(b, cout[0], cfo, r->grf_spheres + (size_t)k * 3 * ng, r->cop + (size_t)k * 3 * ng);
    }
    if (b->d_sup >= 0) {
      track_support_load(&m->bodies[s->support_body], dv[b->d_sup], ld + 9 * (nl - 1));
    }
    const double *in[5] = {0};
    in[iq] = x, in[iqd] = x + n, in[iqdd] = u, in[igr] = grav, in[il] = ld;
    double *out[2] = {0};
    double *tau = r->tau + (size_t)k * n;
    out[otau] = tau;
    if (orx >= 0) out[orx] = rx;
    sx_func_eval(F, in, out, w);
    for (int c = 0; c < n; c++) mom[c] = 0;
    if (nm) {
      const double *min[2] = {x, u};
      double *mout[4] = {r->f_tendon + (size_t)k * nm, r->f_active + (size_t)k * nm, r->f_passive + (size_t)k * nm, mom};
      sx_func_eval(MF, min, mout, mw);
      for (int j = 0; j < nm; j++) r->a[(size_t)k * nm + j] = x[b->xa + j], r->ft[(size_t)k * nm + j] = x[b->xf + j];
      if (!jrc) jrc = jrf_with_muscles(b, ps, fk, frames, x, u, ls, ld, nl, r->f_tendon + (size_t)k * nm, rx,
                                       r->jrf_point + (size_t)k * 3 * m->njoints, err);
    }
    for (int j = 0; j < 6 * m->njoints; j++) r->jrf[(size_t)k * 6 * m->njoints + j] = rx[j];
    /* the dynamics rows' generalized forces: a coupled coordinate's acts on its independent one */
    for (int c = 0; c < n; c++) taue[c] = tau[c];
    for (int i = 0; i < m->ncouplers; i++) {
      const OsimCoupler *cp = &m->couplers[i];
      if (!cp->enforced || s->role[cp->dependent] != TRACK_COUPLED) continue;
      double f1 = 0;
      osim_function_eval(cp->fn, x[cp->independent], &f1, NULL);
      taue[cp->independent] += cp->scale_factor * f1 * tau[cp->dependent], taue[cp->dependent] = 0;
    }
    for (int c = 0; c < n; c++) {
      size_t ix = (size_t)k * n + c;
      r->q[ix] = x[c], r->qd[ix] = x[n + c], r->qdd[ix] = u[c];
      r->q_ref[ix] = dv[b->d_q + c];
      r->tau_ref[ix] = b->tcol[c] >= 0 ? dv[b->d_tau + c] : NAN;
      int a = b->act_of[c];
      int rv = b->res_of[c];
      r->muscle_moment[ix] = mom[c];
      r->reserve[ix] = rv >= 0 ? u[b->ur + rv] : 0;
      r->act[ix] = a >= 0 ? x[2 * n + a] * s->tmax[c] : mom[c] + r->reserve[ix];
      r->residual[ix] = taue[c] - r->act[ix];
      if (fabs(r->residual[ix]) > r->max_residual) {
        r->max_residual = fabs(r->residual[ix]);
        snprintf(r->worst, sizeof r->worst, "%s at t = %.4f s", m->coords[c].name, t);
      }
      double e = r->q[ix] - r->q_ref[ix];
      r->rmse[c] += e * e / N;
      if (b->tcol[c] >= 0) r->rmse_tau[c] += (tau[c] - r->tau_ref[ix]) * (tau[c] - r->tau_ref[ix]) / N;
    }
  }
  for (int c = 0; c < n; c++) r->rmse[c] = sqrt(r->rmse[c]), r->rmse_tau[c] = b->tcol[c] >= 0 ? sqrt(r->rmse_tau[c]) : NAN;
  for (int c = 0; c < n; c++) /* not tracked: moved by its coupler */
    if (s->role[c] == TRACK_COUPLED) r->rmse[c] = r->rmse_tau[c] = NAN;
  sx_func_free(F);
  sx_func_free(MF);
  sx_func_free(CF);
  path_model_fk_free(fk);
  path_set_free(ps);
  return jrc;
}

/* The cost's terms at the solution: each term's integrand (b->term_L, on the problem's graph,
 * which must still exist, over its symbols S) compiled into one function of (x, u, p, d) and
 * integrated with the quadrature of the objective (ocp.h): OCP_QUAD_MESH sum_k h L(X_k0, U_k,
 * d_k), OCP_QUAD_RADAU sum_k sum_j h B_j L(X_kj, U_k, d_kj), the data d as ocp_set_data got
 * them (data_at). The terms add up to the objective up to rounding. */
int track_cost_terms(const Build *b, const OcpSyms *S, const OcpSolution *sol, TrackResult *r, HlError *err) {
  int nt = b->nterms, N = sol->N, d = sol->d;
  Arena *A = &r->arena;
  r->nterms = 0;
  if (!nt) return 0;
  r->term_name = arena_calloc(A, (size_t)nt, sizeof(char *));
  r->term = arena_calloc(A, (size_t)nt, sizeof(double));
  double *v = arena_calloc(A, (size_t)nt, sizeof(double)), *dv = arena_calloc(A, (size_t)b->nd + 1, sizeof(double));
  if (!r->term_name || !r->term || !v || !dv) return hl_error(err, HL_ERR_NOMEM, "track: out of memory");
  for (int i = 0; i < nt; i++)
    if (!(r->term_name[i] = arena_strdup(A, b->term_name[i] ? b->term_name[i] : "?"))) return hl_error(err, HL_ERR_NOMEM, "track: out of memory");
  SxVec in[4] = {{"x", (uint32_t)b->nx, S->x}, {"u", (uint32_t)b->nu, S->u}, {"p", (uint32_t)b->np, S->p}, {"d", (uint32_t)b->nd, S->d}};
  SxVec out = {"terms", (uint32_t)nt, b->term_L};
  HlError se;
  SxFunc *F = sx_func_new("track_cost_terms", 4, in, 1, &out, &se);
  if (!F) return hl_error(err, HL_ERR_INPUT, "track: cost terms function: %s", se.msg);
  double *w = arena_calloc(A, sx_func_work(F) + 1, sizeof(double));
  double B[OCP_MAX_DEGREE + 1] = {0}, tau[OCP_MAX_DEGREE + 1];
  if (!w || ocp_radau(d, tau, NULL, NULL, B)) {
    sx_func_free(F);
    return w ? hl_error(err, HL_ERR_INPUT, "track: cost terms: degree %d", d) : hl_error(err, HL_ERR_NOMEM, "track: out of memory");
  }
  double h = (sol->tf - sol->t0) / N;
  for (int k = 0; k < N; k++)
    for (int j = 0; j <= d; j++) {
      double wt = b->quad == OCP_QUAD_MESH ? (j == 0 ? h : 0) : (fabs(B[j]) > 1e-14 ? h * B[j] : 0);
      if (wt == 0) continue;
      size_t pt = (size_t)k * d + j;
      track_data_at(b, sol->t[pt], dv);
      const double *fin[4] = {sol->x + pt * (size_t)sol->nx, sol->u + (size_t)k * (size_t)sol->nu, sol->p, dv};
      double *fout[1] = {v};
      sx_func_eval(F, fin, fout, w);
      for (int i = 0; i < nt; i++) r->term[i] += wt * v[i];
    }
  sx_func_free(F);
  r->nterms = nt;
  return 0;
}
