/* track.c: the data-tracking OCP of FORMULATION.md section 6 on the OCP layer (ocp.h). */
#include "hypoload/track.h"
#include "hypoload/track_expr.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* the paper's GRF scale factors, N (FORMULATION.md 6.3: vertical, horizontal) */
static const double GRF_SCALE_V = 50, GRF_SCALE_H = 5.1;

#define NSAMPLE 201 /* reference samples used for bounds */

static int set_err(char *err, size_t len, int rc, const char *fmt, ...) {
  if (err && len) {
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err, len, fmt, ap);
    va_end(ap);
  }
  return rc;
}

static int is_trans(const OsimModel *m, int c) { return m->coords[c].motion == OSIM_MOTION_TRANSLATIONAL; }

/* ---- spec ---------------------------------------------------------------------------------- */
/* 1 when body b is child or below it (walking up the joints) */
static int in_subtree(const OsimModel *m, int b, int child) {
  for (int depth = 0; b > 0 && depth < m->nbodies; depth++) {
    if (b == child) return 1;
    int up = -1;
    for (int j = 0; j < m->njoints; j++)
      if (m->joints[j].child == b) up = m->joints[j].parent;
    b = up;
  }
  return 0;
}

static int find_body_prefix(const OsimModel *m, const char *name) { return osim_find_body(m, name); }

int track_is_sphere_marker(const char *marker_name) { return strncmp(marker_name, "contact_sphere", 14) == 0; }

int track_spec_defaults(TrackSpec *s, const OsimModel *m, const DataTrial *tr, char *err, size_t errlen) {
  memset(s, 0, sizeof *s);
  if (!m || !tr || !tr->angles) return set_err(err, errlen, -1, "track: a model and a trial with kinematics are needed");
  arena_init(&s->arena);
  s->model = m;
  s->trial = tr;
  s->t0 = tr->angles->t0;
  s->t1 = tr->angles->t1;
  int n = m->ncoords;
  s->role = arena_calloc(&s->arena, (size_t)(n ? n : 1), sizeof *s->role);
  s->tmax = arena_calloc(&s->arena, (size_t)(n ? n : 1), sizeof *s->tmax);
  s->periodic_free = arena_calloc(&s->arena, (size_t)(n ? n : 1), sizeof *s->periodic_free);
  if (!s->role || !s->tmax || !s->periodic_free) return set_err(err, errlen, -3, "track: out of memory");
  for (int c = 0; c < n; c++) {
    const char *nm = m->coords[c].name;
    s->tmax[c] = 150;
    if (strncmp(nm, "pelvis", 6) == 0) {
      s->role[c] = TRACK_UNACTUATED;
      continue;
    }
    s->role[c] = TRACK_TORQUE;
    /* a coordinate spanned by a muscle: path points both inside and outside the subtree of
     * the coordinate's child body */
    int j = m->coords[c].joint;
    int child = j >= 0 ? m->joints[j].child : -1;
    for (int k = 0; child > 0 && k < m->nmuscles && s->role[c] != TRACK_MUSCLE; k++) {
      const OsimMuscle *mu = &m->muscles[k];
      int in = 0, out = 0;
      for (int p = mu->first_point; p < mu->first_point + mu->npoints; p++) {
        if (in_subtree(m, m->points[p].body, child)) in = 1;
        else out = 1;
      }
      if (in && out) s->role[c] = TRACK_MUSCLE;
    }
  }
  s->tau_act = 0.035;
  s->grf_mode = TRACK_GRF_CONTROL;
  s->support_body = tr->support ? osim_find_body(m, "pelvis") : -1;
  s->gravity = 9.81;
  s->fn_smooth = TRACK_FN_SMOOTH;
  s->w1 = 0.01, s->w2 = 1, s->w3 = 10;
  s->s_rot = 2 * M_PI / 180, s->s_tr = 0.02, s->s_tau = 28.6;
  s->s_grf_h = GRF_SCALE_H, s->s_grf_v = GRF_SCALE_V, s->s_res = 2;
  s->w_act = 1;
  s->acc_weight = 1;
  s->res_bound = 50;
  s->N = 50, s->degree = 3;
  s->quadrature = OCP_QUAD_MESH;
  s->tol = 1e-4, s->max_iter = 10000;
  s->guesses = 3;
  s->codegen = 0;
  s->contact_k = TRACK_CONTACT_K, s->contact_c = 2;
  s->k_bounds[0] = 1e5, s->k_bounds[1] = 1e7;
  s->c_bounds[0] = 0.5, s->c_bounds[1] = 5;
  s->centre_bound = 0.025;
  s->contact_free = 3;
  s->stance_threshold = TRACK_STANCE_N;
  s->flight_clearance = 0.005;
  s->bound_floor[0] = s->bound_floor[1] = s->bound_floor[2] = 1e-3;
  s->contact = contact_default_consts();
  /* contact spheres marked in the model: markers named contact_sphere* (docs/TRACKING.md) */
  for (int i = 0; i < m->nmarkers; i++) {
    const OsimMarker *mk = &m->markers[i];
    if (!track_is_sphere_marker(mk->name)) continue;
    if (s->nspheres == TRACK_MAX_SPHERES)
      return set_err(err, errlen, -1, "%s:%d: marker '%s': more than %d contact spheres", m->file, mk->line, mk->name, TRACK_MAX_SPHERES);
    TrackSphere *sp = &s->sphere[s->nspheres++];
    sp->body = mk->body, sp->radius = CONTACT_PAPER_RADIUS, sp->mirror = -1;
    memcpy(sp->centre, mk->location, sizeof sp->centre);
  }
  if (s->nspheres) s->grf_mode = TRACK_GRF_CONTACT;
  /* OpenSim-named GRF columns */
  if (tr->grf) {
    static const char *ids[2][3] = {{"ground_force_v", "ground_force_p", "ground_torque_"},
                                    {"1_ground_force_v", "1_ground_force_p", "1_ground_torque_"}};
    static const char *bodies[2] = {"calcn_r", "calcn_l"};
    for (int k = 0; k < 2; k++) {
      char nm[64];
      snprintf(nm, sizeof nm, "%sy", ids[k][0]);
      int b = find_body_prefix(m, bodies[k]);
      if (data_reference_find(tr->grf, nm) < 0 || b < 0) continue;
      snprintf(nm, sizeof nm, "%sx", ids[k][2]);
      int has_t = data_reference_find(tr->grf, nm) >= 0;
      s->grf[s->ngrf++] = (TrackGrf){b, ids[k][0], ids[k][1], has_t ? ids[k][2] : NULL};
    }
  }
  return 0;
}

int track_spec_set_loads(TrackSpec *s, const OsimExternalLoads *L, char *err, size_t errlen) {
  s->ngrf = 0;
  for (int i = 0; i < L->nforces; i++) {
    const OsimExternalForce *x = &L->forces[i];
    if (!x->applies) continue;
    if (s->ngrf == TRACK_MAX_LOADS) return set_err(err, errlen, -1, "%s: more than %d external forces", L->file, TRACK_MAX_LOADS);
    int b = osim_find_body(s->model, x->body);
    if (b < 0) return set_err(err, errlen, -1, "%s:%d: ExternalForce '%s' names body '%s', absent from the model", L->file, x->line, x->name, x->body);
    if ((x->force_frame && strcmp(x->force_frame, "ground")) || (x->point_frame && strcmp(x->point_frame, "ground")))
      return set_err(err, errlen, -1, "%s:%d: ExternalForce '%s': only forces and points expressed in ground are supported", L->file, x->line, x->name);
    if (!x->point_id || !*x->point_id) return set_err(err, errlen, -1, "%s:%d: ExternalForce '%s' has no point identifier", L->file, x->line, x->name);
    const char *fid = arena_strdup(&s->arena, x->force_id), *pid = arena_strdup(&s->arena, x->point_id);
    const char *tid = x->torque_id && *x->torque_id ? arena_strdup(&s->arena, x->torque_id) : NULL;
    s->grf[s->ngrf++] = (TrackGrf){b, fid, pid, tid};
  }
  return 0;
}

int track_spec_foot_layout(TrackSpec *s, char *err, size_t errlen) {
  const OsimModel *m = s->model;
  int first_right = -1, n = 0;
  for (int side = 0; side < 2; side++) {
    char c = side ? 'l' : 'r';
    ContactSite site[CONTACT_SPHERES_PER_FOOT];
    contact_foot_layout(c, site);
    char nm[16];
    snprintf(nm, sizeof nm, "calcn_%c", c);
    int calcn = osim_find_body(m, nm);
    if (calcn < 0) continue;
    if (side == 0) first_right = n;
    for (int i = 0; i < CONTACT_SPHERES_PER_FOOT; i++) {
      int body = osim_find_body(m, site[i].body);
      TrackSphere *sp = &s->sphere[n];
      sp->body = body >= 0 ? body : calcn;
      memcpy(sp->centre, site[i].centre, sizeof sp->centre);
      sp->radius = CONTACT_PAPER_RADIUS;
      sp->mirror = side == 1 && first_right >= 0 ? first_right + i : -1;
      n++;
    }
  }
  if (!n) return set_err(err, errlen, -1, "%s: no body calcn_r or calcn_l for the contact spheres", m->file);
  s->nspheres = n;
  s->grf_mode = TRACK_GRF_CONTACT;
  return n;
}

void track_spec_free(TrackSpec *s) {
  if (!s) return;
  arena_free(&s->arena);
  s->role = NULL, s->tmax = NULL;
}

/* Handsfield volumes of the spec's muscles (muscle_strength_scale): F_M0 = sigma V / l_M0 into
 * f_max (sigma in N/cm^2) and the effort weights P_V into effort_w (NULL: not wanted). 0, or -1
 * with err naming the first muscle without a volume fraction (err may be NULL with errlen 0). */
static int spec_volumes(TrackSpec *s, double height, double mass, double sigma, double *f_max, double *effort_w,
                        char *err, size_t errlen) {
  int nm = s->nmuscles;
  const char **names = arena_calloc(&s->arena, (size_t)nm + 1, sizeof(char *));
  double *fg = arena_calloc(&s->arena, (size_t)nm + 1, sizeof(double)), *lopt = arena_calloc(&s->arena, (size_t)nm + 1, sizeof(double));
  double *vol = arena_calloc(&s->arena, (size_t)nm + 1, sizeof(double)), *w = arena_calloc(&s->arena, (size_t)nm + 1, sizeof(double));
  if (!names || !fg || !lopt || !vol || !w) return set_err(err, errlen, -3, "track: out of memory");
  for (int j = 0; j < nm; j++) names[j] = s->model->muscles[s->muscle[j]].name, fg[j] = s->mp[j].f_max, lopt[j] = s->mp[j].l_opt;
  char msg[256];
  if (muscle_strength_scale(nm, names, fg, lopt, height, mass, sigma, vol, f_max, w, msg, sizeof msg))
    return set_err(err, errlen, -1, "track: %s", msg);
  for (int j = 0; j < nm && effort_w; j++) effort_w[j] = w[j];
  return 0;
}

