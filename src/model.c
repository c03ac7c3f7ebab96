/* model.c: kinematic tree, joint transforms, body kinematics, inverse dynamics (recursive
 * Newton-Euler in the ground frame) and joint reactions, all on Sx scalars (see model.h).
 *
 * Per joint (frames as in osim.h), with Q_0 = I, Q_k = Q_k-1 R(a_k, th_k), R_FM = Q_3:
 *   u_k = Q_k-1 a_k (rotation axis k in F), w_rel = sum u_k thd_k,
 *   al_rel = sum (u_k thdd_k + (sum_{i<k} u_i thd_i) x u_k thd_k), p_FM = sum t_k a_3+k.
 * Ground-frame recursion from parent p to child b through F and M:
 *   w_b = w_p + R_F w_rel,  al_b = al_p + R_F al_rel + w_p x (R_F w_rel),
 *   o_M = o_F + d (d = R_F p_FM): v_M = v_F + w_p x d + R_F pd,
 *   a_M = a_F + al_p x d + w_p x (w_p x d) + 2 w_p x (R_F pd) + R_F pdd,
 * and rigid offsets r (F from the parent origin, the body origin from M) add
 * v += w x r, a += al x r + w x (w x r).
 * Newton-Euler: each body's inertial wrench about the ground origin,
 *   F = m (a_c - g), N_O = R (I al_B + w_B x I w_B) + c x F   (w_B = R^T w, al_B = R^T al),
 * summed over the subtree minus the external loads, is the wrench the joint transmits; its
 * moment about o_M dotted with the rotation axes (and its force with the translation axes),
 * times d(th_k)/dq, gives the generalized forces. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "hypoload/model.h"

static int fail(HlError *err, int code, const char *msg, const char *name) {
  if (err) {
    err->code = code;
    snprintf(err->msg, sizeof err->msg, "%s%s%s", msg, name ? ": " : "", name ? name : "");
  }
  return code;
}

ModelTree *model_tree_free(ModelTree *t) {
  if (!t) return NULL;
  hl_free(t->order);
  hl_free(t->joint_of);
  hl_free(t->coupled);
  hl_free(t);
  return NULL;
}

int model_tree_new(const OsimModel *m, ModelTree **out, HlError *err) {
  *out = NULL;
  ModelTree *t = hl_calloc(1, sizeof *t);
  if (!t) return fail(err, HL_ERR_NOMEM, "out of memory", NULL);
  t->osim = m;
  t->nbodies = m->nbodies;
  t->ncoords = m->ncoords;
  t->order = hl_calloc((size_t)(m->nbodies > 1 ? m->nbodies - 1 : 1), sizeof(int));
  t->joint_of = hl_calloc((size_t)m->nbodies, sizeof(int));
  t->coupled = hl_calloc((size_t)(m->ncoords ? m->ncoords : 1), sizeof(int));
  if (!t->order || !t->joint_of || !t->coupled) {
    model_tree_free(t);
    return fail(err, HL_ERR_NOMEM, "out of memory", NULL);
  }
  /* the reader built the tree from the joint graph (osim.h): each body's mobilizer and parent */
  for (int b = 0; b < m->nbodies; b++) t->joint_of[b] = b == 0 ? -1 : m->bodies[b].joint;
  for (int c = 0; c < m->ncoords; c++) t->coupled[c] = -1;
  for (int k = 0; k < m->ncouplers; k++)
    if (m->couplers[k].enforced) t->coupled[m->couplers[k].dependent] = k;
  /* parents first: repeatedly take bodies whose parent is placed (no recursion) */
  char *placed = hl_calloc((size_t)m->nbodies, 1);
  if (!placed) {
    model_tree_free(t);
    return fail(err, HL_ERR_NOMEM, "out of memory", NULL);
  }
  placed[0] = 1;
  int n = 0;
  for (int progress = 1; progress && n < m->nbodies - 1;) {
    progress = 0;
    for (int b = 1; b < m->nbodies; b++) {
      int j = t->joint_of[b], p = m->bodies[b].parent;
      if (placed[b] || j < 0 || j >= m->njoints || p < 0 || p >= m->nbodies || !placed[p]) continue;
      placed[b] = 1;
      t->order[n++] = b;
      progress = 1;
    }
  }
  hl_free(placed);
  if (n != m->nbodies - 1) {
    model_tree_free(t);
    return fail(err, HL_ERR_INPUT, "the joints do not connect every body to ground (a loop or a detached body)", NULL);
  }
  /* coupler chains must end at an independent coordinate */
  for (int k = 0; k < m->ncouplers; k++)
    if (m->couplers[k].enforced && t->coupled[m->couplers[k].independent] >= 0) {
      model_tree_free(t);
      return fail(err, HL_ERR_UNSUPPORTED, "a coupler's independent coordinate is itself coupled",
                  m->couplers[k].name);
    }
  *out = t;
  return 0;
}

