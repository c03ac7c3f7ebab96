/* scale.c: scale factors from marker measurements and manual scales, and a model scaled by them
 * as OpenSim's ScaleTool does (see scale.h). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "hypoload/path.h"
#include "hypoload/scale.h"

ScaleResult *scale_result_free(ScaleResult *r) {
  if (!r) return NULL;
  arena_free(&r->arena);
  hl_free(r);
  return NULL;
}

static int find_marker(const OsimModel *m, const char *name) {
  for (int i = 0; i < m->nmarkers; i++)
    if (strcmp(m->markers[i].name, name) == 0) return i;
  return -1;
}

/* Coordinates in the default pose: default values, couplers applied (OpenSim's
 * applyDefaultConfiguration). */
static void default_pose(const OsimModel *m, double *q) {
  for (int c = 0; c < m->ncoords; c++) q[c] = m->coords[c].default_value;
  path_apply_couplers(m, q);
}

/* Every body's frame in the default pose (frames: nbodies). */
static int default_frames(const OsimModel *m, PathFrame *frames, HlError *err) {
  PathModelFk *fk = NULL;
  double *q = hl_malloc(sizeof(double) * (size_t)(m->ncoords ? m->ncoords : 1));
  if (!q) return hl_error(err, HL_ERR_NOMEM, "out of memory");
  int st = path_model_fk_new(m, &fk, err);
  if (st == HL_OK) {
    default_pose(m, q);
    st = path_model_fk(fk, q, frames);
    if (st != HL_OK) st = hl_error(err, st, "%s: kinematics of the default pose failed", m->file);
  }
  path_model_fk_free(fk);
  hl_free(q);
  return st;
}

static void station(const PathFrame *f, const double loc[3], double out[3]) {
  for (int i = 0; i < 3; i++)
    out[i] = f->p[i] + f->R[3 * i] * loc[0] + f->R[3 * i + 1] * loc[1] + f->R[3 * i + 2] * loc[2];
}

/* OpenSim's MarkerData::findFrameRange: the last frame at or before t0 (else the first), then the
 * first frame from there at or after t1 (else the last). */
static void frame_range(const DataTable *t, const double range[2], int *first, int *last) {
  int n = (int)t->nrows;
  *first = 0;
  *last = n - 1;
  for (int i = n - 1; i >= 0; i--)
    if (t->time[i] <= range[0]) {
      *first = i;
      break;
    }
  for (int i = *first; i < n; i++)
    if (t->time[i] >= range[1]) {
      *last = i;
      break;
    }
}

/* The marker's three columns in the trial, or an error naming the trial and the measurement. */
static int trial_columns(const DataTable *t, const char *marker, const OsimScaleSetup *su,
                         const OsimMeasurement *ms, long col[3], HlError *err) {
  char name[300];
  for (int k = 0; k < 3; k++) {
    snprintf(name, sizeof name, "%s_%c", marker, "xyz"[k]);
    col[k] = data_table_find(t, name);
    if (col[k] < 0)
      return hl_error(err, HL_ERR_REF, "%s:%d: <Measurement name=\"%s\">: marker '%s' is not in the static trial %s",
                      su->file, ms->line, ms->name, marker, t->path);
  }
  return HL_OK;
}

