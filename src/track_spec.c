/* track_spec.c: the TrackSpec of a trial: defaults, GRF loads, the paper's foot layout, muscles and
 * strength by volume. */
#include "track_impl.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- spec ---------------------------------------------------------------------------------- */
/* 1 when body b is child or below it (walking up the tree, osim.h) */
int track_in_subtree(const OsimModel *m, int b, int child) {
  for (int depth = 0; b > 0 && depth < m->nbodies; depth++) {
    if (b == child) return 1;
    b = m->bodies[b].parent;
  }
  return 0;
}

static int find_body_prefix(const OsimModel *m, const char *name) { return osim_find_body(m, name); }

int track_is_sphere_marker(const char *marker_name) { return strncmp(marker_name, "contact_sphere", 14) == 0; }

/* The paper's left foot mirrors the right (FORMULATION.md 3): a sphere marker NAME_l on BODY_l
 * whose centre is that of NAME_r on BODY_r with z negated uses NAME_r's centre parameters
 * (mirror), so 12 marked spheres carry 6 free centres, as track_spec_foot_layout's do. Spheres
 * without such a twin (hopper2d's right foot alone) keep their own. */
static void mirror_left_spheres(TrackSpec *s, const OsimModel *m) {
  const OsimMarker *mk[TRACK_MAX_SPHERES];
  int n = 0;
  for (int i = 0; i < m->nmarkers && n < s->contact.nspheres; i++)
    if (track_is_sphere_marker(m->markers[i].name)) mk[n++] = &m->markers[i];
  for (int i = 0; i < n; i++) {
    size_t len = strlen(mk[i]->name);
    const char *bi = m->bodies[mk[i]->body].name;
    size_t bl = strlen(bi);
    if (len < 2 || strcmp(mk[i]->name + len - 2, "_l") || bl < 2 || strcmp(bi + bl - 2, "_l")) continue;
    for (int j = 0; j < n; j++) {
      const char *bj = m->bodies[mk[j]->body].name;
      if (j == i || strlen(mk[j]->name) != len || strncmp(mk[j]->name, mk[i]->name, len - 2) || strcmp(mk[j]->name + len - 2, "_r"))
        continue;
      if (strlen(bj) != bl || strncmp(bj, bi, bl - 2) || strcmp(bj + bl - 2, "_r")) continue;
      const double *a = mk[i]->location, *b = mk[j]->location;
      if (fabs(a[0] - b[0]) > 1e-9 || fabs(a[1] - b[1]) > 1e-9 || fabs(a[2] + b[2]) > 1e-9) continue;
      s->contact.sphere[i].mirror = j;
      break;
    }
  }
}

