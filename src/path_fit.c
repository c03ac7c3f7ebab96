/* path_fit.c: polynomial surrogates for a model's muscles — sample poses, path geometry at
 * each, spanned coordinates, lowest acceptable order (docs/FORMULATION.md 5.3-5.4). */
#include "hypoload/path.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "hypoload/arena.h"

int path_fit_model(const PathSet *ps, PathKinematicsFn fk, void *ctx, const double *q_default,
                   const PathFitSpec *sp, int n_muscles, const int *muscles, const double *l_slack,
                   PathSurrogate *out, HlError *err) {
  const OsimModel *m = path_set_model(ps);
  const int S = sp->n_samples, nc = sp->n_coords, nm = m->nmuscles;
  if (S < 1 || nc < 1) {
    return hl_error(err, HL_ERR_INPUT,
                    "surrogate fit: %d samples over %d coordinates (expected >= 1 each)", S, nc);
  }
  for (int j = 0; j < nc; j++)
    if (sp->coords[j] < 0 || sp->coords[j] >= m->ncoords || !(sp->lo[j] <= sp->hi[j])) {
      return hl_error(err, HL_ERR_INPUT,
                      "surrogate fit: candidate %d (coordinate index %d) has range "
                      "[%g, %g] (expected a model coordinate and lo <= hi)",
                      j, sp->coords[j], sp->lo[j], sp->hi[j]);
    }
  for (int i = 0; i < n_muscles && muscles; i++)
    if (muscles[i] < 0 || muscles[i] >= nm) {
      return hl_error(err, HL_ERR_INPUT, "surrogate fit: muscle index %d out of range", muscles[i]);
    }
  int status = HL_ERR_INTERNAL;
  double *poses = hl_malloc(sizeof(double) * (size_t)S * nc);
  double *len = hl_malloc(sizeof(double) * (size_t)S * nm);          /* S x nm */
  double *arm = hl_malloc(sizeof(double) * (size_t)S * nm * nc);     /* S x nm x nc */
  double *q = hl_malloc(sizeof(double) * (size_t)m->ncoords);
  double *work = hl_malloc(sizeof(double) * path_eval_work(ps));
  double *lk = hl_malloc(sizeof(double) * (size_t)nm), *ak = hl_malloc(sizeof(double) * (size_t)nm * nc);
  double *fq = hl_malloc(sizeof(double) * (size_t)S * PATH_POLY_MAX_DOF);
  double *fl = hl_malloc(sizeof(double) * (size_t)S), *fd = hl_malloc(sizeof(double) * (size_t)S * PATH_POLY_MAX_DOF);
  double *sums = hl_malloc(sizeof(double) * (size_t)nc);
  if (!poses || !len || !arm || !q || !work || !lk || !ak || !fq || !fl || !fd || !sums) {
    status =
        hl_error(err, HL_ERR_NOMEM, "surrogate fit: out of memory (%d samples, %d muscles)", S, nm);
    goto done;
  }
  if (path_poly_sample(S, nc, sp->lo, sp->hi, sp->stratified, sp->seed, poses) != 0) {
    status = hl_error(err, HL_ERR_INPUT, "surrogate fit: cannot sample poses");
    goto done;
  }
  for (int s = 0; s < S; s++) {
    memcpy(q, q_default, sizeof *q * (size_t)m->ncoords);
    for (int j = 0; j < nc; j++) q[sp->coords[j]] = poses[(size_t)s * nc + j];
    path_apply_couplers(m, q);
    status = path_eval_all(ps, fk, ctx, q, nc, sp->coords, lk, ak, NULL, NULL, work, err);
    if (status != 0) goto done;
    memcpy(len + (size_t)s * nm, lk, sizeof *lk * (size_t)nm);
    memcpy(arm + (size_t)s * nm * nc, ak, sizeof *ak * (size_t)nm * nc);
  }
  for (int i = 0; i < n_muscles; i++) {
    int k = muscles ? muscles[i] : i;
    PathSurrogate *o = &out[i];
    memset(o, 0, sizeof *o);
    o->muscle = k;
    o->l_min = INFINITY, o->l_max = -INFINITY;
    for (int s = 0; s < S; s++) {
      double l = len[(size_t)s * nm + k];
      if (l < o->l_min) o->l_min = l;
      if (l > o->l_max) o->l_max = l;
    }
    if (l_slack && l_slack[i] >= o->l_max) {
      status = hl_error(err, HL_ERR_INPUT,
                        "%s:%d: muscle '%s': tendon_slack_length %g m is longer than its "
                        "path at every sampled pose (at most %g m)",
                        m->file, m->muscles[k].line, m->muscles[k].name, l_slack[i], o->l_max);
      goto done;
    }
    /* spanned candidates, keeping the (at most 4) largest |sum of moment arms| */
    for (int j = 0; j < nc; j++) {
      double t = 0;
      for (int s = 0; s < S; s++) t += arm[((size_t)s * nm + k) * nc + j];
      sums[j] = fabs(t);
      if (sums[j] > sp->poly.span_threshold) o->n_spanned_all++;
    }
    int chosen[PATH_POLY_MAX_DOF], nch = 0;
    for (int pick = 0; pick < PATH_POLY_MAX_DOF; pick++) {
      int best = -1;
      for (int j = 0; j < nc; j++) {
        int used = 0;
        for (int u = 0; u < nch; u++) used |= chosen[u] == j;
        if (!used && sums[j] > sp->poly.span_threshold && (best < 0 || sums[j] > sums[best])) best = j;
      }
      if (best < 0) break;
      chosen[nch++] = best;
    }
    for (int a = 1; a < nch; a++) /* candidate order */
      for (int b = a; b > 0 && chosen[b] < chosen[b - 1]; b--) {
        int t = chosen[b];
        chosen[b] = chosen[b - 1], chosen[b - 1] = t;
      }
    if (nch == 0) { /* spans none of the candidates: nothing to fit */
      o->status = PATH_SURROGATE_NONE;
      continue;
    }
    o->n_dof = nch;
    for (int u = 0; u < nch; u++) o->coord[u] = sp->coords[chosen[u]];
    for (int s = 0; s < S; s++) {
      fl[s] = len[(size_t)s * nm + k];
      for (int u = 0; u < nch; u++) {
        fq[(size_t)s * nch + u] = poses[(size_t)s * nc + chosen[u]];
        fd[(size_t)s * nch + u] = arm[((size_t)s * nm + k) * nc + chosen[u]];
      }
    }
    int st = path_poly_fit_auto(S, nch, fq, fl, fd, &sp->poly, &o->fit, err);
    if (st < 0) {
      status = st;
      goto done;
    }
    o->status = st;
  }
  status = 0;
done:
  hl_free(poses), hl_free(len), hl_free(arm), hl_free(q), hl_free(work), hl_free(lk), hl_free(ak);
  hl_free(fq), hl_free(fl), hl_free(fd), hl_free(sums);
  return status;
}

