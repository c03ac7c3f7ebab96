/* path.c: muscle path geometry from an OpenSim model — active points, wrapping, length and
 * moment arms (OpenSim's GeometryPath rules, our own implementation). */
#include "hypoload/path.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "hypoload/arena.h"

typedef struct {
  double R[9]; /* wrap frame in its body */
  PathCylinder cyl;
  PathSphere sph;
  PathEllipsoid ell;
  int supported;
} WrapInfo;

struct PathSet {
  const OsimModel *m;
  WrapInfo *wraps; /* per model wrap object */
  int flags;
};

static void euler_xyz(const double r[3], double R[9]) {
  /* body-fixed X-Y-Z: R = Rx(r0) Ry(r1) Rz(r2) */
  double c0 = cos(r[0]), s0 = sin(r[0]), c1 = cos(r[1]), s1 = sin(r[1]), c2 = cos(r[2]),
         s2 = sin(r[2]);
  R[0] = c1 * c2, R[1] = -c1 * s2, R[2] = s1;
  R[3] = c0 * s2 + s0 * s1 * c2, R[4] = c0 * c2 - s0 * s1 * s2, R[5] = -s0 * c1;
  R[6] = s0 * s2 - c0 * s1 * c2, R[7] = s0 * c2 + c0 * s1 * s2, R[8] = c0 * c1;
}

static const char *wrap_kind_name(OsimWrapKind k) {
  switch (k) {
  case OSIM_WRAP_CYLINDER: return "WrapCylinder";
  case OSIM_WRAP_SPHERE: return "WrapSphere";
  case OSIM_WRAP_ELLIPSOID: return "WrapEllipsoid";
  case OSIM_WRAP_TORUS: return "WrapTorus";
  }
  return "wrap object";
}