void model_couple(const ModelTree *t, Sx *q, Sx *qd, Sx *qdd) {
  const OsimModel *m = t->osim;
  for (int k = 0; k < m->ncouplers; k++) {
    const OsimCoupler *c = &m->couplers[k];
    if (!c->enforced) continue;
    Sx x = q[c->independent], f, f1, f2;
    model_fn_smooth(c->fn, t->fn_smooth, x, &f, &f1, &f2);
    q[c->dependent] = sx_mulc(f, c->scale_factor);
    if (qd) qd[c->dependent] = sx_mulc(sx_mul(f1, qd[c->independent]), c->scale_factor);
    if (qd && qdd)
      qdd[c->dependent] = sx_mulc(sx_add(sx_mul(f2, sx_sq(qd[c->independent])), sx_mul(f1, qdd[c->independent])),
                                  c->scale_factor);
  }
}

/* Body-fixed X-Y-Z Euler angles to a rotation matrix, row-major. */
static void euler_xyz(const double r[3], double M[9]) {
  double c1 = cos(r[0]), s1 = sin(r[0]), c2 = cos(r[1]), s2 = sin(r[1]), c3 = cos(r[2]), s3 = sin(r[2]);
  M[0] = c2 * c3;                M[1] = -c2 * s3;               M[2] = s2;
  M[3] = c1 * s3 + s1 * s2 * c3; M[4] = c1 * c3 - s1 * s2 * s3; M[5] = -s1 * c2;
  M[6] = s1 * s3 - c1 * s2 * c3; M[7] = s1 * c3 + c1 * s2 * s3; M[8] = c1 * c2;
}

static SxM33 rot_axis(const double a[3], Sx th) {
  if (a[1] == 0 && a[2] == 0 && a[0] == 1) return sx_m33_rotx(th);
  if (a[0] == 0 && a[2] == 0 && a[1] == 1) return sx_m33_roty(th);
  if (a[0] == 0 && a[1] == 0 && a[2] == 1) return sx_m33_rotz(th);
  return sx_m33_axis_angle(a, th);
}

static SxV3 v3c(SxGraph *g, const double v[3]) { return sx_v3_num(g, v[0], v[1], v[2]); }

/* v += w x r, a += al x r + w x (w x r), for a rigid offset r (ground coordinates) */
static void carry(int level, SxV3 w, SxV3 al, SxV3 r, SxV3 *v, SxV3 *a) {
  if (level >= 1) *v = sx_v3_add(*v, sx_v3_cross(w, r));
  if (level >= 2) *a = sx_v3_add(*a, sx_v3_add(sx_v3_cross(al, r), sx_v3_cross(w, sx_v3_cross(w, r))));
}

/* A frame fixed in body P at offset `off`: its rotation, origin, and the origin's velocity and
 * acceleration in ground. */
static void frame_on(SxGraph *g, int level, const ModelBodyKin *P, const OsimOffset *off, SxM33 *R, SxV3 *o,
                     SxV3 *v, SxV3 *a) {
  double E[9];
  euler_xyz(off->r, E);
  *R = sx_m33_mul(P->R, sx_m33_num(g, E));
  SxV3 r = sx_m33_mulv(P->R, v3c(g, off->p));
  *o = sx_v3_add(P->o, r), *v = P->v, *a = P->a;
  carry(level, P->w, P->al, r, v, a);
}

/* Body B from a joint frame fixed in it at offset `off`: the frame's rotation RX and origin oX
 * (velocity v, acceleration a), the body's angular velocity w and acceleration al. */
