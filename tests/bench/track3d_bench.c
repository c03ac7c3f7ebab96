/* track3d_bench.c: times one tracking solve at a given model scale for docs/PERFORMANCE.md
 * "Tracking at 3-D scale" (make bench-track3d): NLP construction, iterations, CPU per
 * iteration, IPOPT's own split of its time (NLP evaluations, linear solver) and peak memory.
 * Usage (from the project root):
 *   track3d_bench CASE [T0 T1 [N [SAMPLES]]]
 * CASE hopper2d  the bundled planar model (6 coordinates, 15 muscles, 6 contact spheres) on the
 *                synthetic 0.5 s bounce of make bench-track (T0 T1 ignored);
 *      case01    oracle case 01, gait10dof18musc (10 coordinates, 18 muscles), GRF applied
 *                from its ExternalLoads file, lab inverse dynamics tracked;
 *      case03    oracle case 03, gait2392 (23 coordinates, 92 muscles), GRF from
 *                foot_floor_loads.xml; the lab's inverse dynamics tracked when CASE03_ID names
 *                its file (`hypoload id ... --filter 6`, as make validate-gait3d makes it; the
 *                bench script does), else none;
 *      hop3d     the bundled 3-D model fullbody3d (37 coordinates, 80 muscles, the paper's 12
 *                contact spheres, track_spec_foot_layout) hopping on the right leg: the planar
 *                synthetic hop studies/hopping_hypogravity/data/hop_1g_01 (HOP3D_TRIAL names
 *                another, e.g. hop_0.17g_01) mapped onto its pelvis and right-leg sagittal
 *                coordinates (hop3d_trial below), the left leg tucked; T0 T1 ignored, the
 *                window is the hop trial's crop, as a study's. With HOP3D_LAB=PREFIX the lab
 *                files of a 3-D hop of fullbody3d instead (PREFIX.mot, PREFIX_grf.mot with both
 *                feet, PREFIX_bwss.sto, the support force on the pelvis as the default study
 *                applies it, and PREFIX_id.sto, the lab's inverse dynamics, tracked).
 * T0 T1: window in s; 0 0 = one gait cycle (right touchdown to the next). N mesh intervals (50);
 * SAMPLES surrogate fitting poses (5000, a study's default). The oracle is read from
 * $HYPOLOAD_ORACLE (default ../shared/oracle); without it the program says so and exits 77.
 * Environment: TRACK_PRINT (IPOPT print level on stdout), TRACK_MAXITER, TRACK_IPOPT="k=v ...",
 * TRACK_LBFGS=1 (IPOPT's limited-memory Hessian, the cowburn2024 protocol's, instead of the exact),
 * TRACK_W1 (the pelvis translations' weight w1; validate-gait3d's study sets w2 = 1),
 * TRACK_ACC_WEIGHT (a factor on the accelerations term, 1; for experiments on the Hessian).
 * Output: readable lines, then one machine-readable line starting "track3d ". */
#define _GNU_SOURCE
#include <link.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "hypoload/track.h"
#include "../validation/track_hopper.h"

static double wall_now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static double cpu_now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

/* the BLAS this process loaded: the path of the first object named like libblas or openblas */
static int find_blas(struct dl_phdr_info *info, size_t size, void *data) {
  (void)size;
  char *out = data;
  const char *n = info->dlpi_name;
  if (!out[0] && n && (strstr(n, "libblas") || strstr(n, "openblas") || strstr(n, "blis"))) snprintf(out, 512, "%s", n);
  return 0;
}

static const char *blas_label(const char *path) {
  if (strstr(path, "openblas")) return "openblas";
  if (strstr(path, "blis")) return "blis";
  return "reference";
}

/* The value of IPOPT's timing statistic `name` (user + sys CPU seconds) in its output file, or
 * NAN: lines "name.....: 1.234 (sys: 0.010 wall: 1.250)". */
static double ipopt_timing(const char *file, const char *name) {
  FILE *f = fopen(file, "r");
  if (!f) return NAN;
  char line[512];
  double v = NAN;
  size_t n = strlen(name);
  while (fgets(line, sizeof line, f)) {
    const char *p = line;
    while (*p == ' ') p++;
    if (strncmp(p, name, n) || p[n] != '.') continue;
    const char *c = strchr(p, ':');
    double u, s;
    if (c && sscanf(c + 1, " %lf (sys: %lf", &u, &s) == 2) v = u + s;
  }
  fclose(f);
  return v;
}