int track_spec_add_muscles(TrackSpec *s, int n_samples, char *err, size_t errlen) {
  const OsimModel *m = s->model;
  const DataTrial *tr = s->trial;
  int n = m->ncoords;
  int nc = 0, *coords = arena_calloc(&s->arena, (size_t)n + 1, sizeof(int));
  double *lo = arena_calloc(&s->arena, (size_t)n + 1, sizeof(double)), *hi = arena_calloc(&s->arena, (size_t)n + 1, sizeof(double));
  double *q0 = arena_calloc(&s->arena, (size_t)n + 1, sizeof(double));
  int *mus = arena_calloc(&s->arena, (size_t)m->nmuscles + 1, sizeof(int));
  if (!coords || !lo || !hi || !q0 || !mus) return set_err(err, errlen, -3, "track: out of memory");
  for (int c = 0; c < n; c++) {
    q0[c] = m->coords[c].default_value;
    if (s->role[c] != TRACK_MUSCLE) continue;
    /* the trial's range widened by the range (6.5), at least +-10 degrees around it */
    long col = data_reference_find(tr->angles, m->coords[c].name);
    double a = m->coords[c].range[0], b = m->coords[c].range[1];
    if (col >= 0) {
      double mn = INFINITY, mx = -INFINITY, v[3];
      for (int i = 0; i < NSAMPLE; i++) {
        data_reference_eval(tr->angles, (size_t)col, s->t0 + (s->t1 - s->t0) * i / (NSAMPLE - 1), 0, v);
        mn = fmin(mn, v[0]), mx = fmax(mx, v[0]);
      }
      double r = fmax(mx - mn, 10 * M_PI / 180);
      a = mn - r, b = mx + r;
    }
    coords[nc] = c, lo[nc] = a, hi[nc] = b, nc++;
  }
  if (!nc) return set_err(err, errlen, -1, "track: no muscle-driven coordinate");
  PathSet *ps = NULL;
  PathModelFk *fk = NULL;
  char msg[512];
  if (path_set_new(m, PATH_SKIP_UNSUPPORTED_WRAPS, &ps, NULL, msg, sizeof msg) || path_model_fk_new(m, &fk, msg, sizeof msg)) {
    path_set_free(ps);
    return set_err(err, errlen, -1, "track: %s", msg);
  }
  for (int k = 0; k < m->nmuscles; k++) mus[k] = k;
  PathSurrogate *sur = arena_calloc(&s->arena, (size_t)m->nmuscles + 1, sizeof *sur);
  PathFitSpec fs = {.n_coords = nc, .coords = coords, .lo = lo, .hi = hi, .stratified = NULL,
                    .n_samples = n_samples > 0 ? n_samples : 5000, .seed = 1, .poly = path_poly_default_options()};
  int rc = sur ? path_fit_model(ps, path_model_fk, fk, q0, &fs, m->nmuscles, mus, NULL, sur, msg, sizeof msg) : -3;
  path_model_fk_free(fk);
  path_set_free(ps);
  if (rc) return set_err(err, errlen, -1, "track: muscle surrogates: %s", rc == -3 ? "out of memory" : msg);
  s->muscle = arena_calloc(&s->arena, (size_t)m->nmuscles + 1, sizeof(int));
  s->mp = arena_calloc(&s->arena, (size_t)m->nmuscles + 1, sizeof(MuscleParams));
  s->sur = arena_calloc(&s->arena, (size_t)m->nmuscles + 1, sizeof(PathSurrogate));
  s->effort_w = arena_calloc(&s->arena, (size_t)m->nmuscles + 1, sizeof(double));
  if (!s->muscle || !s->mp || !s->sur || !s->effort_w) return set_err(err, errlen, -3, "track: out of memory");
  int nm = 0;
  for (int k = 0; k < m->nmuscles; k++) {
    if (sur[k].status == 2 || sur[k].n_dof == 0) continue; /* spans no muscle-driven coordinate */
    if (muscle_params_from_osim(m, k, &s->mp[nm], msg, sizeof msg)) return set_err(err, errlen, -1, "track: %s", msg);
    if (s->k_tendon > 0) s->mp[nm].k_tendon = s->k_tendon; /* plan constants (track_plan.c) */
    if (s->v_max_rel > 0) s->mp[nm].v_max = s->v_max_rel * s->mp[nm].l_opt;
    s->muscle[nm] = k, s->sur[nm] = sur[k], nm++;
  }
  s->nmuscles = nm;
  /* effort weights: P_V = 100 V / sum V; V from Handsfield's fractions when every muscle has a
   * Rajagopal name, else V proportional to F_M0 l_M0 (PCSA times fibre length) */
  double tot = 0, *fnew = arena_calloc(&s->arena, (size_t)nm + 1, sizeof(double));
  if (!fnew) return set_err(err, errlen, -3, "track: out of memory");
  for (int j = 0; j < nm; j++) s->effort_w[j] = s->mp[j].f_max * s->mp[j].l_opt, tot += s->effort_w[j];
  double mass = osim_total_mass(m);
  /* P_V does not depend on height and mass (V_tot cancels); any positive pair will do */
  if (spec_volumes(s, 1.82, mass > 0 ? mass : 79.9, MUSCLE_SPECIFIC_TENSION, fnew, s->effort_w, NULL, 0) == 0) tot = 100;
  for (int j = 0; j < nm && tot > 0; j++) s->effort_w[j] *= 100 / tot;
  return 0;
}

int track_spec_strength_by_volume(TrackSpec *s, double height, double mass, double specific_tension, char *err,
                                  size_t errlen) {
  if (s->nmuscles == 0) return 0;
  double *fnew = arena_calloc(&s->arena, (size_t)s->nmuscles, sizeof(double));
  if (!fnew) return set_err(err, errlen, -3, "track: out of memory");
  if (spec_volumes(s, height, mass, specific_tension * 1e-4, fnew, NULL, err, errlen)) return -1;
  for (int j = 0; j < s->nmuscles; j++) s->mp[j].f_max = fnew[j];
  return 0;
}

/* The trial's kinematics column of every coordinate (-1: none, allowed for a locked one). */
static int coord_columns(const OsimModel *m, const DataTrial *tr, long *qcol, char *err, size_t errlen) {
  for (int c = 0; c < m->ncoords; c++) {
    qcol[c] = data_reference_find(tr->angles, m->coords[c].name);
    if (qcol[c] < 0 && !m->coords[c].locked)
      return set_err(err, errlen, -1, "%s: no kinematics column for coordinate '%s' of %s", tr->name ? tr->name : "trial", m->coords[c].name, m->file);
  }
  return 0;
}

/* The trial's GRF columns of every load of s: per load force x/y/z, point x/y/z, torque x/y/z
 * (-1: none) and their factor to N / m / N m (body weight for a "BW" column). The force is
 * required, the point too unless need_point is 0, the free torque is optional. */
static int grf_columns(const TrackSpec *s, int need_point, long gcol[][9], double gscale[][9], char *err, size_t errlen) {
  const OsimModel *m = s->model;
  const DataTrial *tr = s->trial;
  for (int k = 0; k < s->ngrf; k++) {
    const TrackGrf *G = &s->grf[k];
    if (!tr->grf) return set_err(err, errlen, -1, "track: GRF loads given but the trial has no GRF");
    if (G->body < 1 || G->body >= m->nbodies) return set_err(err, errlen, -1, "track: GRF load %d: bad body %d", k, G->body);
    const char *ids[3] = {G->force_id, G->point_id, G->torque_id};
    for (int part = 0; part < 3; part++)
      for (int a = 0; a < 3; a++) {
        int i = 3 * part + a;
        gcol[k][i] = -1, gscale[k][i] = 1;
        if (!ids[part] || !*ids[part]) {
          if (part == 0 || (part == 1 && need_point))
            return set_err(err, errlen, -1, "track: GRF load %d lacks its %s identifier", k, part ? "point" : "force");
          continue;
        }
        char nm[256];
        snprintf(nm, sizeof nm, "%s%c", ids[part], 'x' + a);
        gcol[k][i] = data_reference_find(tr->grf, nm);
        if (gcol[k][i] < 0 && part > 0 && !need_point) continue; /* CoP not needed */
        if (gcol[k][i] < 0) return set_err(err, errlen, -1, "%s: no GRF column '%s'", tr->name ? tr->name : "trial", nm);
        if (strcmp(tr->grf->units[gcol[k][i]], "BW") == 0) gscale[k][i] = tr->body_weight;
      }
  }
  return 0;
}

/* The support force f (N, vertical, ground) at body B's mass centre, as a load of
 * model_id_func's layout (point in B's frame, force, torque). */
static void support_load(const OsimBody *B, double f, double *L) {
  L[0] = B->com[0], L[1] = B->com[1], L[2] = B->com[2];
  L[3] = 0, L[4] = f, L[5] = 0, L[6] = L[7] = L[8] = 0;
}

int track_reference_id(const TrackSpec *s, size_t nt, const double *t, double *tau, char *err, size_t errlen) {
  const OsimModel *m = s->model;
  const DataTrial *tr = s->trial;
  int n = m->ncoords, ng = s->ngrf, nl = ng + (s->support_body >= 0 && tr->support ? 1 : 0);
  if (ng > TRACK_MAX_LOADS) return set_err(err, errlen, -1, "track: more than %d GRF loads", TRACK_MAX_LOADS);
  long *qcol = calloc((size_t)n + 1, sizeof *qcol), gcol[TRACK_MAX_LOADS][9];
  double gscale[TRACK_MAX_LOADS][9];
  if (!qcol) return set_err(err, errlen, -3, "track: out of memory");
  int rc = coord_columns(m, tr, qcol, err, errlen);
  if (!rc) rc = grf_columns(s, 1, gcol, gscale, err, errlen);
  ModelTree *tree = NULL;
  ModelErr me;
  if (!rc && model_tree_new(m, &tree, &me)) rc = set_err(err, errlen, -1, "%s: %s", m->file, me.msg);
  ModelLoadSpec ls[TRACK_MAX_LOADS + 1];
  for (int k = 0; k < ng; k++) ls[k] = (ModelLoadSpec){s->grf[k].body, 0, 0}; /* in ground */
  if (nl > ng) ls[ng] = (ModelLoadSpec){s->support_body, 0, s->support_body};
  SxFunc *F = rc ? NULL : model_id_func_new(tree, nl, ls, &me);
  if (!rc && !F) rc = set_err(err, errlen, -1, "track: %s", me.msg);
  double *w = F ? malloc((sx_func_work(F) + (size_t)(3 * n + 9 * nl)) * sizeof *w) : NULL;
  if (F && !w) rc = set_err(err, errlen, -3, "track: out of memory");
  if (!rc) {
    double *q = w + sx_func_work(F), *qd = q + n, *qdd = qd + n, *ld = qdd + n, grav[3] = {0, -s->gravity, 0}, v[3];
    const OsimBody *B = nl > ng ? &m->bodies[s->support_body] : NULL;
    const double sup_scale = B && strcmp(tr->support->units[0], "BW") == 0 ? tr->body_weight : 1;
    const double *in[5] = {0};
    in[sx_func_in_index(F, "q")] = q, in[sx_func_in_index(F, "qd")] = qd, in[sx_func_in_index(F, "qdd")] = qdd;
    in[sx_func_in_index(F, "gravity")] = grav, in[sx_func_in_index(F, "loads")] = ld;
    double *out[2] = {0};
    int otau = sx_func_out_index(F, "tau");
    for (size_t r = 0; r < nt; r++) {
      for (int c = 0; c < n; c++) {
        v[0] = m->coords[c].default_value, v[1] = v[2] = 0;
        if (qcol[c] >= 0) data_reference_eval(tr->angles, (size_t)qcol[c], t[r], 2, v);
        q[c] = v[0], qd[c] = v[1], qdd[c] = v[2];
      }
      /* the columns are force, point, torque; model_id_func's loads point, force, torque */
      for (int k = 0; k < ng; k++)
        for (int i = 0; i < 9; i++) {
          v[0] = 0;
          if (gcol[k][i] >= 0) data_reference_eval(tr->grf, (size_t)gcol[k][i], t[r], 0, v);
          ld[9 * k + (i < 6 ? (i + 3) % 6 : i)] = v[0] * gscale[k][i];
        }
      if (B) { /* the support force, vertical, at the body's mass centre (FORMULATION.md 6.1) */
        data_reference_eval(tr->support, 0, t[r], 0, v);
        support_load(B, v[0] * sup_scale, ld + 9 * ng);
      }
      out[otau] = tau + r * (size_t)n;
      sx_func_eval(F, in, out, w);
    }
  }
  free(w);
  free(qcol);
  sx_func_free(F);
  model_tree_free(tree);
  return rc;
}

