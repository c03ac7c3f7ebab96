/* data_pipeline.c: named processing pipelines (the paper's, OpenSim's), reference trajectories,
 * gait events, cropping, trial loading and file pairing by glob. */
#include <glob.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <strings.h>

#include "data_impl.h"

#define GRAVITY_BW 9.81 /* spec: BW = m * 9.81 (body weight at 1 g) */

/* ---- events --------------------------------------------------------------------------- */

void data_event_defaults(DataEventOptions *o) {
  o->threshold = DATA_STANCE_N;
  o->hysteresis = 5.0;
  o->min_contact = 0.02;
  o->min_flight = 0.02;
}

static double cross_time(const double *t, const double *f, size_t i, double level) {
  double f0 = f[i - 1], f1 = f[i];
  double a = f1 != f0 ? (level - f0) / (f1 - f0) : 0.5;
  if (a < 0) a = 0;
  if (a > 1) a = 1;
  return t[i - 1] + a * (t[i] - t[i - 1]);
}

int data_events_detect(const double *t, const double *fy, size_t n, const DataEventOptions *o,
                       Arena *a, DataEvents *ev) {
  memset(ev, 0, sizeof *ev);
  DataEventOptions d;
  if (!o) {
    data_event_defaults(&d);
    o = &d;
  }
  if (n < 2 || !(o->hysteresis >= 0)) return HL_ERR_INPUT;
  /* contacts as (start, end); NaN = before the data / after it */
  size_t cap = n / 2 + 2, nc = 0;
  double *cs = hl_malloc(cap * sizeof(double)), *ce = hl_malloc(cap * sizeof(double));
  if (!cs || !ce) {
    hl_free(cs);
    hl_free(ce);
    return HL_ERR_NOMEM;
  }
  double on = o->threshold, off = o->threshold - o->hysteresis;
  int contact = fy[0] >= on;
  double last_down = NAN;
  if (contact) cs[nc] = NAN;
  for (size_t i = 1; i < n; i++) {
    if (isnan(fy[i]) || isnan(fy[i - 1])) continue;
    if (!contact) {
      if (fy[i] >= on && fy[i - 1] < on) {
        contact = 1;
        cs[nc] = cross_time(t, fy, i, on);
        last_down = NAN;
      }
    } else {
      if (fy[i] < on && fy[i - 1] >= on) last_down = cross_time(t, fy, i, on);
      if (fy[i] < on) {
        /* still in contact until the force has fallen below the lower level */
      }
      if (fy[i] < off) {
        ce[nc] = isnan(last_down) ? cross_time(t, fy, i, off) : last_down;
        nc++;
        contact = 0;
      } else if (fy[i] >= on) {
        last_down = NAN;
      }
    }
  }
  if (contact) ce[nc++] = NAN;
  /* bridge short flights, then drop short contacts */
  size_t k = 0;
  for (size_t i = 0; i < nc; i++) {
    if (k > 0 && !isnan(ce[k - 1]) && !isnan(cs[i]) && cs[i] - ce[k - 1] < o->min_flight) {
      ce[k - 1] = ce[i];
      continue;
    }
    cs[k] = cs[i];
    ce[k] = ce[i];
    k++;
  }
  nc = k;
  k = 0;
  for (size_t i = 0; i < nc; i++) {
    if (!isnan(cs[i]) && !isnan(ce[i]) && ce[i] - cs[i] < o->min_contact) continue;
    cs[k] = cs[i];
    ce[k] = ce[i];
    k++;
  }
  nc = k;
  ev->td = arena_alloc(a, (nc + 1) * sizeof(double));
  ev->to = arena_alloc(a, (nc + 1) * sizeof(double));
  if (!ev->td || !ev->to) {
    hl_free(cs);
    hl_free(ce);
    return HL_ERR_NOMEM;
  }
  for (size_t i = 0; i < nc; i++) {
    if (!isnan(cs[i])) ev->td[ev->ntd++] = cs[i];
    if (!isnan(ce[i])) ev->to[ev->nto++] = ce[i];
  }
  hl_free(cs);
  hl_free(ce);
  return 0;
}

DataCrop data_crop_td_to_td(double before, double after) {
  return (DataCrop){.kind = DATA_CROP_TD_TO_TD, .before = before, .after = after, .which = 0};
}

int data_crop_window(const DataCrop *c, const DataEvents *ev, double tmin, double tmax,
                     double *t0, double *t1, double *a0, double *a1) {
  if (!c || c->kind == DATA_CROP_NONE) {
    *t0 = *a0 = tmin;
    *t1 = *a1 = tmax;
    return 0;
  }
  /* NaN or negative margins would give a window that is NaN or misses the cycle */
  if (!(c->before >= 0 && c->before < INFINITY && c->after >= 0 && c->after < INFINITY) || c->which < 0)
    return HL_ERR_INPUT;
  const double eps = 1e-9;
  int seen = 0;
  for (size_t k = 0; k + 1 < ev->ntd; k++) {
    double s = ev->td[k] - c->before, e = ev->td[k + 1] + c->after;
    if (s < tmin - eps || e > tmax + eps) continue;
    if (seen++ < c->which) continue;
    *t0 = s < tmin ? tmin : s;
    *t1 = e > tmax ? tmax : e;
    *a0 = ev->td[k];
    *a1 = ev->td[k + 1];
    return 0;
  }
  return HL_ERR_EVENTS;
}