static void body_at_frame(SxGraph *g, int level, const OsimOffset *off, SxM33 RX, SxV3 oX, SxV3 w, SxV3 al,
                          SxV3 v, SxV3 a, ModelBodyKin *B) {
  double C[9];
  euler_xyz(off->r, C);
  B->R = sx_m33_mul(RX, sx_m33_transpose(sx_m33_num(g, C)));
  SxV3 e = sx_v3_neg(sx_m33_mulv(B->R, v3c(g, off->p)));
  B->o = sx_v3_add(oX, e);
  B->w = w, B->al = al, B->v = v, B->a = a;
  carry(level, w, al, e, &B->v, &B->a);
}

int model_kin(const ModelTree *t, SxGraph *g, const Sx *q, const Sx *qd, const Sx *qdd, Arena *a,
              ModelKin *out, HlError *err) {
  const OsimModel *m = t->osim;
  memset(out, 0, sizeof *out);
  out->g = g;
  out->t = t;
  out->level = qd ? (qdd ? 2 : 1) : 0;
  out->body = arena_calloc(a, (size_t)m->nbodies, sizeof *out->body);
  out->joint = arena_calloc(a, (size_t)(m->njoints ? m->njoints : 1), sizeof *out->joint);
  if (!out->body || !out->joint) return fail(err, HL_ERR_NOMEM, "out of memory", NULL);
  int level = out->level;
  SxV3 zero = sx_v3_zero(g);
  ModelBodyKin *gb = &out->body[0];
  gb->R = sx_m33_identity(g);
  gb->o = gb->w = gb->v = gb->al = gb->a = zero;
  for (int bi = 0; bi < m->nbodies - 1; bi++) {
    int b = t->order[bi];
    const OsimJoint *J = &m->joints[t->joint_of[b]];
    ModelJointKin *jk = &out->joint[t->joint_of[b]];
    ModelBodyKin *B = &out->body[b];
    /* the spatial transform X_FM(q) in F: Q = R_FM, relative angular velocity and acceleration,
     * the M origin p and its derivatives, each axis in F (u) */
    SxM33 Q = sx_m33_identity(g);
    SxV3 wrel = zero, alrel = zero, p = zero, pd = zero, pdd = zero, u[6];
    for (int k = 0; k < 6; k++) {
      const OsimTransformAxis *ax = &J->axes[k];
      Sx th = sx_c(zero.x, 0.0), f1 = th, f2 = th;
      if (ax->fn) {
        Sx x = ax->coord >= 0 ? q[ax->coord] : sx_c(zero.x, 0.0);
        model_fn_smooth(ax->fn, t->fn_smooth, x, &th, &f1, &f2);
      }
      Sx thd = sx_c(zero.x, 0.0), thdd = thd;
      if (ax->coord >= 0 && level >= 1) thd = sx_mul(f1, qd[ax->coord]);
      if (ax->coord >= 0 && level >= 2)
        thdd = sx_add(sx_mul(f2, sx_sq(qd[ax->coord])), sx_mul(f1, qdd[ax->coord]));
      jk->dfdq[k] = ax->coord >= 0 ? f1 : sx_c(zero.x, 0.0);
      SxV3 av = v3c(g, ax->axis);
      if (k < 3) {
        u[k] = sx_m33_mulv(Q, av); /* axis k in F */
        if (level >= 2) alrel = sx_v3_add(alrel, sx_v3_add(sx_v3_scale(thdd, u[k]), sx_v3_cross(wrel, sx_v3_scale(thd, u[k]))));
        if (level >= 1) wrel = sx_v3_add(wrel, sx_v3_scale(thd, u[k]));
        if (ax->fn) Q = sx_m33_mul(Q, rot_axis(ax->axis, th));
      } else {
        u[k] = av;
        p = sx_v3_add(p, sx_v3_scale(th, av));
        if (level >= 1) pd = sx_v3_add(pd, sx_v3_scale(thd, av));
        if (level >= 2) pdd = sx_v3_add(pdd, sx_v3_scale(thdd, av));
      }
    }
    SxM33 RF, RM;
    SxV3 oF, vF, aF, oM, vM, aM;
    if (!J->reversed) { /* parent (inboard) -> F -> M -> child */
      const ModelBodyKin *P = &out->body[J->parent];
      frame_on(g, level, P, &J->in_parent, &RF, &oF, &vF, &aF);
      for (int k = 0; k < 6; k++) jk->axis[k] = sx_m33_mulv(RF, u[k]);
      SxV3 d = sx_m33_mulv(RF, p);
      oM = sx_v3_add(oF, d), vM = zero, aM = zero;
      SxV3 wb = zero, alb = zero;
      if (level >= 1) {
        SxV3 Rpd = sx_m33_mulv(RF, pd), Rw = sx_m33_mulv(RF, wrel);
        vM = sx_v3_add(sx_v3_add(vF, sx_v3_cross(P->w, d)), Rpd);
        wb = sx_v3_add(P->w, Rw);
        if (level >= 2) {
          aM = sx_v3_add(sx_v3_add(aF, sx_v3_cross(P->al, d)), sx_v3_cross(P->w, sx_v3_cross(P->w, d)));
          aM = sx_v3_add(aM, sx_v3_add(sx_v3_scalec(2.0, sx_v3_cross(P->w, Rpd)), sx_m33_mulv(RF, pdd)));
          alb = sx_v3_add(sx_v3_add(P->al, sx_m33_mulv(RF, alrel)), sx_v3_cross(P->w, Rw));
        }
      }
      RM = sx_m33_mul(RF, Q);
      body_at_frame(g, level, &J->in_child, RM, oM, wb, alb, vM, aM, B);
    } else { /* reversed: written child (inboard) -> M -> F = M X_FM^-1 -> written parent */
      const ModelBodyKin *P = &out->body[J->child];
      frame_on(g, level, P, &J->in_child, &RM, &oM, &vM, &aM);
      RF = sx_m33_mul(RM, sx_m33_transpose(Q));
      for (int k = 0; k < 6; k++) jk->axis[k] = sx_m33_mulv(RF, u[k]);
      /* o_M = o_F + d; w_M = w_F + W, W = R_F wrel; al_M = al_F + R_F alrel + w_F x W;
       * v_M = v_F + w_F x d + R_F pd; a_M = a_F + al_F x d + w_F x (w_F x d) + 2 w_F x R_F pd
       * + R_F pdd: solved for the F side */
      SxV3 d = sx_m33_mulv(RF, p);
      oF = sx_v3_sub(oM, d), vF = zero, aF = zero;
      SxV3 wF = zero, alF = zero;
      if (level >= 1) {
        SxV3 Rpd = sx_m33_mulv(RF, pd), W = sx_m33_mulv(RF, wrel);
        wF = sx_v3_sub(P->w, W);
        vF = sx_v3_sub(sx_v3_sub(vM, sx_v3_cross(wF, d)), Rpd);
        if (level >= 2) {
          alF = sx_v3_sub(sx_v3_sub(P->al, sx_m33_mulv(RF, alrel)), sx_v3_cross(wF, W));
          SxV3 acc = sx_v3_add(sx_v3_cross(alF, d), sx_v3_cross(wF, sx_v3_cross(wF, d)));
          acc = sx_v3_add(acc, sx_v3_add(sx_v3_scalec(2.0, sx_v3_cross(wF, Rpd)), sx_m33_mulv(RF, pdd)));
          aF = sx_v3_sub(aM, acc);
        }
      }
      body_at_frame(g, level, &J->in_parent, RF, oF, wF, alF, vF, aF, B);
    }
    jk->RF = RF;
    jk->oF = oF;
    jk->oM = oM;
  }
  if (sx_graph_status(g) != 0) return fail(err, sx_graph_status(g), "expression graph error", sx_graph_error(g));
  return 0;
}