/* ---- problem building --------------------------------------------------------------------- */
typedef struct {
  const TrackSpec *s;
  const OsimModel *m;
  ModelTree *tree;
  int n, na, ngc;        /* coordinates, actuators, GRF controls */
  int nm, nr;            /* muscles, reserves */
  int *res_of;           /* per coordinate: reserve index or -1 */
  int *res_coord;
  int xa, xf, uda, udf, ur; /* offsets: activations, tendon forces; their rates; reserves */
  int *act_of;           /* per coordinate: actuator index or -1 */
  int *act_coord;        /* per actuator: coordinate */
  long *qcol, *tcol;     /* reference columns (angles, moments) per coordinate, -1 absent */
  double *tscale;        /* moments column factor (BW -> N) */
  long gcol[TRACK_MAX_LOADS][9];
  double gscale[TRACK_MAX_LOADS][9]; /* BW -> N */
  double sup_scale;
  int nx, nu, nd;
  int d_q, d_tau, d_grf, d_sup; /* offsets in the data vector */
  /* contact (grf_mode TRACK_GRF_CONTACT) */
  int ns, ncr;           /* spheres; contact-consistency rows (3 per GRF load) */
  int npc;               /* path rows of the problem block's constraints (after the others) */
  int foot[TRACK_MAX_SPHERES];  /* GRF load of each sphere, -1 none */
  int np, pk, pc;        /* static parameters; index of K and c (-1 fixed) */
  int pcen[TRACK_MAX_SPHERES];  /* index of the sphere's centre parameters (-1 fixed) */
  double *plb, *pub, *p0;
  /* prescribed contact phases (stance_lock): per load the heel and toe sphere, -1 none */
  int lock[TRACK_MAX_LOADS][2];
  int nbnd;              /* boundary rows (periodicity), after every interval's rows */
  int *bnd_state;        /* nbnd: the state of each periodicity row */
  int nlock, d_lock;     /* rows (3 per locked load); data offset (4 per locked load: heel x,
                            heel y, toe y, toe x) */
  int lock_of[TRACK_MAX_LOADS]; /* per load: its index among the locked loads, -1 none */
  int nlocked;           /* locked loads */
  int cop_of[TRACK_MAX_LOADS]; /* per load: index of its CoP-x control after ucop, -1 none */
  int ncop, ucop;        /* CoP controls (one per locked load) and their offset */
  SxFunc *lockf;         /* x -> heel x, heel y, toe y of every locked load (ground) */
  double *lock_x, *lock_w; /* its scratch: a state, the work */
  const char **xname, **uname; /* state and control names (nx, nu) */
  double *xlb, *xub, *ulb, *uub;
  /* the cost's terms: each one's integrand at a point on the problem's graph (they add up to
   * the Lagrange integrand) and the quadrature that integrates them */
  int nterms;
  const char **term_name;
  Sx *term_L;
  OcpQuadrature quad;
  Arena a;
} Build;

static void ref_eval(const DataReference *r, long c, double t, int nd, double *v) {
  if (!r || c < 0) {
    v[0] = v[1] = v[2] = 0;
    return;
  }
  data_reference_eval(r, (size_t)c, t, nd, v);
}