int path_set_new(const OsimModel *m, int flags, PathSet **out, int *n_skipped, HlError *err) {
  *out = NULL;
  if (n_skipped) *n_skipped = 0;
  PathSet *ps = hl_calloc(1, sizeof *ps);
  if (!ps || (m->nwraps && !(ps->wraps = hl_calloc((size_t)m->nwraps, sizeof *ps->wraps)))) {
    hl_free(ps);
    return hl_error(err, HL_ERR_NOMEM, "%s: out of memory for muscle paths", m->file);
  }
  ps->m = m;
  ps->flags = flags;
  for (int w = 0; w < m->nwraps; w++) {
    const OsimWrapObject *wo = &m->wraps[w];
    WrapInfo *wi = &ps->wraps[w];
    euler_xyz(wo->xyz_body_rotation, wi->R);
    wi->supported = wo->kind == OSIM_WRAP_CYLINDER || wo->kind == OSIM_WRAP_SPHERE ||
                    wo->kind == OSIM_WRAP_ELLIPSOID;
    wi->cyl.radius = wo->radius;
    wi->cyl.length = wo->length;
    wi->cyl.axis = wo->quadrant_axis < 0 ? 0 : wo->quadrant_axis;
    wi->cyl.sign = wo->quadrant_axis < 0 ? 0 : wo->quadrant_sign;
    wi->cyl.method = flags & PATH_OPENSIM_CYLINDERS ? PATH_CYLINDER_OPENSIM : PATH_CYLINDER_GEODESIC;
    wi->sph.radius = wo->radius;
    wi->sph.axis = wi->cyl.axis;
    wi->sph.sign = wi->cyl.sign;
    memcpy(wi->ell.dim, wo->dimensions, sizeof wi->ell.dim);
    wi->ell.axis = wi->cyl.axis;
    wi->ell.sign = wi->cyl.sign;
    wi->ell.method = PATH_ELLIPSOID_HYBRID;
    if (wo->kind == OSIM_WRAP_ELLIPSOID &&
        !(wo->dimensions[0] > 0 && wo->dimensions[1] > 0 && wo->dimensions[2] > 0 &&
          isfinite(wo->dimensions[0] + wo->dimensions[1] + wo->dimensions[2]))) {
      path_set_free(ps);
      return hl_error(err, HL_ERR_INPUT,
                      "%s:%d: WrapEllipsoid '%s': dimensions %g %g %g m (expected three "
                      "positive semi-axes)",
                      m->file, wo->line, wo->name, wo->dimensions[0], wo->dimensions[1],
                      wo->dimensions[2]);
    }
    if (wo->kind == OSIM_WRAP_SPHERE && !(wo->radius > 0)) {
      path_set_free(ps);
      return hl_error(err, HL_ERR_INPUT,
                      "%s:%d: WrapSphere '%s': radius %g m (expected a positive radius)", m->file,
                      wo->line, wo->name, wo->radius);
    }
    if (wo->kind == OSIM_WRAP_CYLINDER && !(wo->radius > 0 && wo->length >= 0)) {
      path_set_free(ps);
      return hl_error(err, HL_ERR_INPUT,
                      "%s:%d: WrapCylinder '%s': radius %g m and length %g m (expected "
                      "a positive radius)",
                      m->file, wo->line, wo->name, wo->radius, wo->length);
    }
  }
  for (int k = 0; k < m->nmuscles; k++) {
    const OsimMuscle *mu = &m->muscles[k];
    if (mu->npoints < 2) {
      path_set_free(ps);
      return hl_error(err, HL_ERR_INPUT,
                      "%s:%d: muscle '%s' has %d path point%s (expected at least 2)", m->file,
                      mu->line, mu->name, mu->npoints, mu->npoints == 1 ? "" : "s");
    }
    if (mu->npoints + 2 * mu->nwraps > PATH_MAX_VERTICES) {
      path_set_free(ps);
      return hl_error(err, HL_ERR_LIMIT,
                      "%s:%d: muscle '%s' has %d points and %d wraps (at most %d "
                      "vertices are supported)",
                      m->file, mu->line, mu->name, mu->npoints, mu->nwraps, PATH_MAX_VERTICES);
    }
    for (int i = 0; i < mu->npoints; i++) {
      const OsimPathPoint *pt = &m->points[mu->first_point + i];
      if (pt->body < 0 || pt->body >= m->nbodies) {
        path_set_free(ps);
        return hl_error(err, HL_ERR_REF, "%s:%d: muscle '%s', path point '%s': unknown body",
                        m->file, pt->line, mu->name, pt->name);
      }
      if (pt->kind == OSIM_POINT_CONDITIONAL && (pt->coord < 0 || pt->coord >= m->ncoords)) {
        path_set_free(ps);
        return hl_error(err, HL_ERR_INPUT,
                        "%s:%d: muscle '%s', ConditionalPathPoint '%s': no coordinate "
                        "(expected a model coordinate)",
                        m->file, pt->line, mu->name, pt->name);
      }
      if (pt->kind == OSIM_POINT_MOVING)
        for (int c = 0; c < 3; c++)
          if (pt->moving_fn[c] && (pt->moving_coord[c] < 0 || pt->moving_coord[c] >= m->ncoords)) {
            path_set_free(ps);
            return hl_error(err, HL_ERR_INPUT,
                            "%s:%d: muscle '%s', MovingPathPoint '%s': the %c location "
                            "has no coordinate",
                            m->file, pt->line, mu->name, pt->name, "xyz"[c]);
          }
    }
    for (int j = 0; j < mu->nwraps; j++) {
      const OsimPathWrap *pw = &m->pathwraps[mu->first_wrap + j];
      const OsimWrapObject *wo = &m->wraps[pw->wrap];
      if (ps->wraps[pw->wrap].supported) continue;
      if (!(flags & PATH_SKIP_UNSUPPORTED_WRAPS)) {
        path_set_free(ps);
        return hl_error(err, HL_ERR_UNSUPPORTED,
                        "%s:%d: muscle '%s' wraps over %s '%s', which is not supported "
                        "(supported: WrapCylinder, WrapSphere, WrapEllipsoid)",
                        m->file, wo->line, mu->name, wrap_kind_name(wo->kind), wo->name);
      }
      if (n_skipped) (*n_skipped)++;
    }
  }
  *out = ps;
  return 0;
}

PathSet *path_set_free(PathSet *ps) {
  if (ps) {
    hl_free(ps->wraps);
    hl_free(ps);
  }
  return NULL;
}

const OsimModel *path_set_model(const PathSet *ps) { return ps->m; }

static void to_ground(const PathFrame *f, const double *x, double *y) {
  for (int i = 0; i < 3; i++) y[i] = f->R[3 * i] * x[0] + f->R[3 * i + 1] * x[1] + f->R[3 * i + 2] * x[2] + f->p[i];
}
static double dist3(const double *a, const double *b) {
  return sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
}