SxV3 model_station_pos(const ModelKin *k, int body, SxV3 p) {
  const ModelBodyKin *B = &k->body[body];
  return sx_v3_add(B->o, sx_m33_mulv(B->R, p));
}

SxV3 model_station_vel(const ModelKin *k, int body, SxV3 p) {
  const ModelBodyKin *B = &k->body[body];
  return sx_v3_add(B->v, sx_v3_cross(B->w, sx_m33_mulv(B->R, p)));
}

SxV3 model_station_acc(const ModelKin *k, int body, SxV3 p) {
  const ModelBodyKin *B = &k->body[body];
  SxV3 r = sx_m33_mulv(B->R, p);
  return sx_v3_add(B->a, sx_v3_add(sx_v3_cross(B->al, r), sx_v3_cross(B->w, sx_v3_cross(B->w, r))));
}

void model_station_jac(const ModelKin *k, int body, SxV3 p, Sx *Jac) {
  const ModelTree *t = k->t;
  const OsimModel *m = t->osim;
  SxGraph *g = k->g;
  for (int i = 0; i < 3 * t->ncoords; i++) Jac[i] = sx_num(g, 0.0);
  SxV3 s = model_station_pos(k, body, p);
  for (int b = body; b != 0;) {
    int j = t->joint_of[b];
    const OsimJoint *J = &m->joints[j];
    const ModelJointKin *jk = &k->joint[j];
    for (int a = 0; a < 6; a++) {
      int c = J->axes[a].coord;
      if (c < 0) continue;
      SxV3 col = a < 3 ? sx_v3_cross(jk->axis[a], sx_v3_sub(s, jk->oM)) : jk->axis[a];
      col = sx_v3_scale(jk->dfdq[a], col);
      if (J->reversed) col = sx_v3_neg(col); /* the point is on the F side: it moves by -X_FM */
      Jac[c] = sx_add(Jac[c], col.x);
      Jac[t->ncoords + c] = sx_add(Jac[t->ncoords + c], col.y);
      Jac[2 * t->ncoords + c] = sx_add(Jac[2 * t->ncoords + c], col.z);
    }
    b = m->bodies[b].parent;
  }
}

