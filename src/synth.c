/* synth.c: the synthetic participant's hop template, its optimal control solve and lab files. */
#include "hypoload/synth.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "hypoload/fs.h"
#include "hypoload/model.h"

void synth_hop_defaults(SynthHop *h) {
  *h = (SynthHop){.level = 1, .freq = 2, .contact = 0.30, .mass = 79.9, .g0 = 9.81, .tilt = 0,
                  .crouch = 15 * M_PI / 180, .flight_pf = 0, .flight_knee = 5 * M_PI / 180,
                  .td0 = 0.2, .duration = 0, .dt = 0.005};
}

void synth_solve_defaults(SynthSolveOptions *o) {
  *o = (SynthSolveOptions){.N = 0, .s_rot = 10 * M_PI / 180, .s_tr = 0.02, .s_grf_v = 50,
                           .n_samples = 2000, .tol = 1e-4, .max_iter = 1000, .max_wall_s = 0, .contact = 1,
                           .acc_weight = 1, .periodic = 1, .flight_clearance = 0.005,
                           .flight_margin = 1, .specific_tension = NAN, .height = NAN};
}

void synth_record_defaults(SynthRecord *r) { *r = (SynthRecord){.before = 0.2, .cycles = 2, .after = 0.2}; }

double synth_cycle_touchdown(const SynthHop *h) { return (1 / h->freq - h->contact) / 2; }

double synth_hop_height(const SynthHop *h, double contact) {
  double tf = 1 / h->freq - contact;
  return h->level * h->g0 * tf * tf / 8;
}

void synth_noise_defaults(SynthNoise *n) {
  *n = (SynthNoise){.seed = 2024, .angle = 0.5 * M_PI / 180, .translation = 0.001, .force = 5,
                    .cop = 0.002, .moment = 0, .dt = 0.01, .lab_id = 1};
}

/* ---- forward kinematics of a few stations (heel, toe, body mass centres) ------------------ */
typedef struct {
  const OsimModel *m;
  ModelTree *tree;
  SxFunc *f;
  double *w, *pos;
  int nst;
  Arena a;
} Fk;

static void fk_free(Fk *k) {
  sx_func_free(k->f);
  model_tree_free(k->tree);
  arena_free(&k->a);
}

static int find_marker(const OsimModel *m, const char *name) {
  for (int i = 0; i < m->nmarkers; i++)
    if (!strcmp(m->markers[i].name, name)) return i;
  return -1;
}

/* stations: 0 heel sphere, 1 toe sphere, then the mass centre of bodies 1..nbodies-1 */
static int fk_new(const OsimModel *m, Fk *k, HlError *err) {
  memset(k, 0, sizeof *k);
  arena_init(&k->a);
  k->m = m;
  int heel = find_marker(m, "contact_sphere1_r"), toe = find_marker(m, "contact_sphere2_r");
  if (heel < 0) return hl_error(err, HL_ERR_INPUT, "%s: the synthetic hop needs a marker 'contact_sphere1_r' (heel) on the hopping foot", m->file ? m->file : "model");
  if (toe < 0) toe = heel;
  k->nst = 2 + m->nbodies - 1;
  int *bodies = arena_calloc(&k->a, (size_t)k->nst, sizeof(int));
  double *pts = arena_calloc(&k->a, 3 * (size_t)k->nst, sizeof(double));
  k->pos = arena_calloc(&k->a, 3 * (size_t)k->nst, sizeof(double));
  if (!bodies || !pts || !k->pos) return hl_error(err, HL_ERR_NOMEM, "synth: out of memory");
  int mk[2] = {heel, toe};
  for (int i = 0; i < 2; i++) {
    bodies[i] = m->markers[mk[i]].body;
    memcpy(pts + 3 * i, m->markers[mk[i]].location, 3 * sizeof(double));
  }
  for (int b = 1; b < m->nbodies; b++) {
    bodies[1 + b] = b;
    memcpy(pts + 3 * (1 + b), m->bodies[b].com, 3 * sizeof(double));
  }
  HlError me = {0};
  if (model_tree_new(m, &k->tree, &me) || !(k->f = model_station_func_new(k->tree, k->nst, bodies, pts, &me)))
    return hl_error(err, HL_ERR_INPUT, "synth: %s", me.msg);
  k->w = arena_calloc(&k->a, sx_func_work(k->f) + 1, sizeof(double));
  if (!k->w) return hl_error(err, HL_ERR_NOMEM, "synth: out of memory");
  return 0;
}

static const double *fk_eval(Fk *k, const double *q) {
  int n = sx_func_n_in(k->f);
  const double *in[8] = {0};
  for (int i = 0; i < n && i < 8; i++) in[i] = strcmp(sx_func_in_name(k->f, i), "q") ? NULL : q;
  double *out[8] = {0};
  out[sx_func_out_index(k->f, "pos")] = k->pos;
  sx_func_eval(k->f, in, out, k->w);
  return k->pos;
}

