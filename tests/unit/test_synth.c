/* test_synth.c: the synthetic participant's hop template (synth.h) against closed-form answers:
 * the vertical GRF impulse per cycle carries the emulated body weight (level * m * g * T), the
 * half-sine peak is pi m g_eff T / (2 tc), the pelvis height is periodic and its stance excursion
 * equals the spring-mass integral, the foot stays flat with the heel sphere fixed through
 * stance (checked on the model's own forward kinematics), the support column is (1 - level) BW;
 * bad inputs give errors, not crashes. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "hypoload/model.h"
#include "hypoload/synth.h"
#include "hypoload/synth_model.h"

#define MODEL_FILE "stdlib/models/hopper2d.osim"

static OsimModel *load(void) {
  OsimModel *m = NULL;
  HlError e;
  assert_int_equal(osim_read_file(MODEL_FILE, &m, &e), 0);
  return m;
}

static long col(const DataTable *t, const char *n) {
  long c = data_table_find(t, n);
  assert_true(c >= 0);
  return c;
}

/* heel and toe sphere positions at row r of the template */
static void foot_at(const OsimModel *m, const DataTable *K, size_t r, double heel[3], double toe[3]) {
  ModelTree *tr = NULL;
  HlError me;
  assert_int_equal(model_tree_new(m, &tr, &me), 0);
  int bodies[2];
  double pts[6];
  int found = 0;
  for (int i = 0; i < m->nmarkers; i++) {
    int k = !strcmp(m->markers[i].name, "contact_sphere1_r") ? 0 : !strcmp(m->markers[i].name, "contact_sphere2_r") ? 1 : -1;
    if (k < 0) continue;
    bodies[k] = m->markers[i].body;
    memcpy(pts + 3 * k, m->markers[i].location, sizeof(double) * 3);
    found++;
  }
  assert_int_equal(found, 2);
  SxFunc *f = model_station_func_new(tr, 2, bodies, pts, &me);
  assert_non_null(f);
  double q[16], pos[6], w[4096];
  assert_true(sx_func_work(f) <= 4096);
  for (int c = 0; c < m->ncoords; c++) q[c] = data_table_col(K, (size_t)c)[r];
  const double *in[3] = {q, NULL, NULL};
  double *out[3] = {NULL, NULL, NULL};
  out[sx_func_out_index(f, "pos")] = pos;
  for (int i = 0; i < sx_func_n_in(f); i++) in[i] = strcmp(sx_func_in_name(f, i), "q") ? NULL : q;
  sx_func_eval(f, in, out, w);
  memcpy(heel, pos, sizeof(double) * 3);
  memcpy(toe, pos + 3, sizeof(double) * 3);
  sx_func_free(f);
  model_tree_free(tr);
}

static void check_level(double level, double freq, double tc) {
  OsimModel *m = load();
  SynthHop h;
  synth_hop_defaults(&h);
  h.level = level, h.freq = freq, h.contact = tc, h.dt = 0.001;
  h.td0 = 0.1, h.duration = 0.1 + 2 / freq;
  DataTable *K = NULL, *G = NULL;
  HlError err = {0};
  assert_int_equal(synth_template(m, &h, &K, &G, &err), 0);
  double T = 1 / freq, ge = level * 9.81, bw = h.mass * 9.81;
  const double *fy = data_table_col(G, (size_t)col(G, "ground_force_vy"));
  const double *sup = data_table_col(G, (size_t)col(G, "bwss_force_vy"));
  const double *ty = data_table_col(K, (size_t)col(K, "pelvis_ty"));
  /* impulse over one cycle [td0, td0 + T] (trapezoid) and peak */
  double imp = 0, pk = 0;
  for (size_t r = 0; r + 1 < K->nrows; r++) {
    if (G->time[r] < h.td0 - 1e-9 || G->time[r + 1] > h.td0 + T + 1e-9) continue;
    imp += 0.5 * (fy[r] + fy[r + 1]) * (G->time[r + 1] - G->time[r]);
    pk = fmax(pk, fy[r]);
  }
  assert_true(fabs(imp - level * bw * T) < 2e-3 * level * bw * T);
  assert_true(fabs(pk - M_PI * h.mass * ge * T / (2 * tc)) < 1e-3 * pk);
  assert_true(fabs(sup[0] - (1 - level) * bw) < 1e-9);
  /* periodic pelvis height; minimum at mid-stance = spring-mass excursion */
  double v0 = ge * (T - tc) / 2;
  size_t r0 = (size_t)llround(h.td0 / h.dt), r1 = (size_t)llround((h.td0 + T) / h.dt), rm = (size_t)llround((h.td0 + tc / 2) / h.dt);
  assert_true(fabs(ty[r0] - ty[r1]) < v0 * h.dt + 1e-9); /* r1 is T rounded to the sample step */
  double w = M_PI / tc, fpk = M_PI * h.mass * ge * T / (2 * tc), c = tc / 2;
  double dy = -v0 * c + fpk / h.mass / w * (c - sin(w * c) / w) - ge * c * c / 2;
  assert_true(fabs(ty[rm] - ty[r0] - dy) < 1e-4); /* mid-stance rounded to the sample step */
  assert_true(dy < 0);
  /* stance: heel fixed, foot flat (heel and toe at the same height as standing) */
  double h0[3], t0[3], h1[3], t1[3];
  foot_at(m, K, r0, h0, t0);
  foot_at(m, K, rm, h1, t1);
  assert_true(fabs(h1[0] - h0[0]) < 1e-6 && fabs(h1[1] - h0[1]) < 1e-6);
  assert_true(fabs((t1[1] - h1[1]) - (t0[1] - h0[1])) < 1e-6);
  /* flight: the foot is off the ground at mid-flight */
  size_t rf = (size_t)llround((h.td0 + tc + (T - tc) / 2) / h.dt);
  foot_at(m, K, rf, h1, t1);
  assert_true(h1[1] > h0[1] + 0.005 && t1[1] > t0[1] + 0.005);
  assert_true(fy[rf] == 0);
  double ty_mid = ty[rm];
  data_table_free(K);
  data_table_free(G);
  /* a soft ground (the contact spheres' Hertz coefficient of six paper spheres): at mid-stance the
   * flat foot has sunk (F / k)^(2/3) with F the template force there; the pelvis is unchanged */
  assert_true(fabs(contact_hertz_coeff(1e6, 0.02) - 4.0 / 3 * 5000 * 10) < 1e-9); /* k = 1e4 / 2, sqrt(0.02 k) = 10 */
  h.ground_k = 6 * contact_hertz_coeff(1e6, 0.02);
  assert_int_equal(synth_template(m, &h, &K, &G, &err), 0);
  double sink = pow(data_table_col(G, (size_t)col(G, "ground_force_vy"))[rm] / h.ground_k, 2.0 / 3.0);
  foot_at(m, K, rm, h1, t1);
  print_message("sink at mid-stance %.2f mm (%.0f N)\n", 1000 * sink, data_table_col(G, (size_t)col(G, "ground_force_vy"))[rm]);
  assert_true(sink > 0.001 && fabs(h1[1] - (h0[1] - sink)) < 1e-6 && fabs((t1[1] - h1[1]) - (t0[1] - h0[1])) < 1e-6);
  assert_true(fabs(data_table_col(K, (size_t)col(K, "pelvis_ty"))[rm] - ty_mid) < 1e-12);
  data_table_free(K);
  data_table_free(G);
  h.ground_k = -1;
  assert_true(synth_template(m, &h, &K, &G, &err) < 0);
  assert_non_null(strstr(err.msg, "ground stiffness"));
  osim_free(m);
}