/* Wrap frame W in ground: R_GW = R_GB R_BW, p_GW = p_GB + R_GB t. */
static void wrap_frame(const PathSet *ps, int w, const PathFrame *frames, double *Rgw, double *pgw) {
  const OsimWrapObject *wo = &ps->m->wraps[w];
  const PathFrame *fb = &frames[wo->body];
  const double *Rbw = ps->wraps[w].R;
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++)
      Rgw[3 * i + j] = fb->R[3 * i] * Rbw[j] + fb->R[3 * i + 1] * Rbw[3 + j] + fb->R[3 * i + 2] * Rbw[6 + j];
  to_ground(fb, wo->translation, pgw);
}

static double path_total(const PathVertex *v, int n) {
  double l = 0;
  for (int i = 0; i + 1 < n; i++)
    l += v[i + 1].wrap >= 0 && v[i + 1].wrap == v[i].wrap ? v[i + 1].wrap_length
                                                          : dist3(v[i].ground, v[i + 1].ground);
  return l;
}

/* Tries wrap object w on segment (a, b); fills the two tangent vertices. */
static int wrap_segment(const PathSet *ps, int w, OsimWrapMethod method, const PathFrame *frames,
                        const PathVertex *a, const PathVertex *b, PathVertex *t1, PathVertex *t2) {
  double Rgw[9], pgw[3], pa[3], pb[3];
  wrap_frame(ps, w, frames, Rgw, pgw);
  for (int i = 0; i < 3; i++) { /* p_W = R_GW^T (x - p_GW) */
    pa[i] = pb[i] = 0;
    for (int j = 0; j < 3; j++) {
      pa[i] += Rgw[3 * j + i] * (a->ground[j] - pgw[j]);
      pb[i] += Rgw[3 * j + i] * (b->ground[j] - pgw[j]);
    }
  }
  double r1[3], r2[3], wl;
  int st;
  if (ps->m->wraps[w].kind == OSIM_WRAP_SPHERE) {
    st = path_wrap_sphere(&ps->wraps[w].sph, pa, pb, r1, r2, &wl);
  } else if (ps->m->wraps[w].kind == OSIM_WRAP_ELLIPSOID) {
    PathEllipsoid ell = ps->wraps[w].ell;
    ell.method = method == OSIM_WRAP_MIDPOINT ? PATH_ELLIPSOID_MIDPOINT
                 : method == OSIM_WRAP_AXIAL  ? PATH_ELLIPSOID_AXIAL
                                              : PATH_ELLIPSOID_HYBRID;
    st = path_wrap_ellipsoid(&ell, pa, pb, r1, r2, &wl);
  } else {
    st = path_wrap_cylinder(&ps->wraps[w].cyl, pa, pb, r1, r2, &wl);
  }
  if (st != PATH_WRAP_WRAPPED && st != PATH_WRAP_MANDATORY) return st;
  const OsimWrapObject *wo = &ps->m->wraps[w];
  PathVertex *tv[2] = {t1, t2};
  double *rr[2] = {r1, r2};
  for (int k = 0; k < 2; k++) {
    PathVertex *v = tv[k];
    for (int i = 0; i < 3; i++) {
      v->ground[i] = pgw[i] + Rgw[3 * i] * rr[k][0] + Rgw[3 * i + 1] * rr[k][1] + Rgw[3 * i + 2] * rr[k][2];
      v->local[i] = wo->translation[i];
      for (int j = 0; j < 3; j++) v->local[i] += ps->wraps[w].R[3 * i + j] * rr[k][j];
    }
    v->body = wo->body;
    v->wrap = w;
    v->point = -1;
    v->wrap_length = k == 1 ? wl : 0.0;
  }
  return st;
}