static char oracle_path[16][4096];
static int oracle_next;
static const char *oracle(const char *rel) {
  const char *d = getenv("HYPOLOAD_ORACLE");
  char *b = oracle_path[oracle_next++ % 16];
  snprintf(b, sizeof oracle_path[0], "%s/%s", d && *d ? d : "../shared/oracle", rel);
  return b;
}

/* Ground positions (3 each) at pose q of the model's markers named contact_sphere*_<side>
 * (the spheres' centres, docs/TRACKING.md) and, last, of body `body`'s origin; returns how many
 * spheres, or -1. */
static int foot_points(const OsimModel *m, const ModelTree *tree, int body, char side, const double *q, double *pos) {
  int bodies[17], ns = 0;
  double pts[51] = {0};
  HlError me;
  for (int i = 0; i < m->nmarkers && ns < 16; i++) {
    const char *nm = m->markers[i].name;
    size_t l = strlen(nm);
    if (strncmp(nm, "contact_sphere", 14) || l < 2 || nm[l - 2] != '_' || nm[l - 1] != side) continue;
    bodies[ns] = m->markers[i].body;
    memcpy(pts + 3 * ns, m->markers[i].location, sizeof(double) * 3);
    ns++;
  }
  bodies[ns] = body;
  double qd[64] = {0}, vel[51], acc[51], w[16384];
  SxFunc *st = model_station_func_new(tree, ns + 1, bodies, pts, &me);
  if (!st || sx_func_work(st) > 16384 || m->ncoords > 64) return sx_func_free(st), -1;
  const double *in[3];
  in[sx_func_in_index(st, "q")] = q, in[sx_func_in_index(st, "qd")] = qd, in[sx_func_in_index(st, "qdd")] = qd;
  double *o[3];
  o[sx_func_out_index(st, "pos")] = pos, o[sx_func_out_index(st, "vel")] = vel, o[sx_func_out_index(st, "acc")] = acc;
  sx_func_eval(st, in, o, w);
  sx_func_free(st);
  return ns;
}

static double lowest(const double *pos, int ns) {
  double y = INFINITY;
  for (int i = 0; i < ns; i++) y = fmin(y, pos[3 * i + 1]);
  return y;
}

/* A 3-D hop for the bundled fullbody3d model made from a planar synthetic hop of hopper2d (kin,
 * grf: its .mot files; hop: hopper2d). At each of 201 times of the hop trial's cropped span:
 * fullbody3d's default pose with pelvis_tilt, hip_flexion_r, knee_angle_r, ankle_angle_r from the
 * hop, the left leg tucked (hip 45 deg, knee 100 deg flexed: its spheres clear the ground), and
 * pelvis_ty moved so that the lowest right contact sphere (markers contact_sphere*_r) is as high
 * as hopper2d's lowest one (the same depth in the ground), pelvis_tx so that calcn_r's origin
 * moves forward as hopper2d's does from its default pose. The right foot's GRF is the hop's
 * in body weights (times fullbody3d's weight). Pipeline "none" (the hop's own pipeline already
 * smoothed it). Returns 0 or -1 with a message on stderr. */
