/* test_track.c: the tracking OCP on oracle case 01 (gait10dof18musc walking), short windows
 * and coarse meshes: torque-driven and muscle-driven solves, dynamic consistency of the
 * result, plan mapping and bad input. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>
#include <sys/stat.h>
#include <unistd.h>
#include "hypoload/results.h"
#include "oracle_dir.h"

#include "hypoload/muscle.h"
#include "hypoload/track.h"

#define CASE "01_gait10dof18musc_walk/"

typedef struct {
  OsimModel *m;
  DataTrial *tr;
  TrackSpec s;
} Fix;

static int setup(void **state) {
  static Fix f;
  memset(&f, 0, sizeof f);
  HlError oe;
  if (osim_read_file(oracle_file(CASE "model/subject01.osim"), &f.m, &oe)) return -1;
  DataTrialSpec ds;
  data_trial_spec_defaults(&ds);
  ds.kinematics = oracle_file(CASE "reference/IK/subject01_walk_IK.mot");
  ds.grf = oracle_file(CASE "input/subject01_walk_grf.mot");
  ds.moments = oracle_file(CASE "reference/ID/subject01_walk_ID.sto");
  ds.body_mass = osim_total_mass(f.m);
  HlError de;
  if (data_trial_load(&ds, &f.tr, &de)) return -1;
  *state = &f;
  return 0;
}

static int teardown(void **state) {
  Fix *f = *state;
  data_trial_free(f->tr);
  osim_free(f->m);
  return 0;
}

static int coord(const OsimModel *m, const char *name) { return osim_find_coord(m, name); }
static int coord_is_trans(const OsimModel *m, int c) { return m->coords[c].motion == OSIM_MOTION_TRANSLATIONAL; }

static void test_defaults(void **state) {
  Fix *f = *state;
  TrackSpec s;
  HlError err = {0};
  assert_int_equal(track_spec_defaults(&s, f->m, f->tr, &err), 0);
  assert_int_equal(s.role[coord(f->m, "pelvis_tx")], TRACK_UNACTUATED);
  assert_int_equal(s.role[coord(f->m, "pelvis_tilt")], TRACK_UNACTUATED);
  assert_int_equal(s.role[coord(f->m, "knee_angle_r")], TRACK_MUSCLE);
  assert_int_equal(s.role[coord(f->m, "ankle_angle_l")], TRACK_MUSCLE);
  assert_int_equal(s.role[coord(f->m, "lumbar_extension")], TRACK_TORQUE);
  assert_int_equal(s.ngrf, 2);
  assert_int_equal(s.grf[0].body, osim_find_body(f->m, "calcn_r"));
  assert_int_equal(s.grf[1].body, osim_find_body(f->m, "calcn_l"));
  assert_int_equal(s.solver.N, 50);
  assert_int_equal(s.solver.degree, 3);
  assert_true(fabs(s.s_rot - 0.03490658504) < 1e-10);
  track_spec_free(&s);
}

/* Checks that hold for any solved tracking result. */
static void check_consistent(const TrackResult *r, const OsimModel *m) {
  assert_true(r->max_residual < 1e-2);
  /* the N mesh points k = 0..N-1, not the window's end (no path constraint holds there) */
  assert_int_equal(r->nt, r->N);
  for (int k = 0; k + 1 < r->nt; k++) assert_true(r->t[k + 1] > r->t[k]);
  for (int c = 0; c < r->ncoords; c++) {
    int tr = m->coords[c].motion == OSIM_MOTION_TRANSLATIONAL;
    for (int k = 0; k < r->nt; k++) {
      double res = r->tau[k * r->ncoords + c] - r->act[k * r->ncoords + c];
      assert_true(fabs(res) < 1e-2);
      if (strncmp(m->coords[c].name, "pelvis", 6) == 0) assert_true(fabs(r->tau[k * r->ncoords + c]) < 1e-2);
    }
    assert_true(r->rmse[c] < (tr ? 0.02 : 2 * M_PI / 180));
  }
}

static int term_index(const TrackResult *r, const char *name) {
  for (int i = 0; i < r->nterms; i++)
    if (strcmp(r->term_name[i], name) == 0) return i;
  return -1;
}