int path_length(const PathSet *ps, int k, const PathFrame *frames, const double *q, double *length,
                PathVertex *verts, int *nverts, HlError *err) {
  const OsimModel *m = ps->m;
  const OsimMuscle *mu = &m->muscles[k];
  PathVertex path[PATH_MAX_VERTICES];
  int orig[PATH_MAX_VERTICES]; /* path-point index of each vertex, -1 for tangent points */
  int n = 0;
  for (int i = 0; i < mu->npoints; i++) {
    const OsimPathPoint *pt = &m->points[mu->first_point + i];
    if (pt->kind == OSIM_POINT_CONDITIONAL &&
        !(q[pt->coord] >= pt->range[0] && q[pt->coord] <= pt->range[1]))
      continue;
    PathVertex *v = &path[n];
    memcpy(v->local, pt->location, sizeof v->local);
    if (pt->kind == OSIM_POINT_MOVING)
      for (int c = 0; c < 3; c++)
        if (pt->moving_fn[c]) v->local[c] = osim_function_eval(pt->moving_fn[c], q[pt->moving_coord[c]], NULL, NULL);
    v->body = pt->body;
    v->wrap = -1;
    v->wrap_length = 0;
    v->point = mu->first_point + i;
    to_ground(&frames[pt->body], v->local, v->ground);
    orig[n++] = i;
  }
  if (n < 2) {
    return hl_error(err, HL_ERR_NUMERIC,
                    "%s:%d: muscle '%s' has %d active path point%s at this pose "
                    "(expected at least 2)",
                    m->file, mu->line, mu->name, n, n == 1 ? "" : "s");
  }
  int nw = 0, wlist[PATH_MAX_VERTICES];
  for (int j = 0; j < mu->nwraps; j++) {
    const OsimPathWrap *pw = &m->pathwraps[mu->first_wrap + j];
    if (ps->wraps[pw->wrap].supported && m->wraps[pw->wrap].active) wlist[nw++] = j;
  }
  if (nw > 0) {
    int order[PATH_MAX_VERTICES], result[PATH_MAX_VERTICES];
    for (int i = 0; i < nw; i++) order[i] = i, result[i] = PATH_WRAP_NONE;
    int max_iter = nw < 2 ? 1 : 8;
    double last = INFINITY;
    for (int it = 0; it < max_iter; it++) {
      for (int oi = 0; oi < nw; oi++) {
        const OsimPathWrap *pw = &m->pathwraps[mu->first_wrap + wlist[order[oi]]];
        int w = pw->wrap;
        result[oi] = PATH_WRAP_NONE;
        /* take this wrap's tangent points out of the path */
        for (int j = 0; j < n; j++)
          if (path[j].wrap == w) {
            memmove(&path[j], &path[j + 2], sizeof *path * (size_t)(n - j - 2));
            memmove(&orig[j], &orig[j + 2], sizeof *orig * (size_t)(n - j - 2));
            n -= 2;
            break;
          }
        /* segment range: first and last active path points within the PathWrap range */
        int lo = pw->range[0] < 1 ? 0 : pw->range[0] - 1;
        int hi = pw->range[1] < 1 ? mu->npoints - 1 : pw->range[1] - 1;
        int start = -1, end = -1;
        for (int j = 0; j < n; j++)
          if (orig[j] >= lo && orig[j] <= hi) {
            if (start < 0) start = j;
            end = j;
          }
        if (start < 0 || end <= start) continue;
        PathVertex best[2];
        int best_at = -1;
        double best_change = INFINITY;
        for (int j = start; j < end; j++) {
          if (path[j].wrap >= 0 && path[j].wrap == path[j + 1].wrap) continue;
          PathVertex t[2];
          int st = wrap_segment(ps, w, pw->method, frames, &path[j], &path[j + 1], &t[0], &t[1]);
          result[oi] = st;
          if (st == PATH_WRAP_MANDATORY) {
            best[0] = t[0], best[1] = t[1], best_at = j;
            break;
          }
          if (st == PATH_WRAP_WRAPPED) {
            double change = dist3(path[j].ground, t[0].ground) + t[1].wrap_length +
                            dist3(t[1].ground, path[j + 1].ground) -
                            dist3(path[j].ground, path[j + 1].ground);
            if (change < best_change) best[0] = t[0], best[1] = t[1], best_at = j, best_change = change;
          }
        }
        if (best_at >= 0) {
          int at = best_at + 1;
          memmove(&path[at + 2], &path[at], sizeof *path * (size_t)(n - at));
          memmove(&orig[at + 2], &orig[at], sizeof *orig * (size_t)(n - at));
          path[at] = best[0], path[at + 1] = best[1];
          orig[at] = orig[at + 1] = -1;
          n += 2;
        }
      }
      double l = path_total(path, n);
      if (fabs(l - last) < 0.0005) break;
      last = l;
      if (it == 0 && nw > 1 && result[0] == PATH_WRAP_NONE && result[1] == PATH_WRAP_INSIDE) {
        /* the first object did not wrap because the second holds a point inside: swap them */
        order[0] = 1, order[1] = 0;
        int w0 = m->pathwraps[mu->first_wrap + wlist[0]].wrap;
        for (int j = 0; j < n; j++)
          if (path[j].wrap == w0) {
            memmove(&path[j], &path[j + 2], sizeof *path * (size_t)(n - j - 2));
            memmove(&orig[j], &orig[j + 2], sizeof *orig * (size_t)(n - j - 2));
            n -= 2;
            break;
          }
      }
    }
  }
  double l = path_total(path, n);
  if (!(l > 0) || !isfinite(l)) {
    return hl_error(err, HL_ERR_NUMERIC,
                    "%s:%d: muscle '%s' has path length %g m at this pose (its points "
                    "coincide or the pose is not finite)",
                    m->file, mu->line, mu->name, l);
  }
  *length = l;
  if (verts) memcpy(verts, path, sizeof *path * (size_t)n);
  if (nverts) *nverts = n;
  return 0;
}

