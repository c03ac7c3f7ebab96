/* test_contact.c: smooth Hunt-Crossley contact against the worked examples of FORMULATION.md
 * section 3, a sphere dropped under gravity, friction direction, finiteness and derivatives. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "hypoload/contact.h"

static void near_at(double x, double ref, double tol, const char *what, int line) {
  if (!(fabs(x - ref) <= tol))
    fail_msg("line %d: %s = %.13g, expected %.13g (|diff| %.3g > %.3g)", line, what, x, ref,
             fabs(x - ref), tol);
}
#define NEAR(x, ref, tol) near_at((x), (ref), (tol), #x, __LINE__)

/* Inputs: p = [K, c, R, centre x y z] (6), b = [rot (9, row-major), origin (3), vel (3),
 * omega (3)] (18). Output y = [depth, depth_rate, f_H, f_n, mu, point (3), force (3),
 * moment (3)] (14). */
enum { NP = 6, NB = 18, NY = 14 };
static SxFunc *contact_func(void) {
  SxGraph *g = sx_graph_new();
  Sx p[NP], b[NB];
  sx_sym_vec(g, "p", NP, p);
  sx_sym_vec(g, "b", NB, b);
  ContactSphere s = {p[0], p[1], p[2], sx_v3(p[3], p[4], p[5])};
  ContactBody body;
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) body.rot.m[i][j] = b[3 * i + j];
  body.origin = sx_v3(b[9], b[10], b[11]);
  body.vel = sx_v3(b[12], b[13], b[14]);
  body.omega = sx_v3(b[15], b[16], b[17]);
  ContactConsts k = contact_default_consts();
  ContactOut o;
  contact_sphere(&k, &s, &body, &o);
  Sx y[NY] = {o.depth, o.depth_rate, o.f_elastic, o.f_normal, o.mu, o.point.x, o.point.y,
              o.point.z, o.force.x, o.force.y, o.force.z, o.moment.x, o.moment.y, o.moment.z};
  SxVec in[2] = {{"p", NP, p}, {"b", NB, b}};
  SxVec out = {"y", NY, y};
  HlError err = {0};
  SxFunc *f = sx_func_new("contact", 2, in, 1, &out, &err);
  if (!f) fail_msg("sx_func_new: %s", err.msg);
  sx_graph_free(g);
  return f;
}

static void eval(const SxFunc *f, const double *p, const double *b, double *y) {
  double w[4096];
  assert_true(sx_func_work(f) <= 4096);
  const double *in[2] = {p, b};
  double *out[1] = {y};
  sx_func_eval(f, in, out, w);
}