/* The built-in cost's ten terms, every one >= 0, add up to the kept solve's objective. */
static void check_builtin_terms(const TrackResult *r) {
  static const char *const want[] = {"effort", "rotations", "translations", "grf", "moments", "accelerations",
                                     "tendon_force_rates", "activation_rates", "reserves", "torque_activation"};
  assert_int_equal(r->nterms, 10);
  double sum = 0, total = r->obj[r->guess];
  for (int i = 0; i < 10; i++) {
    assert_string_equal(r->term_name[i], want[i]);
    assert_true(r->term[i] >= 0);
    sum += r->term[i];
  }
  print_message("objective %.15g, sum of terms %.15g (rel. diff %.2e)\n", total, sum, fabs(sum - total) / fabs(total));
  assert_true(fabs(sum - total) <= 1e-9 * fabs(total));
}

static void test_torque_driven(void **state) {
  Fix *f = *state;
  TrackSpec s;
  HlError err = {0};
  assert_int_equal(track_spec_defaults(&s, f->m, f->tr, &err), 0);
  s.t0 = 0.60, s.t1 = 0.80, s.solver.N = 6;
  TrackResult r;
  int rc = track_solve(&s, &r, &err);
  if (rc) print_message("%s %s\n", err.msg, r.message);
  assert_int_equal(rc, 0);
  assert_int_equal(r.nmuscles, 0);
  assert_int_equal(r.nt, 6);
  assert_true(fabs(r.t[0] - 0.60) < 1e-12 && fabs(r.t[5] - (0.80 - 0.20 / 6)) < 1e-12); /* t1 is not a row */
  check_consistent(&r, f->m);
  check_builtin_terms(&r);
  /* no muscles: their terms are 0; tracking, accelerations and the actuators cost something */
  assert_true(r.term[term_index(&r, "effort")] == 0 && r.term[term_index(&r, "reserves")] == 0);
  assert_true(r.term[term_index(&r, "rotations")] > 0 && r.term[term_index(&r, "grf")] > 0);
  assert_true(r.term[term_index(&r, "torque_activation")] > 0 && r.term[term_index(&r, "accelerations")] > 0);
  /* the measured data are not dynamically consistent (OpenSim's ID leaves a pelvis_tx residual
   * of tens of N): the solution must have removed it */
  int ptx = coord(f->m, "pelvis_tx");
  double rms = 0;
  for (int k = 0; k < r.nt; k++) rms += r.tau_ref[k * r.ncoords + ptx] * r.tau_ref[k * r.ncoords + ptx] / r.nt;
  assert_true(sqrt(rms) > 5);
  /* both guesses were solved and reach the same optimum */
  assert_false(isnan(r.obj[0]) || isnan(r.obj[1]));
  assert_true(fabs(r.obj[0] - r.obj[1]) < 1e-3 * fabs(r.obj[0]) + 1e-6);
  assert_int_equal(track_result_hicks(&r, f->m), 0);
  track_result_free(&r);
  track_spec_free(&s);
}