/* whole-body mass centre x */
static double fk_com_x(Fk *k, const double *q) {
  const double *p = fk_eval(k, q);
  double sm = 0, sx = 0;
  for (int b = 1; b < k->m->nbodies; b++) sm += k->m->bodies[b].mass, sx += k->m->bodies[b].mass * p[3 * (1 + b)];
  return sm > 0 ? sx / sm : 0;
}

/* Solve r(x) = 0 for three coordinates (indices c[3]) of q: heel x, heel y at target, and
 * toe y - heel y at target (the foot's pitch). Newton with a forward-difference Jacobian. */
static int fk_solve3(Fk *k, double *q, const int c[3], const double target[3]) {
  for (int it = 0; it < 50; it++) {
    const double *p = fk_eval(k, q);
    double r[3] = {p[0] - target[0], p[1] - target[1], p[4] - p[1] - target[2]};
    if (fabs(r[0]) + fabs(r[1]) + fabs(r[2]) < 1e-10) return 0;
    double J[3][3];
    for (int j = 0; j < 3; j++) {
      double save = q[c[j]], hstep = 1e-7;
      q[c[j]] = save + hstep;
      p = fk_eval(k, q);
      double rj[3] = {p[0] - target[0], p[1] - target[1], p[4] - p[1] - target[2]};
      for (int i = 0; i < 3; i++) J[i][j] = (rj[i] - r[i]) / hstep;
      q[c[j]] = save;
    }
    /* Gaussian elimination with partial pivoting on [J | -r] */
    double A[3][4];
    for (int i = 0; i < 3; i++) {
      for (int j = 0; j < 3; j++) A[i][j] = J[i][j];
      A[i][3] = -r[i];
    }
    for (int col = 0; col < 3; col++) {
      int piv = col;
      for (int i = col + 1; i < 3; i++)
        if (fabs(A[i][col]) > fabs(A[piv][col])) piv = i;
      if (fabs(A[piv][col]) < 1e-12) return -1;
      for (int j = 0; j < 4; j++) {
        double t = A[col][j];
        A[col][j] = A[piv][j], A[piv][j] = t;
      }
      for (int i = 0; i < 3; i++) {
        if (i == col) continue;
        double f = A[i][col] / A[col][col];
        for (int j = col; j < 4; j++) A[i][j] -= f * A[col][j];
      }
    }
    for (int j = 0; j < 3; j++) {
      double d = A[j][3] / A[j][j];
      if (d > 0.2) d = 0.2;
      if (d < -0.2) d = -0.2;
      q[c[j]] += d;
    }
  }
  return -1;
}

/* ---- the template ------------------------------------------------------------------------- */
typedef struct {
  double T, tc, tf, ge, v0, fpk;
} Spring;

static Spring spring_of(const SynthHop *h) {
  Spring s;
  s.T = 1 / h->freq, s.tc = h->contact, s.tf = s.T - s.tc, s.ge = h->level * h->g0;
  s.v0 = s.ge * s.tf / 2;
  s.fpk = M_PI * h->mass * s.ge * s.T / (2 * s.tc); /* impulse per cycle = m g_eff T */
  return s;
}

/* vertical displacement from touchdown height, and the vertical GRF, at cycle time c in [0, T) */
static void spring_eval(const Spring *s, double mass, double c, double *dy, double *fy) {
  if (c < s->tc) {
    double w = M_PI / s->tc;
    *dy = -s->v0 * c + s->fpk / mass / w * (c - sin(w * c) / w) - s->ge * c * c / 2;
    *fy = s->fpk * sin(w * c);
  } else {
    double u = c - s->tc;
    *dy = s->v0 * u - s->ge * u * u / 2;
    *fy = 0;
  }
}

