/* test_track_contact.c: contact spheres in the tracking OCP (FORMULATION.md 3, 6.4.4) on the
 * bundled hopper2d with synthetic references: spheres from the model's markers and from the
 * paper's layout, standing at 1 g and with 0.83 BW support (the solution's GRF must be body
 * weight minus support), the contact-consistency and dynamics Jacobians against central
 * differences through the transcribed NLP, and bad input. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "hypoload/track.h"
#include "../validation/track_hopper.h"

#define HOPPER "stdlib/models/hopper2d.osim"

typedef struct {
  OsimModel *m;
  DataTrial stand, stand_sup;
} Fix;

static int setup(void **state) {
  static Fix f;
  memset(&f, 0, sizeof f);
  HlError oe;
  if (osim_read_file(HOPPER, &f.m, &oe)) return -1;
  if (hopper_trial(f.m, 0.2, 21, 0, 0.01, 0, &f.stand)) return -1;
  if (hopper_trial(f.m, 0.2, 21, 0, 0.004, 0.83, &f.stand_sup)) return -1;
  *state = &f;
  return 0;
}

static int teardown(void **state) {
  Fix *f = *state;
  hopper_trial_free(&f->stand);
  hopper_trial_free(&f->stand_sup);
  osim_free(f->m);
  return 0;
}

static void test_spheres_from_markers(void **state) {
  Fix *f = *state;
  TrackSpec s;
  HlError err = {0};
  assert_int_equal(track_spec_defaults(&s, f->m, &f->stand, &err), 0);
  assert_int_equal(s.grf_mode, TRACK_GRF_CONTACT);
  assert_int_equal(s.contact.nspheres, 6);
  assert_int_equal(s.ngrf, 1);
  ContactSite site[CONTACT_SPHERES_PER_FOOT];
  contact_foot_layout('r', site);
  for (int i = 0; i < 6; i++) {
    assert_int_equal(s.contact.sphere[i].body, osim_find_body(f->m, site[i].body));
    for (int a = 0; a < 3; a++) assert_true(fabs(s.contact.sphere[i].centre[a] - site[i].centre[a]) < 1e-9);
    assert_true(fabs(s.contact.sphere[i].radius - 0.02) < 1e-15);
    assert_int_equal(s.contact.sphere[i].mirror, -1);
  }
  /* the paper's layout on both feet: the left mirrors the right */
  assert_int_equal(track_spec_foot_layout(&s, &err), 12);
  for (int i = 0; i < 6; i++) {
    assert_int_equal(s.contact.sphere[6 + i].mirror, i);
    assert_true(fabs(s.contact.sphere[6 + i].centre[2] + s.contact.sphere[i].centre[2]) < 1e-15);
  }
  assert_int_equal(s.contact.sphere[6].body, osim_find_body(f->m, "calcn_l"));
  track_spec_free(&s);
}

/* The bundled 3-D model marks 12 spheres: each left one (contact_sphereK_l on calcn_l/toes_l) is
 * its right twin with z negated, so it mirrors that twin (the paper's 6 free centres); a left
 * marker moved off the mirror image keeps its own centre. */
static void test_spheres_mirrored_3d(void **state) {
  (void)state;
  OsimModel *m = NULL;
  HlError oe, err = {0};
  assert_int_equal(osim_read_file("stdlib/models/fullbody3d.osim", &m, &oe), 0);
  DataTrial tr;
  assert_int_equal(hopper_trial(m, 0.2, 21, 0, 0.01, 0, &tr), 0);
  TrackSpec s;
  assert_int_equal(track_spec_defaults(&s, m, &tr, &err), 0);
  assert_int_equal(s.contact.nspheres, 12);
  int nmirror = 0, moved = -1, moved_k = -1, other_k = -1;
  for (int i = 0, k = 0; i < m->nmarkers; i++) {
    if (!track_is_sphere_marker(m->markers[i].name)) continue;
    const TrackSphere *sp = &s.contact.sphere[k];
    const char *nm = m->markers[i].name;
    if (nm[strlen(nm) - 1] == 'l') {
      assert_true(sp->mirror >= 0);
      const TrackSphere *tw = &s.contact.sphere[sp->mirror];
      assert_int_equal(tw->mirror, -1);
      assert_true(fabs(tw->centre[2] + sp->centre[2]) < 1e-12 && fabs(tw->centre[0] - sp->centre[0]) < 1e-12);
      nmirror++;
      other_k = moved_k;
      moved = i, moved_k = k;
    } else {
      assert_int_equal(sp->mirror, -1);
    }
    k++;
  }
  assert_int_equal(nmirror, 6);
  track_spec_free(&s);
  m->markers[moved].location[2] += 0.001; /* 1 mm off the mirror image: its own centre */
  assert_int_equal(track_spec_defaults(&s, m, &tr, &err), 0);
  assert_int_equal(s.contact.sphere[moved_k].mirror, -1);
  assert_true(s.contact.sphere[other_k].mirror >= 0);
  track_spec_free(&s);
  hopper_trial_free(&tr);
  osim_free(m);
}

