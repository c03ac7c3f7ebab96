/* track_refid.c: the lab's inverse dynamics of a trial (track_reference_id) and the trial's
 * kinematics and GRF columns it shares with the problem. */
#include "track_impl.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* The trial's kinematics column of every coordinate (-1: none, allowed for a locked one and for
 * the dependent coordinate of an enforced coupler, which its coupler moves). */
int track_coord_columns(const OsimModel *m, const DataTrial *tr, long *qcol, HlError *err) {
  for (int c = 0; c < m->ncoords; c++) {
    qcol[c] = data_reference_find(tr->angles, m->coords[c].name);
    int coupled = 0;
    for (int k = 0; k < m->ncouplers; k++) coupled |= m->couplers[k].enforced && m->couplers[k].dependent == c;
    if (qcol[c] < 0 && !m->coords[c].locked && !coupled)
      return hl_error(err, HL_ERR_INPUT, "%s: no kinematics column for coordinate '%s' of %s", tr->name ? tr->name : "trial", m->coords[c].name, m->file);
  }
  return 0;
}

/* The trial's GRF columns of every load of s: per load force x/y/z, point x/y/z, torque x/y/z
 * (-1: none) and their factor to N / m / N m (body weight for a "BW" column). The force is
 * required, the point too unless need_point is 0, the free torque is optional. */
int track_grf_columns(const TrackSpec *s, int need_point, long gcol[][9], double gscale[][9], HlError *err) {
  const OsimModel *m = s->model;
  const DataTrial *tr = s->trial;
  for (int k = 0; k < s->ngrf; k++) {
    const TrackGrf *G = &s->grf[k];
    if (!tr->grf) return hl_error(err, HL_ERR_INPUT, "track: GRF loads given but the trial has no GRF");
    if (G->body < 1 || G->body >= m->nbodies) return hl_error(err, HL_ERR_INPUT, "track: GRF load %d: bad body %d", k, G->body);
    const char *ids[3] = {G->force_id, G->point_id, G->torque_id};
    for (int part = 0; part < 3; part++)
      for (int a = 0; a < 3; a++) {
        int i = 3 * part + a;
        gcol[k][i] = -1, gscale[k][i] = 1;
        if (!ids[part] || !*ids[part]) {
          if (part == 0 || (part == 1 && need_point))
            return hl_error(err, HL_ERR_INPUT, "track: GRF load %d lacks its %s identifier", k, part ? "point" : "force");
          continue;
        }
        char nm[256];
        snprintf(nm, sizeof nm, "%s%c", ids[part], 'x' + a);
        gcol[k][i] = data_reference_find(tr->grf, nm);
        if (gcol[k][i] < 0 && part > 0 && !need_point) continue; /* CoP not needed */
        if (gcol[k][i] < 0) return hl_error(err, HL_ERR_INPUT, "%s: no GRF column '%s'", tr->name ? tr->name : "trial", nm);
        if (strcmp(tr->grf->units[gcol[k][i]], "BW") == 0) gscale[k][i] = tr->body_weight;
      }
  }
  return 0;
}

/* The support force f (N, vertical, ground) at body B's mass centre, as a load of
 * model_id_func's layout (point in B's frame, force, torque). */
void track_support_load(const OsimBody *B, double f, double *L) {
  L[0] = B->com[0], L[1] = B->com[1], L[2] = B->com[2];
  L[3] = 0, L[4] = f, L[5] = 0, L[6] = L[7] = L[8] = 0;
}