/* ---- pipelines -------------------------------------------------------------------------- */

int data_pipeline_named(const char *name, DataPipeline *p) {
  if (!name) return HL_ERR_INPUT;
  if (strcasecmp(name, "cowburn2024") == 0 || strcasecmp(name, "paper") == 0) {
    *p = (DataPipeline){DATA_PIPE_COWBURN2024, 6.0, 2, 1};
  } else if (strcasecmp(name, "opensim") == 0) {
    *p = (DataPipeline){DATA_PIPE_OPENSIM, 6.0, 3, 0};
  } else if (strcasecmp(name, "none") == 0) {
    *p = (DataPipeline){DATA_PIPE_NONE, 0.0, 0, 0};
  } else {
    return HL_ERR_INPUT;
  }
  return 0;
}

DataReference *data_reference_free(DataReference *r) {
  if (r) {
    for (size_t c = 0; c < r->ncols; c++) data_spline_free(r->splines[c]);
    Arena a = r->arena;
    arena_free(&a);
  }
  return NULL;
}

long data_reference_find(const DataReference *r, const char *name) {
  for (size_t c = 0; c < r->ncols; c++)
    if (strcmp(r->names[c], name) == 0) return (long)c;
  return -1;
}

void data_reference_eval(const DataReference *r, size_t c, double t, int nd, double *d) {
  data_spline_eval(r->splines[c], t, nd, d);
}

static int uniform(const double *t, size_t n, double *dtmin) {
  double mn = INFINITY;
  for (size_t i = 1; i < n; i++)
    if (t[i] - t[i - 1] < mn) mn = t[i] - t[i - 1];
  *dtmin = mn;
  double avg = (t[n - 1] - t[0]) / (double)(n - 1);
  return avg - mn <= 2.220446049250313e-16; /* OpenSim's test (SimTK::Eps) */
}

/* OpenSim's Signal::Pad: n_pad samples at each end, reflected and negated about the end value
 * (keeps value and slope); times are reflected the same way. */
static void pad_odd(const double *x, size_t n, size_t np, double *out) {
  for (size_t i = 0; i < np; i++) {
    out[i] = 2.0 * x[0] - x[np - i];
    out[np + n + i] = 2.0 * x[n - 1] - x[n - 2 - i];
  }
  memcpy(out + np, x, n * sizeof(double));
}

/* One column through the pipeline: a spline of the processed signal. grid and ngrid (first column
 * only) receive the pipeline's sample times inside [t[0], t[n-1]]. */