/* Standing still: the solution's GRF (u_GRF and the spheres' sum) carries body weight minus
 * the support force; the ankle reaction on the foot balances GRF and foot weight. */
static void stand(const OsimModel *m, const DataTrial *tr, double support_bw) {
  TrackSpec s;
  HlError err = {0};
  assert_int_equal(track_spec_defaults(&s, m, tr, &err), 0);
  s.solver.N = 5, s.solver.guesses = TRACK_GUESS_DATA;
  TrackResult r;
  int rc = track_solve(&s, &r, &err);
  if (rc) print_message("%s %s\n", err.msg, r.message);
  assert_int_equal(rc, 0);
  assert_int_equal(r.nspheres, 6);
  double bw = 9.81 * osim_total_mass(m), want = bw * (1 - support_bw), mean = 0;
  int ankle = -1;
  for (int j = 0; j < m->njoints; j++)
    if (strcmp(m->joints[j].name, "ankle_r") == 0) ankle = j;
  assert_true(ankle >= 0);
  double foot_w = 9.81 * m->bodies[osim_find_body(m, "calcn_r")].mass;
  for (int k = 0; k < r.nt; k++) {
    const double *G = r.grf + 3 * k, *Gs = r.grf_spheres + 3 * k;
    for (int a = 0; a < 3; a++) assert_true(fabs(G[a] - Gs[a]) < 0.05); /* u_GRF = sum F_s */
    assert_true(fabs(Gs[1] - want) < 0.02 * want);
    assert_true(fabs(Gs[0]) < 0.01 * want);
    mean += Gs[1] / r.nt;
    /* centre of pressure under the foot, on the ground */
    const double *P = r.cop + 3 * k;
    assert_true(P[1] == 0);
    assert_true(P[0] > -0.3 && P[0] < 0.4);
    /* ankle reaction on calcn: F_ankle + GRF - m_foot g = 0 */
    const double *J = r.jrf + (size_t)k * 6 * r.njoints + 6 * ankle;
    assert_true(fabs(J[1] + Gs[1] - foot_w) < 0.02 * want + 1);
  }
  print_message("stand support %.2f BW: mean GRF_y %.3f N (BW - S = %.3f N), K %.4g, c %.3g, iterations %d, %s\n", support_bw, mean,
                want, r.contact_k, r.contact_c, r.iters[0], r.message);
  assert_true(fabs(mean - want) < 0.005 * want);
  assert_true(r.contact_k >= 1e5 && r.contact_k <= 1e7);
  for (int i = 0; i < 6; i++)
    for (int a = 0; a < 3; a++) assert_true(fabs(r.sphere_centre[3 * i + a] - s.contact.sphere[i].centre[a]) <= 0.025 + 1e-9);
  track_result_free(&r);
  track_spec_free(&s);
}

static void test_stand_1g(void **state) {
  Fix *f = *state;
  stand(f->m, &f->stand, 0);
}

static void test_stand_supported(void **state) {
  Fix *f = *state;
  stand(f->m, &f->stand_sup, 0.83);
}

/* The NLP's constraint Jacobian against central differences of its constraints, on the contact
 * and dynamics rows of every interval, at a perturbed data-informed guess. */
