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
#include "hypoload/synth_model.h"

void synth_hop_defaults(SynthHop *h) {
  *h = (SynthHop){.level = 1, .freq = 2, .contact = 0.30, .mass = 79.9, .g0 = 9.81, .tilt = 0,
                  .crouch = 15 * M_PI / 180, .flight_pf = 0, .flight_knee = 5 * M_PI / 180,
                  .td0 = 0.2, .duration = 0, .dt = 0.005, .left_hip = 30 * M_PI / 180,
                  .left_knee = 110 * M_PI / 180};
}

void synth_solve_defaults(SynthSolveOptions *o) {
  *o = (SynthSolveOptions){.N = 0, .s_rot = 10 * M_PI / 180, .s_tr = 0.02, .s_grf_v = 50,
                           .n_samples = 2000, .tol = 1e-4, .max_iter = 1000, .max_wall_s = 0, .contact = 1,
                           .acc_weight = 1, .periodic = 1, .flight_clearance = 0.005,
                           .flight_margin = 1, .specific_tension = NAN, .height = NAN, .lift = 1};
}

void synth_record_defaults(SynthRecord *r) { *r = (SynthRecord){.before = 0.2, .cycles = 2, .after = 0.2}; }

double synth_cycle_touchdown(const SynthHop *h) { return (1 / h->freq - h->contact) / 2; }

double synth_hop_height(const SynthHop *h, double contact) {
  double tf = 1 / h->freq - contact;
  return h->level * h->g0 * tf * tf / 8;
}

void synth_noise_defaults(SynthNoise *n) {
  *n = (SynthNoise){.seed = 2024, .angle = 0.5 * M_PI / 180, .translation = 0.001, .force = 5,
                    .cop = 0.002, .moment = 0, .dt = 0.01, .lab_id = 1, .marker = 0.001};
}