static void test_muscle_driven(void **state) {
  Fix *f = *state;
  TrackSpec s;
  HlError err = {0};
  assert_int_equal(track_spec_defaults(&s, f->m, f->tr, &err), 0);
  s.t0 = 0.60, s.t1 = 0.80, s.solver.N = 5, s.solver.guesses = TRACK_GUESS_DATA;
  assert_int_equal(track_spec_add_muscles(&s, 400, &err), 0);
  assert_int_equal(s.muscles.n, 18);
  double sum = 0;
  for (int j = 0; j < s.muscles.n; j++) sum += s.muscles.effort_w[j];
  assert_true(fabs(sum - 100) < 1e-9);
  TrackResult r;
  int rc = track_solve(&s, &r, &err);
  if (rc) print_message("%s %s\n", err.msg, r.message);
  assert_int_equal(rc, 0);
  assert_int_equal(r.nmuscles, 18);
  check_consistent(&r, f->m);
  check_builtin_terms(&r);
  assert_true(r.term[term_index(&r, "effort")] > 0 && r.term[term_index(&r, "reserves")] > 0);
  assert_true(r.term[term_index(&r, "activation_rates")] > 0 && r.term[term_index(&r, "tendon_force_rates")] > 0);
  for (int k = 0; k < r.nt * r.nmuscles; k++) {
    assert_true(r.a[k] >= -1e-6 && r.a[k] <= 1 + 1e-6);
    assert_true(r.f_tendon[k] >= -1e-3);
  }
  /* muscles carry the joint moments, reserves stay small (the paper's rule, 5 N m) */
  for (int k = 0; k < r.nt * r.ncoords; k++) assert_true(fabs(r.reserve[k]) < 5);
  int knee = coord(f->m, "knee_angle_r");
  double mm = 0;
  for (int k = 0; k < r.nt; k++) mm = fmax(mm, fabs(r.muscle_moment[k * r.ncoords + knee]));
  assert_true(mm > 10);
  /* the joint reactions in JointReaction's layout (oracle case 03's header: fx..mz, px..pz per
   * joint, loads on the child in ground), with the point where the moment is taken */
  char dir[128], path[256];
  snprintf(dir, sizeof dir, "/tmp/test_track_jr_%ld", (long)getpid());
  assert_int_equal(mkdir(dir, 0700), 0);
  assert_int_equal(track_write_opensim(&s, &r, dir, &err), 0);
  snprintf(path, sizeof path, "%s/joint_reaction_loads.sto", dir);
  DataTable *tab = NULL;
  HlError de;
  assert_int_equal(data_table_read(path, NULL, &tab, &de), 0);
  assert_string_equal(tab->title, "Joint Reaction Loads");
  assert_int_equal((int)tab->ncols, 9 * f->m->njoints);
  int kj = f->m->coords[knee].joint;
  char col[200];
  snprintf(col, sizeof col, "%s_on_%s_in_ground_fy", f->m->joints[kj].name, f->m->bodies[f->m->joints[kj].child].name);
  long cy = data_table_find(tab, col);
  assert_true(cy >= 0 && !strcmp(tab->names[cy + 6], (snprintf(col, sizeof col, "%s_on_%s_in_ground_py", f->m->joints[kj].name,
                                                               f->m->bodies[f->m->joints[kj].child].name), col)));
  for (int k = 0; k < r.nt; k++) {
    assert_true(fabs(data_table_col(tab, (size_t)cy)[k] - r.jrf[(size_t)k * 6 * r.njoints + 6 * kj + 1]) < 1e-6);
    assert_true(isfinite(data_table_col(tab, (size_t)cy + 6)[k]) && fabs(data_table_col(tab, (size_t)cy + 6)[k]) < 2);
  }
  data_table_free(tab);
  for (const char *const *fn = (const char *const[]){"motion.mot", "states_opensim.sto", "forces.sto", "joint_reaction_loads.sto", NULL};
       *fn; fn++) {
    snprintf(path, sizeof path, "%s/%s", dir, *fn);
    remove(path);
  }
  rmdir(dir);
  track_result_free(&r);
  track_spec_free(&s);
}

/* The subject's muscle_strength = by_volume(...) (FORMULATION.md section 7): every F_M0 becomes
 * sigma V / l_M0 from Handsfield et al. 2014's fractions, the effort weights stay; a model
 * without Rajagopal-style names, or a non-positive height, is an error naming the cause. */
static void test_strength_by_volume(void **state) {
  Fix *f = *state;
  TrackSpec s;
  HlError err = {0};
  /* case 01's gait10dof18musc names (hamstrings_r, vasti_r, ...) have no volume fraction */
  assert_int_equal(track_spec_defaults(&s, f->m, f->tr, &err), 0);
  s.t0 = 0.60, s.t1 = 0.80;
  assert_int_equal(track_spec_add_muscles(&s, 100, &err), 0);
  assert_true(track_spec_strength_by_volume(&s, 1.82, 79.9, 60e4, &err) < 0);
  assert_non_null(strstr(err.msg, "hamstrings_r"));
  assert_non_null(strstr(err.msg, "Handsfield"));
  track_spec_free(&s);
  /* the bundled hopper (Rajagopal names, one model muscle per volume group) on a committed hop */
  OsimModel *m = NULL;
  HlError oe;
  assert_int_equal(osim_read_file("stdlib/models/hopper2d.osim", &m, &oe), 0);
  DataTrialSpec ds;
  data_trial_spec_defaults(&ds);
  ds.kinematics = "studies/hopping_hypogravity/data/hop_0.5g_01.mot";
  ds.grf = "studies/hopping_hypogravity/data/hop_0.5g_01_grf.mot";
  ds.body_mass = osim_total_mass(m);
  DataTrial *tr = NULL;
  HlError de;
  assert_int_equal(data_trial_load(&ds, &tr, &de), 0);
  assert_int_equal(track_spec_defaults(&s, m, tr, &err), 0);
  assert_int_equal(track_spec_add_muscles(&s, 100, &err), 0);
  assert_int_equal(s.muscles.n, 15);
  double w[15], fg[15];
  for (int j = 0; j < 15; j++) w[j] = s.muscles.effort_w[j], fg[j] = s.muscles.mp[j].f_max;
  assert_true(track_spec_strength_by_volume(&s, 0, 79.9, 60e4, &err) < 0);
  assert_non_null(strstr(err.msg, "height"));
  for (int j = 0; j < 15; j++) assert_true(s.muscles.mp[j].f_max == fg[j]); /* untouched on error */
  assert_int_equal(track_spec_strength_by_volume(&s, 1.82, 79.9, 60e4, &err), 0);
  double v_tot = 47 * 1.82 * 79.9 + 1285; /* cm^3 (F section 7): 8119.646 */
  for (int j = 0; j < 15; j++) {
    const char *nm = m->muscles[s.muscles.index[j]].name;
    double want = 60 * muscle_volume_fraction(muscle_volume_group(nm)) * v_tot / (100 * s.muscles.mp[j].l_opt);
    assert_true(fabs(s.muscles.mp[j].f_max - want) < 1e-9 * want);
    assert_true(s.muscles.effort_w[j] == w[j]);
    /* docs/MODELS.md's figures for this model: vastus lateralis 6051 N, vastus intermedius 1918 N */
    if (!strcmp(nm, "vaslat_r")) assert_true(fabs(s.muscles.mp[j].f_max - 6051) < 1);
    if (!strcmp(nm, "vasint_r")) assert_true(fabs(s.muscles.mp[j].f_max - 1918) < 1);
  }
  track_spec_free(&s);
  data_trial_free(tr);
  osim_free(m);
}