static int process_column(const double *t, const double *x, size_t n, DataRole role,
                          const DataPipeline *p, const char *file, const char *col,
                          DataSpline **out, double **grid, size_t *ngrid, Arena *a,
                          HlError *err) {
  int st = 0;
  double *buf = NULL;
  *out = NULL;
  if (n < 4)
    return data_fail(err, HL_ERR_INPUT, file, 0, 0, "column '%s': %zu samples, need at least 4", col, n);
  for (size_t i = 0; i < n; i++)
    if (!isfinite(x[i]))
      return data_fail(err, HL_ERR_INPUT, file, 0, 0,
                       "column '%s' has a missing value at t = %.6g s; fill gaps before processing", col, t[i]);
  /* Unfiltered: "none"; no cut-off; the paper's moments (inverse dynamics of the filtered
   * data, spec 6.1: only IK, GRF and support force are filtered); OpenSim's forces/moments. */
  if (p->kind == DATA_PIPE_NONE || !(p->cutoff > 0) || role == DATA_ROLE_MOMENTS ||
      (p->kind == DATA_PIPE_OPENSIM && role != DATA_ROLE_KINEMATICS)) {
    if (p->kind == DATA_PIPE_OPENSIM) /* ID without a filter: GCVSplineSet(5) of the raw q;
                                         ExternalForce: cubic GCV spline; both interpolating */
      st = data_gcvspl(t, x, NULL, n, role == DATA_ROLE_KINEMATICS ? 3 : 2, DATA_GCV_INTERP, 0, out, NULL);
    else
      st = data_bspline_interp(t, x, n, out);
    if (st) return data_fail(err, st, file, 0, 0, "column '%s': spline failed (%s)", col, hl_status_message(st));
    if (grid && !*grid) {
      *grid = arena_alloc(a, n * sizeof(double));
      if (!*grid) return data_fail(err, HL_ERR_NOMEM, file, 0, 0, "out of memory");
      memcpy(*grid, t, n * sizeof(double));
      *ngrid = n;
    }
    return 0;
  }
  if (p->kind == DATA_PIPE_COWBURN2024) {
    /* uniform grid (resample with the cubic B-spline when the file's times are rounded) */
    double dt = (t[n - 1] - t[0]) / (double)(n - 1), dtmin;
    DataButter f;
    if ((st = data_butter_lowpass(p->order, p->cutoff, 1.0 / dt, &f)))
      return data_fail(err, st, file, 0, 0, "column '%s': cannot design a %d-order %.4g Hz low-pass at %.4g Hz sampling",
                       col, p->order, p->cutoff, 1.0 / dt);
    size_t nw = data_filtfilt_work(&f, n);
    buf = hl_malloc((3 * n + nw) * sizeof(double));
    if (!buf) return data_fail(err, HL_ERR_NOMEM, file, 0, 0, "out of memory");
    double *tu = buf, *xu = buf + n, *yf = buf + 2 * n, *work = buf + 3 * n;
    for (size_t i = 0; i < n; i++) tu[i] = i + 1 == n ? t[n - 1] : t[0] + (double)i * dt;
    if (uniform(t, n, &dtmin) || (t[n - 1] - t[0]) / (double)(n - 1) - dtmin < 1e-9 * dt) {
      memcpy(xu, x, n * sizeof(double));
    } else {
      DataSpline *s;
      if ((st = data_bspline_interp(t, x, n, &s))) goto fail;
      for (size_t i = 0; i < n; i++) data_spline_eval(s, tu[i], 0, &xu[i]);
      data_spline_free(s);
    }
    if ((st = data_filtfilt(&f, xu, n, yf, work))) goto fail;
    if ((st = data_bspline_interp(tu, yf, n, out))) goto fail;
    if (grid && !*grid) {
      *grid = arena_alloc(a, n * sizeof(double));
      if (!*grid) {
        st = HL_ERR_NOMEM;
        goto fail;
      }
      memcpy(*grid, tu, n * sizeof(double));
      *ngrid = n;
    }
    hl_free(buf);
    return 0;
  }
  /* OpenSim's ID tool: pad(n/2), resample at dtmin (quintic spline) if not uniform, 3rd-order
   * IIR forwards and backwards, quintic interpolating GCV spline. */
  size_t np = n / 2 < n - 1 ? n / 2 : n - 1, m = n + 2 * np;
  double dtmin;
  buf = hl_malloc(2 * m * sizeof(double));
  if (!buf) return data_fail(err, HL_ERR_NOMEM, file, 0, 0, "out of memory");
  double *tp = buf, *xp = buf + m;
  pad_odd(t, n, np, tp);
  pad_odd(x, n, np, xp);
  double *tr = tp, *xr = xp, *rbuf = NULL;
  size_t nr = m;
  if (!uniform(tp, m, &dtmin)) {
    /* Storage::resample caps the grid at 100000 intervals (MAX_RESAMPLE_SIZE) */
    if ((tp[m - 1] - tp[0]) / dtmin > 100000.0) dtmin = (tp[m - 1] - tp[0]) / 100000.0;
    DataSpline *s;
    if ((st = data_gcvspl(tp, xp, NULL, m, 3, DATA_GCV_INTERP, 0, &s, NULL))) goto fail;
    nr = (size_t)floor((tp[m - 1] - tp[0]) / dtmin + 1e-9) + 1;
    rbuf = hl_malloc(3 * nr * sizeof(double));
    if (!rbuf) {
      data_spline_free(s);
      st = HL_ERR_NOMEM;
      goto fail;
    }
    tr = rbuf;
    xr = rbuf + nr;
    for (size_t i = 0; i < nr; i++) {
      tr[i] = tp[0] + (double)i * dtmin;
      data_spline_eval(s, tr[i], 0, &xr[i]);
    }
    data_spline_free(s);
  } else {
    rbuf = hl_malloc(3 * nr * sizeof(double));
    if (!rbuf) {
      st = HL_ERR_NOMEM;
      goto fail;
    }
    memcpy(rbuf, tp, m * sizeof(double));
    memcpy(rbuf + nr, xp, m * sizeof(double));
    tr = rbuf;
    xr = rbuf + nr;
  }
  double *yf = rbuf + 2 * nr;
  double *w2 = hl_malloc(nr * sizeof(double));
  if (!w2) {
    hl_free(rbuf);
    st = HL_ERR_NOMEM;
    goto fail;
  }
  st = data_lowpass_opensim(dtmin, p->cutoff, xr, nr, yf, w2);
  hl_free(w2);
  if (!st) st = data_gcvspl(tr, yf, NULL, nr, 3, DATA_GCV_INTERP, 0, out, NULL);
  if (!st && grid && !*grid) {
    /* OpenSim reports the grid rows from the last one at or before t[0] to t[n-1] */
    size_t i0 = 0;
    while (i0 + 1 < nr && tr[i0 + 1] <= t[0] + 1e-12) i0++;
    size_t i1 = i0;
    while (i1 + 1 < nr && tr[i1 + 1] <= t[n - 1] + 1e-12) i1++;
    *ngrid = i1 - i0 + 1;
    *grid = arena_alloc(a, *ngrid * sizeof(double));
    if (!*grid) st = HL_ERR_NOMEM;
    else memcpy(*grid, tr + i0, *ngrid * sizeof(double));
  }
  hl_free(rbuf);
  if (st) goto fail;
  hl_free(buf);
  return 0;
fail:
  hl_free(buf);
  data_spline_free(*out);
  *out = NULL;
  return data_fail(err, st, file, 0, 0, "column '%s': processing failed (%s)", col, hl_status_message(st));
}