static void test_moon(void **st) {
  (void)st;
  check_level(0.17, 1.88, 0.29);
}

static void test_earth(void **st) {
  (void)st;
  check_level(1.0, 1.85, 0.34);
}

static void test_half(void **st) {
  (void)st;
  check_level(0.5, 2.16, 0.32);
}

static void test_bad_inputs(void **st) {
  (void)st;
  OsimModel *m = load();
  SynthHop h;
  synth_hop_defaults(&h);
  h.duration = 1;
  DataTable *K = NULL, *G = NULL;
  HlError err = {0};
  h.contact = 0.6; /* longer than the cycle */
  assert_true(synth_template(m, &h, &K, &G, &err) < 0);
  assert_non_null(strstr(err.msg, "contact time"));
  assert_null(K);
  synth_hop_defaults(&h);
  h.duration = 1, h.level = 0;
  assert_true(synth_template(m, &h, &K, &G, &err) < 0);
  assert_non_null(strstr(err.msg, "gravity level"));
  synth_hop_defaults(&h);
  h.duration = 1, h.freq = NAN;
  assert_true(synth_template(m, &h, &K, &G, &err) < 0);
  synth_hop_defaults(&h);
  h.duration = 1, h.crouch = NAN;
  assert_true(synth_template(m, &h, &K, &G, &err) < 0);
  osim_free(m);
  /* a model without the heel marker */
  static const char doc[] =
      "<OpenSimDocument Version=\"40000\"><Model name=\"x\"><BodySet><objects>"
      "<Body name=\"b\"><mass>1</mass><mass_center>0 0 0</mass_center><inertia>1 1 1 0 0 0</inertia></Body>"
      "</objects></BodySet></Model></OpenSimDocument>";
  HlError oe;
  if (osim_read_memory(doc, sizeof doc - 1, "tiny.osim", &m, &oe) == 0) {
    synth_hop_defaults(&h);
    h.duration = 1;
    assert_true(synth_template(m, &h, &K, &G, &err) < 0);
    osim_free(m);
  }
}

/* synth_solve into a fresh temporary directory (dir: a mkdtemp template), which must succeed */
static void solve_in_tmp(const OsimModel *m, const SynthHop *h, const SynthSolveOptions *o, char *dir, TrackResult *r,
                         int *muscle, HlError *err) {
  assert_non_null(mkdtemp(dir));
  int rc = synth_solve(m, h, o, dir, "hop", r, muscle, err);
  if (rc) print_message("%s %s\n", err->msg, r->message);
  assert_int_equal(rc, 0);
}

static void remove_dir(const char *dir) {
  char cmd[300];
  snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
  assert_int_equal(system(cmd), 0);
}

/* The periodic predictive hop (synth_solve, coarse mesh and surrogates to stay fast): the states
 * at both ends agree, the vertical impulse per cycle carries the emulated weight m g_eff T
 * (within 1 %: with x(T) = x(0) the body's vertical momentum returns), the tiled record repeats
 * with period T and has no jump where the copies meet; periodic-only options are refused on a
 * non-periodic solution. */