size_t path_eval_work(const PathSet *ps) {
  return (size_t)ps->m->ncoords + (size_t)ps->m->nbodies * 12;
}

void path_apply_couplers(const OsimModel *m, double *q) {
  for (int i = 0; i < m->ncouplers; i++) {
    const OsimCoupler *cp = &m->couplers[i];
    if (cp->independent >= 0 && cp->dependent >= 0 && cp->fn)
      q[cp->dependent] = cp->scale_factor * osim_function_eval(cp->fn, q[cp->independent], NULL, NULL);
  }
}

/* Set coordinate c to value x in qq and move every coupled coordinate it drives. */
static void set_coord(const OsimModel *m, double *qq, int c, double x) {
  qq[c] = x;
  for (int i = 0; i < m->ncouplers; i++) {
    const OsimCoupler *cp = &m->couplers[i];
    if (cp->independent == c && cp->dependent >= 0 && cp->fn)
      qq[cp->dependent] = cp->scale_factor * osim_function_eval(cp->fn, x, NULL, NULL);
  }
}

int path_eval_all(const PathSet *ps, PathKinematicsFn fk, void *ctx, const double *q, int nc,
                  const int *coords, double *lengths, double *arms, const double *qdot,
                  double *velocities, double *work, HlError *err) {
  const OsimModel *m = ps->m;
  int rc;
  double *qq = work;
  PathFrame *frames = (PathFrame *)(work + m->ncoords);
  memcpy(qq, q, sizeof *qq * (size_t)m->ncoords);
  if (fk(ctx, qq, frames) != 0) {
    return hl_error(err, HL_ERR_NUMERIC, "%s: kinematics failed at this pose", m->file);
  }
  for (int k = 0; k < m->nmuscles; k++)
    if ((rc = path_length(ps, k, frames, qq, &lengths[k], NULL, NULL, err)) != 0) return rc;
  if (velocities)
    for (int k = 0; k < m->nmuscles; k++) velocities[k] = 0;
  if (!arms && !velocities) return 0;
  if (arms)
    for (size_t i = 0; i < (size_t)m->nmuscles * nc; i++) arms[i] = 0;
  for (int j = 0; j < nc; j++) {
    int c = coords[j];
    /* central difference; h balances truncation (h^2 l'''/6) and rounding (1e-16 l / h) */
    const double h = 1e-6;
    for (int side = 1; side >= -1; side -= 2) {
      memcpy(qq, q, sizeof *qq * (size_t)m->ncoords);
      set_coord(m, qq, c, q[c] + side * h);
      if (fk(ctx, qq, frames) != 0) {
        return hl_error(err, HL_ERR_NUMERIC, "%s: kinematics failed at this pose", m->file);
      }
      for (int k = 0; k < m->nmuscles; k++) {
        double l;
        if ((rc = path_length(ps, k, frames, qq, &l, NULL, NULL, err)) != 0) return rc;
        double dl = side * l / (2 * h); /* this side's share of dl/dq_c */
        if (arms) arms[(size_t)k * nc + j] -= dl;
        if (velocities) velocities[k] += dl * qdot[c];
      }
    }
  }
  return 0;
}