static int hop3d_trial(const OsimModel *full, const char *hop_model, const char *kin, const char *grf, DataTrial *tr) {
  memset(tr, 0, sizeof *tr);
  OsimModel *hm = NULL;
  DataTrial *ht = NULL;
  ModelTree *tf = NULL, *th = NULL;
  DataTable *kt = NULL, *gt = NULL;
  HlError e = {0};
  int rc = -1, n = full->ncoords, nh;
  if (osim_read_file(hop_model, &hm, &e)) goto out;
  nh = hm->ncoords;
  DataTrialSpec ds;
  data_trial_spec_defaults(&ds);
  ds.name = "hop3d", ds.kinematics = kin, ds.grf = grf, ds.body_mass = osim_total_mass(hm);
  if (data_trial_load(&ds, &ht, &e) || model_tree_new(full, &tf, &e) || model_tree_new(hm, &th, &e)) goto out;
  int cf = osim_find_body(full, "calcn_r"), ch = osim_find_body(hm, "calcn_r");
  int tx = osim_find_coord(full, "pelvis_tx"), ty = osim_find_coord(full, "pelvis_ty");
  const char *mapped[] = {"pelvis_tilt", "hip_flexion_r", "knee_angle_r", "ankle_angle_r"};
  int fi[4], hi[4];
  long hc[64];
  for (int k = 0; k < 4; k++) fi[k] = osim_find_coord(full, mapped[k]), hi[k] = osim_find_coord(hm, mapped[k]);
  if (n > 64 || nh > 64 || cf < 0 || ch < 0 || tx < 0 || ty < 0 || fi[0] < 0 || fi[1] < 0 || fi[2] < 0 || fi[3] < 0 ||
      hi[0] < 0 || hi[1] < 0 || hi[2] < 0 || hi[3] < 0) {
    snprintf(e.msg, sizeof e.msg, "hop3d: a model lacks calcn_r, pelvis_tx/ty or a mapped coordinate");
    goto out;
  }
  for (int c = 0; c < nh; c++) hc[c] = data_reference_find(ht->angles, hm->coords[c].name);
  double qf[64], qh[64], pf0[51], ph0[51], pf[51], ph[51], pl[51], clear = INFINITY;
  for (int c = 0; c < n; c++) qf[c] = full->coords[c].default_value;
  for (int c = 0; c < nh; c++) qh[c] = hm->coords[c].default_value;
  int nsf = foot_points(full, tf, cf, 'r', qf, pf0), nsh = foot_points(hm, th, ch, 'r', qh, ph0);
  if (nsf < 1 || nsh < 1) {
    snprintf(e.msg, sizeof e.msg, "hop3d: a model has no contact_sphere*_r markers");
    goto out;
  }
  const int nrows = 201;
  const char *names[64], *units[64];
  for (int c = 0; c < n; c++)
    names[c] = full->coords[c].name, units[c] = full->coords[c].motion == OSIM_MOTION_TRANSLATIONAL ? "m" : "rad";
  const char *gn[3] = {"ground_force_vx", "ground_force_vy", "ground_force_vz"}, *gu[3] = {"N", "N", "N"};
  long gc[3];
  for (int a = 0; a < 3; a++) gc[a] = data_reference_find(ht->grf, gn[a]);
  if (gc[0] < 0 || gc[1] < 0 || gc[2] < 0) {
    snprintf(e.msg, sizeof e.msg, "hop3d: %s has no ground_force_vx/vy/vz", grf);
    goto out;
  }
  if (!(kt = data_table_new(nrows, (size_t)n, names, units)) || !(gt = data_table_new(nrows, 3, gn, gu))) goto out;
  double bw = 9.81 * osim_total_mass(full), t0 = ht->angles->t0, t1 = ht->angles->t1;
  int lhip = osim_find_coord(full, "hip_flexion_l"), lknee = osim_find_coord(full, "knee_angle_l");
  for (int i = 0; i < nrows; i++) {
    double t = t0 + (t1 - t0) * i / (nrows - 1), v[3];
    for (int c = 0; c < nh; c++)
      if (hc[c] >= 0) data_reference_eval(ht->angles, (size_t)hc[c], t, 0, v), qh[c] = v[0];
    for (int c = 0; c < n; c++) qf[c] = full->coords[c].default_value;
    if (lhip >= 0) qf[lhip] = 45 * M_PI / 180;
    if (lknee >= 0) qf[lknee] = 100 * M_PI / 180;
    for (int k = 0; k < 4; k++) qf[fi[k]] = qh[hi[k]];
    if (foot_points(hm, th, ch, 'r', qh, ph) != nsh || foot_points(full, tf, cf, 'r', qf, pf) != nsf) goto out;
    qf[tx] += (ph[3 * nsh] - ph0[3 * nsh]) - (pf[3 * nsf] - pf0[3 * nsf]);
    qf[ty] += lowest(ph, nsh) - lowest(pf, nsf);
    int nl = foot_points(full, tf, cf, 'l', qf, pl);
    if (nl > 0) clear = fmin(clear, lowest(pl, nl));
    kt->time[i] = gt->time[i] = t;
    for (int c = 0; c < n; c++) data_table_col(kt, (size_t)c)[i] = qf[c];
    for (int a = 0; a < 3; a++) {
      data_reference_eval(ht->grf, (size_t)gc[a], t, 0, v);
      int inbw = strcmp(ht->grf->units[gc[a]], "BW") == 0;
      data_table_col(gt, (size_t)a)[i] = inbw ? v[0] * bw : v[0] * bw / ht->body_weight;
    }
  }
  DataPipeline pipe;
  data_pipeline_named("none", &pipe);
  pipe.normalise_forces = 0;
  tr->name = "hop3d", tr->body_weight = bw;
  if (data_reference_build(kt, NULL, 0, DATA_ROLE_KINEMATICS, &pipe, bw, &tr->angles, &e) ||
      data_reference_build(gt, NULL, 0, DATA_ROLE_FORCES, &pipe, bw, &tr->grf, &e))
    goto out;
  printf("hop3d trial: %s mapped onto %s; the tucked left foot's spheres' centres at least %.3f m above "
         "the ground\n", kin, full->file, clear);
  rc = 0;
out:
  if (rc) fprintf(stderr, "hop3d: %s\n", e.msg[0] ? e.msg : "could not build the trial");
  data_table_free(kt);
  data_table_free(gt);
  model_tree_free(tf);
  model_tree_free(th);
  data_trial_free(ht);
  osim_free(hm);
  return rc;
}