static void test_periodic_hop(void **st) {
  (void)st;
  OsimModel *m = load();
  SynthHop h;
  synth_hop_defaults(&h);
  h.level = 0.5, h.freq = 2.16, h.contact = 0.32, h.duration = 1; /* periodic: duration and td0 replaced */
  SynthSolveOptions o;
  synth_solve_defaults(&o);
  o.N = 16, o.n_samples = 300, o.contact = 0, o.s_rot = 10 * M_PI / 180, o.s_grf_v = 0, o.acc_weight = 1000, o.max_iter = 500;
  char dir[] = "/tmp/hl_synth_XXXXXX";
  HlError err = {0};
  TrackResult r;
  int muscle[64];
  solve_in_tmp(m, &h, &o, dir, &r, muscle, &err);
  double T = 1 / h.freq, bw = h.mass * h.g0, step = T / r.nt;
  assert_int_equal(r.nt, 16);
  assert_true(fabs(r.t[r.nt - 1] + step - T) < 1e-9); /* exactly one period */
  print_message("periodicity %.3g, %d iterations\n", r.x0_periodic_err, r.iters[0]);
  assert_true(r.x0_periodic_err < 1e-6);
  for (int i = 0; i < r.nx; i++) assert_true(fabs(r.x_end[i] - r.x_start[i]) < 1e-6);
  /* no force at the ends (mid-flight) */
  assert_true(r.grf[1] == 0 && r.grf[(size_t)(r.nt - 1) * 3 * r.ngrf + 1] == 0);
  double imp = 0;
  for (int k = 0; k < r.nt; k++) imp += r.grf[(size_t)k * 3 * r.ngrf + 1] * step; /* the piecewise-constant control */
  print_message("impulse %.4f BW s, level BW T %.4f BW s (ratio %.5f); model mass %.3f kg\n", imp / bw, h.level * T,
                imp / (h.level * bw * T), osim_total_mass(m));
  assert_true(fabs(imp - h.level * bw * T) < 0.01 * h.level * bw * T);
  /* tile it: first touchdown at 0.17 s, one cycle, 0.2 s after; no noise to compare copies */
  SynthNoise nz;
  synth_noise_defaults(&nz);
  nz.angle = nz.translation = nz.force = nz.cop = nz.moment = 0, nz.dt = 0.002;
  SynthRecord rec = {0.17, 1, 0.2};
  assert_int_equal(synth_write(m, &h, &r, muscle, &nz, &rec, dir, "hop", &err), 0);
  char path[256];
  snprintf(path, sizeof path, "%s/hop.mot", dir);
  DataTable *K = NULL, *G = NULL, *Tr = NULL;
  HlError de;
  assert_int_equal(data_table_read(path, NULL, &K, &de), 0);
  snprintf(path, sizeof path, "%s/hop_grf.mot", dir);
  assert_int_equal(data_table_read(path, NULL, &G, &de), 0);
  snprintf(path, sizeof path, "%s/hop_truth.sto", dir);
  assert_int_equal(data_table_read(path, NULL, &Tr, &de), 0);
  double dur = 0.17 + T + 0.2;
  assert_true(fabs(K->time[K->nrows - 1] - dur) < nz.dt);
  /* period T: a sample and the one T later agree (up to the file's digits); the largest
   * sample-to-sample step anywhere is small (no jump where the copies meet) */
  size_t shift = (size_t)0, nr = K->nrows;
  double best = 1;
  for (size_t i = 1; i < nr; i++)
    if (fabs(K->time[i] - K->time[0] - T) < best) best = fabs(K->time[i] - K->time[0] - T), shift = i;
  for (size_t c = 0; c < K->ncols; c++) {
    const double *x = data_table_col(K, c);
    double maxstep = 0;
    for (size_t i = 1; i < nr; i++) maxstep = fmax(maxstep, fabs(x[i] - x[i - 1]));
    assert_true(maxstep < 0.02); /* rad or m per 2 ms */
    if (fabs(K->time[shift] - K->time[0] - T) < 1e-9) /* the sample step divides T only by chance */
      for (size_t i = 0; i + shift < nr; i++) assert_true(fabs(x[i + shift] - x[i]) < 1e-6);
  }
  /* the same at the wrap point itself: the hermite segment from the last mesh point back to the first */
  long ty = data_table_find(K, "pelvis_ty");
  assert_true(ty >= 0);
  double tdc = synth_cycle_touchdown(&h); /* the cycle's touchdown: its first contact interval */
  for (int k = 0; k < r.nt; k++)
    if (r.grf[(size_t)k * 3 * r.ngrf + 1] > 20) {
      tdc = r.t[k];
      break;
    }
  assert_true(fabs(tdc - synth_cycle_touchdown(&h)) <= step);
  double wrap = 0.17 - tdc + T; /* record time of the cycle's end (= start) */
  for (size_t i = 2; i < nr; i++)
    if (K->time[i - 1] <= wrap && K->time[i] > wrap) {
      double d1 = data_table_col(K, (size_t)ty)[i] - data_table_col(K, (size_t)ty)[i - 1];
      double d0 = data_table_col(K, (size_t)ty)[i - 1] - data_table_col(K, (size_t)ty)[i - 2];
      assert_true(fabs(d1 - d0) < 1e-4); /* smooth: the step hardly changes across the wrap */
    }
  /* two touchdowns 0.17 s and 0.17 s + T into the record, the force 0 before the first */
  long fy = data_table_find(G, "ground_force_vy");
  int ntd = 0;
  for (size_t i = 1; i < G->nrows; i++) {
    double a = data_table_col(G, (size_t)fy)[i - 1], b = data_table_col(G, (size_t)fy)[i];
    if (a < 20 && b >= 20) {
      double t = G->time[i];
      assert_true(fabs(t - (0.17 + ntd * T)) < 2 * step);
      ntd++;
    }
  }
  assert_int_equal(ntd, 2);
  /* truth: the tiled mesh points, increasing times, inside the record */
  assert_true(Tr->nrows > (size_t)r.nt);
  for (size_t i = 1; i < Tr->nrows; i++) assert_true(Tr->time[i] > Tr->time[i - 1]);
  assert_true(Tr->time[0] >= 0 && Tr->time[Tr->nrows - 1] <= dur + 1e-9);
  /* the ID file is a lab's: the inverse dynamics of the files just written through the paper's
   * 6 Hz pipeline, close to the solution's own knee moment (truth) but not a copy of it; with
   * lab_id = 0 it is the solution's moment itself, linearly interpolated between mesh points */
  long kt = data_table_find(Tr, "knee_angle_r_moment");
  assert_true(kt >= 0);
  for (int lab = 1; lab >= 0; lab--) {
    nz.lab_id = lab;
    assert_int_equal(synth_write(m, &h, &r, muscle, &nz, &rec, dir, "hop", &err), 0);
    DataTable *I = NULL;
    snprintf(path, sizeof path, "%s/hop_id.sto", dir);
    assert_int_equal(data_table_read(path, NULL, &I, &de), 0);
    long ki = data_table_find(I, "knee_angle_r_moment");
    assert_true(ki >= 0);
    double e2 = 0, emax = 0, pk = 0;
    size_t ne = 0;
    for (size_t i = 0; i < I->nrows; i++) {
      double t = I->time[i];
      if (t < 0.17 || t > 0.17 + T || t < Tr->time[0] || t > Tr->time[Tr->nrows - 1]) continue; /* one cycle, off the edges */
      size_t j = 1;
      while (j + 1 < Tr->nrows && Tr->time[j] < t) j++;
      double f = (t - Tr->time[j - 1]) / (Tr->time[j] - Tr->time[j - 1]);
      double tv = (1 - f) * data_table_col(Tr, (size_t)kt)[j - 1] + f * data_table_col(Tr, (size_t)kt)[j];
      double d = data_table_col(I, (size_t)ki)[i] - tv;
      e2 += d * d, emax = fmax(emax, fabs(d)), pk = fmax(pk, fabs(tv)), ne++;
    }
    double rms = sqrt(e2 / (double)ne);
    print_message("ID file (%s): knee moment RMS difference from the truth %.3g N m (peak %.1f N m)\n",
                  lab ? "lab" : "solution", rms, pk);
    if (lab) assert_true(rms < 0.2 * pk && rms > 1e-3 * pk);
    else assert_true(emax < 1e-6 * pk);
    data_table_free(I);
  }
  data_table_free(K), data_table_free(G), data_table_free(Tr);
  /* bad input: tiling a solution that is not periodic; no GRF term without periodicity */
  double save = r.x0_periodic_err;
  r.x0_periodic_err = NAN;
  assert_true(synth_write(m, &h, &r, muscle, &nz, &rec, dir, "bad", &err) < 0);
  assert_non_null(strstr(err.msg, "needs a periodic solution"));
  r.x0_periodic_err = save;
  rec.cycles = 0;
  assert_true(synth_write(m, &h, &r, muscle, &nz, &rec, dir, "bad", &err) < 0);
  assert_non_null(strstr(err.msg, "cycles 0"));
  track_result_free(&r);
  o.periodic = 0, o.s_grf_v = 0;
  assert_true(synth_solve(m, &h, &o, dir, "bad", &r, muscle, &err) < 0);
  assert_non_null(strstr(err.msg, "needs the periodic problem"));
  track_result_free(&r);
  o.periodic = 2;
  assert_true(synth_solve(m, &h, &o, dir, "bad", &r, muscle, &err) < 0);
  assert_non_null(strstr(err.msg, "periodic = 2"));
  track_result_free(&r);
  remove_dir(dir);
  osim_free(m);
}