void path_point_forces(const PathVertex *v, int n, double tension, double *force) {
  for (int i = 0; i < 3 * n; i++) force[i] = 0;
  for (int i = 0; i + 1 < n; i++) {
    if (v[i + 1].wrap >= 0 && v[i + 1].wrap == v[i].wrap) continue; /* over the wrap surface */
    double d[3], len = 0;
    for (int a = 0; a < 3; a++) d[a] = v[i + 1].ground[a] - v[i].ground[a], len += d[a] * d[a];
    len = sqrt(len);
    if (!(len > 0)) continue;
    for (int a = 0; a < 3; a++) {
      force[3 * i + a] += tension * d[a] / len;
      force[3 * (i + 1) + a] -= tension * d[a] / len;
    }
  }
}

size_t path_force_work(const PathSet *ps) {
  const OsimModel *m = ps->m;
  return path_eval_work(ps) + (size_t)m->nbodies * 12 + (size_t)m->nmuscles * PATH_MAX_VERTICES * 6;
}

int path_eval_forces(const PathSet *ps, PathKinematicsFn fk, void *ctx, const double *q, int nc,
                     const int *coords, double *lengths, double *gen, double *work, HlError *err) {
  const OsimModel *m = ps->m;
  int rc;
  double *qq = work;
  PathFrame *frames = (PathFrame *)(work + m->ncoords);
  PathFrame *fp = frames + m->nbodies;
  double *fv = (double *)(fp + m->nbodies); /* per muscle: forces at its vertices, 3 each */
  double *lv = fv + (size_t)m->nmuscles * PATH_MAX_VERTICES * 3; /* their body-fixed points */
  int nv_all[m->nmuscles > 0 ? m->nmuscles : 1];
  memcpy(qq, q, sizeof *qq * (size_t)m->ncoords);
  if (fk(ctx, qq, frames) != 0) {
    return hl_error(err, HL_ERR_NUMERIC, "%s: kinematics failed at this pose", m->file);
  }
  int vbody[m->nmuscles > 0 ? m->nmuscles : 1][PATH_MAX_VERTICES];
  int vpoint[m->nmuscles > 0 ? m->nmuscles : 1][PATH_MAX_VERTICES];
  for (int k = 0; k < m->nmuscles; k++) {
    PathVertex vv[PATH_MAX_VERTICES];
    int nv = 0;
    if ((rc = path_length(ps, k, frames, qq, &lengths[k], vv, &nv, err)) != 0) return rc;
    nv_all[k] = nv;
    path_point_forces(vv, nv, 1.0, fv + (size_t)k * PATH_MAX_VERTICES * 3);
    for (int i = 0; i < nv; i++) {
      vbody[k][i] = vv[i].body;
      vpoint[k][i] = vv[i].point >= 0 && m->points[vv[i].point].kind == OSIM_POINT_MOVING ? vv[i].point : -1;
      memcpy(lv + ((size_t)k * PATH_MAX_VERTICES + i) * 3, vv[i].local, sizeof vv[i].local);
    }
  }
  for (size_t i = 0; i < (size_t)m->nmuscles * nc; i++) gen[i] = 0;
  const double h = 1e-6;
  for (int j = 0; j < nc; j++) {
    int c = coords[j];
    for (int side = 1; side >= -1; side -= 2) {
      memcpy(qq, q, sizeof *qq * (size_t)m->ncoords);
      set_coord(m, qq, c, q[c] + side * h);
      if (fk(ctx, qq, fp) != 0) {
        return hl_error(err, HL_ERR_NUMERIC, "%s: kinematics failed at this pose", m->file);
      }
      for (int k = 0; k < m->nmuscles; k++)
        for (int i = 0; i < nv_all[k]; i++) {
          double x[3], loc[3];
          memcpy(loc, lv + ((size_t)k * PATH_MAX_VERTICES + i) * 3, sizeof loc);
          if (vpoint[k][i] >= 0) { /* a moving point also moves in its body (OpenSim adds
                                      that work as a generalized force too) */
            const OsimPathPoint *pt = &m->points[vpoint[k][i]];
            for (int a = 0; a < 3; a++)
              if (pt->moving_fn[a]) loc[a] = osim_function_eval(pt->moving_fn[a], qq[pt->moving_coord[a]], NULL, NULL);
          }
          to_ground(&fp[vbody[k][i]], loc, x);
          const double *f = fv + ((size_t)k * PATH_MAX_VERTICES + i) * 3;
          gen[(size_t)k * nc + j] += side * (f[0] * x[0] + f[1] * x[1] + f[2] * x[2]) / (2 * h);
        }
    }
  }
  return 0;
}