int synth_template(const OsimModel *m, const SynthHop *h, DataTable **kin, DataTable **grf, HlError *err) {
  *kin = *grf = NULL;
  if (!(h->level > 0 && h->level <= 1.5)) return hl_error(err, HL_ERR_INPUT, "synth: gravity level %g outside (0, 1.5]", h->level);
  if (!(h->freq > 0.5 && h->freq < 5)) return hl_error(err, HL_ERR_INPUT, "synth: hop frequency %g Hz outside (0.5, 5)", h->freq);
  if (!(h->contact > 0.05 && h->contact < 0.9 / h->freq))
    return hl_error(err, HL_ERR_INPUT, "synth: contact time %g s must be in (0.05 s, 0.9 / frequency)", h->contact);
  if (!isfinite(h->tilt) || !isfinite(h->crouch) || !isfinite(h->flight_knee) || !isfinite(h->flight_pf) || !isfinite(h->td0))
    return hl_error(err, HL_ERR_INPUT, "synth: tilt, crouch, flight angles and first touchdown must be finite numbers");
  if (!(h->mass > 0) || !(h->dt > 0) || !(h->duration > 0) || !(h->g0 > 0)) return hl_error(err, HL_ERR_INPUT, "synth: mass, g0, dt and duration must be positive");
  if (!(h->ground_k >= 0) || !isfinite(h->ground_k)) return hl_error(err, HL_ERR_INPUT, "synth: ground stiffness %g must be >= 0 (0: rigid)", h->ground_k);
  int ip = osim_find_coord(m, "pelvis_ty"), it = osim_find_coord(m, "pelvis_tilt"), ix = osim_find_coord(m, "pelvis_tx");
  int ih = osim_find_coord(m, "hip_flexion_r"), ik = osim_find_coord(m, "knee_angle_r"), ia = osim_find_coord(m, "ankle_angle_r");
  if (ip < 0 || it < 0 || ih < 0 || ik < 0 || ia < 0)
    return hl_error(err, HL_ERR_INPUT, "%s: the synthetic hop needs coordinates pelvis_tilt, pelvis_ty, hip_flexion_r, knee_angle_r, ankle_angle_r", m->file ? m->file : "model");
  Fk k;
  int rc = fk_new(m, &k, err);
  if (rc) {
    fk_free(&k);
    return rc;
  }
  int n = m->ncoords;
  double q[64], qtd[64];
  if (n > 64) {
    fk_free(&k);
    return hl_error(err, HL_ERR_INPUT, "synth: more than 64 coordinates");
  }
  for (int c = 0; c < n; c++) q[c] = m->coords[c].default_value;
  const double *p = fk_eval(&k, q);
  double target[3] = {p[0], p[1], p[4] - p[1]}; /* standing heel position and foot pitch */
  /* touchdown shape: knee at the crouch, pelvis height and hip/ankle so that the foot is flat */
  q[it] = h->tilt, q[ik] = h->crouch;
  int c1[3] = {ip, ih, ia};
  if (fk_solve3(&k, q, c1, target)) {
    fk_free(&k);
    return hl_error(err, HL_ERR_NUMERIC, "synth: no flat-foot pose with knee flexion %g deg", h->crouch * 180 / M_PI);
  }
  memcpy(qtd, q, sizeof(double) * (size_t)n);
  double cop_x = fk_com_x(&k, qtd);
  p = fk_eval(&k, qtd);
  double heel_x = p[0], toe_x = p[3], cop_z = p[2];
  if (cop_x < heel_x) cop_x = heel_x;
  if (cop_x > toe_x) cop_x = toe_x;
  Spring s = spring_of(h);
  size_t nr = (size_t)floor(h->duration / h->dt + 0.5) + 1;
  const char **names = arena_calloc(&k.a, (size_t)n + 1, sizeof(char *)), **units = arena_calloc(&k.a, (size_t)n + 1, sizeof(char *));
  if (!names || !units) {
    fk_free(&k);
    return hl_error(err, HL_ERR_NOMEM, "synth: out of memory");
  }
  for (int c = 0; c < n; c++) names[c] = m->coords[c].name, units[c] = m->coords[c].motion == OSIM_MOTION_TRANSLATIONAL ? "m" : "rad";
  static const char *gn[10] = {"ground_force_vx", "ground_force_vy", "ground_force_vz", "ground_force_px", "ground_force_py",
                               "ground_force_pz", "ground_torque_x", "ground_torque_y", "ground_torque_z", "bwss_force_vy"};
  static const char *gu[10] = {"N", "N", "N", "m", "m", "m", "N*m", "N*m", "N*m", "N"};
  DataTable *K = data_table_new(nr, (size_t)n, names, units), *G = data_table_new(nr, 10, gn, gu);
  if (!K || !G) {
    data_table_free(K), data_table_free(G), fk_free(&k);
    return hl_error(err, HL_ERR_NOMEM, "synth: out of memory");
  }
  K->title = "synthetic hop template", G->title = "synthetic hop template GRF";
  int c2[3] = {ih, ik, ia};
  double qprev[64];
  memcpy(qprev, qtd, sizeof(double) * (size_t)n);
  for (size_t r = 0; r < nr; r++) {
    double t = (double)r * h->dt, ph = fmod(t - h->td0, s.T);
    if (ph < 0) ph += s.T;
    double dy, fy;
    spring_eval(&s, h->mass, ph, &dy, &fy);
    memcpy(q, qtd, sizeof(double) * (size_t)n);
    q[ip] = qtd[ip] + dy;
    if (ph < s.tc) {
      /* stance: heel fixed, foot flat; hip and knee follow the pelvis height */
      memcpy(q, qprev, sizeof(double) * (size_t)n);
      q[ip] = qtd[ip] + dy, q[it] = h->tilt;
      if (ix >= 0) q[ix] = qtd[ix];
      double sunk[3] = {target[0], target[1], target[2]};
      if (h->ground_k > 0) sunk[1] -= pow(fy / h->ground_k, 2.0 / 3.0);
      if (fk_solve3(&k, q, c2, sunk)) {
        data_table_free(K), data_table_free(G), fk_free(&k);
        return hl_error(err, HL_ERR_NUMERIC, "synth: no flat-foot pose at pelvis height %.4f m (t = %.3f s)", q[ip], t);
      }
      memcpy(qprev, q, sizeof(double) * (size_t)n);
    } else {
      double u = sin(M_PI * (ph - s.tc) / s.tf);
      q[ik] = qtd[ik] + h->flight_knee * u * u;
      q[ih] = qtd[ih] + 0.5 * h->flight_knee * u * u;
      q[ia] = qtd[ia] - h->flight_pf * u * u + 0.5 * h->flight_knee * u * u;
      memcpy(qprev, qtd, sizeof(double) * (size_t)n);
    }
    K->time[r] = G->time[r] = t;
    for (int c = 0; c < n; c++) K->data[(size_t)c * nr + r] = q[c];
    double row[10] = {0, fy, 0, cop_x, 0, cop_z, 0, 0, 0, (1 - h->level) * h->mass * h->g0};
    for (int c = 0; c < 10; c++) G->data[(size_t)c * nr + r] = row[c];
  }
  fk_free(&k);
  *kin = K, *grf = G;
  return 0;
}