/* The periodic hop with the contact spheres (synth's default): the GRF is the spheres' force,
 * the flight phase is prescribed (heel and toe at least flight_clearance above the ground away
 * from the template's contact) and the contact is free. Periodic, the impulse carries the
 * emulated weight, nothing touches the ground in mid-flight, the force rises and falls over a
 * contact time near the target. */
static void test_contact_hop(void **st) {
  (void)st;
  OsimModel *m = load();
  SynthHop h;
  synth_hop_defaults(&h);
  h.level = 0.5, h.freq = 2.16, h.contact = 0.32;
  SynthSolveOptions o;
  synth_solve_defaults(&o);
  o.N = 20, o.n_samples = 300, o.contact = 1, o.s_rot = 10 * M_PI / 180, o.s_grf_v = 50, o.max_iter = 1000;
  o.flight_clearance = 0.005, o.flight_margin = 1;
  char dir[] = "/tmp/hl_synth_XXXXXX";
  HlError err = {0};
  TrackResult r;
  int muscle[64];
  solve_in_tmp(m, &h, &o, dir, &r, muscle, &err);
  assert_true(r.nspheres >= 2 && r.grf_spheres);
  double T = 1 / h.freq, bw = h.mass * h.g0, step = T / r.nt, td0 = synth_cycle_touchdown(&h);
  print_message("periodicity %.3g, %d iterations\n", r.x0_periodic_err, r.iters[0]);
  assert_true(r.x0_periodic_err < 1e-6);
  double imp = 0, peak = 0, tc = 0, flight_max = 0;
  for (int k = 0; k < r.nt; k++) {
    double f = r.grf_spheres[(size_t)k * 3 * r.ngrf + 1];
    assert_true(fabs(f - r.grf[(size_t)k * 3 * r.ngrf + 1]) < 1e-3 * bw); /* u_GRF is the spheres' sum */
    imp += f * step, peak = fmax(peak, f), tc += f > 20 ? step : 0;
    double t = r.t[k];
    if (t < td0 - 2 * step || t > td0 + h.contact + 2 * step) flight_max = fmax(flight_max, f);
  }
  print_message("impulse ratio %.4f, peak %.3f BW, contact %.3f s (target %.3f), mid-flight force <= %.2f N\n",
                imp / (h.level * bw * T), peak / bw, tc, h.contact, flight_max);
  assert_true(fabs(imp - h.level * bw * T) < 0.02 * h.level * bw * T);
  assert_true(flight_max < 15); /* 5 mm above the ground the smooth contact carries a few N per sphere, 36 N at 0 mm */
  assert_true(fabs(tc - h.contact) <= 3 * step);
  assert_true(peak > h.level * bw && peak < 4 * h.level * bw);
  track_result_free(&r);
  o.flight_margin = -1; /* a bad margin is refused */
  assert_true(synth_solve(m, &h, &o, dir, "bad", &r, muscle, &err) < 0);
  assert_non_null(strstr(err.msg, "flight_margin -1"));
  track_result_free(&r);
  remove_dir(dir);
  osim_free(m);
}