/* the data vector at time t */
static void data_at(const Build *b, double t, double *d) {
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

/* Spheres, their feet and the static parameters K, c, centres with bounds (OPEN 8) and the
 * initial values of 6.7. Order: K, c (contact_free bit 0), then x, y, z of every sphere that
 * mirrors none (bit 1). */
static int contact_init(Build *b, char *err, size_t errlen) {
  const TrackSpec *s = b->s;
  const OsimModel *m = b->m;
  b->pk = b->pc = -1;
  if (s->grf_mode != TRACK_GRF_CONTACT) return 0;
  if (s->nspheres < 1 || s->nspheres > TRACK_MAX_SPHERES)
    return set_err(err, errlen, -1, "track: grf_mode contact needs 1..%d contact spheres, got %d", TRACK_MAX_SPHERES, s->nspheres);
  if (!(s->k_bounds[0] > 0 && s->k_bounds[1] > s->k_bounds[0] && s->c_bounds[0] > 0 && s->c_bounds[1] > s->c_bounds[0]))
    return set_err(err, errlen, -1, "track: contact bounds K [%g, %g], c [%g, %g]: expected 0 < lower < upper", s->k_bounds[0], s->k_bounds[1], s->c_bounds[0], s->c_bounds[1]);
  if (!(s->contact_k >= s->k_bounds[0] && s->contact_k <= s->k_bounds[1] && s->contact_c >= s->c_bounds[0] && s->contact_c <= s->c_bounds[1]))
    return set_err(err, errlen, -1, "track: contact K = %g, c = %g outside their bounds", s->contact_k, s->contact_c);
  if (!(s->centre_bound > 0)) return set_err(err, errlen, -1, "track: centre_bound %g must be > 0", s->centre_bound);
  b->ns = s->nspheres;
  b->ncr = 3 * s->ngrf;
  int np = 0;
  if (s->contact_free & 1) b->pk = np++, b->pc = np++;
  for (int i = 0; i < b->ns; i++) {
    const TrackSphere *sp = &s->sphere[i];
    if (sp->body < 1 || sp->body >= m->nbodies) return set_err(err, errlen, -1, "track: contact sphere %d: bad body %d", i, sp->body);
    if (!(sp->radius > 0) || !isfinite(sp->radius)) return set_err(err, errlen, -1, "track: contact sphere %d: radius %g must be > 0", i, sp->radius);
    for (int a = 0; a < 3; a++)
      if (!isfinite(sp->centre[a])) return set_err(err, errlen, -1, "track: contact sphere %d: centre is not finite", i);
    if (sp->mirror >= 0 && (sp->mirror >= b->ns || s->sphere[sp->mirror].mirror >= 0))
      return set_err(err, errlen, -1, "track: contact sphere %d mirrors %d, which is not a sphere with its own centre", i, sp->mirror);
    b->pcen[i] = -1;
    if ((s->contact_free & 2) && sp->mirror < 0) b->pcen[i] = np, np += 3;
    /* its foot: the first GRF load on the sphere's body or an ancestor */
    b->foot[i] = -1;
    for (int k = 0; k < s->ngrf && b->foot[i] < 0; k++)
      if (in_subtree(m, sp->body, s->grf[k].body)) b->foot[i] = k;
  }
  b->np = np;
  b->plb = arena_calloc(&b->a, (size_t)np + 1, sizeof(double));
  b->pub = arena_calloc(&b->a, (size_t)np + 1, sizeof(double));
  b->p0 = arena_calloc(&b->a, (size_t)np + 1, sizeof(double));
  if (!b->plb || !b->pub || !b->p0) return set_err(err, errlen, -3, "track: out of memory");
  if (b->pk >= 0) {
    b->plb[b->pk] = s->k_bounds[0], b->pub[b->pk] = s->k_bounds[1], b->p0[b->pk] = s->contact_k;
    b->plb[b->pc] = s->c_bounds[0], b->pub[b->pc] = s->c_bounds[1], b->p0[b->pc] = s->contact_c;
  }
  for (int i = 0; i < b->ns; i++)
    for (int a = 0; b->pcen[i] >= 0 && a < 3; a++) {
      double c = s->sphere[i].centre[a];
      b->plb[b->pcen[i] + a] = c - s->centre_bound, b->pub[b->pcen[i] + a] = c + s->centre_bound, b->p0[b->pcen[i] + a] = c;
    }
  return 0;
}

/* The contact of every sphere at kinematics kin (level >= 1), K, c and centres from the
 * parameters p (NULL or fixed: the spec's values). */
static void sphere_forces(const Build *b, SxGraph *g, const ModelKin *kin, const Sx *p, ContactOut *out) {
  const TrackSpec *s = b->s;
  Sx K = b->pk >= 0 ? p[b->pk] : sx_num(g, s->contact_k);
  Sx C = b->pc >= 0 ? p[b->pc] : sx_num(g, s->contact_c);
  for (int i = 0; i < b->ns; i++) {
    const TrackSphere *sp = &s->sphere[i];
    int src = sp->mirror >= 0 ? sp->mirror : i;
    SxV3 cen = sx_v3_num(g, sp->centre[0], sp->centre[1], sp->centre[2]);
    if (b->pcen[src] >= 0) {
      const Sx *c = p + b->pcen[src];
      cen = sx_v3(c[0], c[1], sp->mirror >= 0 ? sx_neg(c[2]) : c[2]);
    }
    ContactSphere cs = {K, C, sx_num(g, sp->radius), cen};
    const ModelBodyKin *bk = &kin->body[sp->body];
    ContactBody cb = {bk->R, bk->o, bk->v, bk->w};
    contact_sphere(&s->contact, &cs, &cb, &out[i]);
  }
}

/* The heel and toe sphere centres of every locked foot (4 per load: heel x, heel y, toe y,
 * toe x, ground frame) at kinematics kin, into e. */
static void lock_points(const Build *b, SxGraph *g, const ModelKin *kin, Sx *e) {
  for (int k = 0; k < b->s->ngrf; k++) {
    if (b->lock[k][0] < 0) continue;
    SxV3 p[2];
    for (int h = 0; h < 2; h++) {
      const TrackSphere *sp = &b->s->sphere[b->lock[k][h]];
      p[h] = model_station_pos(kin, sp->body, sx_v3_num(g, sp->centre[0], sp->centre[1], sp->centre[2]));
    }
    *e++ = p[0].x, *e++ = p[0].y, *e++ = p[1].y, *e++ = p[1].x;
  }
}

/* stance_lock: per GRF load the two spheres of its foot farthest apart (heel: lower body x);
 * the rows' data (reference positions) come from lockf at the reference kinematics. */
static int lock_init(Build *b, char *err, size_t errlen) {
  const TrackSpec *s = b->s;
  const OsimModel *m = b->m;
  b->nlock = 0, b->d_lock = -1;
  for (int k = 0; k < TRACK_MAX_LOADS; k++) b->lock[k][0] = b->lock[k][1] = b->cop_of[k] = b->lock_of[k] = -1;
  b->ncop = b->nlocked = 0;
  if (!s->stance_lock || (s->grf_mode != TRACK_GRF_CONTROL && s->grf_mode != TRACK_GRF_CONTACT)) return 0;
  if (!(s->stance_threshold >= 0)) return set_err(err, errlen, -1, "track: stance_threshold %g must be >= 0 N", s->stance_threshold);
  if (!(s->flight_clearance >= 0) || !isfinite(s->flight_clearance))
    return set_err(err, errlen, -1, "track: flight_clearance %g must be >= 0 m", s->flight_clearance);
  if (s->flight_margin < 0 || s->flight_margin > s->N)
    return set_err(err, errlen, -1, "track: flight_margin %d must be 0..%d intervals (the mesh)", s->flight_margin, s->N);
  for (int k = 0; k < s->ngrf; k++) {
    double best = 0;
    for (int i = 0; i < s->nspheres; i++)
      for (int j = i + 1; j < s->nspheres; j++) {
        const TrackSphere *a = &s->sphere[i], *c = &s->sphere[j];
        if (!in_subtree(m, a->body, s->grf[k].body) || !in_subtree(m, c->body, s->grf[k].body)) continue;
        double d = 0;
        for (int x = 0; x < 3; x++) d += (a->centre[x] - c->centre[x]) * (a->centre[x] - c->centre[x]);
        if (a->body != c->body) d += 1; /* heel and toe on two bodies: take them when there are */
        if (d > best) best = d, b->lock[k][0] = i, b->lock[k][1] = j;
      }
    if (b->lock[k][0] < 0)
      return set_err(err, errlen, -1, "track: stance_lock: GRF load %d (body '%s') has fewer than two contact spheres", k,
                     m->bodies[s->grf[k].body].name);
    /* the heel: the lower body x on one body; the sphere on the parent body across two (the
     * toe sits on the child, toes under calcn) */
    const TrackSphere *h = &s->sphere[b->lock[k][0]], *t = &s->sphere[b->lock[k][1]];
    if (h->body == t->body ? t->centre[0] < h->centre[0] : in_subtree(m, h->body, t->body)) {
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
  ModelErr me;
  int rc = 0;
  if (!g || !x || !o) {
    rc = set_err(err, errlen, -3, "track: out of memory");
  } else {
    sx_sym_vec(g, "x", (uint32_t)b->nx, x);
    if (model_kin(b->tree, g, x, NULL, NULL, &A, &kin, &me)) {
      rc = set_err(err, errlen, -1, "track: kinematics: %s", me.msg);
    } else {
      lock_points(b, g, &kin, o);
      SxVec in = {"x", (uint32_t)b->nx, x}, out = {"lock", (uint32_t)no, o};
      SxErr se;
      b->lockf = sx_func_new("track_lock", 1, &in, 1, &out, &se);
      if (!b->lockf) rc = set_err(err, errlen, -1, "track: stance lock function: %s", se.msg);
      b->lock_x = arena_calloc(&b->a, (size_t)b->nx + 1, sizeof(double));
      b->lock_w = b->lockf ? arena_calloc(&b->a, sx_func_work(b->lockf) + 1, sizeof(double)) : NULL;
      if (!rc && (!b->lock_x || !b->lock_w)) rc = set_err(err, errlen, -3, "track: out of memory");
    }
  }
  arena_free(&A);
  sx_graph_free(g);
  return rc;
}

static void build_free(Build *b) {
  sx_func_free(b->lockf);
  model_tree_free(b->tree);
  arena_free(&b->a);
}

static int build_init(Build *b, const TrackSpec *s, char *err, size_t errlen) {
  memset(b, 0, sizeof *b);
  arena_init(&b->a);
  b->s = s;
  b->m = s->model;
  const OsimModel *m = s->model;
  const DataTrial *tr = s->trial;
  if (s->N < 1 || s->degree < 1 || s->degree > OCP_MAX_DEGREE)
    return set_err(err, errlen, -1, "track: mesh N = %d and degree %d: expected N >= 1, degree 1..%d", s->N, s->degree, OCP_MAX_DEGREE);
  if (!(s->t1 > s->t0)) return set_err(err, errlen, -1, "track: empty window [%g, %g] s", s->t0, s->t1);
  if (s->t0 < tr->angles->t0 - 1e-9 || s->t1 > tr->angles->t1 + 1e-9)
    return set_err(err, errlen, -1, "track: window [%g, %g] s outside the trial's [%g, %g] s", s->t0, s->t1, tr->angles->t0, tr->angles->t1);
  ModelErr me;
  if (model_tree_new(m, &b->tree, &me)) return set_err(err, errlen, -1, "%s: %s", m->file, me.msg);
  if (!(s->fn_smooth >= 0)) return set_err(err, errlen, -1, "track: fn_smooth = %g: expected >= 0", s->fn_smooth);
  if (!(s->acc_weight >= 0)) return set_err(err, errlen, -1, "track: acc_weight = %g: expected >= 0", s->acc_weight);
  if (s->periodic != 0 && s->periodic != 1) return set_err(err, errlen, -1, "track: periodic = %d: expected 0 or 1", s->periodic);
  for (int c = 0; !s->periodic && s->periodic_free && c < m->ncoords; c++)
    if (s->periodic_free[c])
      return set_err(err, errlen, -1, "track: coordinate '%s' is marked periodic_free but the problem is not periodic", m->coords[c].name);
  b->tree->fn_smooth = s->fn_smooth;
  int n = b->n = m->ncoords;
  for (int c = 0; c < n; c++)
    if (b->tree->coupled[c] >= 0) return set_err(err, errlen, -1, "%s: coordinate '%s' is coupled; coupled coordinates are not yet supported by track", m->file, m->coords[c].name);
  b->act_of = arena_calloc(&b->a, (size_t)n + 1, sizeof(int));
  b->act_coord = arena_calloc(&b->a, (size_t)n + 1, sizeof(int));
  b->res_of = arena_calloc(&b->a, (size_t)n + 1, sizeof(int));
  b->res_coord = arena_calloc(&b->a, (size_t)n + 1, sizeof(int));
  if (!b->res_of || !b->res_coord) return set_err(err, errlen, -3, "track: out of memory");
  b->nm = s->nmuscles;
  b->qcol = arena_calloc(&b->a, (size_t)n + 1, sizeof(long));
  b->tcol = arena_calloc(&b->a, (size_t)n + 1, sizeof(long));
  b->tscale = arena_calloc(&b->a, (size_t)n + 1, sizeof(double));
  if (!b->tscale || !b->act_of || !b->act_coord || !b->qcol || !b->tcol) return set_err(err, errlen, -3, "track: out of memory");
  for (int c = 0; c < n; c++) {
    b->act_of[c] = -1, b->res_of[c] = -1;
    if (s->role[c] == TRACK_MUSCLE && b->nm > 0) {
      b->res_of[c] = b->nr, b->res_coord[b->nr++] = c;
    } else if (s->role[c] != TRACK_UNACTUATED) {
      if (!(s->tmax[c] > 0)) return set_err(err, errlen, -1, "track: coordinate '%s': T_max %g must be > 0", m->coords[c].name, s->tmax[c]);
      b->act_of[c] = b->na, b->act_coord[b->na++] = c;
    }
    b->tcol[c] = moment_col(tr->moments, m->coords[c].name, is_trans(m, c));
    b->tscale[c] = b->tcol[c] >= 0 && strcmp(tr->moments->units[b->tcol[c]], "BW") == 0 ? tr->body_weight : 1;
  }
  int rc = coord_columns(m, tr, b->qcol, err, errlen);
  if (!rc) rc = grf_columns(s, s->grf_mode != TRACK_GRF_CONTACT, b->gcol, b->gscale, err, errlen);
  if (rc) return rc;
  b->sup_scale = 1;
  if (s->support_body >= 0 && tr->support && strcmp(tr->support->units[0], "BW") == 0) b->sup_scale = tr->body_weight;
  b->ngc = s->grf_mode != TRACK_GRF_DATA ? 3 * s->ngrf : 0;
  rc = contact_init(b, err, errlen);
  if (rc) return rc;
  b->xa = 2 * n + b->na, b->xf = b->xa + b->nm;
  b->nx = b->xf + b->nm;
  rc = lock_init(b, err, errlen);
  if (rc) return rc;
  b->ucop = n + b->na + b->ngc;
  b->uda = b->ucop + b->ncop, b->udf = b->uda + b->nm, b->ur = b->udf + b->nm;
  b->nu = b->ur + b->nr;
  b->d_q = 0, b->d_tau = n, b->d_grf = 2 * n;
  b->nd = 2 * n + 9 * s->ngrf;
  b->d_sup = -1;
  if (s->support_body >= 0 && tr->support) b->d_sup = b->nd++;
  if (b->nlocked) b->d_lock = b->nd, b->nd += 4 * b->nlocked;
  /* bounds from the reference (FORMULATION.md 6.5) */
  b->xlb = arena_calloc(&b->a, (size_t)b->nx, sizeof(double));
  b->xub = arena_calloc(&b->a, (size_t)b->nx, sizeof(double));
  b->ulb = arena_calloc(&b->a, (size_t)b->nu, sizeof(double));
  b->uub = arena_calloc(&b->a, (size_t)b->nu, sizeof(double));
  if (!b->xlb || !b->xub || !b->ulb || !b->uub) return set_err(err, errlen, -3, "track: out of memory");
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
    if (!dv) return set_err(err, errlen, -3, "track: out of memory");
    for (int j = 0; j < b->ncop; j++) b->ulb[b->ucop + j] = INFINITY, b->uub[b->ucop + j] = -INFINITY;
    for (int i = 0; i < NSAMPLE; i++) {
      data_at(b, s->t0 + (s->t1 - s->t0) * i / (NSAMPLE - 1), dv);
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
                    int *nloads, ContactOut *co, char *err, size_t errlen) {
  const TrackSpec *s = b->s;
  int n = b->n;
  ModelErr me;
  if (model_kin(b->tree, g, S->x, S->x + n, S->u, ar, kin, &me)) return set_err(err, errlen, -1, "track: kinematics: %s", me.msg);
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
  sphere_forces(b, g, kin, S->p, co);
  for (int i = 0; i < b->ns; i++) loads[nl++] = (ModelLoad){s->sphere[i].body, co[i].point, co[i].force, sx_v3_zero(g)};
  if (b->d_sup >= 0) {
    const OsimBody *B = &b->m->bodies[s->support_body];
    SxV3 P = model_station_pos(kin, s->support_body, sx_v3_num(g, B->com[0], B->com[1], B->com[2]));
    loads[nl++] = (ModelLoad){s->support_body, P, sx_v3(sx_num(g, 0), S->d[b->d_sup], sx_num(g, 0)), sx_v3_zero(g)};
  }
  *nloads = nl;
  if (model_id(kin, sx_v3_num(g, 0, -s->gravity, 0), nl, loads, tau, NULL, &me)) return set_err(err, errlen, -1, "track: inverse dynamics: %s", me.msg);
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
                      double **pl, double **pu, char *err, size_t errlen) {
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
    return set_err(err, errlen, -3, "track: out of memory");
  const Sx none = {NULL, SX_NONE};
  for (int c = 0; c < n; c++) {
    cn[c] = m->coords[c].name, tr[c] = is_trans(m, c), pel[c] = s->role[c] == TRACK_UNACTUATED;
    qr[c] = b->qcol[c] >= 0 ? S->d[b->d_q + c] : none, qdr[c] = none;
    tr_ref[c] = b->tcol[c] >= 0 ? S->d[b->d_tau + c] : none;
  }
  for (int j = 0; j < nm; j++) mn[j] = m->muscles[s->muscle[j]].name;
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
                     .q = S->x, .qdot = S->x + n, .qddot = S->u, .q_ref = qr, .qdot_ref = qdr, .moment = tau, .moment_ref = tr_ref,
                     .nmuscles = nm, .muscle_name = mn, .activation = S->x + b->xa, .activation_dot = S->u + b->uda,
                     .tendon_force = ftf, .tendon_force_norm = S->x + b->xf, .tendon_force_norm_dot = S->u + b->udf,
                     .volume_fraction = s->effort_w, .ngrf = nl > 2 ? 3 * nl : nl ? 3 + 3 * left : 0, .grf = gf, .grf_ref = gr,
                     .nreserves = b->nr, .reserve_name = rn, .reserve = S->u + b->ur, .bound_scale = plan_bound_scale, .ud = (void *)ud};
  char msg[512];
  int nt = track_expr_cost(P, &v, terms, msg, sizeof msg), np = nt < 0 ? -1 : track_expr_path(P, &v, paths, msg, sizeof msg);
  if (nt < 0 || np < 0) return set_err(err, errlen, -1, "%s", msg);
  if (nt) {
    /* the study's terms, then the builder's w_act sum a_tau^2 as "torque_activation" (renamed
     * when a study term has that name) */
    int nterm = nt + (b->na > 0);
    const char **tn = arena_calloc(&b->a, (size_t)nterm, sizeof(char *));
    Sx *tl = arena_calloc(&b->a, (size_t)nterm, sizeof(Sx));
    if (!tn || !tl) return set_err(err, errlen, -3, "track: out of memory");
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

/* Contact consistency u_GRF,foot - sum of its spheres' forces = 0 (FORMULATION.md 6.4.4; rows
 * divided by s_GRF) and the parameters' bounds with 6.6's affine scaling. */
static int add_contact(Build *b, OcpProblem *O, const ContactOut *co) {
  const TrackSpec *s = b->s;
  const OcpSyms *S = ocp_sym(O);
  int ncr = b->ncr;
  Sx *gc = arena_calloc(&b->a, (size_t)ncr + 1, sizeof(Sx));
  double *z = arena_calloc(&b->a, (size_t)ncr + 1, sizeof(double)), *sc = arena_calloc(&b->a, (size_t)ncr + 1, sizeof(double));
  if (!gc || !z || !sc) return -3;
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
  if (ncr && ocp_add_path(O, ncr, gc, z, z, sc, "contact")) return -1;
  if (b->np && (ocp_bound_p(O, b->plb, b->pub) || ocp_set_param_affine(O, 1))) return -1;
  return 0;
}

static OcpProblem *build_ocp(Build *b, SxGraph *g, char *err, size_t errlen) {
  const TrackSpec *s = b->s;
  const OsimModel *m = b->m;
  int n = b->n, na = b->na;
  if (s->quadrature != OCP_QUAD_MESH && s->quadrature != OCP_QUAD_RADAU)
    return set_err(err, errlen, -1, "track: quadrature %d: expected OCP_QUAD_MESH or OCP_QUAD_RADAU", s->quadrature), NULL;
  b->quad = (OcpQuadrature)s->quadrature;
  const char **xn = arena_calloc(&b->a, (size_t)b->nx, sizeof(char *));
  const char **un = arena_calloc(&b->a, (size_t)b->nu, sizeof(char *));
  if (!xn || !un) return set_err(err, errlen, -3, "track: out of memory"), NULL;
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
    const char *mn = m->muscles[s->muscle[j]].name;
    snprintf(buf, sizeof buf, "a_%s", mn), xn[b->xa + j] = arena_strdup(&b->a, buf);
    snprintf(buf, sizeof buf, "ft_%s", mn), xn[b->xf + j] = arena_strdup(&b->a, buf);
    snprintf(buf, sizeof buf, "da_%s", mn), un[b->uda + j] = arena_strdup(&b->a, buf);
    snprintf(buf, sizeof buf, "dft_%s", mn), un[b->udf + j] = arena_strdup(&b->a, buf);
  }
  for (int r = 0; r < b->nr; r++)
    snprintf(buf, sizeof buf, "res_%s", m->coords[b->res_coord[r]].name), un[b->ur + r] = arena_strdup(&b->a, buf);
  OcpProblem *O = ocp_new(g, b->nx, b->nu, b->np, b->nd, xn, un, err, errlen);
  if (!O) return NULL;
  const OcpSyms *S = ocp_sym(O);
  Sx *f = arena_calloc(&b->a, (size_t)b->nx, sizeof(Sx));
  Sx *tau = arena_calloc(&b->a, (size_t)n + 1, sizeof(Sx));
  Sx *res = arena_calloc(&b->a, (size_t)n + 1, sizeof(Sx));
  double *rl = arena_calloc(&b->a, (size_t)n + 1, sizeof(double)), *rs = arena_calloc(&b->a, (size_t)n + 1, sizeof(double));
  ModelLoad *loads = arena_calloc(&b->a, TRACK_MAX_LOADS + TRACK_MAX_SPHERES + 1, sizeof(ModelLoad));
  ContactOut *co = arena_calloc(&b->a, TRACK_MAX_SPHERES, sizeof(ContactOut));
  if (!f || !tau || !res || !rl || !rs || !loads || !co) return set_err(err, errlen, -3, "track: out of memory"), ocp_free(O);
  /* explicit dynamics: q' = qd, qd' = qdd (interval control), a' = (e - a)/tau_act */
  for (int c = 0; c < n; c++) f[c] = S->x[n + c], f[n + c] = S->u[c];
  for (int a = 0; a < na; a++) f[2 * n + a] = sx_mulc(sx_sub(S->u[n + a], S->x[2 * n + a]), 1 / s->tau_act);
  for (int j = 0; j < b->nm; j++) f[b->xa + j] = S->u[b->uda + j], f[b->xf + j] = S->u[b->udf + j];
  ModelKin kin;
  int nl = 0;
  if (build_id(b, g, S, &b->a, tau, &kin, loads, &nl, co, err, errlen)) return ocp_free(O);
  /* muscles: surrogate geometry, Hill equilibrium, moments */
  int nm = b->nm;
  Sx *mom = arena_calloc(&b->a, (size_t)n + 1, sizeof(Sx));
  Sx *hill = arena_calloc(&b->a, (size_t)nm + 1, sizeof(Sx)), *act = arena_calloc(&b->a, 2 * (size_t)nm + 1, sizeof(Sx));
  Sx *ftf = arena_calloc(&b->a, (size_t)nm + 1, sizeof(Sx)); /* F_T, N (for a problem's cost terms) */
  double *hl = arena_calloc(&b->a, (size_t)nm + 1, sizeof(double));
  double *al = arena_calloc(&b->a, 2 * (size_t)nm + 1, sizeof(double)), *au = arena_calloc(&b->a, 2 * (size_t)nm + 1, sizeof(double));
  if (!mom || !hill || !act || !hl || !al || !au || !ftf) return set_err(err, errlen, -3, "track: out of memory"), ocp_free(O);
  for (int c = 0; c < n; c++) mom[c] = sx_num(g, 0);
  for (int j = 0; j < nm; j++) {
    const PathSurrogate *P = &s->sur[j];
    Sx lmt, vmt, arm[PATH_POLY_MAX_DOF];
    path_surrogate_sx(P, S->x, S->x + n, &lmt, arm, &vmt);
    MuscleIn in = {S->x[b->xa + j], S->x[b->xf + j], S->u[b->udf + j], lmt, vmt};
    MuscleOut mo;
    muscle_hill(&s->mp[j], &in, &mo);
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
  for (int c = 0; c < n; c++) {
    int a = b->act_of[c], r = b->res_of[c];
    if (a >= 0) res[c] = sx_sub(tau[c], sx_mulc(S->x[2 * n + a], s->tmax[c])), rs[c] = s->tmax[c];
    else if (r >= 0) res[c] = sx_sub(sx_sub(tau[c], mom[c]), S->u[b->ur + r]), rs[c] = 1;
    else res[c] = tau[c], rs[c] = 150;
  }
  /* cost at the mesh point (the code's convention, FORMULATION.md 4); every component also goes
   * into its term (L's own sums are built exactly as before, so the NLP does not change) */
  Sx *T = arena_calloc(&b->a, TERM_BUILTIN, sizeof(Sx));
  if (!T) return set_err(err, errlen, -3, "track: out of memory"), ocp_free(O);
  for (int i = 0; i < TERM_BUILTIN; i++) T[i] = sx_num(g, 0);
  b->nterms = TERM_BUILTIN, b->term_name = builtin_term_name, b->term_L = T;
  Sx L = sx_num(g, 0);
  for (int c = 0; c < n; c++) {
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
    double pv = s->effort_w[j], sa = fmax(fabs(b->ulb[b->uda + j]), fabs(b->uub[b->uda + j]));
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
  if (s->problem && plan_terms(b, g, S, tau, ftf, &L, &npc, &pg, &pl, &pu, err, errlen)) return ocp_free(O);
  if (ocp_set_dynamics_explicit(O, f) || ocp_add_path(O, n, res, rl, rl, rs, "dynamics") ||
      (nm && (ocp_add_path(O, nm, hill, hl, hl, NULL, "hill") || ocp_add_path(O, 2 * nm, act, al, au, NULL, "activation"))) ||
      ocp_set_lagrange(O, L, b->quad) || ocp_set_time(O, s->t0, s->t1) || ocp_bound_x(O, b->xlb, b->xub) ||
      ocp_bound_u(O, b->ulb, b->uub)) {
    set_err(err, errlen, -1, "track: %s", ocp_error(O));
    return ocp_free(O);
  }
  if ((b->ns && add_contact(b, O, co)) || (npc && ocp_add_path(O, npc, pg, pl, pu, NULL, "constraints"))) {
    set_err(err, errlen, -1, "track: %s", ocp_error(O));
    return ocp_free(O);
  }
  b->npc = npc;
  if (b->nlock) {
    Sx *e = arena_calloc(&b->a, 4 * (size_t)b->nlocked, sizeof(Sx));
    double *z0 = arena_calloc(&b->a, (size_t)b->nlock, sizeof(double));
    if (!e || !z0) return set_err(err, errlen, -3, "track: out of memory"), ocp_free(O);
    lock_points(b, g, &kin, e);
    for (int j = 0; j < b->nlocked; j++) /* heel x, heel y, toe y (toe x is data for the CoP bounds) */
      for (int a = 0; a < 3; a++) e[3 * j + a] = sx_sub(e[4 * j + a], S->d[b->d_lock + 4 * j + a]);
    if (ocp_add_path(O, b->nlock, e, z0, z0, NULL, "stance")) {
      set_err(err, errlen, -1, "track: %s", ocp_error(O));
      return ocp_free(O);
    }
  }
  /* periodicity: x(t1) - x(t0) = 0 for every state but the values of the free coordinates */
  if (s->periodic) {
    Sx *e = arena_calloc(&b->a, (size_t)b->nx, sizeof(Sx));
    b->bnd_state = arena_calloc(&b->a, (size_t)b->nx, sizeof(int));
    if (!e || !b->bnd_state) return set_err(err, errlen, -3, "track: out of memory"), ocp_free(O);
    int ne = 0;
    for (int i = 0; i < b->nx; i++)
      if (i >= n || !s->periodic_free || !s->periodic_free[i]) b->bnd_state[ne] = i, e[ne++] = sx_sub(S->xf[i], S->x0[i]);
    if (ne && ocp_add_boundary(O, ne, e, NULL, NULL, "periodic")) {
      set_err(err, errlen, -1, "track: %s", ocp_error(O));
      return ocp_free(O);
    }
    b->nbnd = ne;
  }
  return O;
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
  data_at(b, t, d);
  return d[b->d_grf + 9 * k + 1] > b->s->stance_threshold;
}

static void lock_bounds(const Build *b, OcpProblem *O, const TrackProblem *P, double *dv) {
  NlpProblem *nlp = ocp_nlp(O);
  double *gl = nlp_gl(nlp), *gu = nlp_gu(nlp), *zl = nlp_zl(nlp), *zu = nlp_zu(nlp);
  int N = b->s->N, d = b->s->degree;
  size_t nd1 = (size_t)b->nd + 1;
  double *dm = dv + nd1, *dp = dv + 2 * nd1; /* the midpoints before and after mesh point i */
  double *dx = dv + 3 * nd1;                  /* scratch for the flight margin's samples */
  for (int i = 0; i < N; i++) {
    int cnt, row = track_problem_rows(P, "stance", i, &cnt);
    double ti = ocp_point_time(O, i * d), h = ocp_point_time(O, (i + 1) * d) - ti;
    data_at(b, ti - h / 2, dm);
    data_at(b, ti + h / 2, dp);
    data_at(b, ti, dv); /* the data of the mesh point itself (the rows subtract them) */
    for (int k = 0; k < b->s->ngrf; k++) {
      int j = b->lock_of[k];
      if (j < 0) continue;
      /* this interval and the one before: contact at their midpoints? */
      int before = i > 0 && dm[b->d_grf + 9 * k + 1] > b->s->stance_threshold;
      int contact = dp[b->d_grf + 9 * k + 1] > b->s->stance_threshold;
      if (b->s->grf_mode == TRACK_GRF_CONTACT) { /* flight clearance: heel and toe above the ground */
        const double *Li = dv + b->d_lock + 4 * j;
        int near = contact || before; /* a contact interval within flight_margin intervals */
        for (int m = 1; m <= b->s->flight_margin && !near; m++)
          near = contact_at(b, ti - (m + 0.5) * h, k, dx) || contact_at(b, ti + (m + 0.5) * h, k, dx);
        for (int a = 0; a < 3 && row >= 0; a++) {
          const TrackSphere *sp = &b->s->sphere[b->lock[k][a == 2]];
          int flight = !near && a > 0;
          gl[row + 3 * j + a] = flight ? sp->radius + b->s->flight_clearance - Li[a] : -1e20, gu[row + 3 * j + a] = 1e20;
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

/* ---- post-processing ------------------------------------------------------------------------ */
/* Joint reactions with the muscles at mesh point k: inverse dynamics on a graph of constants
 * (folded as it is built) with the ground loads ld (nl x 9: point, force, torque, ground; the
 * support load's point is in its body) plus each muscle's tension along its real path
 * (path_length vertices, model_path_loads). Writes 6 per joint (force on the child, moment
 * about the M origin, ground) to jrf. */
static int jrf_with_muscles(const Build *b, const PathSet *ps, PathModelFk *fk, PathFrame *frames, const double *x,
                            const double *u, const ModelLoadSpec *ls, const double *ld, int nl, const double *ft, double *jrf,
                            char *err, size_t errlen) {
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
    rc = set_err(err, errlen, -3, "track: out of memory");
    goto out;
  }
  for (int c = 0; c < n; c++) q[c] = sx_num(g, x[c]), q[n + c] = sx_num(g, x[n + c]), q[2 * n + c] = sx_num(g, u[c]);
  ModelKin kin;
  ModelErr me;
  if (model_kin(b->tree, g, q, q + n, q + 2 * n, &A, &kin, &me)) {
    rc = set_err(err, errlen, -1, "track: %s", me.msg);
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
    rc = set_err(err, errlen, -1, "track: body poses for the muscle paths failed");
    goto out;
  }
  for (int j = 0; j < b->nm; j++) {
    double len;
    int nv = 0;
    char msg[256];
    if (path_length(ps, s->muscle[j], frames, x, &len, V, &nv, msg, sizeof msg)) {
      rc = set_err(err, errlen, -1, "track: %s", msg);
      goto out;
    }
    for (int v = 0; v < nv; v++) vb[v] = V[v].body, vx[v] = sx_v3_num(g, V[v].ground[0], V[v].ground[1], V[v].ground[2]);
    model_path_loads(g, nv, vb, vx, sx_num(g, ft[j]), L + k);
    k += nv;
  }
  if (model_id(&kin, sx_v3_num(g, 0, -s->gravity, 0), k, L, tau, W, &me)) {
    rc = set_err(err, errlen, -1, "track: %s", me.msg);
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
  }
out:
  arena_free(&A);
  sx_graph_free(g);
  return rc;
}

/* Numeric muscle quantities at (x, u): outputs ft, fce, fpe (N, nm each) and mom (n). */
static SxFunc *muscle_func(const Build *b, char *err, size_t errlen) {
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
      const PathSurrogate *P = &s->sur[j];
      Sx lmt, vmt, arm[PATH_POLY_MAX_DOF];
      path_surrogate_sx(P, x, x + n, &lmt, arm, &vmt);
      MuscleIn in = {x[b->xa + j], x[b->xf + j], u[b->udf + j], lmt, vmt};
      MuscleOut mo;
      muscle_hill(&s->mp[j], &in, &mo);
      o[j] = mo.force_tendon, o[nm + j] = mo.force_ce, o[2 * nm + j] = mo.force_pass;
      for (int k = 0; k < P->n_dof; k++) mom[P->coord[k]] = sx_add(mom[P->coord[k]], sx_mul(arm[k], mo.force_tendon));
    }
    SxVec in[2] = {{"x", (uint32_t)b->nx, x}, {"u", (uint32_t)b->nu, u}};
    SxVec out[4] = {{"ft", (uint32_t)nm, o}, {"fce", (uint32_t)nm, o + nm}, {"fpe", (uint32_t)nm, o + 2 * nm}, {"mom", (uint32_t)n, mom}};
    SxErr se;
    F = sx_func_new("track_muscles", 2, in, 4, out, &se);
    if (!F) set_err(err, errlen, -1, "track: muscle function: %s", se.msg);
  } else {
    set_err(err, errlen, -3, "track: out of memory");
  }
  hl_free(x), hl_free(u), hl_free(o);
  sx_graph_free(g);
  return F;
}

/* Numeric contact at (x, p): outputs "force" and "point" (3 per sphere, ground). */
static SxFunc *sphere_func(const Build *b, char *err, size_t errlen) {
  int n = b->n, ns = b->ns;
  SxGraph *g = sx_graph_new();
  Arena A;
  arena_init(&A);
  Sx *x = arena_calloc(&A, (size_t)b->nx, sizeof(Sx)), *p = arena_calloc(&A, (size_t)b->np + 1, sizeof(Sx));
  Sx *o = arena_calloc(&A, 6 * (size_t)ns, sizeof(Sx));
  ContactOut *co = arena_calloc(&A, (size_t)ns, sizeof(ContactOut));
  SxFunc *F = NULL;
  ModelKin kin;
  ModelErr me;
  if (!g || !x || !p || !o || !co) {
    set_err(err, errlen, -3, "track: out of memory");
  } else {
    sx_sym_vec(g, "x", (uint32_t)b->nx, x);
    sx_sym_vec(g, "p", (uint32_t)b->np, p);
    if (model_kin(b->tree, g, x, x + n, NULL, &A, &kin, &me)) {
      set_err(err, errlen, -1, "track: kinematics: %s", me.msg);
    } else {
      sphere_forces(b, g, &kin, p, co);
      for (int i = 0; i < ns; i++) {
        o[3 * i] = co[i].force.x, o[3 * i + 1] = co[i].force.y, o[3 * i + 2] = co[i].force.z;
        o[3 * (ns + i)] = co[i].point.x, o[3 * (ns + i) + 1] = co[i].point.y, o[3 * (ns + i) + 2] = co[i].point.z;
      }
      SxVec in[2] = {{"x", (uint32_t)b->nx, x}, {"p", (uint32_t)b->np, p}};
      SxVec out[2] = {{"force", 3 * (uint32_t)ns, o}, {"point", 3 * (uint32_t)ns, o + 3 * ns}};
      SxErr se;
      F = sx_func_new("track_spheres", 2, in, 2, out, &se);
      if (!F) set_err(err, errlen, -1, "track: sphere function: %s", se.msg);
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

static int post(const Build *b, const OcpSolution *sol, TrackResult *r, char *err, size_t errlen) {
  const TrackSpec *s = b->s;
  const OsimModel *m = b->m;
  int n = b->n, na = b->na, N = sol->N, d = sol->d, ng = s->ngrf;
  Arena *A = &r->arena;
  r->N = N, r->nt = N, r->ncoords = n, r->ngrf = ng, r->njoints = m->njoints;
  /* the states at both ends and, when periodic, how far the constrained ones differ */
  r->nx = b->nx;
  r->x_start = arena_calloc(A, (size_t)b->nx, sizeof(double));
  r->x_end = arena_calloc(A, (size_t)b->nx, sizeof(double));
  if (!r->x_start || !r->x_end) return set_err(err, errlen, -3, "track: out of memory");
  memcpy(r->x_start, sol->x, sizeof(double) * (size_t)b->nx);
  memcpy(r->x_end, sol->x + (size_t)N * (size_t)d * (size_t)b->nx, sizeof(double) * (size_t)b->nx);
  r->x0_periodic_err = NAN;
  if (s->periodic) {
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
    if (!(MF = muscle_func(b, err, errlen))) return -1;
    mw = arena_calloc(A, sx_func_work(MF) + 1, sizeof(double));
  }
  if ((nm && !mw) || !mom || !r->a || !r->ft || !r->f_tendon || !r->f_active || !r->f_passive || !r->reserve || !r->muscle_moment) {
    sx_func_free(MF);
    return set_err(err, errlen, -3, "track: out of memory");
  }
  if (!r->t || !r->q || !r->qd || !r->qdd || !r->q_ref || !r->tau || !r->tau_ref || !r->act || !r->residual || !r->grf ||
      !r->grf_ref || !r->jrf || !r->rmse || !r->rmse_tau || !dv) {
    sx_func_free(MF);
    return set_err(err, errlen, -3, "track: out of memory");
  }
  /* numeric ID with reactions: loads in ground (support at the body's COM, given in body frame) */
  /* layout: GRF loads (zero in contact mode), spheres, support */
  ModelLoadSpec ls[TRACK_MAX_LOADS + TRACK_MAX_SPHERES + 1];
  int nl = 0, ns = b->ns;
  for (int k = 0; k < ng; k++) ls[nl++] = (ModelLoadSpec){s->grf[k].body, 0, 0};
  for (int i = 0; i < ns; i++) ls[nl++] = (ModelLoadSpec){s->sphere[i].body, 0, 0};
  if (b->d_sup >= 0) ls[nl++] = (ModelLoadSpec){s->support_body, 0, s->support_body};
  ModelErr me;
  SxFunc *F = model_id_func_new(b->tree, nl, ls, &me);
  if (!F) {
    sx_func_free(MF);
    return set_err(err, errlen, -1, "track: %s", me.msg);
  }
  SxFunc *CF = NULL;
  double *cw = NULL, *cfo = NULL;
  r->nspheres = ns;
  if (b->ncop && !ns && !(r->cop = arena_calloc(A, (size_t)N * 3 * (size_t)ng + 1, sizeof(double)))) {
    sx_func_free(F);
    sx_func_free(MF);
    return set_err(err, errlen, -3, "track: out of memory");
  }
  if (ns) {
    r->grf_spheres = arena_calloc(A, (size_t)N * 3 * (size_t)ng + 1, sizeof(double));
    r->cop = arena_calloc(A, (size_t)N * 3 * (size_t)ng + 1, sizeof(double));
    r->sphere_force = arena_calloc(A, (size_t)N * 3 * (size_t)ns, sizeof(double));
    r->sphere_centre = arena_calloc(A, 3 * (size_t)ns, sizeof(double));
    cfo = arena_calloc(A, 3 * (size_t)ns, sizeof(double));
    CF = sphere_func(b, err, errlen);
    if (CF) cw = arena_calloc(A, sx_func_work(CF) + 1, sizeof(double));
    if (!CF || !cw || !r->grf_spheres || !r->cop || !r->sphere_force || !r->sphere_centre || !cfo) {
      sx_func_free(CF);
      sx_func_free(F);
      sx_func_free(MF);
      return CF ? set_err(err, errlen, -3, "track: out of memory") : -1;
    }
    r->contact_k = b->pk >= 0 ? sol->p[b->pk] : s->contact_k;
    r->contact_c = b->pc >= 0 ? sol->p[b->pc] : s->contact_c;
    for (int i = 0; i < ns; i++) {
      const TrackSphere *sp = &s->sphere[i];
      int src = sp->mirror >= 0 ? sp->mirror : i;
      for (int a = 0; a < 3; a++) r->sphere_centre[3 * i + a] = b->pcen[src] >= 0 ? sol->p[b->pcen[src] + a] : sp->centre[a];
      if (sp->mirror >= 0 && b->pcen[src] >= 0) r->sphere_centre[3 * i + 2] = -r->sphere_centre[3 * i + 2];
    }
  }
  double *w = arena_calloc(A, sx_func_work(F) + 1, sizeof(double));
  double *ld = arena_calloc(A, 9 * (size_t)nl + 1, sizeof(double));
  double *rx = arena_calloc(A, 6 * (size_t)m->njoints + 1, sizeof(double));
  double grav[3] = {0, -s->gravity, 0};
  int iq = sx_func_in_index(F, "q"), iqd = sx_func_in_index(F, "qd"), iqdd = sx_func_in_index(F, "qdd");
  int igr = sx_func_in_index(F, "gravity"), il = sx_func_in_index(F, "loads");
  int otau = sx_func_out_index(F, "tau"), orx = sx_func_out_index(F, "reaction");
  if (!w || !ld || !rx) {
    sx_func_free(F);
    sx_func_free(MF);
    sx_func_free(CF);
    return set_err(err, errlen, -3, "track: out of memory");
  }
  PathSet *ps = NULL;
  PathModelFk *fk = NULL;
  PathFrame *frames = arena_calloc(A, (size_t)m->nbodies + 1, sizeof(PathFrame));
  if (nm) {
    char msg[512];
    if (!frames || path_set_new(m, PATH_SKIP_UNSUPPORTED_WRAPS, &ps, NULL, msg, sizeof msg) || path_model_fk_new(m, &fk, msg, sizeof msg)) {
      path_set_free(ps);
      sx_func_free(F);
      sx_func_free(MF);
      sx_func_free(CF);
      return set_err(err, errlen, -1, "track: %s", frames ? msg : "out of memory");
    }
  }
  int jrc = 0;
  r->max_residual = 0;
  r->worst[0] = 0;
  for (int k = 0; k < N; k++) {
    const double *x = sol->x + (size_t)k * d * (size_t)sol->nx, *u = sol->u + (size_t)k * (size_t)sol->nu;
    double t = sol->t[(size_t)k * d];
    r->t[k] = t;
    data_at(b, t, dv);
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
      support_load(&m->bodies[s->support_body], dv[b->d_sup], ld + 9 * (nl - 1));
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
      if (!jrc) jrc = jrf_with_muscles(b, ps, fk, frames, x, u, ls, ld, nl, r->f_tendon + (size_t)k * nm, rx, err, errlen);
    }
    for (int j = 0; j < 6 * m->njoints; j++) r->jrf[(size_t)k * 6 * m->njoints + j] = rx[j];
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
      r->residual[ix] = tau[c] - r->act[ix];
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
static int cost_terms(const Build *b, const OcpSyms *S, const OcpSolution *sol, TrackResult *r, char *err,
                      size_t errlen) {
  int nt = b->nterms, N = sol->N, d = sol->d;
  Arena *A = &r->arena;
  r->nterms = 0;
  if (!nt) return 0;
  r->term_name = arena_calloc(A, (size_t)nt, sizeof(char *));
  r->term = arena_calloc(A, (size_t)nt, sizeof(double));
  double *v = arena_calloc(A, (size_t)nt, sizeof(double)), *dv = arena_calloc(A, (size_t)b->nd + 1, sizeof(double));
  if (!r->term_name || !r->term || !v || !dv) return set_err(err, errlen, -3, "track: out of memory");
  for (int i = 0; i < nt; i++)
    if (!(r->term_name[i] = arena_strdup(A, b->term_name[i] ? b->term_name[i] : "?"))) return set_err(err, errlen, -3, "track: out of memory");
  SxVec in[4] = {{"x", (uint32_t)b->nx, S->x}, {"u", (uint32_t)b->nu, S->u}, {"p", (uint32_t)b->np, S->p}, {"d", (uint32_t)b->nd, S->d}};
  SxVec out = {"terms", (uint32_t)nt, b->term_L};
  SxErr se;
  SxFunc *F = sx_func_new("track_cost_terms", 4, in, 1, &out, &se);
  if (!F) return set_err(err, errlen, -1, "track: cost terms function: %s", se.msg);
  double *w = arena_calloc(A, sx_func_work(F) + 1, sizeof(double));
  double B[OCP_MAX_DEGREE + 1] = {0}, tau[OCP_MAX_DEGREE + 1];
  if (!w || ocp_radau(d, tau, NULL, NULL, B)) {
    sx_func_free(F);
    return set_err(err, errlen, w ? -1 : -3, w ? "track: cost terms: degree %d" : "track: out of memory", d);
  }
  double h = (sol->tf - sol->t0) / N;
  for (int k = 0; k < N; k++)
    for (int j = 0; j <= d; j++) {
      double wt = b->quad == OCP_QUAD_MESH ? (j == 0 ? h : 0) : (fabs(B[j]) > 1e-14 ? h * B[j] : 0);
      if (wt == 0) continue;
      size_t pt = (size_t)k * d + j;
      data_at(b, sol->t[pt], dv);
      const double *fin[4] = {sol->x + pt * (size_t)sol->nx, sol->u + (size_t)k * (size_t)sol->nu, sol->p, dv};
      double *fout[1] = {v};
      sx_func_eval(F, fin, fout, w);
      for (int i = 0; i < nt; i++) r->term[i] += wt * v[i];
    }
  sx_func_free(F);
  r->nterms = nt;
  return 0;
}

/* The three largest constraint violations of the returned point, by name (rows as ocp.h lays
 * them out: per interval the path blocks dynamics, hill, activation, contact; then collocation j = 1..d
 * and continuity of every state). Values are those of the scaled NLP rows. */
static void worst_rows(const Build *b, OcpProblem *O, const OcpSolution *sol, char *buf, size_t len) {
  int n = b->n, nm = b->nm, d = sol->d, nx = b->nx;
  int nc = b->ncr + b->npc + b->nlock, per = n + 3 * nm + nc + (d + 1) * nx;
  buf[0] = 0;
  if (!sol->nlp.g || nlp_m(ocp_nlp(O)) != sol->N * per + b->nbnd) return;
  double lb1[2], ub1[2];
  muscle_activation_constraint_bounds(lb1, ub1);
  double top[3] = {0, 0, 0};
  int row[3] = {-1, -1, -1};
  for (int i = 0; i < sol->N * per + b->nbnd; i++) {
    int r = i % per;
    double g = sol->nlp.g[i], v;
    if (i >= sol->N * per) {
      v = fabs(g); /* periodicity */
    } else if (r >= n + nm && r < n + 3 * nm) {
      int q = (r - n - nm) % 2;
      v = fmax(fmax(lb1[q] - g, g - ub1[q]), 0);
    } else if (r >= n + 3 * nm + b->ncr && r < n + 3 * nm + nc) {
      v = fmax(fmax(nlp_gl(ocp_nlp(O))[i] - g, g - nlp_gu(ocp_nlp(O))[i]), 0); /* a problem block's or stance row */
    } else {
      v = fabs(g);
    }
    for (int t = 0; t < 3; t++)
      if (v > top[t]) {
        for (int u = 2; u > t; u--) top[u] = top[u - 1], row[u] = row[u - 1];
        top[t] = v, row[t] = i;
        break;
      }
  }
  size_t off = 0;
  for (int t = 0; t < 3 && row[t] >= 0; t++) {
    int k = row[t] / per, r = row[t] % per;
    char nm_[160];
    if (row[t] >= sol->N * per) {
      snprintf(nm_, sizeof nm_, "periodicity %s", b->xname[b->bnd_state[row[t] - sol->N * per]]);
      k = sol->N - 1;
    } else if (r < n) snprintf(nm_, sizeof nm_, "dynamics %s", b->m->coords[r].name);
    else if (r < n + nm) snprintf(nm_, sizeof nm_, "hill %s", b->m->muscles[b->s->muscle[r - n]].name);
    else if (r < n + 3 * nm) snprintf(nm_, sizeof nm_, "activation%d %s", (r - n - nm) % 2 + 1, b->m->muscles[b->s->muscle[(r - n - nm) / 2]].name);
    else if (r < n + 3 * nm + b->ncr) snprintf(nm_, sizeof nm_, "contact grf%d_%c", (r - n - 3 * nm) / 3, 'x' + (r - n - 3 * nm) % 3);
    else if (r < n + 3 * nm + b->ncr + b->npc) snprintf(nm_, sizeof nm_, "problem constraint %d", r - n - 3 * nm - b->ncr);
    else if (r < n + 3 * nm + nc) snprintf(nm_, sizeof nm_, "stance grf%d %s", (r - n - 3 * nm - b->ncr - b->npc) / 3,
                                           (const char *[]){"heel x", "heel y", "toe y"}[(r - n - 3 * nm - b->ncr - b->npc) % 3]);
    else {
      int c = r - n - 3 * nm - nc, j = c / nx, st = c % nx;
      snprintf(nm_, sizeof nm_, "%s state %d", j < d ? "collocation" : "continuity", st);
    }
    int w = snprintf(buf + off, len - off, "%s%s at interval %d: %.3g", t ? "; " : "", nm_, k, top[t]);
    if (w < 0 || (size_t)w >= len - off) break;
    off += (size_t)w;
  }
}

/* The variable with the largest stationarity residual |df/dz + J^T lambda| among those strictly
 * inside their bounds (where no bound multiplier can balance it): where a solve that stalls
 * on dual infeasibility is stuck. Scaled NLP values. */
static void describe_var(const Build *b, const OcpSolution *sol, int i, char *buf, size_t len) {
  int nx = b->nx, nu = b->nu, d = sol->d, per = nu + (d + 1) * nx;
  if (i < nx) {
    snprintf(buf, len, "%s at mesh point 0 (t = %.4f s, value %.6g)", b->xname[i], sol->t[0], sol->x[i]);
    return;
  }
  i -= nx;
  int k = i / per, r = i % per;
  if (k >= sol->N) {
    snprintf(buf, len, "parameter %d (value %.6g)", i - sol->N * per, sol->p[i - sol->N * per]);
  } else if (r < nu) {
    snprintf(buf, len, "%s in interval %d (value %.6g)", b->uname[r], k, sol->u[(size_t)k * nu + r]);
  } else {
    int j = (r - nu) / nx + 1, c = (r - nu) % nx, pt = k * d + (j > d ? d : j);
    snprintf(buf, len, "%s at %s %d (t = %.4f s, value %.6g)", b->xname[c], j > d ? "mesh point" : "collocation point of interval",
             j > d ? k + 1 : k, sol->t[pt], sol->x[(size_t)pt * nx + c]);
  }
}

static void worst_dual(const Build *b, OcpProblem *O, const OcpSolution *sol, char *buf, size_t len) {
  NlpProblem *P = ocp_nlp(O);
  int n = nlp_n(P), nnz = nlp_jac_nnz(P);
  buf[0] = 0;
  if (!sol->nlp.z || !sol->nlp.lambda) return;
  double *r = hl_calloc((size_t)n + 1, sizeof(double)), *jv = hl_calloc((size_t)nnz + 1, sizeof(double));
  const int *jr, *jc;
  if (r && jv && nlp_eval_grad(P, sol->nlp.z, r) == 0 && nlp_eval_jac(P, sol->nlp.z, jv) == 0) {
    nlp_jac_pattern(P, &jr, &jc);
    for (int e = 0; e < nnz; e++) r[jc[e]] += jv[e] * sol->nlp.lambda[jr[e]];
    const double *zl = nlp_zl(P), *zu = nlp_zu(P);
    int worst = -1;
    double w = 0;
    for (int i = 0; i < n; i++) {
      double z = sol->nlp.z[i], gap = 1e-6 * fmax(1, zu[i] - zl[i]);
      if (z - zl[i] < gap || zu[i] - z < gap) continue;
      if (fabs(r[i]) > w) w = fabs(r[i]), worst = i;
    }
    if (worst >= 0) {
      char nm[160];
      describe_var(b, sol, worst, nm, sizeof nm);
      snprintf(buf, len, "%s: %.3g", nm, w);
    }
  }
  hl_free(r), hl_free(jv);
}

/* ---- guesses and solve ---------------------------------------------------------------------- */

static int guess_data(Build *b, OcpProblem *O, double *z) {
  const TrackSpec *s = b->s;
  int n = b->n, na = b->na, np = ocp_n_points(O);
  double *t = arena_calloc(&b->a, (size_t)np, sizeof(double));
  double *x = arena_calloc(&b->a, (size_t)np * b->nx, sizeof(double));
  double *u = arena_calloc(&b->a, (size_t)np * b->nu, sizeof(double));
  double *dv = arena_calloc(&b->a, (size_t)b->nd + 1, sizeof(double));
  if (!t || !x || !u || !dv) return -3;
  for (int i = 0; i < np; i++) {
    t[i] = ocp_point_time(O, i);
    double *xi = x + (size_t)i * b->nx, *ui = u + (size_t)i * b->nu;
    data_at(b, t[i], dv);
    for (int c = 0; c < n; c++) {
      double v[3] = {b->m->coords[c].default_value, 0, 0};
      if (b->qcol[c] >= 0) data_reference_eval(s->trial->angles, (size_t)b->qcol[c], t[i], 2, v);
      xi[c] = v[0], xi[n + c] = v[1], ui[c] = v[2];
      int a = b->act_of[c];
      if (a >= 0) {
        double av = b->tcol[c] >= 0 ? dv[b->d_tau + c] / s->tmax[c] : 0;
        av = fmax(-1, fmin(1, av));
        xi[2 * n + a] = av, ui[n + a] = av;
      }
    }
    for (int k = 0; k < b->ngc / 3; k++)
      for (int a = 0; a < 3; a++) ui[n + na + 3 * k + a] = dv[b->d_grf + 9 * k + a];
    for (int k = 0; k < s->ngrf; k++) /* the CoP in the heel-toe span */
      if (b->cop_of[k] >= 0) {
        const double *L = dv + b->d_lock + 4 * b->lock_of[k];
        double c = dv[b->d_grf + 9 * k + 3];
        ui[b->ucop + b->cop_of[k]] = fmax(fmin(L[0], L[3]), fmin(fmax(L[0], L[3]), isfinite(c) ? c : L[0]));
      }
    /* the code's muscle guesses (FORMULATION.md 6.7) */
    for (int j = 0; j < b->nm; j++) xi[b->xa + j] = 0.1, xi[b->xf + j] = 0.1, ui[b->uda + j] = 0.01, ui[b->udf + j] = 0.01;
  }
  return ocp_guess(O, np, t, x, u, b->p0, z);
}

struct TrackProblem {
  Build b;
  SxGraph *g;
  OcpProblem *O;
};

TrackProblem *track_problem_free(TrackProblem *P) {
  if (!P) return NULL;
  ocp_free(P->O);
  sx_graph_free(P->g);
  build_free(&P->b);
  hl_free(P);
  return NULL;
}

int track_problem_new(const TrackSpec *s, TrackProblem **out, char *err, size_t errlen) {
  *out = NULL;
  if (!s || !s->model || !s->trial || !s->role || !s->tmax) return set_err(err, errlen, -1, "track: incomplete spec");
  TrackProblem *P = hl_calloc(1, sizeof *P);
  if (!P) return set_err(err, errlen, -3, "track: out of memory");
  Build *b = &P->b;
  int rc = build_init(b, s, err, errlen);
  if (rc) {
    track_problem_free(P);
    return rc;
  }
  P->g = sx_graph_new();
  P->O = P->g ? build_ocp(b, P->g, err, errlen) : NULL;
  if (!P->O) {
    rc = P->g ? -1 : set_err(err, errlen, -3, "track: out of memory");
    track_problem_free(P);
    return rc;
  }
  /* room for four samples: lock_bounds reads the data at a mesh point, both midpoints and (the
   * flight margin) farther midpoints */
  double *dv = arena_calloc(&b->a, 4 * ((size_t)b->nd + 1), sizeof(double));
  if (!dv || ocp_transcribe(P->O, s->N, s->degree)) {
    set_err(err, errlen, -1, "track: transcription: %s", ocp_error(P->O));
    track_problem_free(P);
    return -1;
  }
  int np = ocp_n_points(P->O);
  for (int i = 0; i < np; i++) {
    data_at(b, ocp_point_time(P->O, i), dv);
    ocp_set_data(P->O, i, dv);
  }
  if (b->nlock) lock_bounds(b, P->O, P, dv);
  if (s->codegen) ocp_codegen(P->O, NULL);
  *out = P;
  return 0;
}

OcpProblem *track_problem_ocp(TrackProblem *P) { return P->O; }

int track_problem_guess(TrackProblem *P, int guess, double *z) {
  return guess == 0 ? guess_data(&P->b, P->O, z) : ocp_guess(P->O, 0, NULL, NULL, NULL, P->b.p0, z);
}

int track_problem_rows(const TrackProblem *P, const char *block, int k, int *count) {
  const Build *b = &P->b;
  int sizes[6] = {b->n, b->nm, 2 * b->nm, b->ncr, b->npc, b->nlock};
  const char *names[6] = {"dynamics", "hill", "activation", "contact", "constraints", "stance"};
  int per = b->n + 3 * b->nm + b->ncr + b->npc + b->nlock + (P->b.s->degree + 1) * b->nx, off = 0;
  if (strcmp(block, "periodic") == 0) { /* one block after every interval's rows; k is ignored */
    *count = b->nbnd;
    return b->nbnd ? b->s->N * per : -1;
  }
  for (int i = 0; i < 6; i++) {
    if (strcmp(block, names[i]) == 0) {
      *count = sizes[i];
      return sizes[i] && k >= 0 && k < b->s->N ? k * per + off : -1;
    }
    off += sizes[i];
  }
  *count = 0;
  return -1;
}

int track_solve(const TrackSpec *s, TrackResult *res, char *err, size_t errlen) {
  memset(res, 0, sizeof *res);
  arena_init(&res->arena);
  res->obj[0] = res->obj[1] = NAN;
  res->nlp_status[0] = res->nlp_status[1] = NLP_CANCELLED;
  TrackProblem *TP = NULL;
  int rc = track_problem_new(s, &TP, err, errlen);
  if (rc) return rc;
  Build *b = &TP->b;
  OcpProblem *O = TP->O;
  res->build_s = ocp_build_seconds(O);
  NlpProblem *P = ocp_nlp(O);
  size_t nz = (size_t)nlp_n(P);
  double *z = arena_calloc(&b->a, nz + 1, sizeof(double));
  char tol[32], it[32], pl[32];
  snprintf(tol, sizeof tol, "%g", s->tol);
  snprintf(it, sizeof it, "%d", s->max_iter);
  snprintf(pl, sizeof pl, "%d", s->print_level);
  /* mumps_mem_percent: IPOPT's default 1000 makes MUMPS allocate (and the kernel zero) eleven
   * times its workspace estimate at every factorization, which was half of the solve time of
   * the hopper2d benchmark (docs/PERFORMANCE.md "Tracking"); IPOPT raises it by itself when a
   * factorization needs more. bound_mult_init_method mu-based (bound multipliers start at
   * mu / slack instead of 1) roughly halved the iterations there (145 -> 81). */
  enum { NOPT = 6, MAXOPT = 64 };
  NlpOption opts[MAXOPT] = {{"tol", tol}, {"max_iter", it}, {"print_level", pl}, {"mu_strategy", "adaptive"},
                            {"mumps_mem_percent", "300"}, {"bound_mult_init_method", "mu-based"}};
  int nopt = NOPT;
  char hist[16];
  snprintf(hist, sizeof hist, "%d", s->lbfgs_history);
  if (s->lbfgs) opts[nopt++] = (NlpOption){"hessian_approximation", "limited-memory"};
  if (s->lbfgs && s->lbfgs_history > 0) opts[nopt++] = (NlpOption){"limited_memory_max_history", hist};
  for (int i = 0; i < s->n_ipopt_options && nopt < MAXOPT; i++) opts[nopt++] = s->ipopt_options[i];
  NlpSolveOptions so = {.options = opts, .n_options = nopt, .max_wall_s = s->max_wall_s,
                       .progress = s->progress, .progress_ud = s->progress_ud};
  OcpSolution best = {0};
  int have = 0, best_ok = 0;
  for (int gi = 0; gi < 2 && z; gi++) {
    if (!(s->guesses & (1 << gi))) continue;
    if (track_problem_guess(TP, gi, z)) {
      set_err(err, errlen, -1, "track: guess: %s", ocp_error(O));
      rc = -1;
      goto done;
    }
    OcpSolution sol = {0};
    int st = ocp_solve(O, z, &so, &sol);
    /* the cost of the returned point: IPOPT reports the objective of its last iterate before it
     * moves the point back inside the original bounds (honor_original_bounds), up to ~1e-8
     * relative away; the terms (cost_terms) are those of the returned point. The objective is
     * not scaled here (no ocp_set_scaling), so the NLP's value is the cost. */
    double f;
    if (sol.nlp.z && nlp_eval_f(P, sol.nlp.z, &f) == 0 && isfinite(f)) sol.obj = f;
    res->nlp_status[gi] = st;
    res->iters[gi] = sol.nlp.iter;
    res->solve_s[gi] = sol.nlp.wall_s;
    res->eval_s[gi] = sol.nlp.eval_s;
    res->cpu_s[gi] = sol.nlp.cpu_s, res->eval_cpu_s[gi] = sol.nlp.eval_cpu_s;
    res->obj[gi] = sol.obj;
    int ok = st == NLP_CONVERGED || st == NLP_ACCEPTABLE;
    if (!sol.x) {
      ocp_solution_free(&sol);
      continue;
    }
    if (!have || (ok && !best_ok) || (ok == best_ok && sol.obj < best.obj)) {
      if (have) ocp_solution_free(&best);
      best = sol, have = 1, best_ok = ok, res->guess = gi;
    } else {
      ocp_solution_free(&sol);
    }
  }
  if (!have) {
    set_err(err, errlen, -1, "track: no solve was run (guesses = %d)", s->guesses);
    rc = -1;
    goto done;
  }
  res->status = best.nlp.status;
  rc = post(b, &best, res, err, errlen);
  if (rc == 0) rc = cost_terms(b, ocp_sym(O), &best, res, err, errlen);
  if (rc == 0) {
    char worst[400];
    char dual[200];
    worst_rows(b, O, &best, worst, sizeof worst);
    worst_dual(b, O, &best, dual, sizeof dual);
    snprintf(res->message, sizeof res->message,
             "%s (IPOPT status %d: %s); inf_pr %.3g; largest dynamics residual %.3g (%s); largest violations: %s; "
             "largest stationarity residual (free variables): %s",
             best_ok ? "converged" : "not converged", best.nlp.status, best.nlp.message, best.nlp.inf_pr, res->max_residual,
             res->worst, worst[0] ? worst : "(none)", dual[0] ? dual : "(none)");
    rc = best_ok ? 0 : 2;
  }
  ocp_solution_free(&best);
done:
  track_problem_free(TP);
  return rc;
}

void track_result_free(TrackResult *r) {
  if (!r) return;
  arena_free(&r->arena);
  memset(r, 0, sizeof *r);
}

int track_result_hicks(const TrackResult *r, const OsimModel *m) {
  int over = 0;
  for (int c = 0; c < r->ncoords; c++) over += r->rmse[c] > (is_trans(m, c) ? 0.02 : 2 * M_PI / 180);
  return over;
}

int track_objective_sample(const TrackSpec *s, int npts, unsigned seed, double *obj, char *err, size_t errlen) {
  TrackProblem *TP = NULL;
  int rc = track_problem_new(s, &TP, err, errlen);
  if (rc) return rc;
  NlpProblem *P = ocp_nlp(TP->O);
  int nz = nlp_n(P);
  double *z = arena_calloc(&TP->b.a, (size_t)nz + 1, sizeof(double));
  const double *zl = nlp_zl(P), *zu = nlp_zu(P);
  uint64_t r = seed * 2654435761u + 1;
  if (!z) rc = set_err(err, errlen, -3, "track: out of memory");
  for (int k = 0; z && k < npts && !rc; k++) {
    for (int i = 0; i < nz; i++) {
      r = r * 6364136223846793005ull + 1442695040888963407ull;
      double u = (double)(r >> 11) / 9007199254740992.0, lo = zl[i], hi = zu[i];
      if (lo <= -NLP_INF && hi >= NLP_INF) lo = -1, hi = 1;
      else if (lo <= -NLP_INF) lo = hi - 1;
      else if (hi >= NLP_INF) hi = lo + 1;
      z[i] = lo + (hi - lo) * u;
    }
    if (nlp_eval_f(P, z, &obj[k])) rc = set_err(err, errlen, -1, "track: objective evaluation failed");
  }
  track_problem_free(TP);
  return rc;
}