/* track_reference_id is a lab's inverse dynamics: with OpenSim's pipeline (the 6 Hz IIR filter of
 * its ID tool on the kinematics, the GRF as measured) on case 01 it reproduces OpenSim's own ID
 * output at the motion's frames (two feet, the free torques as the trial gives them) to the
 * file's printed digits. */
static void test_reference_id(void **state) {
  Fix *f = *state;
  DataTrialSpec ds;
  data_trial_spec_defaults(&ds);
  ds.kinematics = oracle_file(CASE "reference/IK/subject01_walk_IK.mot");
  ds.grf = oracle_file(CASE "input/subject01_walk_grf.mot");
  ds.body_mass = osim_total_mass(f->m);
  data_pipeline_named("opensim", &ds.pipeline);
  ds.pipeline.cutoff = 6;
  DataTrial *tr = NULL;
  HlError de;
  assert_int_equal(data_trial_load(&ds, &tr, &de), 0);
  TrackSpec s;
  HlError err = {0};
  assert_int_equal(track_spec_defaults(&s, f->m, tr, &err), 0);
  assert_int_equal(s.ngrf, 2);
  s.gravity = -f->m->gravity[1]; /* OpenSim's ID uses the model's 9.80665 */
  DataTable *ref = NULL;
  assert_int_equal(data_table_read(oracle_file(CASE "reference/ID/subject01_walk_ID.sto"), NULL, &ref, &de), 0);
  size_t nt = ref->nrows;
  int n = f->m->ncoords;
  double *tau = calloc(nt * (size_t)n, sizeof *tau);
  assert_non_null(tau);
  assert_int_equal(track_reference_id(&s, nt, ref->time, tau, &err), 0);
  double worst = 0;
  for (int c = 0; c < n; c++) {
    char nm[128];
    snprintf(nm, sizeof nm, "%s_%s", f->m->coords[c].name, coord_is_trans(f->m, c) ? "force" : "moment");
    long col = data_table_find(ref, nm);
    assert_true(col >= 0);
    double e = 0, pk = 0;
    for (size_t r = 0; r < nt; r++) {
      double d = tau[r * (size_t)n + (size_t)c] - data_table_col(ref, (size_t)col)[r];
      e = fmax(e, fabs(d)), pk = fmax(pk, fabs(data_table_col(ref, (size_t)col)[r]));
    }
    print_message("%-16s max |hypoload - OpenSim| %.3g (peak %.1f)\n", nm, e, pk);
    worst = fmax(worst, e / (pk + 1));
  }
  assert_true(worst < 1e-8); /* OpenSim's file has 8 decimals */
  /* an unknown GRF column is an error naming it */
  s.grf[0].force_id = "nowhere_v";
  assert_true(track_reference_id(&s, nt, ref->time, tau, &err) < 0);
  assert_non_null(strstr(err.msg, "nowhere_vx"));
  free(tau);
  data_table_free(ref);
  track_spec_free(&s);
  data_trial_free(tr);
}