void model_euler_xyz(SxM33 R, Sx a[3]) {
  Sx s2 = sx_fmax(sx_c(R.m[0][2], -1.0), sx_fmin(sx_c(R.m[0][2], 1.0), R.m[0][2])); /* rounding */
  a[0] = sx_atan2(sx_neg(R.m[1][2]), R.m[2][2]);
  a[1] = sx_asin(s2);
  a[2] = sx_atan2(sx_neg(R.m[0][1]), R.m[0][0]);
}

void model_com(const ModelKin *k, SxV3 *pos, SxV3 *vel, SxV3 *acc) {
  const OsimModel *m = k->t->osim;
  SxGraph *g = k->g;
  SxV3 sp = sx_v3_zero(g), sv = sp, sa = sp;
  double mt = osim_total_mass(m);
  for (int b = 1; b < m->nbodies; b++) {
    double mb = m->bodies[b].mass;
    if (mb == 0) continue;
    SxV3 c = v3c(g, m->bodies[b].com);
    sp = sx_v3_add(sp, sx_v3_scalec(mb, model_station_pos(k, b, c)));
    if (vel && k->level >= 1) sv = sx_v3_add(sv, sx_v3_scalec(mb, model_station_vel(k, b, c)));
    if (acc && k->level >= 2) sa = sx_v3_add(sa, sx_v3_scalec(mb, model_station_acc(k, b, c)));
  }
  double s = mt > 0 ? 1.0 / mt : 0.0;
  if (pos) *pos = sx_v3_scalec(s, sp);
  if (vel) *vel = sx_v3_scalec(s, sv);
  if (acc) *acc = sx_v3_scalec(s, sa);
}

void model_path_loads(SxGraph *g, int n, const int *body, const SxV3 *x, Sx tension, ModelLoad *out) {
  SxV3 zero = sx_v3_zero(g);
  for (int i = 0; i < n; i++) out[i] = (ModelLoad){body[i], x[i], zero, zero};
  for (int i = 0; i + 1 < n; i++) {
    SxV3 d = sx_v3_sub(x[i + 1], x[i]);
    Sx len = sx_v3_norm(d);
    /* unit vector times tension; a zero-length segment (coincident points) gives no force */
    Sx s = sx_if_else(sx_gt(len, sx_c(len, 0.0)), sx_div(tension, len), sx_c(len, 0.0));
    SxV3 f = sx_v3_scale(s, d);
    out[i].force = sx_v3_add(out[i].force, f);
    out[i + 1].force = sx_v3_sub(out[i + 1].force, f);
  }
}