/* The factor of one measurement (scale.h), its pair distances in out. */
static int measure(const OsimModel *m, const PathFrame *frames, const DataTable *t, int first,
                   int last, const OsimScaleSetup *su, const OsimMeasurement *ms, Arena *a,
                   ScaleMeasured *out, HlError *err) {
  out->name = ms->name;
  out->npairs = ms->npairs;
  out->model = arena_calloc(a, (size_t)ms->npairs, sizeof(double));
  out->experimental = arena_calloc(a, (size_t)ms->npairs, sizeof(double));
  if (!out->model || !out->experimental) return hl_error(err, HL_ERR_NOMEM, "out of memory");
  double sum = 0;
  for (int p = 0; p < ms->npairs; p++) {
    const char *nm[2] = {ms->pairs[p].a, ms->pairs[p].b};
    double g[2][3];
    long col[2][3];
    for (int k = 0; k < 2; k++) {
      int mk = find_marker(m, nm[k]);
      if (mk < 0)
        return hl_error(err, HL_ERR_REF, "%s:%d: <Measurement name=\"%s\">: marker '%s' is not on the model %s",
                        su->file, ms->line, ms->name, nm[k], m->file);
      station(&frames[m->markers[mk].body], m->markers[mk].location, g[k]);
      int st = trial_columns(t, nm[k], su, ms, col[k], err);
      if (st) return st;
    }
    double dm = sqrt((g[0][0] - g[1][0]) * (g[0][0] - g[1][0]) + (g[0][1] - g[1][1]) * (g[0][1] - g[1][1]) +
                     (g[0][2] - g[1][2]) * (g[0][2] - g[1][2]));
    /* markers closer than 1 micrometre: the ratio would be meaningless (or infinite) */
    if (!(dm > 1e-6))
      return hl_error(err, HL_ERR_INPUT, "%s:%d: <Measurement name=\"%s\">: markers '%s' and '%s' coincide on the model %s (distance %g m)",
                      su->file, ms->line, ms->name, nm[0], nm[1], m->file, dm);
    double de = 0;
    int n = 0;
    for (int i = first; i <= last; i++) {
      double d2 = 0;
      for (int k = 0; k < 3; k++) {
        double u = data_table_col(t, (size_t)col[0][k])[i], v = data_table_col(t, (size_t)col[1][k])[i];
        d2 += (u - v) * (u - v);
      }
      if (isnan(d2)) continue; /* a gap in either marker: the frame drops out of the average */
      de += sqrt(d2);
      n++;
    }
    if (n == 0)
      return hl_error(err, HL_ERR_INPUT, "%s:%d: <Measurement name=\"%s\">: markers '%s' and '%s' have no frame without a gap in %s between %g and %g s",
                      su->file, ms->line, ms->name, nm[0], nm[1], t->path, t->time[first], t->time[last]);
    de /= n;
    if (!(de > 1e-6))
      return hl_error(err, HL_ERR_INPUT, "%s:%d: <Measurement name=\"%s\">: markers '%s' and '%s' coincide in the static trial %s (mean distance %g m)",
                      su->file, ms->line, ms->name, nm[0], nm[1], t->path, de);
    out->model[p] = dm;
    out->experimental[p] = de;
    out->nframes = n > out->nframes ? n : out->nframes;
    sum += de / dm;
  }
  out->factor = sum / ms->npairs;
  return HL_OK;
}

int scale_compute(const OsimModel *m, const OsimScaleSetup *su, const DataTable *trc,
                  ScaleResult **out, HlError *err) {
  *out = NULL;
  ScaleResult *r = hl_calloc(1, sizeof *r);
  if (!r) return hl_error(err, HL_ERR_NOMEM, "out of memory");
  arena_init(&r->arena);
  r->first_frame = r->last_frame = -1;
  r->nbodies = m->nbodies;
  r->s = arena_alloc(&r->arena, sizeof(double) * 3 * (size_t)m->nbodies);
  r->measured = arena_calloc(&r->arena, (size_t)(su->nmeasurements ? su->nmeasurements : 1), sizeof *r->measured);
  PathFrame *frames = hl_malloc(sizeof *frames * (size_t)m->nbodies);
  int st = HL_OK;
  if (!r->s || !r->measured || !frames) {
    st = hl_error(err, HL_ERR_NOMEM, "out of memory");
    goto done;
  }
  for (int i = 0; i < 3 * m->nbodies; i++) r->s[i] = 1;
  bool frames_done = false;
  for (int step = 0; step < su->norder && st == HL_OK; step++) {
    if (su->order[step] == OSIM_SCALE_MEASUREMENTS) {
      int napply = 0;
      for (int i = 0; i < su->nmeasurements; i++) napply += su->measurements[i].apply;
      if (napply == 0) continue;
      if (!trc) {
        st = hl_error(err, HL_ERR_INPUT, "%s: the scaling order has measurements but no static trial (marker_file) is given", su->file);
        break;
      }
      if (trc->nrows == 0) {
        st = hl_error(err, HL_ERR_INPUT, "%s: the static trial has no frames", trc->path);
        break;
      }
      if (!frames_done && (st = default_frames(m, frames, err)) != HL_OK) break;
      frames_done = true;
      frame_range(trc, su->time_range, &r->first_frame, &r->last_frame);
      for (int i = 0; i < su->nmeasurements && st == HL_OK; i++) {
        const OsimMeasurement *ms = &su->measurements[i];
        if (!ms->apply) continue;
        for (int b = 0; b < ms->nbodies; b++)
          if (osim_find_body(m, ms->bodies[b].body) < 0 && r->nwarnings < SCALE_MAX_WARNINGS) {
            char buf[512];
            snprintf(buf, sizeof buf, "%s:%d: <Measurement name=\"%s\">: body '%s' of its BodyScaleSet is not in %s; skipped",
                     su->file, ms->line, ms->name, ms->bodies[b].body, m->file);
            if (!(r->warnings[r->nwarnings++] = arena_strdup(&r->arena, buf))) {
              st = hl_error(err, HL_ERR_NOMEM, "out of memory");
              goto done;
            }
          }
        ScaleMeasured *mo = &r->measured[r->nmeasured++];
        st = measure(m, frames, trc, r->first_frame, r->last_frame, su, ms, &r->arena, mo, err);
        if (st) break;
        for (int b = 0; b < ms->nbodies; b++) {
          int bi = osim_find_body(m, ms->bodies[b].body);
          if (bi < 0) continue;
          for (int k = 0; k < 3; k++)
            if (ms->bodies[b].axis[k]) r->s[3 * bi + k] = mo->factor;
        }
      }
    } else {
      for (int i = 0; i < su->nscales; i++) {
        const OsimScale *sc = &su->scales[i];
        if (!sc->apply) continue;
        int bi = osim_find_body(m, sc->segment);
        if (bi < 0) {
          st = hl_error(err, HL_ERR_REF, "%s:%d: <Scale>: unknown body '%s' in the ScaleSet (not in %s)",
                        su->file, sc->line, sc->segment, m->file);
          break;
        }
        for (int k = 0; k < 3; k++) r->s[3 * bi + k] = sc->s[k];
      }
    }
  }
  for (int i = 0; i < 3 * m->nbodies && st == HL_OK; i++)
    if (!(isfinite(r->s[i]) && r->s[i] > 0))
      st = hl_error(err, HL_ERR_NUMERIC, "%s: the scale factor of body '%s' is %g (expected a finite number > 0)",
                    su->file, m->bodies[i / 3].name, r->s[i]);
done:
  hl_free(frames);
  if (st != HL_OK) return scale_result_free(r), st;
  *out = r;
  return HL_OK;
}