/* "name_r" <-> "name_l" */
static int mirror_name(const char *name, char *out, size_t n) {
  size_t len = strlen(name);
  if (len < 3 || len + 1 > n || name[len - 2] != '_' || (name[len - 1] != 'r' && name[len - 1] != 'l'))
    return -1;
  memcpy(out, name, len + 1);
  out[len - 1] = name[len - 1] == 'r' ? 'l' : 'r';
  return 0;
}

int path_surrogate_mirror(const OsimModel *m, const PathSurrogate *s, PathSurrogate *out,
                          HlError *err) {
  char name[512];
  const char *mname = m->muscles[s->muscle].name;
  int k = mirror_name(mname, name, sizeof name) == 0 ? osim_find_muscle(m, name) : -1;
  if (k < 0) {
    return hl_error(err, HL_ERR_REF,
                    "%s: muscle '%s' has no mirror muscle (expected a name ending in _r "
                    "or _l with its twin in the model)",
                    m->file, mname);
  }
  PathSurrogate o = *s;
  o.muscle = k;
  for (int u = 0; u < s->n_dof; u++) {
    const char *cname = m->coords[s->coord[u]].name;
    int c = mirror_name(cname, name, sizeof name) == 0 ? osim_find_coord(m, name) : -1;
    if (c < 0) {
      return hl_error(err, HL_ERR_REF,
                      "%s: coordinate '%s' of muscle '%s' has no mirror coordinate", m->file, cname,
                      mname);
    }
    o.coord[u] = c;
  }
  *out = o;
  return 0;
}