int data_reference_build(const DataTable *tab, const char *const *cols, size_t ncols,
                         DataRole role, const DataPipeline *p, double body_weight,
                         DataReference **out, HlError *err) {
  *out = NULL;
  if (!cols) ncols = tab->ncols;
  Arena a;
  arena_init(&a);
  DataReference *r = arena_calloc(&a, 1, sizeof *r);
  if (!r) {
    arena_free(&a);
    return data_fail(err, HL_ERR_NOMEM, tab->path, 0, 0, "out of memory");
  }
  r->arena = a;
  r->names = arena_calloc(&r->arena, ncols + 1, sizeof *r->names);
  r->units = arena_calloc(&r->arena, ncols + 1, sizeof *r->units);
  r->splines = arena_calloc(&r->arena, ncols + 1, sizeof *r->splines);
  if (!r->names || !r->units || !r->splines) {
    data_reference_free(r);
    return data_fail(err, HL_ERR_NOMEM, tab->path, 0, 0, "out of memory");
  }
  r->t0 = tab->time[0];
  r->t1 = tab->time[tab->nrows - 1];
  int norm = p->normalise_forces && p->kind != DATA_PIPE_OPENSIM;
  double *tmp = hl_malloc(tab->nrows * sizeof(double));
  if (!tmp) {
    data_reference_free(r);
    return data_fail(err, HL_ERR_NOMEM, tab->path, 0, 0, "out of memory");
  }
  for (size_t k = 0; k < ncols; k++) {
    long c = cols ? data_table_find(tab, cols[k]) : (long)k;
    if (c < 0) {
      hl_free(tmp);
      data_reference_free(r);
      return data_fail(err, HL_ERR_INPUT, tab->path, 0, 0, "no column named '%s'", cols[k]);
    }
    const char *unit = tab->units[c];
    int is_force = norm && strcmp(unit, "N") == 0;
    if (is_force && !(body_weight > 0)) {
      hl_free(tmp);
      data_reference_free(r);
      return data_fail(err, HL_ERR_INPUT, tab->path, 0, 0,
                       "column '%s' is to be normalised to body weight but no body mass was given", tab->names[c]);
    }
    double scale = is_force ? 1.0 / body_weight : 1.0;
    const double *x = data_table_col(tab, (size_t)c);
    for (size_t i = 0; i < tab->nrows; i++) tmp[i] = x[i] * scale;
    r->names[k] = tab->names[c];
    r->units[k] = scale != 1.0 ? "BW" : unit;
    int st = process_column(tab->time, tmp, tab->nrows, role, p, tab->path, tab->names[c],
                            &r->splines[k], &r->grid, &r->ngrid, &r->arena, err);
    if (st) {
      hl_free(tmp);
      data_reference_free(r);
      return st;
    }
    r->ncols = k + 1;
    r->names[k] = arena_strdup(&r->arena, tab->names[c]);
    r->units[k] = arena_strdup(&r->arena, r->units[k]);
    if (!r->names[k] || !r->units[k]) {
      hl_free(tmp);
      data_reference_free(r);
      return data_fail(err, HL_ERR_NOMEM, tab->path, 0, 0, "out of memory");
    }
  }
  hl_free(tmp);
  *out = r;
  return 0;
}

int data_reference_sample(const DataReference *r, const double *t, size_t n, DataTable **q,
                          DataTable **qd, DataTable **qdd) {
  DataTable **outs[3] = {q, qd, qdd};
  for (int d = 0; d < 3; d++) {
    if (!outs[d]) continue;
    *outs[d] = data_table_new(n, r->ncols, r->names, NULL);
    if (!*outs[d]) {
      for (int e = 0; e < d; e++)
        if (outs[e]) *outs[e] = data_table_free(*outs[e]);
      return HL_ERR_NOMEM;
    }
    DataTable *tb = *outs[d];
    memcpy(tb->time, t, n * sizeof(double));
    for (size_t c = 0; c < r->ncols; c++) {
      char u[64];
      const char *base = r->units[c];
      snprintf(u, sizeof u, "%s%s", base, !*base || d == 0 ? "" : d == 1 ? "/s" : "/s^2");
      tb->units[c] = arena_strdup(&tb->arena, u);
      if (!tb->units[c]) return HL_ERR_NOMEM;
      for (size_t i = 0; i < n; i++) {
        double v[3];
        data_spline_eval(r->splines[c], t[i], d, v);
        tb->data[c * n + i] = v[d];
      }
    }
  }
  return 0;
}

/* ---- globs and pairing ------------------------------------------------------------------- */

/* Matches pattern p against s with '*' and '?' wildcards, appending what each wildcard matched
 * to cap (each followed by '\x1f'). Returns 1 on a match. Each '*' tries its shortest run
 * first and backtracks. */