/* The cost integrated by the Radau quadrature: its terms (integrated by the same rule) still
 * add up to the objective. */
static void test_radau_terms(void **state) {
  Fix *f = *state;
  TrackSpec s;
  HlError err = {0};
  assert_int_equal(track_spec_defaults(&s, f->m, f->tr, &err), 0);
  s.t0 = 0.60, s.t1 = 0.70, s.solver.N = 4, s.solver.guesses = TRACK_GUESS_DATA, s.solver.quadrature = OCP_QUAD_RADAU;
  TrackResult r;
  int rc = track_solve(&s, &r, &err);
  if (rc) print_message("%s %s\n", err.msg, r.message);
  assert_int_equal(rc, 0);
  check_consistent(&r, f->m);
  check_builtin_terms(&r);
  track_result_free(&r);
  s.solver.quadrature = 7;
  assert_true(track_solve(&s, &r, &err) < 0);
  assert_non_null(strstr(err.msg, "quadrature 7"));
  track_result_free(&r);
  track_spec_free(&s);
}

static void test_failure_reported(void **state) {
  Fix *f = *state;
  TrackSpec s;
  HlError err = {0};
  assert_int_equal(track_spec_defaults(&s, f->m, f->tr, &err), 0);
  s.t0 = 0.60, s.t1 = 0.70, s.solver.N = 4, s.solver.max_iter = 1, s.solver.guesses = TRACK_GUESS_ZERO;
  TrackResult r;
  assert_int_equal(track_solve(&s, &r, &err), TRACK_NOT_CONVERGED);
  assert_int_equal(r.status, NLP_MAX_ITER);
  assert_non_null(strstr(r.message, "not converged"));
  assert_non_null(strstr(r.message, "iteration limit"));
  assert_non_null(strstr(r.message, "largest violations: "));
  assert_null(strstr(r.message, "(none)"));
  track_result_free(&r);
  track_spec_free(&s);
}

static void test_bad_input(void **state) {
  Fix *f = *state;
  TrackSpec s;
  HlError err = {0};
  TrackResult r;
  assert_int_equal(track_spec_defaults(&s, f->m, f->tr, &err), 0);
  s.t0 = 0.1, s.t1 = 0.3; /* before the crop window */
  assert_true(track_solve(&s, &r, &err) < 0);
  assert_non_null(strstr(err.msg, "outside the trial"));
  track_result_free(&r);
  s.t0 = 0.6, s.t1 = 0.7, s.solver.N = 0;
  assert_true(track_solve(&s, &r, &err) < 0);
  assert_non_null(strstr(err.msg, "N = 0"));
  track_result_free(&r);
  track_spec_free(&s);
  assert_true(track_spec_defaults(&s, NULL, f->tr, &err) < 0);
}

/* Periodicity: x(t1) = x(t0) for every state but the free forward translation, on a walking
 * window that is not a cycle (so the constraint has to act), torque-driven. */