/* ---- the optimal control solve ---------------------------------------------------------------- */
/* A hop's kinematics and GRF files (the GRF file also holds the support column bwss_force_vy),
 * uncropped, through the named data pipeline. */
static int load_hop(const char *name, const char *kin, const char *grf, const char *pipeline, double mass,
                    DataTrial **tr, HlError *de) {
  DataTrialSpec ts;
  data_trial_spec_defaults(&ts);
  ts.name = name, ts.kinematics = kin, ts.grf = grf, ts.support = grf, ts.support_column = "bwss_force_vy";
  ts.crop.kind = DATA_CROP_NONE;
  data_pipeline_named(pipeline, &ts.pipeline);
  ts.body_mass = mass;
  return data_trial_load(&ts, tr, de);
}

int synth_solve(const OsimModel *m, const SynthHop *hop, const SynthSolveOptions *o, const char *dir,
                const char *name, TrackResult *res, int *muscle, HlError *err) {
  memset(res, 0, sizeof *res);
  if (o->periodic != 0 && o->periodic != 1) return hl_error(err, HL_ERR_INPUT, "synth: periodic = %d: expected 0 or 1", o->periodic);
  if (!(o->s_grf_v >= 0) || !(o->s_rot > 0) || !(o->s_tr > 0))
    return hl_error(err, HL_ERR_INPUT, "synth: template scales: rotations %g rad and translations %g m must be > 0, GRF %g N >= 0 (0: no GRF term)",
                   o->s_rot, o->s_tr, o->s_grf_v);
  if (o->s_grf_v == 0 && !o->periodic)
    return hl_error(err, HL_ERR_INPUT, "synth: no GRF template term (grf scale 0) needs the periodic problem: without periodicity nothing ties the impulse to the body weight");
  SynthHop hh = *hop;
  const SynthHop *h = &hh;
  if (o->periodic) { /* mid-flight to mid-flight, on a sample step that divides the period */
    hh.td0 = synth_cycle_touchdown(hop), hh.duration = 1 / hop->freq;
    if (hop->dt > 0) hh.dt = hh.duration / ceil(hh.duration / hop->dt - 1e-9);
  }
  if (o->contact) { /* the template's foot sinks as the model's contact spheres would (flat foot) */
    int ns = 0;
    for (int i = 0; i < m->nmarkers; i++) ns += track_is_sphere_marker(m->markers[i].name);
    hh.ground_k = ns * contact_hertz_coeff(TRACK_CONTACT_K, CONTACT_PAPER_RADIUS);
  }
  DataTable *K = NULL, *G = NULL;
  int rc = synth_template(m, h, &K, &G, err);
  if (rc) return rc;
  char tdir[1024], kp[1100], gp[1100];
  snprintf(tdir, sizeof tdir, "%s/template", dir);
  snprintf(kp, sizeof kp, "%s/%s.mot", tdir, name);
  snprintf(gp, sizeof gp, "%s/%s_grf.mot", tdir, name);
  HlError de = {0};
  if (fs_mkdir_p(tdir, 0777, NULL)) rc = hl_error(err, HL_ERR_IO, "synth: cannot create directory '%s'", tdir);
  if (!rc && (data_table_write(K, kp, 1, &de) || data_table_write(G, gp, 0, &de))) rc = hl_error(err, HL_ERR_IO, "synth: %s", de.msg);
  data_table_free(K), data_table_free(G);
  if (rc) return rc;
  DataTrial *tr = NULL;
  if (load_hop(name, kp, gp, "none", h->mass, &tr, &de)) return hl_error(err, HL_ERR_INPUT, "synth: %s", de.msg);
  TrackSpec sp;
  rc = track_spec_defaults(&sp, m, tr, err);
  if (!rc) rc = track_spec_add_muscles(&sp, o->n_samples, err);
  if (!rc && !isnan(o->specific_tension))
    rc = track_spec_strength_by_volume(&sp, o->height, h->mass, o->specific_tension, err);
  if (!rc) {
    if (o->periodic) sp.t0 = 0, sp.t1 = hh.duration; /* exactly one period */
    sp.solver.N = o->N > 0 ? o->N : (int)floor((sp.t1 - sp.t0) / 0.01 + 0.5);
    sp.s_rot = o->s_rot, sp.s_tr = o->s_tr, sp.s_grf_v = o->s_grf_v;
    if (o->s_grf_v == 0) sp.s_grf_v = sp.s_grf_h = INFINITY; /* weight w2 / s^2 = 0: the GRF is predicted */
    sp.periodicity.on = o->periodic;
    sp.acc_weight = o->acc_weight;
    sp.solver.guesses = TRACK_GUESS_DATA;
    sp.solver.tol = o->tol, sp.solver.max_iter = o->max_iter, sp.solver.max_wall_s = o->max_wall_s;
    sp.gravity = h->g0;
    /* GRF controls: the foot stays where the template puts it while the template's force is
     * on, and carries nothing in flight, so that kinematics and force agree (a force on a
     * foot in the air is what no lab records) */
    /* the template holds the pelvis tilt and fore-aft position constant: the tracking rule's
     * 1e-3 floor would pin them, and with them the angular momentum in flight */
    sp.bound_floor[0] = 0.2, sp.bound_floor[1] = 2, sp.bound_floor[2] = 20;
    if (!o->contact || sp.contact.nspheres == 0) sp.grf_mode = TRACK_GRF_CONTROL, sp.stance.lock = sp.contact.nspheres >= 2;
    else { /* the participant's contact model is known: K, c, centres fixed; periodic: the
            * flight phase is prescribed (foot clear of the ground), the contact is free */
      sp.contact.free = 0;
      sp.stance.lock = o->periodic && sp.contact.nspheres >= 2;
      sp.stance.flight_clearance = o->flight_clearance;
      sp.stance.flight_margin = o->flight_margin;
    }
    rc = track_solve(&sp, res, err);
    for (int j = 0; j < sp.muscles.n && muscle; j++) muscle[j] = sp.muscles.index[j];
  }
  track_spec_free(&sp);
  data_trial_free(tr);
  return rc;
}