/* ---- the 3-D participant (stdlib/models/fullbody3d.osim) ----------------------------------- */
#define MODEL3D_FILE "stdlib/models/fullbody3d.osim"

/* positions (ground) of every contact-sphere marker at row r of K; names[i] their markers */
static int spheres_at(const OsimModel *m, const DataTable *K, size_t r, double *pos, const char **names) {
  ModelTree *tr = NULL;
  HlError me;
  assert_int_equal(model_tree_new(m, &tr, &me), 0);
  int bodies[16], ns = 0;
  double pts[48];
  for (int i = 0; i < m->nmarkers && ns < 16; i++) {
    if (strncmp(m->markers[i].name, "contact_sphere", 14)) continue;
    bodies[ns] = m->markers[i].body, names[ns] = m->markers[i].name;
    memcpy(pts + 3 * ns, m->markers[i].location, sizeof(double) * 3);
    ns++;
  }
  SxFunc *f = model_station_func_new(tr, ns, bodies, pts, &me);
  assert_non_null(f);
  double q[64], *w = calloc(sx_func_work(f) + 1, sizeof *w);
  assert_non_null(w);
  for (int c = 0; c < m->ncoords; c++) q[c] = data_table_col(K, (size_t)data_table_find(K, m->coords[c].name))[r];
  const double *in[4] = {0};
  double *out[4] = {0};
  out[sx_func_out_index(f, "pos")] = pos;
  for (int i = 0; i < sx_func_n_in(f); i++) in[i] = strcmp(sx_func_in_name(f, i), "q") ? NULL : q;
  sx_func_eval(f, in, out, w);
  free(w);
  sx_func_free(f);
  model_tree_free(tr);
  return ns;
}

/* The 3-D template: the stance foot flat (every right sphere at its standing height, i.e. no
 * pitch or roll) and not moving (x, z of every sphere fixed) through stance, the left foot's
 * six spheres at least 5 cm above the ground at every sample, the right foot's spheres centred
 * under the whole-body mass centre, the arms and lumbar at 0, the template periodic; a sin^k
 * force keeps the impulse and has the peak asked for. */
