/* model_compiled.c: compiled functions (SxFunc) for inverse dynamics, joint reactions and
 * station kinematics, built once from symbolic q, qd, qdd (see model.h). */
#include <stdio.h>
#include <string.h>

#include "hypoload/model.h"

static void sxerr_to(HlError *err, const HlError *se, const char *what) {
  if (!err) return;
  err->code = se->code ? se->code : -1;
  snprintf(err->msg, sizeof err->msg, "%.60s: %.190s", what, se->msg);
}

typedef struct {
  SxGraph *g;
  Arena a;
  Sx *q, *qd, *qdd;
} Syms;

static int syms_new(const ModelTree *t, Syms *s, HlError *err) {
  memset(s, 0, sizeof *s);
  arena_init(&s->a);
  s->g = sx_graph_new();
  int n = t->ncoords;
  size_t sz = (size_t)(n ? n : 1) * sizeof(Sx);
  s->q = arena_alloc(&s->a, sz);
  s->qd = arena_alloc(&s->a, sz);
  s->qdd = arena_alloc(&s->a, sz);
  if (!s->g || !s->q || !s->qd || !s->qdd) {
    if (err) err->code = HL_ERR_NOMEM, snprintf(err->msg, sizeof err->msg, "out of memory");
    return HL_ERR_NOMEM;
  }
  const OsimModel *m = t->osim;
  for (int i = 0; i < n; i++) {
    char nm[300];
    s->q[i] = sx_sym(s->g, m->coords[i].name);
    snprintf(nm, sizeof nm, "%s_u", m->coords[i].name);
    s->qd[i] = sx_sym(s->g, nm);
    snprintf(nm, sizeof nm, "%s_udot", m->coords[i].name);
    s->qdd[i] = sx_sym(s->g, nm);
  }
  return 0;
}

static void syms_free(Syms *s) {
  sx_graph_free(s->g);
  arena_free(&s->a);
}

SxFunc *model_id_func_new(const ModelTree *t, int nloads, const ModelLoadSpec *specs, HlError *err) {
  Syms s;
  if (syms_new(t, &s, err)) {
    syms_free(&s);
    return NULL;
  }
  const OsimModel *m = t->osim;
  SxFunc *fn = NULL;
  int nj = m->njoints, n = t->ncoords;
  Sx grav[3];
  sx_sym_vec(s.g, "gravity", 3, grav);
  Sx *lsym = arena_alloc(&s.a, (size_t)(9 * nloads + 1) * sizeof(Sx));
  ModelLoad *loads = arena_alloc(&s.a, (size_t)(nloads + 1) * sizeof *loads);
  Sx *tau = arena_alloc(&s.a, (size_t)(n + 1) * sizeof(Sx));
  Sx *react = arena_alloc(&s.a, (size_t)(6 * nj + 1) * sizeof(Sx));
  ModelWrench *w = arena_alloc(&s.a, (size_t)(nj + 1) * sizeof *w);
  if (!lsym || !loads || !tau || !react || !w) {
    if (err) err->code = HL_ERR_NOMEM, snprintf(err->msg, sizeof err->msg, "out of memory");
    syms_free(&s);
    return NULL;
  }
  if (nloads) sx_sym_vec(s.g, "load", (uint32_t)(9 * nloads), lsym);
  ModelKin k;
  int ok = model_kin(t, s.g, s.q, s.qd, s.qdd, &s.a, &k, err) == 0;
  for (int i = 0; ok && i < nloads; i++) {
    const ModelLoadSpec *sp = &specs[i];
    if (sp->body < 0 || sp->body >= t->nbodies || sp->force_frame < 0 || sp->force_frame >= t->nbodies ||
        sp->point_frame < 0 || sp->point_frame >= t->nbodies) {
      if (err) err->code = HL_ERR_REF, snprintf(err->msg, sizeof err->msg, "load %d: body or frame index out of range", i);
      ok = 0;
      break;
    }
    SxV3 p = sx_v3(lsym[9 * i], lsym[9 * i + 1], lsym[9 * i + 2]);
    SxV3 f = sx_v3(lsym[9 * i + 3], lsym[9 * i + 4], lsym[9 * i + 5]);
    SxV3 tq = sx_v3(lsym[9 * i + 6], lsym[9 * i + 7], lsym[9 * i + 8]);
    const ModelBodyKin *F = &k.body[sp->force_frame], *P = &k.body[sp->point_frame];
    loads[i].body = sp->body;
    loads[i].point = sp->point_frame ? sx_v3_add(P->o, sx_m33_mulv(P->R, p)) : p;
    loads[i].force = sp->force_frame ? sx_m33_mulv(F->R, f) : f;
    loads[i].torque = sp->force_frame ? sx_m33_mulv(F->R, tq) : tq;
  }
  if (ok &&
      model_id(&k, sx_v3(grav[0], grav[1], grav[2]), nloads, loads, tau, w, err) == 0) {
    for (int j = 0; j < nj; j++) {
      react[6 * j] = w[j].f.x, react[6 * j + 1] = w[j].f.y, react[6 * j + 2] = w[j].f.z;
      react[6 * j + 3] = w[j].n.x, react[6 * j + 4] = w[j].n.y, react[6 * j + 5] = w[j].n.z;
    }
    SxVec in[5] = {{"q", (uint32_t)n, s.q}, {"qd", (uint32_t)n, s.qd}, {"qdd", (uint32_t)n, s.qdd},
                   {"gravity", 3, grav}, {"loads", (uint32_t)(9 * nloads), lsym}};
    SxVec out[2] = {{"tau", (uint32_t)n, tau}, {"reaction", (uint32_t)(6 * nj), react}};
    HlError se = {0};
    fn = sx_func_new("model_id", 5, in, 2, out, &se);
    if (!fn) sxerr_to(err, &se, "building the inverse-dynamics function");
  }
  syms_free(&s);
  return fn;
}