int track_spec_defaults(TrackSpec *s, const OsimModel *m, const DataTrial *tr, HlError *err) {
  memset(s, 0, sizeof *s);
  if (!m || !tr || !tr->angles) return hl_error(err, HL_ERR_INPUT, "track: a model and a trial with kinematics are needed");
  arena_init(&s->arena);
  s->model = m;
  s->trial = tr;
  s->t0 = tr->angles->t0;
  s->t1 = tr->angles->t1;
  int n = m->ncoords;
  s->role = arena_calloc(&s->arena, (size_t)(n ? n : 1), sizeof *s->role);
  s->tmax = arena_calloc(&s->arena, (size_t)(n ? n : 1), sizeof *s->tmax);
  s->periodicity.free = arena_calloc(&s->arena, (size_t)(n ? n : 1), sizeof *s->periodicity.free);
  if (!s->role || !s->tmax || !s->periodicity.free) return hl_error(err, HL_ERR_NOMEM, "track: out of memory");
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
    int child = j < 0 ? -1 : m->joints[j].reversed ? m->joints[j].parent : m->joints[j].child; /* outboard */
    for (int k = 0; child > 0 && k < m->nmuscles && s->role[c] != TRACK_MUSCLE; k++) {
      const OsimMuscle *mu = &m->muscles[k];
      int in = 0, out = 0;
      for (int p = mu->first_point; p < mu->first_point + mu->npoints; p++) {
        if (track_in_subtree(m, m->points[p].body, child)) in = 1;
        else out = 1;
      }
      if (in && out) s->role[c] = TRACK_MUSCLE;
    }
  }
  /* a coupler's dependent coordinate moves with its independent one, which carries its
   * generalized force (and the muscles spanning it: their moment arms about the independent
   * coordinate include the coupled motion, path_eval_all) */
  for (int k = 0; k < m->ncouplers; k++) {
    const OsimCoupler *cp = &m->couplers[k];
    if (!cp->enforced || cp->dependent < 0 || cp->independent < 0) continue;
    if (s->role[cp->dependent] == TRACK_MUSCLE && s->role[cp->independent] == TRACK_TORQUE) s->role[cp->independent] = TRACK_MUSCLE;
    s->role[cp->dependent] = TRACK_COUPLED;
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
  s->solver.N = 50, s->solver.degree = 3;
  s->solver.quadrature = OCP_QUAD_MESH;
  s->solver.tol = 1e-4, s->solver.max_iter = 10000;
  s->solver.guesses = TRACK_GUESS_BOTH;
  s->solver.codegen = 0;
  s->solver.permuting_scaling = -1;
  s->contact.k = TRACK_CONTACT_K, s->contact.c = 2;
  s->contact.k_bounds[0] = 1e5, s->contact.k_bounds[1] = 1e7;
  s->contact.c_bounds[0] = 0.5, s->contact.c_bounds[1] = 5;
  s->contact.centre_bound = 0.025;
  s->contact.free = TRACK_FREE_ALL;
  s->stance.threshold = TRACK_STANCE_N;
  s->stance.flight_clearance = 0.005;
  s->bound_floor[0] = s->bound_floor[1] = s->bound_floor[2] = 1e-3;
  s->contact.consts = contact_default_consts();
  /* contact spheres marked in the model: markers named contact_sphere* (docs/TRACKING.md) */
  for (int i = 0; i < m->nmarkers; i++) {
    const OsimMarker *mk = &m->markers[i];
    if (!track_is_sphere_marker(mk->name)) continue;
    if (s->contact.nspheres == TRACK_MAX_SPHERES)
      return hl_error(err, HL_ERR_INPUT, "%s:%d: marker '%s': more than %d contact spheres", m->file, mk->line, mk->name, TRACK_MAX_SPHERES);
    TrackSphere *sp = &s->contact.sphere[s->contact.nspheres++];
    sp->body = mk->body, sp->radius = CONTACT_PAPER_RADIUS, sp->mirror = -1;
    memcpy(sp->centre, mk->location, sizeof sp->centre);
  }
  if (s->contact.nspheres) s->grf_mode = TRACK_GRF_CONTACT;
  mirror_left_spheres(s, m);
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

int track_spec_set_loads(TrackSpec *s, const OsimExternalLoads *L, HlError *err) {
  s->ngrf = 0;
  for (int i = 0; i < L->nforces; i++) {
    const OsimExternalForce *x = &L->forces[i];
    if (!x->applies) continue;
    if (s->ngrf == TRACK_MAX_LOADS) return hl_error(err, HL_ERR_INPUT, "%s: more than %d external forces", L->file, TRACK_MAX_LOADS);
    int b = osim_find_body(s->model, x->body);
    if (b < 0) return hl_error(err, HL_ERR_INPUT, "%s:%d: ExternalForce '%s' names body '%s', absent from the model", L->file, x->line, x->name, x->body);
    if ((x->force_frame && strcmp(x->force_frame, "ground")) || (x->point_frame && strcmp(x->point_frame, "ground")))
      return hl_error(err, HL_ERR_INPUT, "%s:%d: ExternalForce '%s': only forces and points expressed in ground are supported", L->file, x->line, x->name);
    if (!x->point_id || !*x->point_id) return hl_error(err, HL_ERR_INPUT, "%s:%d: ExternalForce '%s' has no point identifier", L->file, x->line, x->name);
    const char *fid = arena_strdup(&s->arena, x->force_id), *pid = arena_strdup(&s->arena, x->point_id);
    const char *tid = x->torque_id && *x->torque_id ? arena_strdup(&s->arena, x->torque_id) : NULL;
    s->grf[s->ngrf++] = (TrackGrf){b, fid, pid, tid};
  }
  return 0;
}

int track_spec_foot_layout(TrackSpec *s, HlError *err) {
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
      TrackSphere *sp = &s->contact.sphere[n];
      sp->body = body >= 0 ? body : calcn;
      memcpy(sp->centre, site[i].centre, sizeof sp->centre);
      sp->radius = CONTACT_PAPER_RADIUS;
      sp->mirror = side == 1 && first_right >= 0 ? first_right + i : -1;
      n++;
    }
  }
  if (!n) return hl_error(err, HL_ERR_INPUT, "%s: no body calcn_r or calcn_l for the contact spheres", m->file);
  s->contact.nspheres = n;
  s->grf_mode = TRACK_GRF_CONTACT;
  return n;
}