/* ---- applying factors ----------------------------------------------------------------- */

/* f scaled by k: a MultiplierFunction around f, or f's own multiplier updated (OpenSim). */
static const OsimFunction *times(Arena *a, const OsimFunction *f, double k) {
  OsimFunction *g = arena_calloc(a, 1, sizeof *g);
  if (!g) return NULL;
  if (f->kind == OSIM_FN_MULTIPLIER) {
    *g = *f;
    g->scale = f->scale * k;
  } else {
    g->kind = OSIM_FN_MULTIPLIER;
    g->line = f->line;
    g->scale = k;
    g->inner = f;
  }
  return g;
}

static void mul3(double v[3], const double s[3]) {
  for (int i = 0; i < 3; i++) v[i] *= s[i];
}

/* |column k of R .* s|: the factor along the k-th axis of a frame rotated by R in the body. */
static double along(const double R[9], int k, const double s[3]) {
  double x = R[k] * s[0], y = R[3 + k] * s[1], z = R[6 + k] * s[2];
  return sqrt(x * x + y * y + z * z);
}

static bool near_equal(double a, double b) { return fabs(a - b) <= 1e-12 * fmax(1.0, fmax(fabs(a), fabs(b))); }

/* OpenSim's Body::scaleInertialProperties: mass by sx sy sz when scale_mass; inertia by s^2 for
 * uniform factors, else re-derived from a cylinder along the axis of least inertia. I is
 * xx yy zz xy xz yz. */
static void scale_inertial(OsimBody *b, const double s[3], bool scale_mass) {
  double m0 = b->mass, vol = fabs(s[0] * s[1] * s[2]);
  if (scale_mass) b->mass *= vol;
  double *I = b->inertia;
  if (b->mass <= 2.2e-16) {
    for (int i = 0; i < 6; i++) I[i] = 0;
    return;
  }
  if (near_equal(s[0], s[1]) && near_equal(s[1], s[2])) {
    double k = (scale_mass ? vol : 1) * s[0] * s[0];
    for (int i = 0; i < 6; i++) I[i] *= k;
    return;
  }
  int ax = I[0] <= I[1] ? (I[0] <= I[2] ? 0 : 2) : (I[1] <= I[2] ? 1 : 2);
  int oa = ax == 0 ? 1 : 0;
  double t = 2 * I[ax] / m0, rad = t < 0 ? 0 : sqrt(t);
  t = 12 * (I[oa] - 0.25 * m0 * rad * rad) / m0;
  double len = (t < 0 ? 0 : sqrt(t)) * s[ax];
  int o1 = (ax + 1) % 3, o2 = (ax + 2) % 3;
  double r2 = rad * s[o1] * rad * s[o2], m = b->mass;
  I[ax] = 0.5 * m * r2;
  I[o1] = I[o2] = m * (len * len / 12 + 0.25 * r2);
  double pk = scale_mass ? vol : 1;
  I[3] *= s[0] * s[1] * pk;
  I[4] *= s[0] * s[2] * pk;
  I[5] *= s[1] * s[2] * pk;
}