/* ---- forward kinematics of a few stations (heel, toe, body mass centres, right spheres) ----- */
typedef struct {
  const OsimModel *m;
  ModelTree *tree;
  SxFunc *f;
  double *w, *pos;
  int nst;
  int sph0, nsph;    /* stations sph0 .. sph0 + nsph - 1: the hopping foot's contact spheres */
  int med, lat;      /* stations of the two calcaneal spheres farthest apart across the foot
                        (roll), -1 when the foot has none */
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

/* the hopping (right) foot's sphere markers: contact_sphere*_r, or every contact sphere of a
 * model without sided names */
static int is_hop_sphere(const OsimModel *m, int i) {
  const char *nm = m->markers[i].name;
  if (!track_is_sphere_marker(nm)) return 0;
  size_t L = strlen(nm);
  return L < 2 || nm[L - 2] != '_' || nm[L - 1] != 'l';
}

/* stations: 0 heel sphere, 1 toe sphere, then the mass centre of bodies 1..nbodies-1, then the
 * hopping foot's spheres */
static int fk_new(const OsimModel *m, Fk *k, HlError *err) {
  memset(k, 0, sizeof *k);
  arena_init(&k->a);
  k->m = m;
  int heel = find_marker(m, "contact_sphere1_r"), toe = find_marker(m, "contact_sphere2_r");
  if (heel < 0) return hl_error(err, HL_ERR_INPUT, "%s: the synthetic hop needs a marker 'contact_sphere1_r' (heel) on the hopping foot", m->file ? m->file : "model");
  if (toe < 0) toe = heel;
  for (int i = 0; i < m->nmarkers; i++) k->nsph += is_hop_sphere(m, i);
  k->sph0 = 1 + m->nbodies;
  k->nst = k->sph0 + k->nsph;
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
  k->med = k->lat = -1;
  double zmin = INFINITY, zmax = -INFINITY;
  for (int i = 0, s = k->sph0; i < m->nmarkers; i++) {
    if (!is_hop_sphere(m, i)) continue;
    const OsimMarker *mk2 = &m->markers[i];
    bodies[s] = mk2->body;
    memcpy(pts + 3 * s, mk2->location, 3 * sizeof(double));
    if (mk2->body == m->markers[heel].body && i != heel) { /* roll: across the heel's body */
      if (mk2->location[2] < zmin) zmin = mk2->location[2], k->med = s;
      if (mk2->location[2] > zmax) zmax = mk2->location[2], k->lat = s;
    }
    s++;
  }
  if (k->med == k->lat) k->med = k->lat = -1;
  HlError me = {0};
  if (model_tree_new(m, &k->tree, &me) || !(k->f = model_station_func_new(k->tree, k->nst, bodies, pts, &me)))
    return hl_error(err, HL_ERR_INPUT, "synth: %s", me.msg);
  k->w = arena_calloc(&k->a, sx_func_work(k->f) + 1, sizeof(double));
  if (!k->w) return hl_error(err, HL_ERR_NOMEM, "synth: out of memory");
  return 0;
}

/* a station function (model_station_func_new) at q: the stations' positions into pos */
static void stations_eval(const SxFunc *f, const double *q, double *pos, double *w) {
  int n = sx_func_n_in(f);
  const double *in[8] = {0};
  for (int i = 0; i < n && i < 8; i++) in[i] = strcmp(sx_func_in_name(f, i), "q") ? NULL : q;
  double *out[8] = {0};
  out[sx_func_out_index(f, "pos")] = pos;
  sx_func_eval(f, in, out, w);
}

static const double *fk_eval(Fk *k, const double *q) {
  stations_eval(k->f, q, k->pos, k->w);
  return k->pos;
}

/* whole-body mass centre, coordinate a (0 x, 2 z) of the stations p */
static double com_of(const Fk *k, const double *p, int a) {
  double sm = 0, sx = 0;
  for (int b = 1; b < k->m->nbodies; b++) sm += k->m->bodies[b].mass, sx += k->m->bodies[b].mass * p[3 * (1 + b) + a];
  return sm > 0 ? sx / sm : 0;
}

static double fk_com_x(Fk *k, const double *q) { return com_of(k, fk_eval(k, q), 0); }

/* the template's pose conditions, each a residual against target[i] */
enum {
  FK_HEEL_X, FK_HEEL_Y, FK_PITCH, /* heel sphere x, y; toe y - heel y (the foot's pitch) */
  FK_UNDER_COM,                   /* the hopping foot's sphere centroid z - the body's mass centre z */
  FK_ROLL,                        /* medial minus lateral heel-body sphere height */
  FK_HEEL_Z, FK_YAW,              /* heel sphere z; toe z - heel z */
  FK_NCOND
};

static void fk_conds(const Fk *k, const double *p, double *v) {
  v[FK_HEEL_X] = p[0], v[FK_HEEL_Y] = p[1], v[FK_PITCH] = p[4] - p[1];
  double z = 0;
  for (int s = 0; s < k->nsph; s++) z += p[3 * (k->sph0 + s) + 2];
  v[FK_UNDER_COM] = z / (k->nsph ? k->nsph : 1) - com_of(k, p, 2);
  v[FK_ROLL] = k->med >= 0 ? p[3 * k->med + 1] - p[3 * k->lat + 1] : 0;
  v[FK_HEEL_Z] = p[2], v[FK_YAW] = p[5] - p[2];
}

/* Solve conditions cond[0..nr-1] = target[cond[i]] (nr <= 6) for nr coordinates (indices c[nr])
 * of q. Newton with a forward-difference Jacobian. */
static int fk_solve(Fk *k, double *q, int nr, const int *c, const int *cond, const double *target) {
  enum { NR = 6 };
  for (int it = 0; it < 50; it++) {
    double v[FK_NCOND], r[NR], rj[NR], A[NR][NR + 1];
    fk_conds(k, fk_eval(k, q), v);
    double s = 0;
    for (int i = 0; i < nr; i++) r[i] = v[cond[i]] - target[cond[i]], s += fabs(r[i]);
    if (s < 1e-10) return 0;
    for (int j = 0; j < nr; j++) {
      double save = q[c[j]], hstep = 1e-7;
      q[c[j]] = save + hstep;
      fk_conds(k, fk_eval(k, q), v);
      for (int i = 0; i < nr; i++) rj[i] = v[cond[i]] - target[cond[i]], A[i][j] = (rj[i] - r[i]) / hstep;
      q[c[j]] = save;
    }
    for (int i = 0; i < nr; i++) A[i][nr] = -r[i];
    /* Gaussian elimination with partial pivoting on [J | -r] */
    for (int col = 0; col < nr; col++) {
      int piv = col;
      for (int i = col + 1; i < nr; i++)
        if (fabs(A[i][col]) > fabs(A[piv][col])) piv = i;
      if (fabs(A[piv][col]) < 1e-12) return -1;
      for (int j = 0; j <= nr; j++) {
        double t = A[col][j];
        A[col][j] = A[piv][j], A[piv][j] = t;
      }
      for (int i = 0; i < nr; i++) {
        if (i == col) continue;
        double f = A[i][col] / A[col][col];
        for (int j = col; j <= nr; j++) A[i][j] -= f * A[col][j];
      }
    }
    for (int j = 0; j < nr; j++) {
      double d = A[j][nr] / A[j][j];
      if (d > 0.2) d = 0.2;
      if (d < -0.2) d = -0.2;
      q[c[j]] += d;
    }
  }
  return -1;
}

/* ---- the template ------------------------------------------------------------------------- */
enum { SPRING_TAB = 2048, SYNTH_3D_DIGITS = 9 }; /* intervals of the stance integrals of a sin^k force */
typedef struct {
  double T, tc, tf, ge, v0, fpk;
  double k;                      /* shape exponent: F = fpk sin^k(pi t / tc); 1 = half sine */
  double i1[SPRING_TAB + 1], i2[SPRING_TAB + 1]; /* k != 1: int F/m and its integral, on [0, tc] */
} Spring;

/* int_0^1 sin^k(pi u) du = Gamma((k+1)/2) / (sqrt(pi) Gamma(k/2 + 1)) */
static double sin_pow_mean(double k) { return exp(lgamma((k + 1) / 2) - lgamma(k / 2 + 1)) / sqrt(M_PI); }

double synth_grf_shape_exponent(double peak_ratio) {
  /* peak_ratio = peak tc / impulse = 1 / sin_pow_mean(k), increasing in k */
  if (!(peak_ratio > 1)) return NAN;
  double lo = 1e-3, hi = 200;
  if (1 / sin_pow_mean(hi) < peak_ratio) return NAN;
  for (int it = 0; it < 200; it++) {
    double mid = 0.5 * (lo + hi);
    if (1 / sin_pow_mean(mid) < peak_ratio) lo = mid;
    else hi = mid;
  }
  return 0.5 * (lo + hi);
}

/* peak and above-threshold duration of the sin^k force of support ts carrying `impulse` */
static int sin_k_force(double impulse, double ts, double peak, double thr, double *k, double *above) {
  *k = synth_grf_shape_exponent(peak * ts / impulse);
  if (isnan(*k) || *k > 150) return -1;
  *above = ts * (1 - 2 / M_PI * asin(pow(thr / peak, 1 / *k)));
  return 0;
}

int synth_grf_template(double peak, double impulse, double contact, double period, double thr, double *k, double *support,
                       double *peak_out) {
  if (!(peak > 0) || !(impulse > 0) || !(contact > 0) || !(period > contact) || !(thr >= 0) || !(thr < peak)) return -1;
  double best = INFINITY, bp = NAN, bs = NAN, bk = NAN;
  double p0 = 0.85 * peak, p1 = 1.15 * peak, s0 = contact, s1 = fmin(1.4 * contact, 0.85 * period);
  for (int level = 0; level < 3; level++) { /* a 41 x 41 grid, then twice around the best point */
    for (int i = 0; i <= 40; i++)
      for (int j = 0; j <= 40 && s1 >= s0; j++) {
        double pk = p0 + (p1 - p0) * i / 40, ts = s0 + (s1 - s0) * j / 40, kk, above;
        if (sin_k_force(impulse, ts, pk, thr, &kk, &above)) continue;
        double e = fmax(fabs(pk / peak - 1), fabs(above / contact - 1));
        if (e < best) best = e, bp = pk, bs = ts, bk = kk;
      }
    if (!isfinite(best)) return -1;
    double dp = (p1 - p0) / 20, ds = (s1 - s0) / 20;
    p0 = fmax(0.85 * peak, bp - dp), p1 = fmin(1.15 * peak, bp + dp);
    s0 = fmax(contact, bs - ds), s1 = fmin(fmin(1.4 * contact, 0.85 * period), bs + ds);
  }
  *k = bk, *support = bs;
  if (peak_out) *peak_out = bp;
  return 0;
}

static void spring_of(const SynthHop *h, Spring *s) {
  s->T = 1 / h->freq, s->tc = h->contact, s->tf = s->T - s->tc, s->ge = h->level * h->g0;
  s->v0 = s->ge * s->tf / 2;
  s->k = h->grf_k > 0 ? h->grf_k : 1;
  /* impulse per cycle = m g_eff T */
  if (s->k == 1) {
    s->fpk = M_PI * h->mass * s->ge * s->T / (2 * s->tc);
    return;
  }
  s->fpk = h->mass * s->ge * s->T / (s->tc * sin_pow_mean(s->k));
  double dt = s->tc / SPRING_TAB, prev = 0;
  s->i1[0] = s->i2[0] = 0;
  for (int i = 1; i <= SPRING_TAB; i++) { /* Simpson on each interval for i1, trapezoid for i2 */
    double t0 = (i - 1) * dt, f0 = prev, fm = pow(sin(M_PI * (t0 + dt / 2) / s->tc), s->k), f1 = pow(fabs(sin(M_PI * (t0 + dt) / s->tc)), s->k);
    s->i1[i] = s->i1[i - 1] + s->fpk / h->mass * dt * (f0 + 4 * fm + f1) / 6;
    s->i2[i] = s->i2[i - 1] + dt * (s->i1[i - 1] + s->i1[i]) / 2;
    prev = f1;
  }
}

/* vertical displacement from touchdown height, and the vertical GRF, at cycle time c in [0, T) */
static void spring_eval(const Spring *s, double mass, double c, double *dy, double *fy) {
  if (c < s->tc) {
    double w = M_PI / s->tc;
    if (s->k == 1) {
      *dy = -s->v0 * c + s->fpk / mass / w * (c - sin(w * c) / w) - s->ge * c * c / 2;
      *fy = s->fpk * sin(w * c);
      return;
    }
    double u = c / s->tc * SPRING_TAB;
    int i = (int)floor(u);
    if (i >= SPRING_TAB) i = SPRING_TAB - 1;
    double fr = u - i, I2 = (1 - fr) * s->i2[i] + fr * s->i2[i + 1];
    *dy = -s->v0 * c + I2 - s->ge * c * c / 2;
    *fy = s->fpk * pow(sin(w * c), s->k);
  } else {
    double u = c - s->tc;
    *dy = s->v0 * u - s->ge * u * u / 2;
    *fy = 0;
  }
}

int synth_model_is_3d(const OsimModel *m) {
  static const char *const need[] = {"hip_flexion_l", "knee_angle_l", "hip_adduction_r", "subtalar_angle_r", "pelvis_list"};
  for (int i = 0; i < 5; i++)
    if (osim_find_coord(m, need[i]) < 0) return 0;
  return 1;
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
  if (!(h->grf_k >= 0) || !(h->grf_k <= 100)) return hl_error(err, HL_ERR_INPUT, "synth: GRF shape exponent %g outside [0, 100] (0 or 1: half sine)", h->grf_k);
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
  double q[SYNTH_MAX_COORDS], qtd[SYNTH_MAX_COORDS];
  if (n > SYNTH_MAX_COORDS) {
    fk_free(&k);
    return hl_error(err, HL_ERR_INPUT, "synth: more than %d coordinates", SYNTH_MAX_COORDS);
  }
  for (int c = 0; c < n; c++) q[c] = m->coords[c].default_value;
  const double *p = fk_eval(&k, q);
  double target[FK_NCOND];
  fk_conds(&k, p, target); /* standing heel position and foot pitch */
  target[FK_UNDER_COM] = target[FK_ROLL] = 0;
  /* touchdown shape: knee at the crouch, pelvis height and hip/ankle so that the foot is flat;
   * a 3-D model (synth_model_is_3d): the other leg flexed clear of the ground, and the hopping
   * foot under the body's mass centre and flat across (hip adduction, subtalar) */
  q[it] = h->tilt, q[ik] = h->crouch;
  int c1[6] = {ip, ih, ia, -1, -1, -1}, nc1 = 3, ir = -1;
  int cond1[5] = {FK_HEEL_X, FK_HEEL_Y, FK_PITCH, FK_UNDER_COM, FK_ROLL};
  int is3d = synth_model_is_3d(m) && k.med >= 0 && (ir = osim_find_coord(m, "hip_rotation_r")) >= 0;
  if (is3d) {
    q[osim_find_coord(m, "hip_flexion_l")] = h->left_hip;
    q[osim_find_coord(m, "knee_angle_l")] = h->left_knee;
    c1[3] = osim_find_coord(m, "hip_adduction_r"), c1[4] = osim_find_coord(m, "subtalar_angle_r"), nc1 = 5;
  }
  if (fk_solve(&k, q, nc1, c1, cond1, target)) {
    fk_free(&k);
    return hl_error(err, HL_ERR_NUMERIC, "synth: no flat-foot pose with knee flexion %g deg", h->crouch * 180 / M_PI);
  }
  memcpy(qtd, q, sizeof(double) * (size_t)n);
  double cop_x = fk_com_x(&k, qtd);
  p = fk_eval(&k, qtd);
  double heel_x = p[0], toe_x = p[3], cop_z = is3d ? com_of(&k, p, 2) : p[2];
  if (is3d) fk_conds(&k, p, target); /* 3-D stance: the touchdown foot's heel z and yaw held too */
  if (cop_x < heel_x) cop_x = heel_x;
  if (cop_x > toe_x) cop_x = toe_x;
  Spring *sp = arena_alloc(&k.a, sizeof *sp);
  if (!sp) {
    fk_free(&k);
    return hl_error(err, HL_ERR_NOMEM, "synth: out of memory");
  }
  spring_of(h, sp);
  const Spring s = *sp;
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
  /* stance: the foot held where it touched down; planar: heel x, y and pitch by hip, knee,
   * ankle; 3-D: in every axis (roll, heel z and yaw too) by the six joint angles of the leg */
  int c2[6] = {ih, ik, ia, c1[3], ir, c1[4]}, nc2 = is3d ? 6 : 3;
  int cond2[6] = {FK_HEEL_X, FK_HEEL_Y, FK_PITCH, FK_ROLL, FK_HEEL_Z, FK_YAW};
  double qprev[SYNTH_MAX_COORDS];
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
      double sunk[FK_NCOND];
      memcpy(sunk, target, sizeof sunk);
      if (h->ground_k > 0) sunk[FK_HEEL_Y] -= pow(fy / h->ground_k, 2.0 / 3.0);
      if (fk_solve(&k, q, nc2, c2, cond2, sunk)) {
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

/* The optimal control problem of one hop on model mm (the model itself, or a 3-D model with
 * coordinates held) for trial tr; dur the periodic cycle's length. */
static int solve_one(const OsimModel *mm, const SynthHop *h, const SynthSolveOptions *o, double dur, const DataTrial *tr,
                     TrackResult *res, int *muscle, HlError *err) {
  TrackSpec sp;
  int rc;
  rc = track_spec_defaults(&sp, mm, tr, err);
  if (!rc) rc = track_spec_add_muscles(&sp, o->n_samples, err);
  if (!rc && !isnan(o->specific_tension))
    rc = track_spec_strength_by_volume(&sp, o->height, h->mass, o->specific_tension, err);
  if (!rc) {
    if (o->periodic) sp.t0 = 0, sp.t1 = dur; /* exactly one period */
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
  return rc;
}

/* ---- the 3-D participant: coordinates held, a sagittal stage, then the lifted one --------- */
/* the coordinates a 3-D hop moves: the sagittal stage's, then the lifted stage's too */
static const char *const free_sagittal[] = {"pelvis_tilt", "pelvis_tx", "pelvis_ty", "hip_flexion_r", "knee_angle_r", "ankle_angle_r"};
static const char *const free_lifted[] = {"pelvis_list", "pelvis_rotation", "pelvis_tz", "hip_adduction_r", "hip_rotation_r", "subtalar_angle_r"};

/* A solution on fz's model as one on the full model: per-coordinate arrays get every coordinate
 * of fz->full, a held one its value (q, q_ref), speed and acceleration 0 and NAN for its forces
 * (the solve has none: a weld carries them). */
static int expand_result(const SynthFrozen *fz, TrackResult *r, HlError *err) {
  int n = fz->full->ncoords, nr = r->ncoords, nt = r->nt;
  double **arr[] = {&r->q, &r->qd, &r->qdd, &r->q_ref, &r->tau, &r->tau_ref, &r->act, &r->residual, &r->reserve, &r->muscle_moment};
  for (size_t i = 0; i < sizeof arr / sizeof arr[0]; i++) {
    const double *old = *arr[i];
    if (!old) continue;
    double *nw = arena_calloc(&r->arena, (size_t)nt * (size_t)n + 1, sizeof(double));
    if (!nw) return hl_error(err, HL_ERR_NOMEM, "synth: out of memory");
    for (int k = 0; k < nt; k++)
      for (int c = 0; c < n; c++) {
        int rc = fz->reduced_of[c];
        nw[(size_t)k * n + c] = rc >= 0 ? old[(size_t)k * nr + rc] : i == 0 || i == 3 ? fz->q_held[c] : i < 3 ? 0 : NAN;
      }
    *arr[i] = nw;
  }
  double **per[] = {&r->rmse, &r->rmse_tau};
  for (int i = 0; i < 2; i++) {
    const double *old = *per[i];
    if (!old) continue;
    double *nw = arena_calloc(&r->arena, (size_t)n + 1, sizeof(double));
    if (!nw) return hl_error(err, HL_ERR_NOMEM, "synth: out of memory");
    for (int c = 0; c < n; c++) nw[c] = fz->reduced_of[c] >= 0 ? old[fz->reduced_of[c]] : i ? NAN : 0;
    *per[i] = nw;
  }
  r->ncoords = n;
  return 0;
}

/* one stage: the model with every coordinate but those of free_sagittal (and free_lifted when
 * lifted) held at qheld, solved for trial tr, the result expanded to the full model */
static int solve_stage(const OsimModel *m, const SynthHop *h, const SynthSolveOptions *o, double dur, const double *qheld,
                       int lifted, const DataTrial *tr, TrackResult *res, int *muscle, HlError *err) {
  unsigned char fr[SYNTH_MAX_COORDS] = {0};
  for (int s = 0; s < 1 + lifted; s++)
    for (int i = 0; i < 6; i++) {
      const char *nm = s ? free_lifted[i] : free_sagittal[i];
      int c = osim_find_coord(m, nm);
      if (c < 0) return hl_error(err, HL_ERR_INPUT, "%s: the 3-D synthetic hop needs a coordinate '%s'", m->file ? m->file : "model", nm);
      fr[c] = 1;
    }
  SynthFrozen fz;
  int rc = synth_model_freeze(m, fr, qheld, &fz, err);
  if (rc) return rc;
  rc = solve_one(&fz.model, h, o, dur, tr, res, muscle, err);
  if (rc >= 0) {
    int e = expand_result(&fz, res, err);
    if (e) rc = e;
  }
  synth_frozen_free(&fz);
  return rc;
}

/* The 3-D hop: the sagittal stage on the template; with o->lift the lifted stage on the
 * sagittal solution's kinematics (written as dir/template/<name>_sagittal.mot) and the same GRF
 * template. */
static int solve_3d(const OsimModel *m, const SynthHop *h, const SynthSolveOptions *o, double dur, const double *qheld,
                    const DataTrial *tr, const char *dir, const char *name, TrackResult *res, int *muscle, HlError *err) {
  int rc = solve_stage(m, h, o, dur, qheld, 0, tr, res, muscle, err);
  if (rc || !o->lift) return rc;
  /* the sagittal solution as the lifted stage's reference: its mesh points and the cycle's end */
  int n = m->ncoords, nt = res->nt;
  const char **names = calloc((size_t)n + 1, sizeof *names), **units = calloc((size_t)n + 1, sizeof *units);
  for (int c = 0; names && units && c < n; c++) names[c] = m->coords[c].name, units[c] = m->coords[c].motion == OSIM_MOTION_TRANSLATIONAL ? "m" : "rad";
  DataTable *K = names && units ? data_table_new((size_t)nt + 1, (size_t)n, names, units) : NULL;
  if (K) { /* the sagittal coordinates solved, the others the template's (the lifted ones hold
            * the stance foot in every axis there) */
    K->title = "synthetic hop template: the sagittal stage's solution";
    for (int c = 0; c < n; c++) {
      int sag = 0;
      for (int i = 0; i < 6; i++) sag |= !strcmp(m->coords[c].name, free_sagittal[i]);
      long col = sag ? -1 : data_reference_find(tr->angles, m->coords[c].name);
      for (int k = 0; k <= nt; k++) {
        double t = k < nt ? res->t[k] : res->t[0] + dur, v[3] = {0, 0, 0};
        K->time[k] = t;
        if (col >= 0) data_reference_eval(tr->angles, (size_t)col, t, 0, v);
        K->data[(size_t)c * (nt + 1) + k] = col >= 0 ? v[0] : res->q[(size_t)(k % nt) * n + c];
      }
    }
  }
  char kp[1200], gp[1200];
  snprintf(kp, sizeof kp, "%s/template/%s_sagittal.mot", dir, name);
  snprintf(gp, sizeof gp, "%s/template/%s_grf.mot", dir, name);
  HlError de = {0};
  if (!K) rc = hl_error(err, HL_ERR_NOMEM, "synth: out of memory");
  else if (data_table_write(K, kp, 1, &de)) rc = hl_error(err, HL_ERR_IO, "synth: %s", de.msg);
  data_table_free(K);
  free(names), free(units);
  if (rc) return rc;
  int it0 = res->iters[0];
  double cpu0 = res->cpu_s[0];
  track_result_free(res);
  DataTrial *t2 = NULL;
  if (load_hop(name, kp, gp, "none", h->mass, &t2, &de)) return hl_error(err, HL_ERR_INPUT, "synth: %s", de.msg);
  rc = solve_stage(m, h, o, dur, qheld, 1, t2, res, muscle, err);
  data_trial_free(t2);
  if (o->first_stage) o->first_stage->iters = it0, o->first_stage->cpu_s = cpu0;
  return rc;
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
    for (int i = 0; i < m->nmarkers; i++) ns += is_hop_sphere(m, i); /* the hopping foot's */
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
  double qheld[SYNTH_MAX_COORDS];
  for (int c = 0; !rc && c < m->ncoords; c++) qheld[c] = K->data[(size_t)c * K->nrows]; /* the pose at t = 0 (mid-flight) */
  data_table_free(K), data_table_free(G);
  if (rc) return rc;
  DataTrial *tr = NULL;
  if (load_hop(name, kp, gp, "none", h->mass, &tr, &de)) return hl_error(err, HL_ERR_INPUT, "synth: %s", de.msg);
  if (!synth_model_is_3d(m)) rc = solve_one(m, h, o, hh.duration, tr, res, muscle, err);
  else rc = solve_3d(m, h, o, hh.duration, qheld, tr, dir, name, res, muscle, err);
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

/* The 3-D lab's force plates beyond the hopping foot's force and CoP (synth_model_is_3d): per
 * mesh point k the hopping foot's free moment ty[k] about the vertical through its centre of
 * pressure (its spheres' forces act below their centres, r->sphere_force in marker order), and
 * the other foot's sphere centroid x, z (cop_l[2k], [2k+1]): the CoP written for the plate it
 * does not load. */
static int plate_extras(const OsimModel *m, const TrackResult *r, double *ty, double *cop_l, HlError *err) {
  int ns = 0;
  for (int i = 0; i < m->nmarkers; i++) ns += track_is_sphere_marker(m->markers[i].name);
  int forces = ns == r->nspheres && r->sphere_force && r->cop; /* else no free moment (0) */
  Arena a;
  arena_init(&a);
  int *bodies = arena_calloc(&a, (size_t)ns + 1, sizeof(int)), *hop = arena_calloc(&a, (size_t)ns + 1, sizeof(int));
  double *pts = arena_calloc(&a, 3 * (size_t)ns + 1, sizeof(double)), *pos = arena_calloc(&a, 3 * (size_t)ns + 1, sizeof(double));
  if (!bodies || !hop || !pts || !pos) {
    arena_free(&a);
    return hl_error(err, HL_ERR_NOMEM, "synth: out of memory");
  }
  for (int i = 0, s = 0; i < m->nmarkers; i++) {
    if (!track_is_sphere_marker(m->markers[i].name)) continue;
    bodies[s] = m->markers[i].body, hop[s] = is_hop_sphere(m, i);
    memcpy(pts + 3 * s, m->markers[i].location, 3 * sizeof(double));
    s++;
  }
  ModelTree *tree = NULL;
  SxFunc *f = NULL;
  HlError me = {0};
  int rc = 0;
  if (model_tree_new(m, &tree, &me) || !(f = model_station_func_new(tree, ns, bodies, pts, &me))) rc = hl_error(err, HL_ERR_INPUT, "synth: %s", me.msg);
  double *w = rc ? NULL : arena_calloc(&a, sx_func_work(f) + 1, sizeof(double));
  if (!rc && !w) rc = hl_error(err, HL_ERR_NOMEM, "synth: out of memory");
  for (int k = 0; !rc && k < r->nt; k++) {
    stations_eval(f, r->q + (size_t)k * r->ncoords, pos, w);
    double F[3] = {0, 0, 0}, My = 0, lx = 0, lz = 0;
    int nl = 0;
    for (int s = 0; s < ns; s++) {
      const double *p = pos + 3 * s;
      if (!hop[s]) {
        lx += p[0], lz += p[2], nl++;
        continue;
      }
      if (!forces) continue;
      const double *fs = r->sphere_force + (size_t)k * 3 * ns + 3 * s;
      for (int c = 0; c < 3; c++) F[c] += fs[c];
      My += p[2] * fs[0] - p[0] * fs[2];
    }
    double cx = forces ? r->cop[(size_t)k * 3 * r->ngrf] : NAN, cz = forces ? r->cop[(size_t)k * 3 * r->ngrf + 2] : NAN;
    ty[k] = isfinite(cx) && isfinite(cz) ? My - (cz * F[0] - cx * F[2]) : 0;
    cop_l[2 * k] = nl ? lx / nl : 0, cop_l[2 * k + 1] = nl ? lz / nl : 0;
  }
  sx_func_free(f);
  model_tree_free(tree);
  arena_free(&a);
  return rc;
}

/* The lab's marker file dir/<name>.trc (models with markers besides the contact spheres): every
 * such marker where the model puts it at the noise-free IK of the record (hermite_at), nr samples
 * from t0 every dt, plus independent Gaussian noise sigma per coordinate from its own generator
 * (seeded from seed, so that adding markers changes none of the other files). */
static int write_markers(const OsimModel *m, const Src *S, size_t nr, double t0, double dt, unsigned long seed, double sigma,
                         const char *dir, const char *name, HlError *err) {
  int nmk = 0;
  for (int i = 0; i < m->nmarkers; i++) nmk += !track_is_sphere_marker(m->markers[i].name);
  if (!nmk) return 0;
  Arena a;
  arena_init(&a);
  int n = m->ncoords, rc = 0;
  int *bodies = arena_calloc(&a, (size_t)nmk, sizeof(int));
  double *pts = arena_calloc(&a, 3 * (size_t)nmk, sizeof(double)), *pos = arena_calloc(&a, 3 * (size_t)nmk, sizeof(double));
  double *q = arena_calloc(&a, (size_t)n + 1, sizeof(double));
  const char **cn = arena_calloc(&a, 3 * (size_t)nmk, sizeof(char *)), **cu = arena_calloc(&a, 3 * (size_t)nmk, sizeof(char *));
  char *buf = arena_calloc(&a, 3 * (size_t)nmk, 96);
  if (!bodies || !pts || !pos || !q || !cn || !cu || !buf) {
    arena_free(&a);
    return hl_error(err, HL_ERR_NOMEM, "synth: out of memory");
  }
  for (int i = 0, j = 0; i < m->nmarkers; i++) {
    if (track_is_sphere_marker(m->markers[i].name)) continue;
    bodies[j] = m->markers[i].body;
    memcpy(pts + 3 * j, m->markers[i].location, 3 * sizeof(double));
    for (int d = 0; d < 3; d++) {
      snprintf(buf + 96 * (3 * j + d), 96, "%s_%c", m->markers[i].name, "xyz"[d]);
      cn[3 * j + d] = buf + 96 * (3 * j + d), cu[3 * j + d] = "m";
    }
    j++;
  }
  ModelTree *tree = NULL;
  SxFunc *f = NULL;
  HlError me = {0};
  if (model_tree_new(m, &tree, &me) || !(f = model_station_func_new(tree, nmk, bodies, pts, &me))) rc = hl_error(err, HL_ERR_INPUT, "synth: %s", me.msg);
  double *w = rc ? NULL : arena_calloc(&a, sx_func_work(f) + 1, sizeof(double));
  DataTable *T = rc ? NULL : data_table_new(nr, 3 * (size_t)nmk, cn, cu);
  if (!rc && (!w || !T)) rc = hl_error(err, HL_ERR_NOMEM, "synth: out of memory");
  Rng g = {seed * 0x9E3779B97F4A7C15ULL + 7, 0, 0};
  for (size_t i = 0; !rc && i < nr; i++) {
    double t = t0 + (double)i * dt;
    T->time[i] = t;
    for (int c = 0; c < n; c++) q[c] = hermite_at(S, c, t);
    stations_eval(f, q, pos, w);
    for (int c = 0; c < 3 * nmk; c++) T->data[(size_t)c * nr + i] = pos[c] + sigma * rng_normal(&g);
  }
  if (T) T->title = "synthetic markers (hypoload synth)";
  sx_func_free(f);
  model_tree_free(tree);
  arena_free(&a);
  if (rc) {
    data_table_free(T);
    return rc;
  }
  T->digits = SYNTH_3D_DIGITS;
  return write_table(T, dir, name, ".trc", 0, err);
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
  /* 3-D files print 9 significant digits (far below their noise; the planar set's 17 stay, so
   * that its files do not change) */
  int is3d = synth_model_is_3d(m), digits = is3d ? SYNTH_3D_DIGITS : 0;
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
  if (T) T->digits = digits;
  rc = write_table(T, dir, name, ".mot", 1, err);
  /* GRF + support; a 3-D model: both feet's plates, the hopping foot's free moment */
  static const char *gn[19] = {"ground_force_vx", "ground_force_vy", "ground_force_vz", "ground_force_px", "ground_force_py",
                               "ground_force_pz", "ground_torque_x", "ground_torque_y", "ground_torque_z", "bwss_force_vy",
                               "1_ground_force_vx", "1_ground_force_vy", "1_ground_force_vz", "1_ground_force_px", "1_ground_force_py",
                               "1_ground_force_pz", "1_ground_torque_x", "1_ground_torque_y", "1_ground_torque_z"};
  static const char *gu[19] = {"N", "N", "N", "m", "m", "m", "N*m", "N*m", "N*m", "N", "N", "N", "N", "m", "m", "m", "N*m", "N*m", "N*m"};
  double *ty = NULL, *copl = NULL;
  if (!rc && is3d) {
    ty = arena_calloc(&a, (size_t)r->nt + 1, sizeof(double)), copl = arena_calloc(&a, 2 * (size_t)r->nt + 1, sizeof(double));
    rc = ty && copl ? plate_extras(m, r, ty, copl, err) : hl_error(err, HL_ERR_NOMEM, "synth: out of memory");
  }
  if (!rc) {
    T = data_table_new(nr, is3d ? 19 : 10, gn, gu);
    if (T) {
      T->title = "synthetic GRF and BWSS load cell (hypoload synth)";
      for (size_t i = 0; i < nr; i++) {
        double t = t0 + (double)i * nz->dt;
        T->time[i] = t;
        for (int c = 0; c < 3; c++) T->data[(size_t)c * nr + i] = lerp_at(&S, r->grf, 3 * r->ngrf, c, t) + nz->force * rng_normal(&g);
        for (int c = 0; c < 3; c++) { /* the solution's CoP where it has one (stance_lock), else the template's */
          double cp = r->cop && (c == 0 || (is3d && c == 2)) ? lerp_at(&S, r->cop, 3 * r->ngrf, c, t) : cop[c];
          T->data[(size_t)(3 + c) * nr + i] = (isfinite(cp) ? cp : cop[c]) + (c == 1 ? 0 : nz->cop * rng_normal(&g));
        }
        T->data[9 * nr + i] = support + nz->force * rng_normal(&g);
        if (!is3d) continue;
        T->data[7 * nr + i] = lerp_at(&S, ty, 1, 0, t);
        for (int c = 0; c < 3; c++) T->data[(size_t)(10 + c) * nr + i] = nz->force * rng_normal(&g);
        for (int c = 0; c < 2; c++) T->data[(size_t)(13 + 2 * c) * nr + i] = lerp_at(&S, copl, 2, c, t) + nz->cop * rng_normal(&g);
      }
    }
    if (T) T->digits = digits;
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
    if (T) T->digits = digits;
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
    if (!rc && T) T->digits = digits;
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
    for (int i = 0; i < n; i++) { /* the solution's own net generalized forces (no noise); a
                                     * coordinate held by the 3-D solve has none */
      if (isnan(r->tau[i])) continue;
      int tr = m->coords[i].motion == OSIM_MOTION_TRANSLATIONAL;
      snprintf(buf + 96 * c, 96, "%s_%s", m->coords[i].name, tr ? "force" : "moment");
      nmv[c] = buf + 96 * c, un[c] = tr ? "N" : "N*m";
      c++;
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
        for (int q = 0; q < n; q++)
          if (!isnan(r->tau[q])) T->data[cc++ * nt + i] = r->tau[k * (size_t)n + (size_t)q];
      }
    }
    if (T) T->digits = digits;
    rc = write_table(T, dir, name, "_truth.sto", 0, err);
  }
  if (!rc) rc = write_markers(m, &S, nr, t0, nz->dt, nz->seed, nz->marker, dir, name, err);
  arena_free(&a);
  return rc;
}