void track_spec_free(TrackSpec *s) {
  if (!s) return;
  arena_free(&s->arena);
  s->role = NULL, s->tmax = NULL;
}

/* Handsfield volumes of the spec's muscles (muscle_strength_scale): F_M0 = sigma V / l_M0 into
 * f_max (sigma in N/cm^2) and the effort weights P_V into effort_w (NULL: not wanted). 0, or < 0
 * with err naming the first muscle without a volume fraction (err may be NULL). */
static int spec_volumes(TrackSpec *s, double height, double mass, double sigma, double *f_max, double *effort_w,
                        HlError *err) {
  int nm = s->muscles.n;
  const char **names = arena_calloc(&s->arena, (size_t)nm + 1, sizeof(char *));
  double *fg = arena_calloc(&s->arena, (size_t)nm + 1, sizeof(double)), *lopt = arena_calloc(&s->arena, (size_t)nm + 1, sizeof(double));
  double *vol = arena_calloc(&s->arena, (size_t)nm + 1, sizeof(double)), *w = arena_calloc(&s->arena, (size_t)nm + 1, sizeof(double));
  if (!names || !fg || !lopt || !vol || !w) return hl_error(err, HL_ERR_NOMEM, "track: out of memory");
  for (int j = 0; j < nm; j++) names[j] = s->model->muscles[s->muscles.index[j]].name, fg[j] = s->muscles.mp[j].f_max, lopt[j] = s->muscles.mp[j].l_opt;
  HlError pe = {0};
  if (muscle_strength_scale(nm, names, fg, lopt, height, mass, sigma, vol, f_max, w, &pe))
    return hl_error(err, HL_ERR_INPUT, "track: %s", pe.msg);
  for (int j = 0; j < nm && effort_w; j++) effort_w[j] = w[j];
  return 0;
}