static void test_periodic(void **state) {
  Fix *f = *state;
  TrackSpec s;
  HlError err = {0};
  TrackResult r;
  assert_int_equal(track_spec_defaults(&s, f->m, f->tr, &err), 0);
  s.t0 = 0.60, s.t1 = 0.80, s.solver.N = 6, s.solver.guesses = TRACK_GUESS_DATA;
  int ptx = coord(f->m, "pelvis_tx"), n = f->m->ncoords;
  /* a free coordinate without periodicity is an inconsistent spec */
  s.periodicity.free[ptx] = 1;
  assert_true(track_solve(&s, &r, &err) < 0);
  assert_non_null(strstr(err.msg, "'pelvis_tx' is marked periodic_free but the problem is not periodic"));
  track_result_free(&r);
  s.periodicity.on = 1;
  TrackProblem *P = NULL;
  assert_int_equal(track_problem_new(&s, &P, &err), 0);
  int cnt, row = track_problem_rows(P, "periodic", 0, &cnt);
  int nx = ocp_nx(track_problem_ocp(P));
  assert_int_equal(cnt, nx - 1); /* every state but pelvis_tx's value */
  assert_int_equal(row + cnt, nlp_m(ocp_nlp(track_problem_ocp(P)))); /* after every interval's rows */
  track_problem_free(P);
  int rc = track_solve(&s, &r, &err);
  if (rc) print_message("%s %s\n", err.msg, r.message);
  assert_int_equal(rc, 0);
  assert_int_equal(r.nx, nx);
  print_message("periodicity error %.3g, pelvis_tx %.4f -> %.4f m\n", r.x0_periodic_err, r.x_start[ptx], r.x_end[ptx]);
  assert_true(r.x0_periodic_err < 1e-6);
  for (int i = 0; i < nx; i++)
    if (i != ptx) assert_true(fabs(r.x_end[i] - r.x_start[i]) < 1e-6);
  /* the free translation is not held (its ends differ), its speed is periodic */
  assert_true(fabs(r.x_end[ptx] - r.x_start[ptx]) > 0.01);
  assert_true(fabs(r.x_end[n + ptx] - r.x_start[n + ptx]) < 1e-6);
  /* the walking window is not a cycle: the knee's reference differs at both ends, so the
   * periodic solution has to depart from it */
  int knee = coord(f->m, "knee_angle_r");
  assert_true(fabs(r.q_ref[knee] - r.q_ref[(r.nt - 1) * n + knee]) > 0.05);
  assert_true(r.rmse[knee] > 0.002);
  track_result_free(&r);
  /* without periodicity the ends differ */
  s.periodicity.on = 0, s.periodicity.free[ptx] = 0;
  assert_int_equal(track_solve(&s, &r, &err), 0);
  assert_true(isnan(r.x0_periodic_err));
  assert_true(fabs(r.x_end[knee] - r.x_start[knee]) > 0.05);
  track_result_free(&r);
  track_spec_free(&s);
}

static void test_from_plan(void **state) {
  Fix *f = *state;
  TrackSpec s;
  HlError err = {0};
  assert_int_equal(track_spec_defaults(&s, f->m, f->tr, &err), 0);
  const char *gs[] = {"zero"};
  HlProblem P = {.name = "tracking", .mesh = 20, .degree = 2, .scheme = "radau", .guesses = gs, .nguesses = 1,
                 .tol = 1e-6, .max_iter = 300};
  HlCondition C = {.name = "0.17 g", .gravity = 9.81 * 0.17};
  HlPlan p = {.file = "x.study", .problems = &P, .nproblems = 1, .conditions = &C, .nconditions = 1};
  assert_int_equal(track_spec_from_plan(&s, &p, 0, 0, &err), 0);
  assert_int_equal(s.solver.N, 20);
  assert_int_equal(s.solver.degree, 2);
  assert_int_equal(s.solver.guesses, 2);
  assert_true(fabs(s.solver.tol - 1e-6) < 1e-18);
  assert_int_equal(s.solver.max_iter, 300);
  assert_true(fabs(s.gravity - 9.81 * 0.17) < 1e-12);
  /* microgravity is solved as written: 0 stays 0 (it once fell back to the default 9.81) */
  C.gravity = 0;
  assert_int_equal(track_spec_from_plan(&s, &p, 0, 0, &err), 0);
  assert_true(s.gravity == 0);
  P.scheme = "trapezoid";
  assert_true(track_spec_from_plan(&s, &p, 0, 0, &err) < 0);
  assert_non_null(strstr(err.msg, "trapezoid"));
  assert_true(track_spec_from_plan(&s, &p, 3, 0, &err) < 0);
  track_spec_free(&s);
}

/* Iteration bounds of the warm-started re-solves in test_checks: measured 9 (2N) and 3 (the same
 * mesh) where the cold N solve takes 11 */
enum { TEST_WARM_2N_ITERS = 12, TEST_WARM_SAME_ITERS = 5 };

/* The credibility checks (track_check.c): a knee actuator too weak for walking saturates, and
 * the check lists its activation and excitation on their bounds as assumptions, at the times
 * the solution shows them there; the worst rows come largest first and name their block; the
 * re-integration of a converged solution agrees with the collocated states; the
 * mesh check's warm-started re-solves take few iterations. */