static void test_template_3d(void **st) {
  (void)st;
  OsimModel *m = NULL;
  HlError e;
  assert_int_equal(osim_read_file(MODEL3D_FILE, &m, &e), 0);
  assert_true(synth_model_is_3d(m));
  OsimModel *m2 = load();
  assert_false(synth_model_is_3d(m2));
  osim_free(m2);
  /* the shape exponent: pi / 2 is the half sine, 2 is sin^2 (mean 1/2) */
  assert_true(fabs(synth_grf_shape_exponent(M_PI / 2) - 1) < 1e-9);
  assert_true(fabs(synth_grf_shape_exponent(2) - 2) < 1e-9);
  assert_true(isnan(synth_grf_shape_exponent(0.9)));
  const double levels[2] = {0.17, 1}, freqs[2] = {1.88, 1.85}, tcs[2] = {0.29, 0.34}, peaks[2] = {0.67, 2.76};
  for (int L = 0; L < 2; L++) {
    SynthHop h;
    synth_hop_defaults(&h);
    h.level = levels[L], h.freq = freqs[L], h.contact = tcs[L], h.dt = 0.002;
    h.td0 = 0.05, h.duration = 0.05 + 1 / h.freq;
    double T = 1 / h.freq, bw = h.mass * h.g0;
    h.grf_k = synth_grf_shape_exponent(peaks[L] * h.contact / (h.level * T));
    DataTable *K = NULL, *G = NULL;
    HlError err = {0};
    assert_int_equal(synth_template(m, &h, &K, &G, &err), 0);
    const double *fy = data_table_col(G, (size_t)col(G, "ground_force_vy"));
    double imp = 0, pk = 0;
    for (size_t r = 0; r + 1 < G->nrows; r++) {
      if (G->time[r] < h.td0 - 1e-9 || G->time[r + 1] > h.td0 + T + 1e-9) continue;
      imp += 0.5 * (fy[r] + fy[r + 1]) * (G->time[r + 1] - G->time[r]);
      pk = fmax(pk, fy[r]);
    }
    print_message("%.2f g: k %.3f, impulse %.4f BW s (level T %.4f), peak %.3f BW (asked %.2f)\n", h.level, h.grf_k, imp / bw, h.level * T, pk / bw,
                  peaks[L]);
    assert_true(fabs(imp - h.level * bw * T) < 3e-3 * h.level * bw * T);
    assert_true(fabs(pk / bw - peaks[L]) < 0.005 * peaks[L]);
    /* the sin^k stance excursion: the template's pelvis height against a direct double
     * integration of F/m - g_eff from the touchdown speed */
    const double *ty = data_table_col(K, (size_t)col(K, "pelvis_ty"));
    size_t r0 = (size_t)llround(h.td0 / h.dt), rm = (size_t)llround((h.td0 + h.contact / 2) / h.dt);
    double ge = h.level * h.g0, v = -ge * (T - h.contact) / 2, y = 0, dtn = 1e-5;
    for (double t = 0; t < G->time[rm] - h.td0 - 1e-12; t += dtn) {
      double f0 = pk * pow(sin(M_PI * t / h.contact), h.grf_k), f1 = pk * pow(sin(M_PI * fmin(t + dtn, h.contact) / h.contact), h.grf_k);
      double a0 = f0 / h.mass - ge, a1 = f1 / h.mass - ge;
      y += v * dtn + (2 * a0 + a1) * dtn * dtn / 6, v += 0.5 * (a0 + a1) * dtn;
    }
    assert_true(fabs(ty[rm] - ty[r0] - y) < 2e-4);
    /* stance: flat and fixed; flight: clear; left foot always clear; the foot under the mass centre */
    double p0[48], p1[48];
    const char *nm[16];
    int ns = spheres_at(m, K, r0, p0, nm);
    assert_int_equal(ns, 12);
    double worst_flat = 0, worst_fix = 0, left_min = INFINITY;
    for (size_t r = 0; r < K->nrows; r++) {
      spheres_at(m, K, r, p1, nm);
      double ph = fmod(K->time[r] - h.td0 + 10 * T, T);
      for (int i = 0; i < ns; i++) {
        size_t len = strlen(nm[i]);
        if (nm[i][len - 1] == 'l') {
          left_min = fmin(left_min, p1[3 * i + 1]);
          continue;
        }
        if (ph < h.contact) {
          worst_flat = fmax(worst_flat, fabs(p1[3 * i + 1] - p0[3 * i + 1]));
          worst_fix = fmax(worst_fix, fmax(fabs(p1[3 * i] - p0[3 * i]), fabs(p1[3 * i + 2] - p0[3 * i + 2])));
        }
      }
    }
    print_message("stance: sphere heights within %.2g m, x/z within %.2g m; left spheres >= %.3f m\n", worst_flat, worst_fix, left_min);
    assert_true(worst_flat < 1e-6 && worst_fix < 1e-6);
    assert_true(left_min > 0.05);
    /* the calcaneal spheres touch the ground at touchdown (standing height: 0.02 m centres) */
    for (int i = 0; i < ns; i++)
      if (strstr(nm[i], "_r") && strcmp(nm[i], "contact_sphere4_r") && strcmp(nm[i], "contact_sphere6_r")) assert_true(fabs(p0[3 * i + 1] - 0.02) < 1e-6);
    static const char *const zero[] = {"lumbar_extension", "lumbar_bending", "arm_flex_r", "elbow_flex_l", "pelvis_list", "pelvis_rotation", "pelvis_tz"};
    for (size_t z = 0; z < sizeof zero / sizeof zero[0]; z++) {
      const double *x = data_table_col(K, (size_t)col(K, zero[z]));
      for (size_t r = 0; r < K->nrows; r++) assert_true(x[r] == 0);
    }
    /* periodic: the sample one period after the first */
    size_t rT = (size_t)llround(T / h.dt);
    if (fabs(K->time[rT] - T) < 1e-9)
      for (size_t c = 0; c < K->ncols; c++) assert_true(fabs(data_table_col(K, c)[rT] - data_table_col(K, c)[0]) < 1e-6);
    data_table_free(K);
    data_table_free(G);
  }
  osim_free(m);
}

/* A model with coordinates held (synth_model_freeze): its forward kinematics at any value of
 * the free coordinates is the full model's with the held ones at their values; muscles, markers
 * and bodies keep their indices; actuators of held coordinates are gone; a model with nothing
 * free is refused. */