SxFunc *model_station_func_new(const ModelTree *t, int ns, const int *bodies, const double *points,
                               HlError *err) {
  Syms s;
  if (syms_new(t, &s, err)) {
    syms_free(&s);
    return NULL;
  }
  SxFunc *fn = NULL;
  int n = t->ncoords;
  Sx *pos = arena_alloc(&s.a, (size_t)(3 * ns + 1) * sizeof(Sx));
  Sx *vel = arena_alloc(&s.a, (size_t)(3 * ns + 1) * sizeof(Sx));
  Sx *acc = arena_alloc(&s.a, (size_t)(3 * ns + 1) * sizeof(Sx));
  ModelKin k;
  if (!pos || !vel || !acc) {
    if (err) err->code = HL_ERR_NOMEM, snprintf(err->msg, sizeof err->msg, "out of memory");
  } else if (model_kin(t, s.g, s.q, s.qd, s.qdd, &s.a, &k, err) == 0) {
    for (int i = 0; i < ns; i++) {
      SxV3 p = sx_v3_num(s.g, points[3 * i], points[3 * i + 1], points[3 * i + 2]);
      SxV3 x = model_station_pos(&k, bodies[i], p), v = model_station_vel(&k, bodies[i], p),
           a = model_station_acc(&k, bodies[i], p);
      pos[3 * i] = x.x, pos[3 * i + 1] = x.y, pos[3 * i + 2] = x.z;
      vel[3 * i] = v.x, vel[3 * i + 1] = v.y, vel[3 * i + 2] = v.z;
      acc[3 * i] = a.x, acc[3 * i + 1] = a.y, acc[3 * i + 2] = a.z;
    }
    SxVec in[3] = {{"q", (uint32_t)n, s.q}, {"qd", (uint32_t)n, s.qd}, {"qdd", (uint32_t)n, s.qdd}};
    SxVec out[3] = {{"pos", (uint32_t)(3 * ns), pos}, {"vel", (uint32_t)(3 * ns), vel}, {"acc", (uint32_t)(3 * ns), acc}};
    HlError se = {0};
    fn = sx_func_new("model_stations", 3, in, 3, out, &se);
    if (!fn) sxerr_to(err, &se, "building the station function");
  }
  syms_free(&s);
  return fn;
}

/* BodyKinematics: per non-ground body (tree order t->order) and then the whole-body mass
 * centre, 6 numbers each: "pos" = mass centre in ground and body-fixed X-Y-Z angles (rad);
 * "vel" = mass-centre velocity and angular velocity (ground); "acc" = the same accelerations. */
SxFunc *model_bodykin_func_new(const ModelTree *t, HlError *err) {
  Syms s;
  if (syms_new(t, &s, err)) {
    syms_free(&s);
    return NULL;
  }
  SxFunc *fn = NULL;
  int n = t->ncoords, nb = t->nbodies - 1, no = 6 * (nb + 1);
  Sx *pos = arena_alloc(&s.a, (size_t)no * sizeof(Sx));
  Sx *vel = arena_alloc(&s.a, (size_t)no * sizeof(Sx));
  Sx *acc = arena_alloc(&s.a, (size_t)no * sizeof(Sx));
  ModelKin k;
  if (!pos || !vel || !acc) {
    if (err) err->code = HL_ERR_NOMEM, snprintf(err->msg, sizeof err->msg, "out of memory");
  } else if (model_kin(t, s.g, s.q, s.qd, s.qdd, &s.a, &k, err) == 0) {
    for (int i = 0; i <= nb; i++) {
      SxV3 x, v, a, w, al;
      Sx e[3];
      if (i < nb) {
        int b = t->order[i];
        const double *c = t->osim->bodies[b].com;
        SxV3 p = sx_v3_num(s.g, c[0], c[1], c[2]);
        x = model_station_pos(&k, b, p), v = model_station_vel(&k, b, p), a = model_station_acc(&k, b, p);
        model_euler_xyz(k.body[b].R, e);
        w = k.body[b].w, al = k.body[b].al;
      } else {
        model_com(&k, &x, &v, &a);
        e[0] = e[1] = e[2] = sx_num(s.g, 0);
        w = al = sx_v3_zero(s.g);
      }
      Sx *P = pos + 6 * i, *V = vel + 6 * i, *A = acc + 6 * i;
      P[0] = x.x, P[1] = x.y, P[2] = x.z, P[3] = e[0], P[4] = e[1], P[5] = e[2];
      V[0] = v.x, V[1] = v.y, V[2] = v.z, V[3] = w.x, V[4] = w.y, V[5] = w.z;
      A[0] = a.x, A[1] = a.y, A[2] = a.z, A[3] = al.x, A[4] = al.y, A[5] = al.z;
    }
    SxVec in[3] = {{"q", (uint32_t)n, s.q}, {"qd", (uint32_t)n, s.qd}, {"qdd", (uint32_t)n, s.qdd}};
    SxVec out[3] = {{"pos", (uint32_t)no, pos}, {"vel", (uint32_t)no, vel}, {"acc", (uint32_t)no, acc}};
    HlError se = {0};
    fn = sx_func_new("model_bodykin", 3, in, 3, out, &se);
    if (!fn) sxerr_to(err, &se, "building the body-kinematics function");
  }
  syms_free(&s);
  return fn;
}