int track_spec_add_muscles(TrackSpec *s, int n_samples, HlError *err) {
  const OsimModel *m = s->model;
  const DataTrial *tr = s->trial;
  int n = m->ncoords;
  int nc = 0, *coords = arena_calloc(&s->arena, (size_t)n + 1, sizeof(int));
  double *lo = arena_calloc(&s->arena, (size_t)n + 1, sizeof(double)), *hi = arena_calloc(&s->arena, (size_t)n + 1, sizeof(double));
  double *q0 = arena_calloc(&s->arena, (size_t)n + 1, sizeof(double));
  int *mus = arena_calloc(&s->arena, (size_t)m->nmuscles + 1, sizeof(int));
  if (!coords || !lo || !hi || !q0 || !mus) return hl_error(err, HL_ERR_NOMEM, "track: out of memory");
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
  if (!nc) return hl_error(err, HL_ERR_INPUT, "track: no muscle-driven coordinate");
  PathSet *ps = NULL;
  PathModelFk *fk = NULL;
  HlError pe = {0};
  if (path_set_new(m, PATH_SKIP_UNSUPPORTED_WRAPS, &ps, NULL, &pe) || path_model_fk_new(m, &fk, &pe)) {
    path_set_free(ps);
    return hl_error(err, HL_ERR_INPUT, "track: %s", pe.msg);
  }
  for (int k = 0; k < m->nmuscles; k++) mus[k] = k;
  PathSurrogate *sur = arena_calloc(&s->arena, (size_t)m->nmuscles + 1, sizeof *sur);
  PathFitSpec fs = {.n_coords = nc, .coords = coords, .lo = lo, .hi = hi, .stratified = NULL,
                    .n_samples = n_samples > 0 ? n_samples : 5000, .seed = 1, .poly = path_poly_default_options()};
  int rc = sur ? path_fit_model(ps, path_model_fk, fk, q0, &fs, m->nmuscles, mus, NULL, sur, &pe) : HL_ERR_NOMEM;
  path_model_fk_free(fk);
  path_set_free(ps);
  if (rc) return hl_error(err, HL_ERR_INPUT, "track: muscle surrogates: %s", !sur ? "out of memory" : pe.msg);
  s->muscles.index = arena_calloc(&s->arena, (size_t)m->nmuscles + 1, sizeof(int));
  s->muscles.mp = arena_calloc(&s->arena, (size_t)m->nmuscles + 1, sizeof(MuscleParams));
  s->muscles.sur = arena_calloc(&s->arena, (size_t)m->nmuscles + 1, sizeof(PathSurrogate));
  s->muscles.effort_w = arena_calloc(&s->arena, (size_t)m->nmuscles + 1, sizeof(double));
  if (!s->muscles.index || !s->muscles.mp || !s->muscles.sur || !s->muscles.effort_w) return hl_error(err, HL_ERR_NOMEM, "track: out of memory");
  int nm = 0;
  for (int k = 0; k < m->nmuscles; k++) {
    if (sur[k].status == PATH_SURROGATE_NONE || sur[k].n_dof == 0) continue; /* spans no muscle-driven coordinate */
    if (muscle_params_from_osim(m, k, &s->muscles.mp[nm], &pe)) return hl_error(err, HL_ERR_INPUT, "track: %s", pe.msg);
    if (s->muscles.k_tendon > 0) s->muscles.mp[nm].k_tendon = s->muscles.k_tendon; /* plan constants (track_plan.c) */
    if (s->muscles.v_max_rel > 0) s->muscles.mp[nm].v_max = s->muscles.v_max_rel * s->muscles.mp[nm].l_opt;
    s->muscles.index[nm] = k, s->muscles.sur[nm] = sur[k], nm++;
  }
  s->muscles.n = nm;
  /* effort weights: P_V = 100 V / sum V; V from Handsfield's fractions when every muscle has a
   * Rajagopal name, else V proportional to F_M0 l_M0 (PCSA times fibre length) */
  double tot = 0, *fnew = arena_calloc(&s->arena, (size_t)nm + 1, sizeof(double));
  if (!fnew) return hl_error(err, HL_ERR_NOMEM, "track: out of memory");
  for (int j = 0; j < nm; j++) s->muscles.effort_w[j] = s->muscles.mp[j].f_max * s->muscles.mp[j].l_opt, tot += s->muscles.effort_w[j];
  double mass = osim_total_mass(m);
  /* P_V does not depend on height and mass (V_tot cancels); any positive pair will do */
  if (spec_volumes(s, 1.82, mass > 0 ? mass : 79.9, MUSCLE_SPECIFIC_TENSION, fnew, s->muscles.effort_w, NULL) == 0) tot = 100;
  for (int j = 0; j < nm && tot > 0; j++) s->muscles.effort_w[j] *= 100 / tot;
  return 0;
}

int track_spec_strength_by_volume(TrackSpec *s, double height, double mass, double specific_tension, HlError *err) {
  if (s->muscles.n == 0) return 0;
  double *fnew = arena_calloc(&s->arena, (size_t)s->muscles.n, sizeof(double));
  if (!fnew) return hl_error(err, HL_ERR_NOMEM, "track: out of memory");
  int rc = spec_volumes(s, height, mass, specific_tension * 1e-4, fnew, NULL, err);
  if (rc) return rc;
  for (int j = 0; j < s->muscles.n; j++) s->muscles.mp[j].f_max = fnew[j];
  return 0;
}