static void test_freeze(void **st) {
  (void)st;
  OsimModel *m = NULL;
  HlError e;
  assert_int_equal(osim_read_file(MODEL3D_FILE, &m, &e), 0);
  int n = m->ncoords;
  unsigned char fr[64] = {0};
  double qh[64], q[64], qr[64];
  const char *freen[] = {"pelvis_tilt", "pelvis_ty", "hip_flexion_r", "knee_angle_r", "ankle_angle_r", "subtalar_angle_r"};
  for (int c = 0; c < n; c++) qh[c] = 0.1 * sin(1.0 + c) * (m->coords[c].motion == OSIM_MOTION_TRANSLATIONAL ? 0.1 : 1);
  for (size_t i = 0; i < 6; i++) fr[osim_find_coord(m, freen[i])] = 1;
  SynthFrozen fz;
  assert_int_equal(synth_model_freeze(m, fr, qh, &fz, &e), 0);
  assert_int_equal(fz.model.ncoords, 6);
  assert_int_equal(fz.model.nmuscles, m->nmuscles);
  assert_int_equal(fz.model.nmarkers, m->nmarkers);
  assert_int_equal(fz.model.nactuators, 2); /* tau_pelvis_tilt and tau_pelvis_ty (pelvis residuals) */
  ModelTree *t1 = NULL, *t2 = NULL;
  assert_int_equal(model_tree_new(m, &t1, &e), 0);
  assert_int_equal(model_tree_new(&fz.model, &t2, &e), 0);
  int nmk = m->nmarkers, bodies[80];
  double pts[240];
  for (int i = 0; i < nmk; i++) bodies[i] = m->markers[i].body, memcpy(pts + 3 * i, m->markers[i].location, sizeof(double) * 3);
  SxFunc *f1 = model_station_func_new(t1, nmk, bodies, pts, &e), *f2 = model_station_func_new(t2, nmk, bodies, pts, &e);
  assert_non_null(f1);
  assert_non_null(f2);
  double *w1 = calloc(sx_func_work(f1) + 1, sizeof(double)), *w2 = calloc(sx_func_work(f2) + 1, sizeof(double));
  double p1[240], p2[240];
  for (int trial = 0; trial < 3; trial++) {
    memcpy(q, qh, sizeof q);
    for (int j = 0; j < fz.model.ncoords; j++) qr[j] = q[fz.full_of[j]] = 0.3 * cos(trial + 2.0 * j) + (j == 1 ? 1.0 : 0);
    const double *in[4] = {0};
    double *out[4] = {0};
    for (int i = 0; i < sx_func_n_in(f1); i++) in[i] = strcmp(sx_func_in_name(f1, i), "q") ? NULL : q;
    out[sx_func_out_index(f1, "pos")] = p1;
    sx_func_eval(f1, in, out, w1);
    for (int i = 0; i < sx_func_n_in(f2); i++) in[i] = strcmp(sx_func_in_name(f2, i), "q") ? NULL : qr;
    out[sx_func_out_index(f2, "pos")] = p2;
    sx_func_eval(f2, in, out, w2);
    double d = 0;
    for (int i = 0; i < 3 * nmk; i++) d = fmax(d, fabs(p1[i] - p2[i]));
    print_message("held model: markers within %.2g m of the full model's\n", d);
    assert_true(d < 1e-6); /* the full model smooths its spline knots by 5 mrad, the held constant is exact */
  }
  free(w1), free(w2);
  sx_func_free(f1), sx_func_free(f2);
  model_tree_free(t1), model_tree_free(t2);
  synth_frozen_free(&fz);
  memset(fr, 0, sizeof fr);
  assert_true(synth_model_freeze(m, fr, qh, &fz, &e) < 0);
  assert_non_null(strstr(e.msg, "every coordinate"));
  synth_frozen_free(&fz);
  osim_free(m);
}

/* The 3-D lab files (synth_write on a 3-D model), from a stand-in solution made of the template
 * itself (no solve: cheap): the .trc holds the 46 anatomical markers where the model's forward
 * kinematics puts them at the written IK (noise off), the GRF file both plates (the left one
 * empty), the truth the generalized forces of the coordinates that have them only. */