static void test_contact_jacobian_fd(void **state) {
  Fix *f = *state;
  TrackSpec s;
  HlError err = {0};
  assert_int_equal(track_spec_defaults(&s, f->m, &f->stand_sup, &err), 0);
  s.solver.N = 3;
  TrackProblem *TP;
  assert_int_equal(track_problem_new(&s, &TP, &err), 0);
  NlpProblem *P = ocp_nlp(track_problem_ocp(TP));
  int n = nlp_n(P), mrows = nlp_m(P), nnz = nlp_jac_nnz(P);
  double *z = test_calloc((size_t)n, sizeof(double)), *g1 = test_calloc((size_t)mrows, sizeof(double));
  double *g2 = test_calloc((size_t)mrows, sizeof(double)), *jv = test_calloc((size_t)nnz, sizeof(double));
  double *J = test_calloc((size_t)n * (size_t)mrows, sizeof(double));
  assert_int_equal(track_problem_guess(TP, 0, z), 0);
  /* off the guess a little (deterministic), so that velocities and forces are not zero */
  for (int i = 0; i < n; i++) z[i] += 0.01 * sin(1.7 * i + 0.3);
  assert_int_equal(nlp_eval_jac(P, z, jv), 0);
  const int *jr, *jc;
  nlp_jac_pattern(P, &jr, &jc);
  for (int e = 0; e < nnz; e++) J[(size_t)jr[e] * n + jc[e]] += jv[e];
  int cnt, rows[64], nrow = 0;
  for (int k = 0; k < s.solver.N; k++) {
    int r0 = track_problem_rows(TP, "contact", k, &cnt);
    assert_true(r0 >= 0);
    assert_int_equal(cnt, 3);
    for (int i = 0; i < cnt; i++) rows[nrow++] = r0 + i;
    r0 = track_problem_rows(TP, "dynamics", k, &cnt);
    for (int i = 0; i < cnt; i++) rows[nrow++] = r0 + i;
  }
  assert_int_equal(track_problem_rows(TP, "hill", 0, &cnt), -1);
  double worst = 0, big = 0;
  for (int i = 0; i < n; i++) {
    double zi = z[i], h = 1e-6 * fmax(1, fabs(zi));
    z[i] = zi + h;
    assert_int_equal(nlp_eval_g(P, z, g1), 0);
    z[i] = zi - h;
    assert_int_equal(nlp_eval_g(P, z, g2), 0);
    z[i] = zi;
    for (int q = 0; q < nrow; q++) {
      int r = rows[q];
      double fd = (g1[r] - g2[r]) / (2 * h), an = J[(size_t)r * n + i];
      worst = fmax(worst, fabs(fd - an) / (1 + fabs(an)));
      big = fmax(big, fabs(an));
    }
  }
  assert_true(big > 1);    /* the rows depend on the variables */
  assert_true(worst < 1e-5);
  test_free(z), test_free(g1), test_free(g2), test_free(jv), test_free(J);
  track_problem_free(TP);
  track_spec_free(&s);
}

static void test_bad_contact_input(void **state) {
  Fix *f = *state;
  TrackSpec s;
  HlError err = {0};
  TrackResult r;
  assert_int_equal(track_spec_defaults(&s, f->m, &f->stand, &err), 0);
  s.solver.N = 2;
  s.contact.nspheres = 0;
  assert_true(track_solve(&s, &r, &err) < 0);
  assert_non_null(strstr(err.msg, "contact spheres"));
  s.contact.nspheres = 6, s.contact.sphere[2].mirror = 5, s.contact.sphere[5].mirror = 1;
  assert_true(track_solve(&s, &r, &err) < 0);
  assert_non_null(strstr(err.msg, "mirrors"));
  s.contact.sphere[2].mirror = s.contact.sphere[5].mirror = -1;
  s.contact.sphere[3].radius = 0;
  assert_true(track_solve(&s, &r, &err) < 0);
  assert_non_null(strstr(err.msg, "radius"));
  s.contact.sphere[3].radius = 0.02, s.contact.k = 1e8;
  assert_true(track_solve(&s, &r, &err) < 0);
  assert_non_null(strstr(err.msg, "outside their bounds"));
  track_spec_free(&s);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_spheres_from_markers), cmocka_unit_test(test_spheres_mirrored_3d), cmocka_unit_test(test_bad_contact_input),
      cmocka_unit_test(test_contact_jacobian_fd),  cmocka_unit_test(test_stand_1g),
      cmocka_unit_test(test_stand_supported),
  };
  return cmocka_run_group_tests(tests, setup, teardown);
}