static void body_set(double *b, const double rot[9], const double o[3], const double v[3],
                     const double w[3]) {
  static const double eye[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  memcpy(b, rot ? rot : eye, 9 * sizeof(double));
  memcpy(b + 9, o, 3 * sizeof(double));
  memcpy(b + 12, v, 3 * sizeof(double));
  memcpy(b + 15, w, 3 * sizeof(double));
}

static void test_contact_worked_examples(void **state) {
  (void)state;
  SxFunc *f = contact_func();
  double p[NP] = {1e6, 2, 0.02, 0, 0, 0}, b[NB], y[NY];
  const double zero[3] = {0, 0, 0};
  /* 1: sliding and sinking */
  body_set(b, NULL, (double[]){0, 0.015, 0}, (double[]){0.1, -0.2, 0.05}, zero);
  eval(f, p, b, y);
  NEAR(y[0], 0.005, 1e-15);
  NEAR(y[1], 0.2, 1e-15);
  NEAR(y[2], 30.33610188, 1e-8);
  NEAR(y[3], 46.23581722, 1e-8);
  NEAR(y[4], 0.5033165008, 1e-10);
  NEAR(y[8], -20.80611775, 1e-8);
  NEAR(y[9], 46.23581722, 1e-8);
  NEAR(y[10], -10.40305887, 1e-8);
  /* 2: touching, at rest: the smoothing leaves ~5.9 N */
  body_set(b, NULL, (double[]){0, 0.02, 0}, zero, zero);
  eval(f, p, b, y);
  NEAR(y[0], 0.0, 1e-15);
  NEAR(y[3], 5.927598033, 1e-9);
  NEAR(y[9], 5.927598033, 1e-9);
  NEAR(y[8], 0.0, 1e-15);
  /* 3: rotated body (30 deg about z), offset sphere, spinning */
  double c = cos(M_PI / 6), s = sin(M_PI / 6);
  double rot[9] = {c, -s, 0, s, c, 0, 0, 0, 1};
  double p3[NP] = {1e6, 2, 0.02, 0.05, -0.02, 0.01};
  body_set(b, rot, (double[]){0.1, 0.008, 0}, (double[]){0.2, -0.1, 0}, (double[]){0, 0, 3});
  eval(f, p3, b, y);
  NEAR(y[0], 0.0043205081, 1e-10);
  NEAR(y[3], 19.93255254, 1e-8);
  NEAR(y[8], -18.24157628, 1e-8);
  NEAR(y[9], 19.93255254, 1e-8);
  NEAR(y[10], 0.0, 1e-15);
  /* the moment is about the body origin: r x F with r = p_c - origin */
  double r[3] = {y[5] - 0.1, y[6] - 0.008, y[7]};
  NEAR(y[13], r[0] * y[9] - r[1] * y[8], 1e-12);
  sx_func_free(f);
}

/* A 5 kg point mass on one sphere, dropped from 3 cm above touch-down, settles where the
 * static force law balances its weight. */
static void test_contact_drop_settles_at_static_penetration(void **state) {
  (void)state;
  SxFunc *f = contact_func();
  const double m = 5.0, g = 9.81, R = 0.02;
  double p[NP] = {1e6, 2, R, 0, 0, 0}, b[NB], y[NY];
  const double zero[3] = {0, 0, 0};
  /* predicted static penetration: f_n(delta, 0) = m g by bisection */
  double lo = 0, hi = 0.05;
  for (int it = 0; it < 200; it++) {
    double mid = 0.5 * (lo + hi);
    body_set(b, NULL, (double[]){0, R - mid, 0}, zero, zero);
    eval(f, p, b, y);
    if (y[9] < m * g) lo = mid;
    else hi = mid;
  }
  double delta_static = 0.5 * (lo + hi);
  assert_true(delta_static > 0.005 && delta_static < 0.012);
  /* RK4 on (height of the centre, vertical velocity) */
  double x = R + 0.03, v = 0, dt = 1e-4;
  double maxdepth = 0;
  for (int step = 0; step < 30000; step++) {
    double k1x, k1v, k2x, k2v, k3x, k3v, k4x, k4v;
#define ACC(xx, vv, out)                                              \
  do {                                                                \
    body_set(b, NULL, (double[]){0, (xx), 0}, (double[]){0, (vv), 0}, zero); \
    eval(f, p, b, y);                                                 \
    out = y[9] / m - g;                                               \
  } while (0)
    k1x = v;
    ACC(x, v, k1v);
    k2x = v + 0.5 * dt * k1v;
    ACC(x + 0.5 * dt * k1x, k2x, k2v);
    k3x = v + 0.5 * dt * k2v;
    ACC(x + 0.5 * dt * k2x, k3x, k3v);
    k4x = v + dt * k3v;
    ACC(x + dt * k3x, k4x, k4v);
#undef ACC
    x += dt / 6 * (k1x + 2 * k2x + 2 * k3x + k4x);
    v += dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    if (R - x > maxdepth) maxdepth = R - x;
  }
  NEAR(R - x, delta_static, 1e-7);
  NEAR(v, 0.0, 1e-5);
  assert_true(maxdepth > delta_static * 1.2); /* it did bounce into the ground first */
  sx_func_free(f);
}

static void test_contact_friction_opposes_sliding(void **state) {
  (void)state;
  SxFunc *f = contact_func();
  double p[NP] = {1e6, 2, 0.02, 0, 0, 0}, b[NB], y[NY];
  const double zero[3] = {0, 0, 0};
  for (int k = 0; k < 12; k++) {
    double ang = 2 * M_PI * k / 12, speed = 0.01 + 0.15 * k;
    double vel[3] = {speed * cos(ang), -0.05, speed * sin(ang)};
    body_set(b, NULL, (double[]){0, 0.012, 0}, vel, zero);
    eval(f, p, b, y);
    double fn = y[9], ft[2] = {y[8], y[10]};
    assert_true(fn > 0);
    double dot = ft[0] * vel[0] + ft[1] * vel[2];
    double cross = ft[0] * vel[2] - ft[1] * vel[0];
    double nft = hypot(ft[0], ft[1]);
    assert_true(dot < 0);                      /* opposes */
    NEAR(cross / (nft * speed), 0.0, 1e-12);   /* and is parallel to the sliding */
    double vslip = sqrt(speed * speed + 1e-5);
    NEAR(nft, fn * y[4] * speed / vslip, 1e-9 * fn);
    double vrel = vslip / 0.2;
    NEAR(y[4], fmin(vrel, 1.0) * 0.8 + 0.5 * vslip, 1e-12);
  }
  sx_func_free(f);
}

/* Values and first derivatives stay finite everywhere: deep penetration, far above the ground,
 * fast impact and fast lift-off, zero and large slip. */
static void test_contact_finite_everywhere(void **state) {
  (void)state;
  SxFunc *f = contact_func();
  HlError err = {0};
  SxFunc *jp = sx_func_jacobian(f, 0, 0, &err);
  SxFunc *jb = sx_func_jacobian(f, 0, 1, &err);
  if (!jp || !jb) fail_msg("jacobian: %s", err.msg);
  const uint32_t nnzp = sx_func_out_sparsity(jp, 0)->nnz, nnzb = sx_func_out_sparsity(jb, 0)->nnz;
  double depths[] = {-1.0, -0.1, -1e-3, 0.0, 1e-3, 0.02, 0.5, 2.0};
  double rates[] = {-100, -1, -1.0 / 3.0, 0, 1, 100};
  double slips[] = {0, 1e-9, 0.2, 50};
  double p[NP] = {1e6, 2, 0.02, 0, 0, 0}, b[NB], y[NY], jv[NY * NB];
  double w[16384];
  assert_true(sx_func_work(jp) <= 16384 && sx_func_work(jb) <= 16384);
  int n = 0;
  for (size_t i = 0; i < sizeof depths / sizeof *depths; i++)
    for (size_t j = 0; j < sizeof rates / sizeof *rates; j++)
      for (size_t k = 0; k < sizeof slips / sizeof *slips; k++) {
        body_set(b, NULL, (double[]){0, 0.02 - depths[i], 0},
                 (double[]){slips[k], -rates[j], 0}, (double[]){0, 0, 0});
        eval(f, p, b, y);
        for (int q = 0; q < NY; q++)
          if (!isfinite(y[q])) fail_msg("y%d not finite at depth %g rate %g slip %g", q, depths[i], rates[j], slips[k]);
        /* never pulls the foot into the ground beyond the 1e-16 floor of the rate switch */
        assert_true(y[9] >= -1e-6);
        if (depths[i] <= -0.1) assert_true(fabs(y[9]) < 1e-6); /* far above: negligible */
        const double *in[2] = {p, b};
        double *out[1] = {jv};
        sx_func_eval(jp, in, out, w);
        for (uint32_t q = 0; q < nnzp; q++) assert_true(isfinite(jv[q]));
        sx_func_eval(jb, in, out, w);
        for (uint32_t q = 0; q < nnzb; q++) assert_true(isfinite(jv[q]));
        n++;
      }
  assert_int_equal(n, 192);
  sx_func_free(jp);
  sx_func_free(jb);
  sx_func_free(f);
}

/* Exact derivatives w.r.t. the parameters (K, c, R, centre) and the body state vs central
 * differences, away from the min() kink. */
static void test_contact_jacobian_matches_finite_differences(void **state) {
  (void)state;
  SxFunc *f = contact_func();
  HlError err = {0};
  SxFunc *jf[2] = {sx_func_jacobian(f, 0, 0, &err), sx_func_jacobian(f, 0, 1, &err)};
  assert_non_null(jf[0]);
  assert_non_null(jf[1]);
  double c = cos(0.4), s = sin(0.4);
  double rot[9] = {c, 0, s, 0, 1, 0, -s, 0, c};
  double p[NP] = {1.3e6, 1.7, 0.025, 0.04, -0.021, 0.012}, b[NB];
  body_set(b, rot, (double[]){0.1, 0.035, -0.2}, (double[]){0.3, -0.4, 0.1},
           (double[]){0.5, -1.0, 2.0});
  double *x[2] = {p, b};
  int nx[2] = {NP, NB};
  double jv[NY * NB], w[16384];
  for (int a = 0; a < 2; a++) {
    const SxCsc *sp = sx_func_out_sparsity(jf[a], 0);
    const double *in[2] = {p, b};
    double *out[1] = {jv};
    sx_func_eval(jf[a], in, out, w);
    for (int j = 0; j < nx[a]; j++) {
      double save = x[a][j], h = 1e-6 * fmax(1.0, fabs(save)), yp[NY], ym[NY];
      x[a][j] = save + h;
      eval(f, p, b, yp);
      x[a][j] = save - h;
      eval(f, p, b, ym);
      x[a][j] = save;
      for (uint32_t i = 0; i < NY; i++) {
        double fd = (yp[i] - ym[i]) / (2 * h);
        long pos = sx_csc_find(sp, i, (uint32_t)j);
        double ad = pos >= 0 ? jv[pos] : 0;
        if (fabs(ad - fd) > 1e-5 * fmax(1.0, fabs(fd)))
          fail_msg("input %d.%d: d y%u = %.10g (AD) vs %.10g (FD)", a, j, i, ad, fd);
      }
    }
  }
  sx_func_free(jf[0]);
  sx_func_free(jf[1]);
  sx_func_free(f);
}

static void test_contact_foot_layout_mirrors_left(void **state) {
  (void)state;
  ContactSite r[6], l[6];
  assert_int_equal(contact_foot_layout('r', r), 6);
  assert_int_equal(contact_foot_layout('l', l), 6);
  assert_int_equal(contact_foot_layout('x', l), 0);
  assert_string_equal(r[0].body, "calcn_r");
  assert_string_equal(r[3].body, "toes_r");
  assert_string_equal(l[5].body, "toes_l");
  NEAR(r[1].centre[0], 0.148386399942063, 0);
  NEAR(r[3].centre[1], -0.0214476, 0);
  NEAR(r[4].centre[1], -0.021859, 0);
  for (int i = 0; i < 6; i++) {
    NEAR(l[i].centre[0], r[i].centre[0], 0);
    NEAR(l[i].centre[1], r[i].centre[1], 0);
    NEAR(l[i].centre[2], -r[i].centre[2], 0);
  }
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_contact_worked_examples),
      cmocka_unit_test(test_contact_drop_settles_at_static_penetration),
      cmocka_unit_test(test_contact_friction_opposes_sliding),
      cmocka_unit_test(test_contact_finite_everywhere),
      cmocka_unit_test(test_contact_jacobian_matches_finite_differences),
      cmocka_unit_test(test_contact_foot_layout_mirrors_left),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