/* ---- lab files ------------------------------------------------------------------------------ */
typedef struct {
  unsigned long long s;
  int have;
  double spare;
} Rng;

static double rng_uniform(Rng *g) { /* splitmix64, 53-bit mantissa in (0, 1) */
  unsigned long long z = (g->s += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  z ^= z >> 31;
  return ((double)(z >> 11) + 0.5) / 9007199254740992.0;
}

static double rng_normal(Rng *g) { /* Box-Muller */
  if (g->have) {
    g->have = 0;
    return g->spare;
  }
  double u = rng_uniform(g), v = rng_uniform(g), r = sqrt(-2 * log(u));
  g->spare = r * sin(2 * M_PI * v), g->have = 1;
  return r * cos(2 * M_PI * v);
}

/* Where a record time falls in the solution: the solution's own span, or (periodic) one cycle
 * of period T tiled so that the record's first touchdown (at rec.before) is the cycle's (at tdc).
 * The mesh points k = 0..nt-1 of a periodic cycle wrap: the point after nt-1 is 0 (x(T) = x(0)). */
typedef struct {
  const TrackResult *r;
  int periodic;
  double T, shift; /* solution time = record time + shift (mod T) */
} Src;

/* k with t[k] <= t < t[k+1] (clamped), its successor k1, the fraction u and the step h */
static int mesh_at(const Src *S, double t, int *k1, double *u, double *h) {
  const TrackResult *r = S->r;
  int k = 0;
  if (S->periodic) {
    double c = fmod(t + S->shift - r->t[0], S->T);
    if (c < 0) c += S->T;
    *h = S->T / r->nt;
    k = (int)floor(c / *h);
    if (k > r->nt - 1) k = r->nt - 1;
    if (k < 0) k = 0;
    *u = (c - k * *h) / *h;
    *k1 = (k + 1) % r->nt;
    return k;
  }
  while (k + 2 < r->nt && r->t[k + 1] <= t) k++;
  *h = r->t[k + 1] - r->t[k];
  *u = (t - r->t[k]) / *h;
  *k1 = k + 1;
  return k;
}

static double lerp_at(const Src *S, const double *x, int stride, int col, double t) {
  double u, h;
  int k1, k = mesh_at(S, t, &k1, &u, &h);
  return (1 - u) * x[(size_t)k * stride + col] + u * x[(size_t)k1 * stride + col];
}

static double hermite_at(const Src *S, int col, double t) {
  const TrackResult *r = S->r;
  double u, h;
  int k1, k = mesh_at(S, t, &k1, &u, &h), n = r->ncoords;
  double p0 = r->q[(size_t)k * n + col], p1 = r->q[(size_t)k1 * n + col];
  double m0 = r->qd[(size_t)k * n + col] * h, m1 = r->qd[(size_t)k1 * n + col] * h;
  double u2 = u * u, u3 = u2 * u;
  return (2 * u3 - 3 * u2 + 1) * p0 + (u3 - 2 * u2 + u) * m0 + (-2 * u3 + 3 * u2) * p1 + (u3 - u2) * m1;
}

static int write_table(DataTable *t, const char *dir, const char *name, const char *suffix, int deg, HlError *err) {
  char path[1200];
  snprintf(path, sizeof path, "%s/%s%s", dir, name, suffix);
  HlError de = {0};
  int rc = t ? data_table_write(t, path, deg, &de) : HL_ERR_NOMEM;
  data_table_free(t);
  if (rc == HL_ERR_NOMEM) return hl_error(err, HL_ERR_NOMEM, "synth: out of memory");
  return rc ? hl_error(err, HL_ERR_IO, "synth: %s", de.msg) : 0;
}

/* The lab's inverse dynamics: dir/<name>.mot and <name>_grf.mot (with its bwss_force_vy column)
 * as just written, noise included, read through the paper's data pipeline (6 Hz Butterworth;
 * docs/FORMULATION.md 6.1) and put through the model's inverse dynamics (track_reference_id) at the
 * nr sample times t0 + i dt; the table into *out. */
static int lab_id_table(const OsimModel *m, const SynthHop *h, const char *dir, const char *name, size_t nr, double t0,
                        double dt, const char *const *names, const char *const *units, DataTable **out, HlError *err) {
  char kp[1200], gp[1200];
  snprintf(kp, sizeof kp, "%s/%s.mot", dir, name);
  snprintf(gp, sizeof gp, "%s/%s_grf.mot", dir, name);
  DataTrial *tr = NULL;
  HlError de = {0};
  if (load_hop(name, kp, gp, "cowburn2024", h->mass, &tr, &de)) return hl_error(err, HL_ERR_INPUT, "synth: lab inverse dynamics: %s", de.msg);
  TrackSpec sp;
  int rc = track_spec_defaults(&sp, m, tr, err);
  int n = m->ncoords;
  DataTable *T = rc ? NULL : data_table_new(nr, (size_t)n, names, units);
  double *tau = T ? calloc(nr * (size_t)n, sizeof *tau) : NULL;
  if (!rc && (!T || !tau)) rc = hl_error(err, HL_ERR_NOMEM, "synth: out of memory");
  if (!rc) {
    sp.gravity = h->g0;
    for (size_t i = 0; i < nr; i++) T->time[i] = t0 + (double)i * dt;
    rc = track_reference_id(&sp, nr, T->time, tau, err);
  }
  if (!rc) {
    T->title = "synthetic inverse dynamics (hypoload synth): the lab files through the cowburn2024 pipeline";
    for (size_t i = 0; i < nr; i++)
      for (int c = 0; c < n; c++) T->data[(size_t)c * nr + i] = tau[i * (size_t)n + (size_t)c];
    *out = T, T = NULL;
  }
  free(tau);
  data_table_free(T);
  track_spec_free(&sp);
  data_trial_free(tr);
  return rc;
}

int synth_write(const OsimModel *m, const SynthHop *h, const TrackResult *r, const int *muscle,
                const SynthNoise *nz, const SynthRecord *rec, const char *dir, const char *name, HlError *err) {
  if (r->nt < 2 || !r->q) return hl_error(err, HL_ERR_INPUT, "synth: the solution has no mesh points");
  if (!(nz->dt > 0)) return hl_error(err, HL_ERR_INPUT, "synth: output sample step %g s must be positive", nz->dt);
  Src S = {r, 0, 0, 0};
  double t0 = r->t[0], t1 = r->t[r->nt - 1];
  if (rec) {
    double T = 1 / h->freq, step = T / r->nt;
    if (!(rec->before >= 0) || !(rec->after >= 0) || rec->cycles < 1 || rec->cycles > 1000)
      return hl_error(err, HL_ERR_INPUT, "synth: record: before %g s and after %g s must be >= 0 and cycles %d in 1..1000", rec->before, rec->after, rec->cycles);
    for (int k = 0; k < r->nt; k++)
      if (fabs(r->t[k] - (t0 + k * step)) > 1e-9 * T)
        return hl_error(err, HL_ERR_INPUT, "synth: tiling needs one periodic cycle of %g s on a uniform mesh; mesh point %d is at %g s, expected %g s",
                       T, k, r->t[k], t0 + k * step);
    if (!isnan(r->x0_periodic_err) && r->x0_periodic_err > 1e-3)
      return hl_error(err, HL_ERR_INPUT, "synth: the solution is not periodic (largest |x(T) - x(0)| %.3g), so it cannot be tiled", r->x0_periodic_err);
    if (isnan(r->x0_periodic_err)) return hl_error(err, HL_ERR_INPUT, "synth: tiling needs a periodic solution (synth_solve with periodic = 1)");
    /* the cycle's touchdown: the start of its first contact interval (vertical u_GRF > TRACK_STANCE_N),
     * which the mesh may put up to half an interval before the template's */
    double tdc = synth_cycle_touchdown(h);
    for (int k = 0; k < r->nt; k++)
      if (r->grf[(size_t)k * 3 * r->ngrf + 1] > TRACK_STANCE_N) {
        tdc = r->t[k] - t0;
        break;
      }
    S.periodic = 1, S.T = T, S.shift = tdc - rec->before;
    t0 = 0, t1 = rec->before + rec->cycles * T + rec->after;
  }
  if (fs_mkdir_p(dir, 0777, NULL)) return hl_error(err, HL_ERR_IO, "synth: cannot create directory '%s'", dir);
  Rng g = {nz->seed * 0x2545F4914F6CDD1DULL + 1, 0, 0};
  int n = r->ncoords, nm = r->nmuscles, nj = r->njoints;
  size_t nr = (size_t)floor((t1 - t0) / nz->dt + 1e-9) + 1;
  Arena a;
  arena_init(&a);
  int rc = 0;
  size_t ncol = (size_t)(2 * n + 2 * nm + 3 * nj + 10);
  const char **nmv = arena_calloc(&a, ncol, sizeof(char *)), **un = arena_calloc(&a, ncol, sizeof(char *));
  char *buf = arena_calloc(&a, ncol, 96);
  if (!nmv || !un || !buf) {
    arena_free(&a);
    return hl_error(err, HL_ERR_NOMEM, "synth: out of memory");
  }
  /* the template's centre of pressure (the solve applied u_GRF there) */
  DataTable *K = NULL, *G = NULL;
  rc = synth_template(m, h, &K, &G, err);
  double cop[3] = {0, 0, 0};
  if (!rc) cop[0] = data_table_col(G, 3)[0], cop[1] = data_table_col(G, 4)[0], cop[2] = data_table_col(G, 5)[0];
  data_table_free(K), data_table_free(G);
  if (rc) {
    arena_free(&a);
    return rc;
  }
  double support = (1 - h->level) * h->mass * h->g0;
  /* IK */
  for (int c = 0; c < n; c++) nmv[c] = m->coords[c].name, un[c] = m->coords[c].motion == OSIM_MOTION_TRANSLATIONAL ? "m" : "rad";
  DataTable *T = data_table_new(nr, (size_t)n, nmv, un);
  if (T) {
    T->title = "synthetic IK (hypoload synth)";
    for (size_t i = 0; i < nr; i++) {
      double t = t0 + (double)i * nz->dt;
      T->time[i] = t;
      for (int c = 0; c < n; c++) {
        double s = m->coords[c].motion == OSIM_MOTION_TRANSLATIONAL ? nz->translation : nz->angle;
        T->data[(size_t)c * nr + i] = hermite_at(&S, c, t) + s * rng_normal(&g);
      }
    }
  }
  rc = write_table(T, dir, name, ".mot", 1, err);
  /* GRF + support */
  static const char *gn[10] = {"ground_force_vx", "ground_force_vy", "ground_force_vz", "ground_force_px", "ground_force_py",
                               "ground_force_pz", "ground_torque_x", "ground_torque_y", "ground_torque_z", "bwss_force_vy"};
  static const char *gu[10] = {"N", "N", "N", "m", "m", "m", "N*m", "N*m", "N*m", "N"};
  if (!rc) {
    T = data_table_new(nr, 10, gn, gu);
    if (T) {
      T->title = "synthetic GRF and BWSS load cell (hypoload synth)";
      for (size_t i = 0; i < nr; i++) {
        double t = t0 + (double)i * nz->dt;
        T->time[i] = t;
        for (int c = 0; c < 3; c++) T->data[(size_t)c * nr + i] = lerp_at(&S, r->grf, 3 * r->ngrf, c, t) + nz->force * rng_normal(&g);
        for (int c = 0; c < 3; c++) { /* the solution's CoP where it has one (stance_lock), else the template's */
          double cp = r->cop && c == 0 ? lerp_at(&S, r->cop, 3 * r->ngrf, 0, t) : cop[c];
          T->data[(size_t)(3 + c) * nr + i] = (isfinite(cp) ? cp : cop[c]) + (c == 1 ? 0 : nz->cop * rng_normal(&g));
        }
        T->data[9 * nr + i] = support + nz->force * rng_normal(&g);
      }
    }
    rc = write_table(T, dir, name, "_grf.mot", 0, err);
  }
  if (!rc) {
    const char *sn[1] = {"bwss_force_vy"}, *su[1] = {"N"};
    T = data_table_new(nr, 1, sn, su);
    if (T) {
      T->title = "synthetic BWSS load cell (hypoload synth)";
      for (size_t i = 0; i < nr; i++) {
        T->time[i] = t0 + (double)i * nz->dt;
        T->data[i] = support + nz->force * rng_normal(&g);
      }
    }
    rc = write_table(T, dir, name, "_bwss.sto", 0, err);
  }
  /* ID: the solution's generalized forces */
  if (!rc) {
    for (int c = 0; c < n; c++) {
      int tr = m->coords[c].motion == OSIM_MOTION_TRANSLATIONAL;
      char *b = buf + 96 * (size_t)c;
      snprintf(b, 96, "%s_%s", m->coords[c].name, tr ? "force" : "moment");
      nmv[c] = b, un[c] = tr ? "N" : "N*m";
    }
    if (nz->lab_id) {
      T = NULL;
      rc = lab_id_table(m, h, dir, name, nr, t0, nz->dt, nmv, un, &T, err);
    } else if ((T = data_table_new(nr, (size_t)n, nmv, un))) {
      T->title = "synthetic inverse dynamics (hypoload synth): the solution's generalized forces";
      for (size_t i = 0; i < nr; i++) {
        double t = t0 + (double)i * nz->dt;
        T->time[i] = t;
        for (int c = 0; c < n; c++) T->data[(size_t)c * nr + i] = lerp_at(&S, r->tau, n, c, t) + nz->moment * rng_normal(&g);
      }
    }
    if (!rc) rc = write_table(T, dir, name, "_id.sto", 0, err);
  }
  /* truth at the mesh points */
  if (!rc) {
    size_t c = 0;
    for (int i = 0; i < n; i++, c++) nmv[c] = m->coords[i].name, un[c] = m->coords[i].motion == OSIM_MOTION_TRANSLATIONAL ? "m" : "rad";
    for (int j = 0; j < nm; j++, c++) {
      snprintf(buf + 96 * c, 96, "%s.activation", m->muscles[muscle[j]].name);
      nmv[c] = buf + 96 * c, un[c] = "";
    }
    for (int j = 0; j < nm; j++, c++) {
      snprintf(buf + 96 * c, 96, "%s.tendon_force", m->muscles[muscle[j]].name);
      nmv[c] = buf + 96 * c, un[c] = "N";
    }
    for (int j = 0; j < nj; j++)
      for (int d = 0; d < 3; d++, c++) {
        snprintf(buf + 96 * c, 96, "%s.reaction_f%c", m->joints[j].name, "xyz"[d]);
        nmv[c] = buf + 96 * c, un[c] = "N";
      }
    for (int d = 0; d < 3; d++, c++) {
      snprintf(buf + 96 * c, 96, "grf_v%c", "xyz"[d]);
      nmv[c] = buf + 96 * c, un[c] = "N";
    }
    for (int i = 0; i < n; i++, c++) { /* the solution's own net generalized forces (no noise) */
      int tr = m->coords[i].motion == OSIM_MOTION_TRANSLATIONAL;
      snprintf(buf + 96 * c, 96, "%s_%s", m->coords[i].name, tr ? "force" : "moment");
      nmv[c] = buf + 96 * c, un[c] = tr ? "N" : "N*m";
    }
    /* the mesh points, or (tiled) their copies in every cycle that falls in the record */
    size_t nt = 0, cap = (size_t)r->nt * (size_t)(rec ? rec->cycles + 3 : 1);
    int *src = arena_calloc(&a, cap, sizeof(int));
    double *tt = arena_calloc(&a, cap, sizeof(double));
    if (!src || !tt) {
      arena_free(&a);
      return hl_error(err, HL_ERR_NOMEM, "synth: out of memory");
    }
    for (int j = rec ? -1 : 0; j <= (rec ? rec->cycles + 1 : 0); j++)
      for (int k = 0; k < r->nt; k++) {
        double t = rec ? r->t[k] - r->t[0] - S.shift + j * S.T : r->t[k];
        if (rec && (t < t0 - 1e-9 || t > t1 + 1e-9)) continue;
        if (nt < cap) src[nt] = k, tt[nt++] = t;
      }
    T = data_table_new(nt, c, nmv, un);
    if (T) {
      T->title = "synthetic participant truth (hypoload synth): mesh points of the optimal control solution";
      for (size_t i = 0; i < nt; i++) {
        size_t k = (size_t)src[i];
        T->time[i] = tt[i];
        size_t cc = 0;
        for (int q = 0; q < n; q++, cc++) T->data[cc * nt + i] = r->q[k * (size_t)n + (size_t)q];
        for (int j = 0; j < nm; j++, cc++) T->data[cc * nt + i] = r->a[k * (size_t)nm + (size_t)j];
        for (int j = 0; j < nm; j++, cc++) T->data[cc * nt + i] = r->f_tendon[k * (size_t)nm + (size_t)j];
        for (int j = 0; j < nj; j++)
          for (int d = 0; d < 3; d++, cc++) T->data[cc * nt + i] = r->jrf[k * 6 * (size_t)nj + 6 * (size_t)j + (size_t)d];
        for (int d = 0; d < 3; d++, cc++) T->data[cc * nt + i] = r->grf[k * 3 * (size_t)r->ngrf + (size_t)d];
        for (int q = 0; q < n; q++, cc++) T->data[cc * nt + i] = r->tau[k * (size_t)n + (size_t)q];
      }
    }
    rc = write_table(T, dir, name, "_truth.sto", 0, err);
  }
  arena_free(&a);
  return rc;
}