static void test_checks(void **state) {
  Fix *f = *state;
  TrackSpec s;
  HlError err = {0};
  assert_int_equal(track_spec_defaults(&s, f->m, f->tr, &err), 0);
  s.t0 = 0.60, s.t1 = 0.80, s.solver.N = 6, s.solver.guesses = TRACK_GUESS_DATA;
  int knee = coord(f->m, "knee_angle_r");
  s.tmax[knee] = 5; /* N m: the walking knee needs tens */
  TrackResult r;
  int rc = track_solve(&s, &r, &err);
  if (rc < 0) print_message("%s\n", err.msg);
  assert_true(rc >= 0);
  const TrackCheck *c = &r.check;
  assert_true(c->done);
  int seen = 0;
  for (int i = 0; i < c->nbounds; i++) {
    const TrackFinding *b = &c->bound[i];
    assert_true(b->count >= 1 && b->t0 <= b->t1);
    assert_true(!strcmp(b->where, "lower") || !strcmp(b->where, "upper"));
    if (i) assert_true(b->warn <= c->bound[i - 1].warn); /* assumptions first */
    if (!strcmp(b->name, "a_knee_angle_r")) {
      seen = 1;
      assert_true(b->warn && fabs(fabs(b->value) - 1) < 1e-9);
      /* the actuator torque of the solution is at +-T_max at the listed first time */
      for (int k = 0; k < r.nt; k++)
        if (fabs(r.t[k] - b->t0) < 1e-9) assert_true(fabs(fabs(r.act[k * r.ncoords + knee]) - 5) < 5 * 2e-3);
    }
  }
  assert_true(seen);
  assert_true(c->bounds_total >= c->nbounds && c->nbounds > 0);
  assert_true(c->nrows > 0);
  for (int i = 1; i < c->nrows; i++) assert_true(c->row[i].value <= c->row[i - 1].value);
  for (int i = 0; i < c->nrows; i++) assert_true(c->row[i].interval >= 0 && c->row[i].interval < 6 && c->row[i].name[0]);
  assert_true(c->ninteg >= 3);
  assert_string_equal(c->integ[0].where, "rad");
  /* q and qdot integrate piecewise-constant accelerations, which the degree-3 polynomial holds
   * exactly; the torque actuators' first-order lag (35 ms, h = 33 ms) it does not: measured
   * 1e-3 of the activation's scale, below the warning limit */
  for (int i = 0; i < c->ninteg; i++) {
    double lim = c->integ[i].where[0] ? 1e-6 : RESULTS_CHECK_INTEG_REL_WARN;
    if (!(c->integ[i].value < lim)) fail_msg("re-integrated %s off by %g", c->integ[i].name, c->integ[i].value);
    assert_true(c->integ[i].t0 > 0.60 && c->integ[i].t0 <= 0.80 + 1e-12);
  }
  /* the message's three worst rows are the check's three */
  char want[200];
  snprintf(want, sizeof want, "%s at interval %d", c->row[0].name, c->row[0].interval);
  if (strncmp(c->row[0].name, "collocation", 11) && strncmp(c->row[0].name, "continuity", 10))
    assert_non_null(strstr(r.message, want));
  /* the OpenSim files read back through our reader, with OpenSim's names and units */
  char dir[128];
  snprintf(dir, sizeof dir, "/tmp/test_track_%ld", (long)getpid());
  assert_int_equal(mkdir(dir, 0700), 0);
  assert_int_equal(track_write_opensim(&s, &r, dir, &err), 0);
  char path[256];
  DataTable *tab = NULL;
  HlError de;
  snprintf(path, sizeof path, "%s/motion.mot", dir);
  assert_int_equal(data_table_read(path, NULL, &tab, &de), 0);
  assert_int_equal(tab->in_degrees, 1);
  assert_int_equal((int)tab->ncols, r.ncoords);
  assert_string_equal(tab->names[knee], "knee_angle_r");
  int ptx = coord(f->m, "pelvis_tx");
  for (int k = 0; k < r.nt; k++) { /* the reader converts the degrees back; translations stay m */
    assert_true(fabs(data_table_col(tab, (size_t)knee)[k] - r.q[k * r.ncoords + knee]) < 1e-9);
    assert_true(fabs(data_table_col(tab, (size_t)ptx)[k] - r.q[k * r.ncoords + ptx]) < 1e-12);
  }
  data_table_free(tab);
  snprintf(path, sizeof path, "%s/states_opensim.sto", dir);
  assert_int_equal(data_table_read(path, NULL, &tab, &de), 0);
  assert_int_equal(tab->in_degrees, 0);
  char want_path[160];
  snprintf(want_path, sizeof want_path, "/jointset/%s/knee_angle_r/value", f->m->joints[f->m->coords[knee].joint].name);
  long kc = data_table_find(tab, want_path);
  assert_true(kc >= 0);
  snprintf(want_path, sizeof want_path, "/jointset/%s/knee_angle_r/speed", f->m->joints[f->m->coords[knee].joint].name);
  assert_true(data_table_find(tab, want_path) == kc + 1);
  assert_true(fabs(data_table_col(tab, (size_t)kc)[3] - r.q[3 * r.ncoords + knee]) < 1e-12);
  data_table_free(tab);
  snprintf(path, sizeof path, "%s/forces.sto", dir);
  assert_int_equal(data_table_read(path, NULL, &tab, &de), 0);
  assert_string_equal(tab->title, "ModelForces");
  long kf = data_table_find(tab, "knee_angle_r_actuator");
  assert_true(kf >= 0 && fabs(data_table_col(tab, (size_t)kf)[2] - r.act[2 * r.ncoords + knee]) < 1e-9);
  data_table_free(tab);
  for (const char *const *fn = (const char *const[]){"motion.mot", "states_opensim.sto", "forces.sto", NULL}; *fn; fn++) {
    snprintf(path, sizeof path, "%s/%s", dir, *fn);
    remove(path);
  }
  rmdir(dir);
  /* the mesh check's re-solve: twice the mesh, warm-started from this solution */
  assert_true(r.sol_npts == 6 * 3 + 1 && r.sol_x && r.sol_u);
  TrackSpec s2 = s;
  s2.solver.N = 12, s2.solver.warm = &r;
  TrackResult r2;
  rc = track_solve(&s2, &r2, &err);
  if (rc) print_message("%s %s\n", err.msg, r2.message);
  assert_int_equal(rc, 0);
  assert_int_equal(r2.nt, 12);
  assert_int_equal(r2.guess, r.guess);
  double dq = 0; /* the two meshes share every other mesh point */
  for (int k = 0; k < 6; k++) {
    assert_true(fabs(r2.t[2 * k] - r.t[k]) < 1e-12);
    for (int c2 = 0; c2 < r.ncoords; c2++) dq = fmax(dq, fabs(r2.q[2 * k * r.ncoords + c2] - r.q[k * r.ncoords + c2]));
  }
  if (!(dq < 2 * M_PI / 180)) fail_msg("2N solution %g rad from the N one", dq);
  /* the warm start (collocation polynomials, exact Hessian, small barrier) starts next to the
   * 2N optimum: few iterations, where a cold start took the N solve's */
  print_message("N solve %d iterations; warm 2N re-solve %d\n", r.iters[r.guess], r2.iters[r2.guess]);
  if (!(r2.iters[r2.guess] <= TEST_WARM_2N_ITERS))
    fail_msg("warm-started 2N re-solve took %d iterations (at most %d expected)", r2.iters[r2.guess], TEST_WARM_2N_ITERS);
  track_result_free(&r2);
  /* warm-started on its own mesh, the solution is its own start: a handful of iterations, the
   * same trajectory */
  TrackSpec s3 = s;
  s3.solver.warm = &r;
  rc = track_solve(&s3, &r2, &err);
  assert_int_equal(rc, 0);
  print_message("warm N re-solve %d iterations\n", r2.iters[r2.guess]);
  if (!(r2.iters[r2.guess] <= TEST_WARM_SAME_ITERS))
    fail_msg("warm-started re-solve on the same mesh took %d iterations (at most %d expected)", r2.iters[r2.guess], TEST_WARM_SAME_ITERS);
  dq = 0;
  for (int k = 0; k < r.nt * r.ncoords; k++) dq = fmax(dq, fabs(r2.q[k] - r.q[k]));
  if (!(dq < 1e-3)) fail_msg("same-mesh warm re-solve moved %g rad from its start", dq);
  track_result_free(&r2);
  /* a warm start from another problem is refused */
  r.sol_nu += 1;
  assert_true(track_solve(&s2, &r2, &err) < 0);
  assert_non_null(strstr(err.msg, "does not belong"));
  r.sol_nu -= 1;
  track_result_free(&r);
  track_spec_free(&s);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_defaults),   cmocka_unit_test(test_from_plan), cmocka_unit_test(test_bad_input), cmocka_unit_test(test_failure_reported),
      cmocka_unit_test(test_torque_driven), cmocka_unit_test(test_muscle_driven), cmocka_unit_test(test_radau_terms),
      cmocka_unit_test(test_periodic), cmocka_unit_test(test_strength_by_volume), cmocka_unit_test(test_reference_id),
      cmocka_unit_test(test_checks),
  };
  return oracle_run_group_tests(tests, setup, teardown);
}