int model_id(const ModelKin *k, SxV3 gravity, int nloads, const ModelLoad *loads, Sx *tau,
             ModelWrench *wrench, HlError *err) {
  const ModelTree *t = k->t;
  const OsimModel *m = t->osim;
  SxGraph *g = k->g;
  if (k->level < 2) return fail(err, HL_ERR_INPUT, "inverse dynamics needs accelerations", NULL);
  /* per-body wrench about the ground origin: f, n (then accumulated into subtrees) */
  SxV3 *f = hl_calloc((size_t)m->nbodies, sizeof *f);
  SxV3 *n = hl_calloc((size_t)m->nbodies, sizeof *n);
  if (!f || !n) {
    hl_free(f), hl_free(n);
    return fail(err, HL_ERR_NOMEM, "out of memory", NULL);
  }
  SxV3 zero = sx_v3_zero(g);
  for (int b = 0; b < m->nbodies; b++) f[b] = n[b] = zero;
  for (int b = 1; b < m->nbodies; b++) {
    const OsimBody *ob = &m->bodies[b];
    const ModelBodyKin *B = &k->body[b];
    SxV3 com = v3c(g, ob->com);
    SxV3 c = model_station_pos(k, b, com);
    if (ob->mass != 0) {
      SxV3 ac = model_station_acc(k, b, com);
      f[b] = sx_v3_scalec(ob->mass, sx_v3_sub(ac, gravity));
      n[b] = sx_v3_cross(c, f[b]);
    }
    const double *I = ob->inertia;
    if (I[0] || I[1] || I[2] || I[3] || I[4] || I[5]) {
      double Im[9] = {I[0], I[3], I[4], I[3], I[1], I[5], I[4], I[5], I[2]};
      SxM33 In = sx_m33_num(g, Im);
      SxV3 wB = sx_m33_tmulv(B->R, B->w), alB = sx_m33_tmulv(B->R, B->al);
      SxV3 NB = sx_v3_add(sx_m33_mulv(In, alB), sx_v3_cross(wB, sx_m33_mulv(In, wB)));
      n[b] = sx_v3_add(n[b], sx_m33_mulv(B->R, NB));
    }
  }
  for (int i = 0; i < nloads; i++) {
    const ModelLoad *L = &loads[i];
    if (L->body <= 0 || L->body >= m->nbodies) continue; /* loads on ground do nothing */
    f[L->body] = sx_v3_sub(f[L->body], L->force);
    n[L->body] = sx_v3_sub(n[L->body], sx_v3_add(L->torque, sx_v3_cross(L->point, L->force)));
  }
  /* children before parents: accumulate subtrees and project on the joint axes */
  for (int c = 0; c < t->ncoords; c++) tau[c] = sx_num(g, 0.0);
  for (int bi = m->nbodies - 2; bi >= 0; bi--) {
    int b = t->order[bi];
    int j = t->joint_of[b];
    const OsimJoint *J = &m->joints[j];
    const ModelJointKin *jk = &k->joint[j];
    /* the wrench on the written child by the joint, about o_M: the subtree's own when the
     * child is outboard; reversed, the subtree hangs from the written parent and the child
     * gets the opposite. tau is its projection on the axes either way (virtual power of the
     * relative motion of M with respect to F). */
    SxV3 fc = f[b], nM = sx_v3_sub(n[b], sx_v3_cross(jk->oM, f[b]));
    if (J->reversed) fc = sx_v3_neg(fc), nM = sx_v3_neg(nM);
    for (int a = 0; a < 6; a++) {
      int c = J->axes[a].coord;
      if (c < 0) continue;
      Sx proj = a < 3 ? sx_v3_dot(jk->axis[a], nM) : sx_v3_dot(jk->axis[a], fc);
      tau[c] = sx_add(tau[c], sx_mul(jk->dfdq[a], proj));
    }
    if (wrench) wrench[j].f = fc, wrench[j].n = nM;
    int up = m->bodies[b].parent;
    f[up] = sx_v3_add(f[up], f[b]);
    n[up] = sx_v3_add(n[up], n[b]);
  }
  hl_free(f);
  hl_free(n);
  if (sx_graph_status(g) != 0) return fail(err, sx_graph_status(g), "expression graph error", sx_graph_error(g));
  return 0;
}

void model_reaction(const ModelKin *k, const ModelWrench *w, int joint, int on_child, int frame,
                    SxV3 *f, SxV3 *mo, SxV3 *p) {
  const ModelJointKin *jk = &k->joint[joint];
  SxV3 F = w[joint].f, N = w[joint].n, at = jk->oM;
  if (!on_child) { /* the parent gets the opposite wrench, taken about the F origin */
    F = sx_v3_neg(F);
    N = sx_v3_sub(sx_v3_neg(N), sx_v3_cross(sx_v3_sub(jk->oM, jk->oF), w[joint].f));
    at = jk->oF;
  }
  const ModelBodyKin *B = &k->body[frame];
  *f = sx_m33_tmulv(B->R, F);
  *mo = sx_m33_tmulv(B->R, N);
  *p = sx_m33_tmulv(B->R, sx_v3_sub(at, B->o));
}