int track_reference_id(const TrackSpec *s, size_t nt, const double *t, double *tau, HlError *err) {
  const OsimModel *m = s->model;
  const DataTrial *tr = s->trial;
  int n = m->ncoords, ng = s->ngrf, nl = ng + (s->support_body >= 0 && tr->support ? 1 : 0);
  if (ng > TRACK_MAX_LOADS) return hl_error(err, HL_ERR_INPUT, "track: more than %d GRF loads", TRACK_MAX_LOADS);
  long *qcol = calloc((size_t)n + 1, sizeof *qcol), gcol[TRACK_MAX_LOADS][9];
  double gscale[TRACK_MAX_LOADS][9];
  if (!qcol) return hl_error(err, HL_ERR_NOMEM, "track: out of memory");
  int rc = track_coord_columns(m, tr, qcol, err);
  if (!rc) rc = track_grf_columns(s, 1, gcol, gscale, err);
  ModelTree *tree = NULL;
  HlError me;
  if (!rc && model_tree_new(m, &tree, &me)) rc = hl_error(err, HL_ERR_INPUT, "%s: %s", m->file, me.msg);
  ModelLoadSpec ls[TRACK_MAX_LOADS + 1];
  for (int k = 0; k < ng; k++) ls[k] = (ModelLoadSpec){s->grf[k].body, 0, 0}; /* in ground */
  if (nl > ng) ls[ng] = (ModelLoadSpec){s->support_body, 0, s->support_body};
  double *q = rc ? NULL : malloc((nt * (size_t)(3 * n + 9 * nl) + 1) * sizeof *q);
  if (!rc && !q) rc = hl_error(err, HL_ERR_NOMEM, "track: out of memory");
  if (!rc) {
    double *qd = q + nt * (size_t)n, *qdd = qd + nt * (size_t)n, *ld = qdd + nt * (size_t)n, grav[3] = {0, -s->gravity, 0}, v[3];
    const OsimBody *B = nl > ng ? &m->bodies[s->support_body] : NULL;
    const double sup_scale = B && strcmp(tr->support->units[0], "BW") == 0 ? tr->body_weight : 1;
    for (size_t r = 0; r < nt; r++) {
      double *qr = q + r * (size_t)n, *qdr = qd + r * (size_t)n, *qddr = qdd + r * (size_t)n, *ldr = ld + r * (size_t)(9 * nl);
      for (int c = 0; c < n; c++) {
        v[0] = m->coords[c].default_value, v[1] = v[2] = 0;
        if (qcol[c] >= 0) data_reference_eval(tr->angles, (size_t)qcol[c], t[r], 2, v);
        qr[c] = v[0], qdr[c] = v[1], qddr[c] = v[2];
      }
      track_couple_values(m, qr, qdr, qddr);
      /* the columns are force, point, torque; model_id_func's loads point, force, torque */
      for (int k = 0; k < ng; k++)
        for (int i = 0; i < 9; i++) {
          v[0] = 0;
          if (gcol[k][i] >= 0) data_reference_eval(tr->grf, (size_t)gcol[k][i], t[r], 0, v);
          ldr[9 * k + (i < 6 ? (i + 3) % 6 : i)] = v[0] * gscale[k][i];
        }
      if (B) { /* the support force, vertical, at the body's mass centre (docs/FORMULATION.md 6.1) */
        data_reference_eval(tr->support, 0, t[r], 0, v);
        track_support_load(B, v[0] * sup_scale, ldr + 9 * ng);
      }
    }
    HlError ie;
    int e = track_id_eval(tree, nl, ls, grav, nt, q, qd, qdd, ld, tau, &ie);
    if (e) rc = hl_error(err, e, "track: %s", ie.msg);
  }
  free(q);
  free(qcol);
  model_tree_free(tree);
  return rc;
}

int track_id_eval(const ModelTree *tree, int nl, const ModelLoadSpec *ls, const double *gravity, size_t nt,
                  const double *q, const double *qd, const double *qdd, const double *loads, double *tau, HlError *err) {
  HlError me;
  SxFunc *F = model_id_func_new(tree, nl, ls, &me);
  if (!F) return hl_error(err, HL_ERR_INPUT, "%s", me.msg);
  double *w = malloc((sx_func_work(F) + 1) * sizeof *w);
  if (!w) {
    sx_func_free(F);
    return hl_error(err, HL_ERR_NOMEM, "out of memory");
  }
  const size_t n = (size_t)tree->ncoords, nld = 9 * (size_t)nl;
  const int iq = sx_func_in_index(F, "q"), iqd = sx_func_in_index(F, "qd"), iqdd = sx_func_in_index(F, "qdd");
  const int il = sx_func_in_index(F, "loads"), otau = sx_func_out_index(F, "tau");
  const double *in[5] = {0};
  double *out[2] = {0};
  in[sx_func_in_index(F, "gravity")] = gravity;
  for (size_t r = 0; r < nt; r++) {
    in[iq] = q + r * n, in[iqd] = qd + r * n, in[iqdd] = qdd + r * n, in[il] = loads + r * nld;
    out[otau] = tau + r * n;
    sx_func_eval(F, in, out, w);
  }
  free(w);
  sx_func_free(F);
  return 0;
}