static int wild_match(const char *p, const char *s, char *cap, size_t capsize) {
  /* recursion depth equals the number of '*' in the pattern: small */
  size_t used = strlen(cap);
  if (!*p) return !*s;
  if (*p == '*') {
    for (const char *e = s;; e++) {
      size_t len = (size_t)(e - s);
      if (used + len + 2 < capsize) {
        memcpy(cap + used, s, len);
        cap[used + len] = '\x1f';
        cap[used + len + 1] = 0;
        if (wild_match(p + 1, e, cap, capsize)) return 1;
        cap[used] = 0;
      }
      if (!*e || *e == '/') break;
    }
    return 0;
  }
  if (!*s) return 0;
  if (*p == '?') {
    if (*s == '/') return 0;
    if (used + 3 < capsize) {
      cap[used] = *s;
      cap[used + 1] = '\x1f';
      cap[used + 2] = 0;
      if (wild_match(p + 1, s + 1, cap, capsize)) return 1;
      cap[used] = 0;
    }
    return 0;
  }
  return *p == *s && wild_match(p + 1, s + 1, cap, capsize);
}

int data_wild_match(const char *pattern, const char *s, char *cap, size_t capsize) {
  char own[DATA_WILD_CAP];
  if (!cap || capsize == 0) {
    cap = own;
    capsize = sizeof own;
  }
  cap[0] = 0;
  return wild_match(pattern, s, cap, capsize);
}

int data_wild_fill(const char *pattern, const char *cap, char *out, size_t outsize) {
  size_t n = 0;
  for (const char *p = pattern; *p; p++) {
    const char *piece = p, *end = p + 1;
    if ((*p == '*' || *p == '?') && cap && *cap) {
      piece = cap;
      end = strchr(cap, '\x1f');
      if (!end) end = cap + strlen(cap);
      cap = *end ? end + 1 : end;
    }
    size_t len = (size_t)(end - piece);
    if (n + len >= outsize) return -1;
    memcpy(out + n, piece, len);
    n += len;
  }
  if (n >= outsize) return -1;
  out[n] = 0;
  return 0;
}

static int join_path(char *buf, size_t size, const char *base, const char *pat) {
  int k = (!base || !*base || pat[0] == '/') ? snprintf(buf, size, "%s", pat)
                                              : snprintf(buf, size, "%s/%s", base, pat);
  return k < 0 || (size_t)k >= size ? -1 : 0;
}

int data_glob_pairs(const char *base_dir, const char *kin_glob, const char *other_glob, Arena *a,
                    DataPairs *out, HlError *err) {
  memset(out, 0, sizeof *out);
  char kp[4096], op[4096];
  if (join_path(kp, sizeof kp, base_dir, kin_glob) ||
      (other_glob && join_path(op, sizeof op, base_dir, other_glob)))
    return data_fail(err, HL_ERR_INPUT, kin_glob, 0, 0, "pattern too long");
  glob_t gk, go;
  memset(&go, 0, sizeof go);
  int rk = glob(kp, 0, NULL, &gk);
  if (rk == GLOB_NOMATCH) {
    globfree(&gk);
    return data_fail(err, HL_ERR_IO, kp, 0, 0, "no file matches this pattern");
  }
  if (rk) return data_fail(err, HL_ERR_IO, kp, 0, 0, "cannot expand the pattern");
  int ro = other_glob ? glob(op, 0, NULL, &go) : GLOB_NOMATCH;
  size_t no = ro == 0 ? go.gl_pathc : 0;
  out->kin = arena_calloc(a, gk.gl_pathc + 1, sizeof *out->kin);
  out->other = arena_calloc(a, gk.gl_pathc + 1, sizeof *out->other);
  int st = 0;
  if (!out->kin || !out->other) {
    st = data_fail(err, HL_ERR_NOMEM, kp, 0, 0, "out of memory");
    goto done;
  }
  for (size_t i = 0; i < gk.gl_pathc; i++) {
    const char *f = gk.gl_pathv[i];
    int is_other = 0;
    for (size_t j = 0; j < no && !is_other; j++) is_other = strcmp(go.gl_pathv[j], f) == 0;
    if (is_other) continue; /* "hop_*.mot" also matches "hop_01_grf.mot" */
    char ck[DATA_WILD_CAP];
    data_wild_match(kp, f, ck, sizeof ck);
    const char *partner = NULL;
    for (size_t j = 0; j < no; j++) {
      char co[DATA_WILD_CAP];
      if (data_wild_match(op, go.gl_pathv[j], co, sizeof co) && strcmp(co, ck) == 0) {
        partner = go.gl_pathv[j];
        break;
      }
    }
    out->kin[out->n] = arena_strdup(a, f);
    out->other[out->n] = partner ? arena_strdup(a, partner) : NULL;
    if (!out->kin[out->n] || (partner && !out->other[out->n])) {
      st = data_fail(err, HL_ERR_NOMEM, kp, 0, 0, "out of memory");
      goto done;
    }
    out->n++;
  }
  if (out->n == 0) st = data_fail(err, HL_ERR_IO, kp, 0, 0, "only force files match this pattern");
done:
  globfree(&gk);
  if (ro == 0) globfree(&go);
  return st;
}