static void test_write_3d(void **st) {
  (void)st;
  OsimModel *m = NULL;
  HlError e = {0};
  assert_int_equal(osim_read_file(MODEL3D_FILE, &m, &e), 0);
  SynthHop h;
  synth_hop_defaults(&h);
  h.level = 0.5, h.freq = 2.16, h.contact = 0.32;
  int N = 24, n = m->ncoords;
  double T = 1 / h.freq;
  h.td0 = (T - h.contact) / 2, h.duration = T, h.dt = T / N;
  DataTable *K = NULL, *G = NULL;
  assert_int_equal(synth_template(m, &h, &K, &G, &e), 0);
  assert_int_equal((int)K->nrows, N + 1);
  TrackResult r;
  memset(&r, 0, sizeof r);
  arena_init(&r.arena);
  r.nt = r.N = N, r.ncoords = n, r.ngrf = 1, r.njoints = m->njoints, r.nmuscles = 0, r.x0_periodic_err = 0;
  r.t = arena_calloc(&r.arena, (size_t)N, sizeof(double));
  r.q = arena_calloc(&r.arena, (size_t)N * n, sizeof(double));
  r.qd = arena_calloc(&r.arena, (size_t)N * n, sizeof(double));
  r.tau = arena_calloc(&r.arena, (size_t)N * n, sizeof(double));
  r.grf = arena_calloc(&r.arena, (size_t)N * 3, sizeof(double));
  r.jrf = arena_calloc(&r.arena, (size_t)N * 6 * m->njoints, sizeof(double));
  for (int k = 0; k < N; k++) {
    r.t[k] = K->time[k];
    for (int c = 0; c < n; c++) {
      const double *x = data_table_col(K, (size_t)c);
      r.q[(size_t)k * n + c] = x[k];
      r.qd[(size_t)k * n + c] = (x[(k + 1) % N] - x[(k + N - 1) % N]) / (2 * h.dt);
      r.tau[(size_t)k * n + c] = c < 6 ? 1.0 + c : NAN; /* the pelvis "solved", the rest held */
    }
    r.grf[3 * k + 1] = data_table_col(G, 1)[k];
  }
  SynthNoise nz;
  synth_noise_defaults(&nz);
  nz.angle = nz.translation = nz.force = nz.cop = nz.moment = nz.marker = 0, nz.lab_id = 0;
  SynthRecord rec = {0.1, 1, 0.1};
  char dir[] = "/tmp/hl_synth3d_XXXXXX";
  assert_non_null(mkdtemp(dir));
  int muscle[1] = {0};
  int rc = synth_write(m, &h, &r, muscle, &nz, &rec, dir, "hop", &e);
  if (rc) print_message("%s\n", e.msg);
  assert_int_equal(rc, 0);
  char path[256];
  DataTable *I = NULL, *M = NULL, *F = NULL, *Tr = NULL;
  snprintf(path, sizeof path, "%s/hop.mot", dir);
  assert_int_equal(data_table_read(path, NULL, &I, &e), 0);
  snprintf(path, sizeof path, "%s/hop.trc", dir);
  assert_int_equal(data_table_read(path, NULL, &M, &e), 0);
  snprintf(path, sizeof path, "%s/hop_grf.mot", dir);
  assert_int_equal(data_table_read(path, NULL, &F, &e), 0);
  snprintf(path, sizeof path, "%s/hop_truth.sto", dir);
  assert_int_equal(data_table_read(path, NULL, &Tr, &e), 0);
  assert_int_equal((int)M->ncols, 3 * 46);
  assert_int_equal((int)M->nrows, (int)I->nrows);
  /* markers = forward kinematics of the IK file */
  ModelTree *tree = NULL;
  assert_int_equal(model_tree_new(m, &tree, &e), 0);
  int bodies[46], nmk = 0;
  double pts[3 * 46], pos[3 * 46], q[64];
  long mcol[46];
  for (int i = 0; i < m->nmarkers; i++) {
    if (!strncmp(m->markers[i].name, "contact_sphere", 14)) continue;
    char nm[96];
    snprintf(nm, sizeof nm, "%s_x", m->markers[i].name);
    mcol[nmk] = data_table_find(M, nm);
    assert_true(mcol[nmk] >= 0);
    bodies[nmk] = m->markers[i].body;
    memcpy(pts + 3 * nmk, m->markers[i].location, sizeof(double) * 3);
    nmk++;
  }
  SxFunc *f = model_station_func_new(tree, nmk, bodies, pts, &e);
  assert_non_null(f);
  double *w = calloc(sx_func_work(f) + 1, sizeof *w);
  double worst = 0;
  for (size_t row = 0; row < I->nrows; row += 7) {
    for (int c = 0; c < n; c++) q[c] = data_table_col(I, (size_t)data_table_find(I, m->coords[c].name))[row];
    const double *in[4] = {0};
    double *out[4] = {0};
    for (int i = 0; i < sx_func_n_in(f); i++) in[i] = strcmp(sx_func_in_name(f, i), "q") ? NULL : q;
    out[sx_func_out_index(f, "pos")] = pos;
    sx_func_eval(f, in, out, w);
    for (int j = 0; j < nmk; j++)
      for (int d = 0; d < 3; d++) worst = fmax(worst, fabs(data_table_col(M, (size_t)mcol[j] + (size_t)d)[row] - pos[3 * j + d]));
  }
  print_message(".trc against the IK's forward kinematics: within %.2g m\n", worst);
  assert_true(worst < 1e-6);
  free(w);
  sx_func_free(f);
  model_tree_free(tree);
  /* both plates; the left empty, its CoP under the held foot; the truth's generalized forces */
  static const char *const plate[] = {"ground_torque_y", "1_ground_force_vx", "1_ground_force_vy", "1_ground_force_vz", "1_ground_force_px",
                                      "1_ground_force_pz", "1_ground_torque_y", "bwss_force_vy"};
  for (size_t i = 0; i < sizeof plate / sizeof plate[0]; i++) assert_true(data_table_find(F, plate[i]) >= 0);
  for (size_t row = 0; row < F->nrows; row++) assert_true(data_table_col(F, (size_t)data_table_find(F, "1_ground_force_vy"))[row] == 0);
  assert_true(data_table_col(F, (size_t)data_table_find(F, "1_ground_force_pz"))[0] < -0.05); /* the left foot, z < 0 */
  assert_true(data_table_find(Tr, "pelvis_tilt_moment") >= 0 && data_table_find(Tr, "knee_angle_r_moment") < 0);
  data_table_free(I), data_table_free(M), data_table_free(F), data_table_free(Tr);
  data_table_free(K), data_table_free(G);
  track_result_free(&r);
  remove_dir(dir);
  osim_free(m);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_moon),
      cmocka_unit_test(test_earth),
      cmocka_unit_test(test_half),
      cmocka_unit_test(test_bad_inputs),
      cmocka_unit_test(test_periodic_hop),
      cmocka_unit_test(test_contact_hop),
      cmocka_unit_test(test_template_3d),
      cmocka_unit_test(test_freeze),
      cmocka_unit_test(test_write_3d),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