int main(int argc, char **argv) {
  if (argc < 2) {
    fprintf(stderr, "usage: track3d_bench hopper2d|case01|case03|hop3d [T0 T1 [N [SAMPLES]]]\n");
    return 2;
  }
  const char *cs = argv[1];
  double t0 = argc > 3 ? atof(argv[2]) : 0, t1 = argc > 3 ? atof(argv[3]) : 0;
  int N = argc > 4 ? atoi(argv[4]) : 50, samples = argc > 5 ? atoi(argv[5]) : 5000;
  int hopper = strcmp(cs, "hopper2d") == 0, hop3d = strcmp(cs, "hop3d") == 0;
  char hopkin[512], hopgrf[512], hopsup[512], hopid[512];
  const char *lab = hop3d && getenv("HOP3D_LAB") && *getenv("HOP3D_LAB") ? getenv("HOP3D_LAB") : NULL, *support = NULL;
  const char *model, *kin = NULL, *grf = NULL, *loads = NULL, *moments = NULL;
  if (hopper) {
    model = "stdlib/models/hopper2d.osim";
  } else if (hop3d) {
    const char *h = getenv("HOP3D_TRIAL") && *getenv("HOP3D_TRIAL") ? getenv("HOP3D_TRIAL") : "hop_1g_01";
    model = "stdlib/models/fullbody3d.osim";
    snprintf(hopkin, sizeof hopkin, "studies/hopping_hypogravity/data/%s.mot", h);
    snprintf(hopgrf, sizeof hopgrf, "studies/hopping_hypogravity/data/%s_grf.mot", h);
    if (lab) {
      snprintf(hopkin, sizeof hopkin, "%s.mot", lab), snprintf(hopgrf, sizeof hopgrf, "%s_grf.mot", lab);
      snprintf(hopsup, sizeof hopsup, "%s_bwss.sto", lab), snprintf(hopid, sizeof hopid, "%s_id.sto", lab);
      kin = hopkin, grf = hopgrf, support = hopsup, moments = hopid;
    }
  } else if (strcmp(cs, "case01") == 0) {
    model = oracle("01_gait10dof18musc_walk/model/subject01.osim");
    kin = oracle("01_gait10dof18musc_walk/reference/IK/subject01_walk_IK.mot");
    grf = oracle("01_gait10dof18musc_walk/input/subject01_walk_grf.mot");
    loads = oracle("01_gait10dof18musc_walk/input/subject01_walk_grf.xml");
    moments = oracle("01_gait10dof18musc_walk/reference/ID/subject01_walk_ID.sto");
  } else if (strcmp(cs, "case03") == 0) {
    model = oracle("03_joint_reaction_gait2392/model/subject01_simbody_adjusted_StaticOp.osim");
    kin = oracle("03_joint_reaction_gait2392/input/subject01_walk1_Kinematics.sto");
    grf = oracle("03_joint_reaction_gait2392/input/subject01_walk1_grf.mot");
    loads = oracle("03_joint_reaction_gait2392/input/foot_floor_loads.xml");
    if (getenv("CASE03_ID") && *getenv("CASE03_ID")) moments = getenv("CASE03_ID");
  } else {
    fprintf(stderr, "track3d_bench: unknown case '%s' (expected hopper2d, case01, case03 or hop3d)\n", cs);
    return 2;
  }
  struct stat st;
  if (!hopper && !hop3d && stat(model, &st) != 0) {
    printf("SKIP: %s: the OpenSim oracle data are absent (set HYPOLOAD_ORACLE)\n", cs);
    return 77;
  }
  char blas[512] = "";
  dl_iterate_phdr(find_blas, blas);
  double w0 = wall_now(), c0 = cpu_now();
  OsimModel *m = NULL;
  HlError e = {0};
  if (osim_read_file(model, &m, &e)) {
    fprintf(stderr, "%s\n", e.msg);
    return 1;
  }
  DataTrial htr, *tr = NULL;
  OsimExternalLoads *L = NULL;
  if (hopper) {
    if (hopper_trial(m, 0.5, 101, 0.25, 0.01, 0, &htr)) {
      fprintf(stderr, "track3d_bench: synthetic trial failed\n");
      return 1;
    }
    tr = &htr;
  } else if (hop3d && !lab) {
    if (hop3d_trial(m, "stdlib/models/hopper2d.osim", hopkin, hopgrf, &htr)) return 1;
    tr = &htr;
  } else {
    DataTrialSpec ds;
    data_trial_spec_defaults(&ds);
    ds.name = cs, ds.kinematics = kin, ds.grf = grf, ds.moments = moments, ds.support = support;
    ds.body_mass = osim_total_mass(m);
    if (!lab) ds.crop = t1 > t0 ? (DataCrop){.kind = DATA_CROP_NONE} : data_crop_td_to_td(0, 0);
    if (data_trial_load(&ds, &tr, &e) || (loads && osim_loads_read_file(loads, &L, &e))) {
      fprintf(stderr, "%s\n", e.msg);
      return 1;
    }
  }
  TrackSpec s;
  if (track_spec_defaults(&s, m, tr, &e) || (L && track_spec_set_loads(&s, L, &e)) || (hop3d && track_spec_foot_layout(&s, &e) < 0)) {
    fprintf(stderr, "%s\n", e.msg);
    return 1;
  }
  if (lab && tr->support) s.support_body = osim_find_body(m, "pelvis");
  if (t1 > t0 && !hop3d) s.t0 = t0, s.t1 = t1;
  else if (!hopper && !hop3d) s.t0 = tr->summary.analysis0, s.t1 = tr->summary.analysis1;
  double load_s = wall_now() - w0, load_cpu = cpu_now() - c0;
  w0 = wall_now(), c0 = cpu_now();
  if (m->nmuscles > 0 && track_spec_add_muscles(&s, samples, &e)) {
    fprintf(stderr, "%s\n", e.msg);
    return 1;
  }
  double fit_s = wall_now() - w0, fit_cpu = cpu_now() - c0;
  s.solver.N = N, s.solver.guesses = TRACK_GUESS_DATA, s.solver.codegen = 0;
  s.solver.print_level = getenv("TRACK_PRINT") ? atoi(getenv("TRACK_PRINT")) : 0;
  if (getenv("TRACK_MAXITER")) s.solver.max_iter = atoi(getenv("TRACK_MAXITER"));
  if (getenv("TRACK_LBFGS")) s.solver.lbfgs = atoi(getenv("TRACK_LBFGS"));
  if (getenv("TRACK_W1")) s.w1 = atof(getenv("TRACK_W1"));
  if (getenv("TRACK_ACC_WEIGHT")) s.acc_weight = atof(getenv("TRACK_ACC_WEIGHT"));
  /* NLP construction: graphs, derivatives, transcription, data at every point (timed alone) */
  TrackProblem *TP = NULL;
  w0 = wall_now(), c0 = cpu_now();
  if (track_problem_new(&s, &TP, &e)) {
    fprintf(stderr, "%s\n", e.msg);
    return 1;
  }
  double build_s = wall_now() - w0, build_cpu = cpu_now() - c0;
  NlpProblem *P = ocp_nlp(track_problem_ocp(TP));
  int nv = nlp_n(P), nc = nlp_m(P), jnz = nlp_jac_nnz(P), hnz = nlp_hess_nnz(P);
  track_problem_free(TP);
  /* IPOPT's own timing split goes to a file of its output */
  char ofile[64];
  snprintf(ofile, sizeof ofile, "/tmp/track3d_bench.%ld.txt", (long)getpid());
  NlpOption xo[40] = {{"output_file", ofile}, {"file_print_level", "5"}, {"print_timing_statistics", "yes"}};
  int nxo = 3;
  char xbuf[1024] = "";
  if (getenv("TRACK_IPOPT")) snprintf(xbuf, sizeof xbuf, "%s", getenv("TRACK_IPOPT"));
  for (char *tok = strtok(xbuf, " "); tok && nxo < 40; tok = strtok(NULL, " ")) {
    char *eq = strchr(tok, '=');
    if (!eq) continue;
    *eq = 0;
    xo[nxo++] = (NlpOption){tok, eq + 1};
  }
  s.solver.ipopt_options = xo, s.solver.n_ipopt_options = nxo;
  TrackResult r;
  int rc = track_solve(&s, &r, &e);
  if (rc < 0) {
    fprintf(stderr, "%s\n", e.msg);
    return 3;
  }
  /* IPOPT 3.11 times MUMPS's factorizations inside the augmented-system solves, not alone */
  double lin = ipopt_timing(ofile, "StdAugSystemSolverMultiSolve"), sym = ipopt_timing(ofile, "LinearSystemSymbolicFactorization");
  double back = ipopt_timing(ofile, "LinearSystemBackSolve"), fev = ipopt_timing(ofile, "Function Evaluations");
  unlink(ofile);
  struct rusage ru;
  getrusage(RUSAGE_SELF, &ru);
  double rss_mb = ru.ru_maxrss / 1024.0; /* ru_maxrss is in KiB on Linux */
  int it = r.iters[0];
  double cpu = r.cpu_s[0], ev = r.eval_cpu_s[0];
  if (isnan(lin)) lin = 0;
  printf("%s: %d coordinates, %d muscles, %d spheres, window [%.3f, %.3f] s, N = %d, %s Hessian, ID %s, w1 %g; BLAS %s\n", cs, m->ncoords, s.muscles.n,
         s.contact.nspheres * (s.grf_mode == TRACK_GRF_CONTACT), s.t0, s.t1, N, s.solver.lbfgs ? "limited-memory" : "exact", moments ? "tracked" : "not tracked", s.w1, blas[0] ? blas : "(none loaded)");
  printf("NLP %d variables, %d constraints, Jacobian %d, Hessian (lower) %d nonzeros\n", nv, nc, jnz, hnz);
  printf("load %.2f s (%.2f CPU); surrogates %.2f s (%.2f CPU); NLP construction %.2f s (%.2f CPU)\n", load_s, load_cpu, fit_s,
         fit_cpu, build_s, build_cpu);
  printf("solve: %d iterations, %.2f s CPU (%.4f s/iter), %.2f s wall; NLP evaluations %.2f s CPU (%.0f%%; IPOPT's "
         "count %.2f s), linear solver (MUMPS: symbolic %.2f, factorizations and solves) %.2f s CPU (%.0f%%; back-solves "
         "alone %.2f), rest of IPOPT %.2f s\n",
         it, cpu, it ? cpu / it : 0, r.solve_s[0], ev, cpu > 0 ? 100 * ev / cpu : 0, fev, sym, lin, cpu > 0 ? 100 * lin / cpu : 0,
         back, cpu - ev - lin);
  printf("peak memory (maxrss) %.0f MB\n", rss_mb);
  printf("%.300s\n", r.message);
  printf("track3d case=%s blas=%s hessian=%s id=%d ncoords=%d nmuscles=%d N=%d vars=%d cons=%d jac_nnz=%d hess_nnz=%d iters=%d status=%d "
         "cost=%.10g cpu_s=%.3f s_per_iter=%.4f eval_cpu_s=%.3f linsolve_cpu_s=%.3f build_s=%.3f fit_s=%.3f maxrss_mb=%.0f\n",
         cs, blas_label(blas), s.solver.lbfgs ? "lbfgs" : "exact", moments != NULL, m->ncoords, s.muscles.n, N, nv, nc, jnz, hnz, it, r.nlp_status[0], r.obj[0], cpu, it ? cpu / it : 0, ev,
         lin, build_s, fit_s, rss_mb);
  track_result_free(&r);
  track_spec_free(&s);
  if (hopper || hop3d) hopper_trial_free(&htr);
  else data_trial_free(tr);
  osim_loads_free(L);
  osim_free(m);
  return rc ? 4 : 0;
}