/* ---- trials --------------------------------------------------------------------------------- */

void data_trial_spec_defaults(DataTrialSpec *s) {
  memset(s, 0, sizeof *s);
  data_pipeline_named("cowburn2024", &s->pipeline);
  s->crop = data_crop_td_to_td(0.15, 0.15);
  data_event_defaults(&s->events);
}

DataTrial *data_trial_free(DataTrial *t) {
  if (t) {
    data_reference_free(t->angles);
    data_reference_free(t->grf);
    data_reference_free(t->support);
    data_reference_free(t->moments);
    Arena a = t->arena;
    arena_free(&a);
  }
  return NULL;
}

long data_find_vertical_force(const DataTable *g, const char *foot) {
  int left = foot && (strcasecmp(foot, "left") == 0 || strcasecmp(foot, "l") == 0);
  long cand[2] = {-1, -1}, named = -1;
  size_t k = 0;
  for (size_t c = 0; c < g->ncols; c++) {
    const char *nm = g->names[c];
    size_t l = strlen(nm);
    if (l < 8 || strcasecmp(nm + l - 8, "force_vy") != 0) continue;
    if (k < 2) cand[k] = (long)c;
    k++;
    int is_left = strstr(nm, "left") || strstr(nm, "Left") || strncasecmp(nm, "l_", 2) == 0;
    int is_right = strstr(nm, "right") || strstr(nm, "Right") || strncasecmp(nm, "r_", 2) == 0;
    if (named < 0 && (left ? is_left : is_right)) named = (long)c;
  }
  if (named >= 0) return named;
  return left ? cand[1] : cand[0];
}

static const char *stem(Arena *a, const char *path) {
  const char *b = strrchr(path, '/');
  b = b ? b + 1 : path;
  const char *d = strrchr(b, '.');
  return arena_strndup(a, b, d ? (size_t)(d - b) : strlen(b));
}

static void set_window(DataReference *r, double t0, double t1) {
  if (r) {
    r->t0 = t0;
    r->t1 = t1;
  }
}