/* Muscle-tendon lengths of every muscle in the default pose (len: nmuscles). */
static int default_lengths(const OsimModel *m, double *len, int *skipped, HlError *err) {
  PathSet *ps = NULL;
  PathModelFk *fk = NULL;
  double *q = hl_malloc(sizeof(double) * (size_t)(m->ncoords ? m->ncoords : 1)), *work = NULL;
  int st = q ? HL_OK : hl_error(err, HL_ERR_NOMEM, "out of memory");
  if (st == HL_OK) st = path_set_new(m, PATH_OPENSIM_CYLINDERS | PATH_SKIP_UNSUPPORTED_WRAPS, &ps, skipped, err);
  if (st == HL_OK) st = path_model_fk_new(m, &fk, err);
  if (st == HL_OK && !(work = hl_malloc(sizeof(double) * (path_eval_work(ps) + 1))))
    st = hl_error(err, HL_ERR_NOMEM, "out of memory");
  if (st == HL_OK) {
    default_pose(m, q);
    st = path_eval_all(ps, path_model_fk, fk, q, 0, NULL, len, NULL, NULL, NULL, work, err);
  }
  hl_free(work);
  path_model_fk_free(fk);
  path_set_free(ps);
  hl_free(q);
  return st;
}

int scale_model(OsimModel *m, ScaleResult *r, const ScaleOptions *opt, HlError *err) {
  if (r->nbodies != m->nbodies)
    return hl_error(err, HL_ERR_INPUT, "%s: scale factors for %d bodies, the model has %d", m->file, r->nbodies, m->nbodies);
  Arena *a = &m->arena;
  const double *S = r->s;
  r->nmuscles = m->nmuscles;
  r->length_ratio = arena_calloc(&r->arena, (size_t)(m->nmuscles ? m->nmuscles : 1), sizeof(double));
  double *before = hl_malloc(sizeof(double) * (size_t)(m->nmuscles ? m->nmuscles : 1));
  int st = r->length_ratio && before ? HL_OK : hl_error(err, HL_ERR_NOMEM, "out of memory");
  if (st == HL_OK && m->nmuscles) st = default_lengths(m, before, &r->skipped_wraps, err);
  if (st != HL_OK) goto done;

  /* couplers first: OpenSim refuses non-uniform factors on a translational coupler */
  for (int i = 0; i < m->ncouplers; i++) {
    OsimCoupler *c = &m->couplers[i];
    const OsimCoordinate *dep = &m->coords[c->dependent];
    if (dep->motion != OSIM_MOTION_TRANSLATIONAL) continue;
    const double *s = S + 3 * m->joints[dep->joint].parent;
    if (!(s[0] == s[1] && s[1] == s[2])) {
      st = hl_error(err, HL_ERR_UNSUPPORTED, "%s:%d: <CoordinateCouplerConstraint name=\"%s\">: a translational coupler needs uniform factors on body '%s' (found %g %g %g)",
                    m->file, c->line, c->name, m->bodies[m->joints[dep->joint].parent].name, s[0], s[1], s[2]);
      goto done;
    }
    c->scale_factor *= s[0];
  }
  for (int b = 0; b < m->nbodies; b++) mul3(m->bodies[b].com, S + 3 * b);
  for (int j = 0; j < m->njoints; j++) {
    OsimJoint *jt = &m->joints[j];
    const double *sp = S + 3 * jt->parent;
    mul3(jt->in_parent.p, sp);
    mul3(jt->in_child.p, S + 3 * jt->child);
    for (int k = 3; k < 6; k++) {
      OsimTransformAxis *ax = &jt->axes[k];
      const OsimFunction *f = ax->fn;
      if (!f || (f->kind == OSIM_FN_LINEAR && f->coef[0] == 1.0 && f->coef[1] == 0.0)) continue;
      double kf = fabs(ax->axis[0]) * sp[0] + fabs(ax->axis[1]) * sp[1] + fabs(ax->axis[2]) * sp[2];
      if (!(ax->fn = times(a, f, kf))) goto oom;
    }
  }
  for (int i = 0; i < m->nmarkers; i++) mul3(m->markers[i].location, S + 3 * m->markers[i].body);
  for (int i = 0; i < m->npoints; i++) {
    OsimPathPoint *p = &m->points[i];
    const double *s = S + 3 * p->body;
    mul3(p->location, s);
    if (p->kind == OSIM_POINT_MOVING)
      for (int k = 0; k < 3; k++)
        if (p->moving_fn[k] && !(p->moving_fn[k] = times(a, p->moving_fn[k], s[k]))) goto oom;
  }
  for (int i = 0; i < m->nwraps; i++) {
    OsimWrapObject *w = &m->wraps[i];
    const double *s = S + 3 * w->body;
    double R[9];
    osim_rotation_xyz(w->xyz_body_rotation, R);
    mul3(w->translation, s);
    double fx = along(R, 0, s), fy = along(R, 1, s), fz = along(R, 2, s);
    switch (w->kind) {
    case OSIM_WRAP_CYLINDER: w->radius *= (fx + fy) / 2, w->length *= fz; break;
    case OSIM_WRAP_SPHERE: w->radius *= (s[0] + s[1] + s[2]) / 3; break;
    case OSIM_WRAP_ELLIPSOID: w->dimensions[0] *= fx, w->dimensions[1] *= fy, w->dimensions[2] *= fz; break;
    case OSIM_WRAP_TORUS: w->inner_radius *= (fx + fy) / 2, w->outer_radius *= (fx + fy) / 2; break;
    }
  }

  /* masses and inertias */
  r->mass_before = osim_total_mass(m);
  for (int b = 1; b < m->nbodies; b++)
    if (!opt->preserve_mass_distribution || opt->inertia_geometric)
      scale_inertial(&m->bodies[b], S + 3 * b, !opt->preserve_mass_distribution);
  double total = osim_total_mass(m);
  if (opt->mass > 0 && total > 0) {
    double f = opt->mass / total;
    for (int b = 1; b < m->nbodies; b++) {
      m->bodies[b].mass *= f;
      for (int i = 0; i < 6; i++) m->bodies[b].inertia[i] *= f;
    }
  }
  r->mass_after = osim_total_mass(m);

  /* fibre and tendon lengths by the default-pose length ratio */
  if (m->nmuscles) {
    double *after = r->length_ratio;
    int skipped = 0;
    st = default_lengths(m, after, &skipped, err);
    if (st != HL_OK) goto done;
    for (int i = 0; i < m->nmuscles; i++) {
      OsimMuscle *mu = &m->muscles[i];
      double k = before[i] > 0 ? after[i] / before[i] : NAN;
      after[i] = NAN;
      if (mu->cls == OSIM_MUSCLE_OTHER || !isfinite(k)) continue;
      after[i] = k;
      if (isfinite(mu->optimal_fiber_length)) mu->optimal_fiber_length *= k;
      if (isfinite(mu->tendon_slack_length)) mu->tendon_slack_length *= k;
    }
  }
  goto done;
oom:
  st = hl_error(err, HL_ERR_NOMEM, "out of memory");
done:
  hl_free(before);
  return st;
}

int scale_set_write(const OsimModel *m, const ScaleResult *r, const char *path, HlError *err) {
  FILE *f = fopen(path, "w");
  if (!f) return hl_error(err, HL_ERR_IO, "%s: cannot write the scale set", path);
  fprintf(f, "<?xml version=\"1.0\" encoding=\"UTF-8\" ?>\n<OpenSimDocument Version=\"%d\">\n"
             "\t<ScaleSet name=\"ScaleSet\">\n\t\t<objects>\n", m->version > 0 ? m->version : 40000);
  for (int b = 0; b < m->nbodies; b++)
    fprintf(f, "\t\t\t<Scale>\n\t\t\t\t<scales> %.17g %.17g %.17g</scales>\n\t\t\t\t<segment>%s</segment>\n"
               "\t\t\t\t<apply>true</apply>\n\t\t\t</Scale>\n",
            r->s[3 * b], r->s[3 * b + 1], r->s[3 * b + 2], m->bodies[b].name);
  fprintf(f, "\t\t</objects>\n\t\t<groups />\n\t</ScaleSet>\n</OpenSimDocument>\n");
  if (fclose(f) != 0) return hl_error(err, HL_ERR_IO, "%s: cannot write the scale set", path);
  return HL_OK;
}