int data_trial_load(const DataTrialSpec *spec, DataTrial **out, HlError *err) {
  *out = NULL;
  if (!spec || !spec->kinematics) return data_fail(err, HL_ERR_INPUT, "trial", 0, 0, "no kinematics file given");
  Arena a;
  arena_init(&a);
  DataTrial *T = arena_calloc(&a, 1, sizeof *T);
  if (!T) {
    arena_free(&a);
    return data_fail(err, HL_ERR_NOMEM, spec->kinematics, 0, 0, "out of memory");
  }
  T->arena = a;
  T->name = spec->name ? arena_strdup(&T->arena, spec->name) : stem(&T->arena, spec->kinematics);
  DataTable *kin = NULL, *grf_read = NULL, *mom = NULL, *sup = NULL;
  const DataTable *grf = spec->grf_table;
  double *summed = NULL; /* the events' force: several columns summed */
  const char *evname = NULL; /* what messages call it */
  int st = 0;
  double bw = spec->body_mass * GRAVITY_BW;
  T->body_weight = bw;
  if (!T->name) {
    st = data_fail(err, HL_ERR_NOMEM, spec->kinematics, 0, 0, "out of memory");
    goto fail;
  }
  if ((st = data_table_read(spec->kinematics, NULL, &kin, err))) goto fail;
  if (!grf && spec->grf) {
    if ((st = data_table_read(spec->grf, NULL, &grf_read, err))) goto fail;
    grf = grf_read;
  }
  if (spec->moments && (st = data_table_read(spec->moments, NULL, &mom, err))) goto fail;
  if (spec->support && (st = data_table_read(spec->support, NULL, &sup, err))) goto fail;
  double tmin = kin->time[0], tmax = kin->time[kin->nrows - 1];
  T->summary.duration = tmax - tmin;
  /* events */
  if (grf) {
    long ec = -1;
    if (spec->event_column) {
      ec = data_table_find(grf, spec->event_column);
      if (ec < 0) {
        st = data_fail(err, HL_ERR_INPUT, spec->grf, 0, 0, "trial '%s': no column '%s' for gait events", T->name,
                       spec->event_column);
        goto fail;
      }
    } else if (spec->nevent_columns) {
      summed = hl_calloc(grf->nrows, sizeof *summed);
      if (!summed) {
        st = data_fail(err, HL_ERR_NOMEM, spec->grf, 0, 0, "out of memory");
        goto fail;
      }
      for (size_t k = 0; k < spec->nevent_columns; k++) {
        long c = data_table_find(grf, spec->event_columns[k]);
        if (c < 0) {
          st = data_fail(err, HL_ERR_INPUT, spec->grf, 0, 0, "trial '%s': no column '%s' for gait events", T->name,
                         spec->event_columns[k]);
          goto fail;
        }
        if (k == 0) ec = c;
        if (evname) { /* "a + b + ..." */
          size_t l = strlen(evname) + strlen(grf->names[c]) + 4;
          char *nm = arena_alloc(&T->arena, l);
          if (nm) snprintf(nm, l, "%s + %s", evname, grf->names[c]);
          evname = nm;
        } else {
          evname = grf->names[c];
        }
        if (!evname) {
          st = data_fail(err, HL_ERR_NOMEM, spec->grf, 0, 0, "out of memory");
          goto fail;
        }
        const double *x = data_table_col(grf, (size_t)c);
        for (size_t r = 0; r < grf->nrows; r++) summed[r] += x[r];
      }
    } else {
      ec = data_find_vertical_force(grf, spec->foot);
      if (ec < 0) {
        st = data_fail(err, HL_ERR_INPUT, spec->grf, 0, 0,
                       "trial '%s': no vertical force column (…force_vy) for the %s foot; name one as the event column",
                       T->name, spec->foot ? spec->foot : "right");
        goto fail;
      }
    }
    if ((st = data_events_detect(grf->time, summed ? summed : data_table_col(grf, (size_t)ec), grf->nrows, &spec->events,
                                 &T->arena, &T->events))) {
      st = data_fail(err, st, spec->grf, 0, 0, "trial '%s': event detection failed", T->name);
      goto fail;
    }
    const DataEvents *ev = &T->events;
    if (!evname) evname = grf->names[ec];
    T->summary.ntouchdowns = ev->ntd;
    T->summary.ntakeoffs = ev->nto;
    double sc = 0;
    size_t nc = 0;
    for (size_t i = 0; i < ev->ntd; i++) /* stance: TD to the next TO */
      for (size_t j = 0; j < ev->nto; j++)
        if (ev->to[j] > ev->td[i]) {
          if (i + 1 >= ev->ntd || ev->to[j] < ev->td[i + 1]) {
            sc += ev->to[j] - ev->td[i];
            nc++;
          }
          break;
        }
    T->summary.contact_time = nc ? sc / (double)nc : 0;
    if (ev->ntd >= 2) {
      T->summary.cycle_time = (ev->td[ev->ntd - 1] - ev->td[0]) / (double)(ev->ntd - 1);
      T->summary.hop_frequency = 1.0 / T->summary.cycle_time;
    }
    if (spec->crop.kind != DATA_CROP_NONE && ev->ntd == 0) {
      st = data_fail(err, HL_ERR_EVENTS, spec->grf, 0, 0,
                     "trial '%s': no touchdown found in '%s' (threshold %.4g N); cannot crop touchdown to touchdown",
                     T->name, evname, spec->events.threshold);
      goto fail;
    }
    double gmin = grf->time[0] > tmin ? grf->time[0] : tmin, gmax = grf->time[grf->nrows - 1] < tmax ? grf->time[grf->nrows - 1] : tmax;
    int cst = data_crop_window(&spec->crop, ev, gmin, gmax, &T->summary.window0, &T->summary.window1,
                               &T->summary.analysis0, &T->summary.analysis1);
    if (cst == HL_ERR_INPUT) {
      st = data_fail(err, HL_ERR_INPUT, spec->grf, 0, 0,
                     "trial '%s': crop margins must be finite and >= 0 s, found %.3g s before and %.3g s after",
                     T->name, spec->crop.before, spec->crop.after);
      goto fail;
    }
    if (cst) {
      st = data_fail(err, HL_ERR_EVENTS, spec->grf, 0, 0,
                     "trial '%s': %zu touchdowns in '%s' but no touchdown-to-touchdown cycle fits in %.4g..%.4g s "
                     "with %.3g s before and %.3g s after",
                     T->name, ev->ntd, evname, gmin, gmax, spec->crop.before, spec->crop.after);
      goto fail;
    }
  } else if (spec->crop.kind != DATA_CROP_NONE) {
    st = data_fail(err, HL_ERR_EVENTS, spec->kinematics, 0, 0,
                   "trial '%s': cropping touchdown to touchdown needs a GRF file", T->name);
    goto fail;
  } else {
    T->summary.window0 = T->summary.analysis0 = tmin;
    T->summary.window1 = T->summary.analysis1 = tmax;
  }
  /* references over the whole recording (filter edges stay outside the window), then cropped */
  if ((st = data_reference_build(kin, NULL, 0, DATA_ROLE_KINEMATICS, &spec->pipeline, bw, &T->angles, err))) goto fail;
  if (grf && (st = data_reference_build(grf, NULL, 0, DATA_ROLE_FORCES, &spec->pipeline, bw, &T->grf, err))) goto fail;
  if (mom && (st = data_reference_build(mom, NULL, 0, DATA_ROLE_MOMENTS, &spec->pipeline, bw, &T->moments, err))) goto fail;
  if (sup) {
    long c = spec->support_column ? data_table_find(sup, spec->support_column) : -1;
    for (size_t k = 0; !spec->support_column && k < sup->ncols && c < 0; k++)
      if (strcmp(sup->units[k], "N") == 0) c = (long)k;
    if (c < 0) {
      st = data_fail(err, HL_ERR_INPUT, spec->support, 0, 0, "trial '%s': no support force column%s%s", T->name,
                     spec->support_column ? " named " : " (unit N)", spec->support_column ? spec->support_column : "");
      goto fail;
    }
    const char *col = sup->names[c];
    if ((st = data_reference_build(sup, &col, 1, DATA_ROLE_FORCES, &spec->pipeline, bw, &T->support, err))) goto fail;
    T->support->names[0] = "support_force";
  }
  set_window(T->angles, T->summary.window0, T->summary.window1);
  set_window(T->grf, T->summary.window0, T->summary.window1);
  set_window(T->moments, T->summary.window0, T->summary.window1);
  set_window(T->support, T->summary.window0, T->summary.window1);
  data_table_free(kin);
  data_table_free(grf_read);
  data_table_free(mom);
  data_table_free(sup);
  hl_free(summed);
  *out = T;
  return 0;
fail:
  hl_free(summed);
  data_table_free(kin);
  data_table_free(grf_read);
  data_table_free(mom);
  data_table_free(sup);
  data_trial_free(T);
  return st;
}

int data_trial_summary_format(const DataTrial *t, char *buf, size_t size) {
  const DataTrialSummary *s = &t->summary;
  int k = snprintf(buf, size,
                   "%s: %.3f s, %zu touchdowns, %zu take-offs, contact %.3f s, cycle %.3f s (%.3f Hz), "
                   "window %.3f..%.3f s, analysis %.3f..%.3f s",
                   t->name, s->duration, s->ntouchdowns, s->ntakeoffs, s->contact_time, s->cycle_time,
                   s->hop_frequency, s->window0, s->window1, s->analysis0, s->analysis1);
  return k < 0 ? HL_ERR_INPUT : 0;
}

int data_trial_write(const DataTrial *t, const char *dir, double dt, HlError *err) {
  if (!(dt > 0)) return data_fail(err, HL_ERR_INPUT, dir, 0, 0, "sampling step must be positive");
  const DataReference *refs[4] = {t->angles, t->grf, t->support, t->moments};
  const char *group[4] = {"angles.", "grf.", "support.", "moments."};
  double t0 = t->summary.window0, t1 = t->summary.window1;
  size_t n = (size_t)floor((t1 - t0) / dt + 1e-9) + 1, nc = 0;
  for (int g = 0; g < 4; g++) nc += refs[g] ? refs[g]->ncols : 0;
  Arena a;
  arena_init(&a);
  const char **names = arena_calloc(&a, nc + 1, sizeof *names), **units = arena_calloc(&a, nc + 1, sizeof *units);
  int st = 0;
  if (!names || !units) {
    arena_free(&a);
    return data_fail(err, HL_ERR_NOMEM, dir, 0, 0, "out of memory");
  }
  size_t k = 0;
  for (int g = 0; g < 4; g++)
    for (size_t c = 0; refs[g] && c < refs[g]->ncols; c++, k++) {
      size_t len = strlen(group[g]) + strlen(refs[g]->names[c]) + 1;
      char *s = arena_alloc(&a, len);
      if (!s) {
        arena_free(&a);
        return data_fail(err, HL_ERR_NOMEM, dir, 0, 0, "out of memory");
      }
      snprintf(s, len, "%s%s", group[g], refs[g]->names[c]);
      names[k] = s;
      units[k] = refs[g]->units[c];
    }
  DataTable *tab = data_table_new(n, nc, names, units);
  if (!tab) {
    arena_free(&a);
    return data_fail(err, HL_ERR_NOMEM, dir, 0, 0, "out of memory");
  }
  tab->title = t->name;
  for (size_t i = 0; i < n; i++) tab->time[i] = i + 1 == n && t0 + (double)i * dt > t1 ? t1 : t0 + (double)i * dt;
  k = 0;
  for (int g = 0; g < 4; g++)
    for (size_t c = 0; refs[g] && c < refs[g]->ncols; c++, k++)
      for (size_t i = 0; i < n; i++) {
        double d[3];
        data_spline_eval(refs[g]->splines[c], tab->time[i], 0, d);
        tab->data[k * n + i] = d[0];
      }
  char path[4096];
  if (snprintf(path, sizeof path, "%s/%s_references.sto", dir, t->name) >= (int)sizeof path)
    st = data_fail(err, HL_ERR_INPUT, dir, 0, 0, "path too long");
  else
    st = data_table_write(tab, path, 1, err);
  data_table_free(tab);
  arena_free(&a);
  if (st) return st;
  snprintf(path, sizeof path, "%s/%s_summary.txt", dir, t->name);
  FILE *f = fopen(path, "w");
  if (!f) return data_fail(err, HL_ERR_IO, path, 0, 0, "cannot create");
  char line[1024];
  data_trial_summary_format(t, line, sizeof line);
  fprintf(f, "%s\ntouchdowns:", line);
  for (size_t i = 0; i < t->events.ntd; i++) fprintf(f, " %.6f", t->events.td[i]);
  fprintf(f, "\ntake-offs:");
  for (size_t i = 0; i < t->events.nto; i++) fprintf(f, " %.6f", t->events.to[i]);
  fprintf(f, "\n");
  if (fclose(f) != 0) return data_fail(err, HL_ERR_IO, path, 0, 0, "write error");
  return 0;
}
