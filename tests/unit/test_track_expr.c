/* test_track_expr.c: problem cost terms and constraints compiled to sx at one point, on a
 * hand-built TrackExprVars (6 coordinates, 3 muscles, one or two feet of GRF, 2 reserves):
 * every op and set against C formulas at random values, every cowburn2024 term (the real stdlib
 * protocol) against FORMULATION.md 6.3 written out by hand, a changed weight, constraints, and
 * the error messages. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>
#include "oracle_dir.h"

#include "hypoload/lang.h"
#include "hypoload/track.h"
#include "hypoload/track_expr.h"

/* The error's first line as hl_error_format prints it: "file:line:col: error: message". */
static const char *shown(const HlError *e) {
  static char buf[2048];
  hl_error_format(e, buf, sizeof buf);
  buf[strcspn(buf, "\n")] = 0;
  return buf;
}

enum { NC = 6, NM = 3, NG = 6, NR = 2, MAXS = 128 };

/* coordinates: pelvis_tilt (pelvis), pelvis_tx (pelvis, m), hip_r, knee_r, lumbar (no moment
 * reference), locked (no reference at all) */
static const char *const cname[NC] = {"pelvis_tilt", "pelvis_tx", "hip_r", "knee_r", "lumbar", "locked"};
static const int ctrans[NC] = {0, 1, 0, 0, 0, 0};
static const int cpelvis[NC] = {1, 1, 0, 0, 0, 0};
static const char *const mname[NM] = {"m0", "m1", "m2"};
static const char *const rname[NR] = {"hip_r", "knee_r"};
static const double vfrac[NM] = {10, 30, 60};

typedef struct {
  SxGraph *g;
  Sx q[NC], qd[NC], qdd[NC], qr[NC], qdr[NC], tau[NC], taur[NC];
  Sx a[NM], da[NM], ft[NM], ftn[NM], dftn[NM];
  Sx grf[NG], grfr[NG], res[NR];
  Sx sym[MAXS];
  double val[MAXS];
  int nsym;
  TrackExprVars v;
} Fix;

static Fix F;

static Sx mk(Fix *f, const char *base, int i) {
  char nm[32];
  snprintf(nm, sizeof nm, "%s%d", base, i);
  Sx s = sx_sym(f->g, nm);
  f->sym[f->nsym++] = s;
  return s;
}

static Sx none(void) { return (Sx){NULL, SX_NONE}; }

static double bscale(int i) { return 5.0 + i; }

/* bounded: qddot (scale 5 + i) and the reserves (50) */
static int bound_cb(void *ud, Sx x, double *scale) {
  Fix *f = ud;
  for (int i = 0; i < NC; i++)
    if (sx_equal(x, f->qdd[i])) return *scale = bscale(i), 0;
  for (int r = 0; r < NR; r++)
    if (sx_equal(x, f->res[r])) return *scale = 50, 0;
  return -1;
}

/* ngrf 3 (right foot only) or 6 */
static void fix_init(Fix *f, int ngrf) {
  memset(f, 0, sizeof *f);
  f->g = sx_graph_new();
  for (int c = 0; c < NC; c++) {
    f->q[c] = mk(f, "q", c), f->qd[c] = mk(f, "qd", c), f->qdd[c] = mk(f, "qdd", c), f->tau[c] = mk(f, "tau", c);
    f->qr[c] = c == 5 ? none() : mk(f, "qr", c);
    f->taur[c] = c >= 4 ? none() : mk(f, "taur", c);
    f->qdr[c] = none();
  }
  for (int m = 0; m < NM; m++)
    f->a[m] = mk(f, "a", m), f->da[m] = mk(f, "da", m), f->ft[m] = mk(f, "ft", m), f->ftn[m] = mk(f, "ftn", m), f->dftn[m] = mk(f, "dftn", m);
  for (int k = 0; k < NG; k++) f->grf[k] = mk(f, "grf", k), f->grfr[k] = mk(f, "grfr", k);
  for (int r = 0; r < NR; r++) f->res[r] = mk(f, "res", r);
  /* values in [0.2, 1.2] (log and sqrt defined), a fixed LCG */
  uint64_t s = 12345;
  for (int i = 0; i < f->nsym; i++) {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    f->val[i] = 0.2 + (double)(s >> 11) / 9007199254740992.0;
  }
  TrackExprVars *v = &f->v;
  v->g = f->g;
  v->ncoords = NC, v->coord_name = cname, v->coord_translational = ctrans, v->coord_pelvis = cpelvis;
  v->q = f->q, v->qdot = f->qd, v->qddot = f->qdd, v->q_ref = f->qr, v->qdot_ref = f->qdr;
  v->moment = f->tau, v->moment_ref = f->taur;
  v->nmuscles = NM, v->muscle_name = mname;
  v->activation = f->a, v->activation_dot = f->da, v->tendon_force = f->ft;
  v->tendon_force_norm = f->ftn, v->tendon_force_norm_dot = f->dftn, v->volume_fraction = vfrac;
  v->ngrf = ngrf, v->grf = f->grf, v->grf_ref = f->grfr;
  v->nreserves = NR, v->reserve_name = rname, v->reserve = f->res;
  v->bound_scale = bound_cb, v->ud = f;
}

static void fix_free(Fix *f) { f->g = sx_graph_free(f->g); }

/* numeric value of symbol x / expression x at the fixture's values */
static double V(const Fix *f, Sx x) {
  for (int i = 0; i < f->nsym; i++)
    if (sx_equal(x, f->sym[i])) return f->val[i];
  fail_msg("not a fixture symbol");
  return NAN;
}

static double eval(const Fix *f, Sx x) {
  SxVec in = {"z", (uint32_t)f->nsym, f->sym}, out = {"y", 1, &x};
  HlError e;
  SxFunc *fn = sx_func_new("f", 1, &in, 1, &out, &e);
  if (!fn) fail_msg("sx_func_new: %s", e.msg);
  double w[4096], y = NAN;
  assert_true(sx_func_work(fn) <= 4096);
  const double *ins[1] = {f->val};
  double *outs[1] = {&y};
  sx_func_eval_vm(fn, ins, outs, w);
  sx_func_free(fn);
  return y;
}

static void diag_sink(const LangDiag *d, void *ud) {
  char *buf = ud;
  size_t n = strlen(buf);
  snprintf(buf + n, 4096 - n, "%s", d->rendered);
}

/* A study from memory (imports allowed: stdlib/ found from the project root). */
static LangStudy *load(const char *src) {
  static char diags[4096];
  diags[0] = 0;
  LangOptions o;
  memset(&o, 0, sizeof o);
  o.sink = diag_sink;
  o.sink_ud = diags;
  LangStudy *s = NULL;
  if (lang_load_buffer("t.study", src, strlen(src), &o, &s) != LANG_OK) fail_msg("study failed to load:\n%s", diags);
  return s;
}

static const HlProblem *problem(const LangStudy *s, const char *name) {
  const HlPlan *p = lang_study_plan(s);
  for (size_t i = 0; i < p->nproblems; i++)
    if (strcmp(p->problems[i].name, name) == 0) return &p->problems[i];
  fail_msg("no problem %s", name);
  return NULL;
}

static const TrackExprTerm *term(const TrackExprTerm *t, int n, const char *name) {
  for (int i = 0; i < n; i++)
    if (strcmp(t[i].name, name) == 0) return &t[i];
  fail_msg("no term %s", name);
  return NULL;
}

static void close_to(double got, double want, const char *what) {
  if (!(fabs(got - want) <= 1e-12 * (1 + fabs(want)))) fail_msg("%s: got %.17g, expected %.17g", what, got, want);
}

/* ---- every op, every set ------------------------------------------------------------------- */
static const char ops_study[] =
    "let w = [0.5, 2]\n"
    "problem p {\n"
    "  mesh = 5\n"
    "  cost.add = integral(q(\"hip_r\") + q(\"knee_r\"))\n"
    "  cost.sub = integral(q(\"hip_r\") - q_ref(\"hip_r\"))\n"
    "  cost.mul = integral(q(\"hip_r\") * qdot(\"knee_r\") * 1 s)\n"
    "  cost.div = integral(q(\"hip_r\") / (activation(\"m0\") + 1))\n"
    "  cost.neg = integral(-q(\"hip_r\"))\n"
    "  cost.pow2 = integral(q(\"hip_r\")^2)\n"
    "  cost.pow3 = integral(q(\"knee_r\")^3)\n"
    "  cost.pown = integral(q(\"knee_r\")^-2)\n"
    "  cost.pow0 = integral(q(\"knee_r\")^0 * activation(\"m2\"))\n"
    "  cost.powh = integral(activation(\"m1\")^0.5)\n"
    "  cost.powf = integral(activation(\"m1\")^2.5)\n"
    "  cost.powu = integral(((q(\"pelvis_tx\") - q_ref(\"pelvis_tx\"))^2 / 1 m^2))\n"
    "  cost.abs = integral(abs(q(\"hip_r\") - 0.7))\n"
    "  cost.sqrt = integral(sqrt(activation(\"m0\")))\n"
    "  cost.sqrtu = integral(sqrt(tendon_force(\"m0\") * 1 N) / 1 N)\n"
    "  cost.exp = integral(exp(activation(\"m0\")))\n"
    "  cost.log = integral(log(activation(\"m0\")))\n"
    "  cost.sin = integral(sin(q(\"hip_r\")))\n"
    "  cost.cos = integral(cos(q(\"hip_r\")))\n"
    "  cost.min = integral(min(q(\"hip_r\"), q(\"knee_r\")))\n"
    "  cost.max = integral(max(q(\"hip_r\"), q(\"knee_r\"), q(\"lumbar\")))\n"
    "  cost.bound = integral(qddot(\"hip_r\") / bound_scale(qddot(\"hip_r\")) + reserve(1) / bound_scale(reserve(1)))\n"
    "  cost.quant = integral(qdot(\"hip_r\") * 1 s + qddot(\"knee_r\") * 1 s^2 + moment(\"hip_r\") / 1 N*m"
    " + moment_ref(\"knee_r\") / 1 N*m + activation_dot(\"m1\") * 1 s + tendon_force(\"m2\") / 1 N"
    " + tendon_force_norm(\"m2\") + tendon_force_norm_dot(\"m0\") * 1 s + volume_fraction(\"m1\")"
    " + grf(2) / 1 N + grf_ref(1) / 1 N + reserve(0) / 1 N*m)\n"
    "  cost.muscles = integral(sum(m in muscles: volume_fraction(m) * activation(m)))\n"
    "  cost.coordinates = integral(sum(c in coordinates: qddot(c) / bound_scale(qddot(c))))\n"
    "  cost.rotations = integral(sum(c in rotations: (q(c) - q_ref(c))^2))\n"
    "  cost.translations = integral(sum(c in translations: (q(c) - q_ref(c)) / 1 m))\n"
    "  cost.non_pelvis = integral(sum(j in non_pelvis_coordinates: (moment(j) - moment_ref(j)) / 1 N*m))\n"
    "  cost.grf_components = integral(sum(k in grf_components: k * grf(k) / 1 N))\n"
    "  cost.reserves = integral(sum(j in reserves: reserve(j) / 1 N*m))\n"
    "  cost.list = integral(sum(k in [0, 1, 2, 3]: grf_ref(k) / 1 N))\n"
    "  cost.nested = integral(sum(m in muscles: sum(j in reserves: activation(m) * reserve(j) / 1 N*m)))\n"
    "  cost.terms = w[1] * integral(q(\"hip_r\")) + integral(q(\"knee_r\")) / 4 - 3 * integral(activation(\"m0\"))"
    " - integral(activation(\"m1\"))\n"
    "  cost.setterms = 2 * sum(m in muscles: integral(activation(m)))\n"
    "  constraints.le = q(\"knee_r\") <= 120 deg\n"
    "  constraints.ge = 0.1 <= activation(\"m0\")\n"
    "  constraints.eq = q(\"hip_r\") == q(\"knee_r\")\n"
    "  constraints.both = q(\"hip_r\") >= q_ref(\"hip_r\") - 10 deg\n"
    "}\n";

static void test_ops_and_sets(void **state) {
  (void)state;
  Fix *f = &F;
  fix_init(f, 3);
  LangStudy *s = load(ops_study);
  const HlProblem *p = problem(s, "p");
  TrackExprTerm t[64];
  HlError err = {0};
  int n = track_expr_cost(p, &f->v, t, &err);
  if (n < 0) fail_msg("%s", err.msg);
  assert_int_equal(n, (int)p->ncosts);
#define Q(i) V(f, f->q[i])
#define QR(i) V(f, f->qr[i])
#define A(m) V(f, f->a[m])
  struct { const char *name; double want; } cases[] = {
      {"add", Q(2) + Q(3)},
      {"sub", Q(2) - QR(2)},
      {"mul", Q(2) * V(f, f->qd[3])},
      {"div", Q(2) / (A(0) + 1)},
      {"neg", -Q(2)},
      {"pow2", Q(2) * Q(2)},
      {"pow3", Q(3) * Q(3) * Q(3)},
      {"pown", 1 / (Q(3) * Q(3))},
      {"pow0", A(2)},
      {"powh", sqrt(A(1))},
      {"powf", pow(A(1), 2.5)},
      {"powu", pow(Q(1) - QR(1), 2)},
      {"abs", fabs(Q(2) - 0.7)},
      {"sqrt", sqrt(A(0))},
      {"sqrtu", sqrt(V(f, f->ft[0]))},
      {"exp", exp(A(0))},
      {"log", log(A(0))},
      {"sin", sin(Q(2))},
      {"cos", cos(Q(2))},
      {"min", fmin(Q(2), Q(3))},
      {"max", fmax(fmax(Q(2), Q(3)), Q(4))},
      {"bound", V(f, f->qdd[2]) / bscale(2) + V(f, f->res[1]) / 50},
      {"quant", V(f, f->qd[2]) + V(f, f->qdd[3]) + V(f, f->tau[2]) + V(f, f->taur[3]) + V(f, f->da[1]) + V(f, f->ft[2]) +
                    V(f, f->ftn[2]) + V(f, f->dftn[0]) + vfrac[1] + V(f, f->grf[2]) + V(f, f->grfr[1]) + V(f, f->res[0])},
      {"muscles", vfrac[0] * A(0) + vfrac[1] * A(1) + vfrac[2] * A(2)},
      {"coordinates", 0},
      {"rotations", 0},
      {"translations", Q(1) - QR(1)},
      {"non_pelvis", 0},
      {"grf_components", V(f, f->grf[1]) + 2 * V(f, f->grf[2])},
      {"reserves", V(f, f->res[0]) + V(f, f->res[1])},
      {"list", V(f, f->grfr[0]) + V(f, f->grfr[1]) + V(f, f->grfr[2])}, /* grf_ref(3): no left foot, dropped */
      {"nested", (A(0) + A(1) + A(2)) * (V(f, f->res[0]) + V(f, f->res[1]))},
      {"terms", 2 * Q(2) + Q(3) / 4 - 3 * A(0) - A(1)},
      {"setterms", 2 * (A(0) + A(1) + A(2))},
  };
  for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
    double want = cases[i].want;
    if (!strcmp(cases[i].name, "coordinates"))
      for (int c = 0; c < NC; c++) want += V(f, f->qdd[c]) / bscale(c);
    if (!strcmp(cases[i].name, "rotations")) /* 'locked' has no reference: left out */
      for (int c = 0; c < 5; c++) want += ctrans[c] ? 0 : (Q(c) - QR(c)) * (Q(c) - QR(c));
    if (!strcmp(cases[i].name, "non_pelvis")) /* lumbar and locked have no moment reference */
      for (int c = 2; c < 4; c++) want += V(f, f->tau[c]) - V(f, f->taur[c]);
    close_to(eval(f, term(t, n, cases[i].name)->integrand), want, cases[i].name);
  }
  /* integer powers are products (no pow node): the second derivative of q^2 is the constant 2 */
  Sx g;
  const Sx x2 = term(t, n, "pow2")->integrand;
  assert_int_equal(sx_gradient(x2, 1, &f->q[2], &g), 0);
  Sx h;
  assert_int_equal(sx_gradient(g, 1, &f->q[2], &h), 0);
  double hv;
  assert_true(sx_is_const(h, &hv) && hv == 2);
  /* constraints: a constant side becomes the bound */
  TrackExprPath c[8];
  assert_int_equal(track_expr_path(p, &f->v, c, &err), 4);
  assert_string_equal(c[0].name, "le");
  assert_true(sx_equal(c[0].g, f->q[3]) && isinf(c[0].lb) && c[0].lb < 0);
  close_to(c[0].ub, 120 * M_PI / 180, "le.ub");
  assert_true(sx_equal(c[1].g, f->a[0]) && isinf(c[1].ub) && c[1].ub > 0);
  close_to(c[1].lb, 0.1, "ge.lb");
  assert_true(c[2].lb == 0 && c[2].ub == 0);
  close_to(eval(f, c[2].g), Q(2) - Q(3), "eq.g");
  assert_true(c[3].lb == 0 && isinf(c[3].ub));
  close_to(eval(f, c[3].g), Q(2) - (QR(2) - 10 * M_PI / 180), "both.g");
  /* one expression */
  Sx y;
  assert_int_equal(track_expr_eval(p->costs[0].expr->args[0], &f->v, &y, &err), 0);
  close_to(eval(f, y), Q(2) + Q(3), "eval");
  lang_study_free(s);
  fix_free(f);
}

/* ---- the stdlib protocol against FORMULATION.md 6.3 -------------------------------------------- */
/* J integrand of 6.3 written out: w1 = 0.01, w2 = 1, w3 = 10 */
static double f63(const Fix *f, const char *name, int ngrf) {
  const double w1 = 0.01, w2 = 1, w3 = 10, s_rot = 2 * M_PI / 180, s_tr = 0.02, s_tau = 28.6, s_res = 2;
  const double s_grf[6] = {5.1, 50, 5.1, 5.1, 50, 5.1};
  double j = 0;
  if (!strcmp(name, "effort"))
    for (int m = 0; m < NM; m++) j += w2 * pow(vfrac[m] * V(f, f->a[m]), 2);
  if (!strcmp(name, "rotations"))
    for (int c = 0; c < NC; c++)
      if (!ctrans[c] && sx_valid(f->qr[c])) j += w2 * pow((V(f, f->q[c]) - V(f, f->qr[c])) / s_rot, 2);
  if (!strcmp(name, "translations"))
    for (int c = 0; c < NC; c++)
      if (ctrans[c]) j += w1 * pow((V(f, f->q[c]) - V(f, f->qr[c])) / s_tr, 2);
  if (!strcmp(name, "grf"))
    for (int k = 0; k < ngrf; k++) j += w2 * pow((V(f, f->grf[k]) - V(f, f->grfr[k])) / s_grf[k], 2);
  if (!strcmp(name, "moments"))
    for (int c = 0; c < NC; c++)
      if (!cpelvis[c] && sx_valid(f->taur[c])) j += w3 * pow((V(f, f->tau[c]) - V(f, f->taur[c])) / s_tau, 2);
  if (!strcmp(name, "accelerations"))
    for (int c = 0; c < NC; c++) j += w2 * pow(V(f, f->qdd[c]) / bscale(c), 2);
  if (!strcmp(name, "tendon_force_rates"))
    for (int m = 0; m < NM; m++) j += w3 * pow(V(f, f->dftn[m]) / 100, 2);
  if (!strcmp(name, "activation_rates")) /* s_Bound,a = 1/tau_a = 66.67 s^-1 */
    for (int m = 0; m < NM; m++) j += w3 * pow(V(f, f->da[m]) / (1 / 0.015), 2);
  if (!strcmp(name, "reserves"))
    for (int r = 0; r < NR; r++) j += w2 * pow(V(f, f->res[r]) / s_res, 2);
  return j;
}

static void check_protocol(int ngrf) {
  Fix *f = &F;
  fix_init(f, ngrf);
  /* the protocol file itself is a module (its adaptation block lacks muscles): a study takes
   * its problem block unchanged */
  LangStudy *s = load("import \"stdlib/protocols/cowburn2024\" as paper\nproblem tracking extends paper.tracking {}\n");
  const HlProblem *p = problem(s, "tracking");
  static const char *names[] = {"effort", "rotations", "translations", "grf", "moments", "accelerations",
                                "tendon_force_rates", "activation_rates", "reserves"};
  assert_int_equal(p->ncosts, 9);
  TrackExprTerm t[16];
  HlError err = {0};
  int n = track_expr_cost(p, &f->v, t, &err);
  if (n < 0) fail_msg("%s", err.msg);
  assert_int_equal(n, 9);
  for (int i = 0; i < 9; i++) {
    assert_string_equal(t[i].name, names[i]);
    double want = f63(f, names[i], ngrf);
    assert_true(want > 0);
    close_to(eval(f, t[i].integrand), want, names[i]);
  }
  lang_study_free(s);
  fix_free(f);
}

static void test_cowburn2024_two_feet(void **state) {
  (void)state;
  check_protocol(6);
}

/* one force plate: the protocol's left-foot components are left out, not an error */
static void test_cowburn2024_one_foot(void **state) {
  (void)state;
  check_protocol(3);
}

/* a study that changes a weight and a scale factor */
static void test_changed_weight(void **state) {
  (void)state;
  Fix *f = &F;
  fix_init(f, 6);
  LangStudy *s = load("import \"stdlib/protocols/cowburn2024\" as paper\n"
                      "problem mine extends paper.tracking {\n"
                      "  mesh = 10\n"
                      "  cost.effort = 3 * paper.w2 * integral(sum(m in muscles: (volume_fraction(m) * activation(m))^2))\n"
                      "  cost.reserves = paper.w2 * integral(sum(j in reserves: (reserve(j) / 4 N*m)^2))\n"
                      "}\n");
  const HlProblem *p = problem(s, "mine");
  TrackExprTerm t[16];
  HlError err = {0};
  int n = track_expr_cost(p, &f->v, t, &err);
  if (n < 0) fail_msg("%s", err.msg);
  assert_int_equal(n, 9);
  close_to(eval(f, term(t, n, "effort")->integrand), 3 * f63(f, "effort", 6), "effort x3");
  close_to(eval(f, term(t, n, "reserves")->integrand), f63(f, "reserves", 6) / 4, "reserves s_res 4");
  close_to(eval(f, term(t, n, "grf")->integrand), f63(f, "grf", 6), "grf unchanged");
  lang_study_free(s);
  fix_free(f);
}

/* ---- the tracking builder with a problem block (oracle case 01, short window) ------------------ */
#define CASE "01_gait10dof18musc_walk/"

/* cowburn2024 with the effort weight w (and optionally one more line in the block) */
static LangStudy *load_protocol(double w, const char *extra) {
  char src[1024];
  snprintf(src, sizeof src,
           "import \"stdlib/protocols/cowburn2024\" as paper\n"
           "problem tracking extends paper.tracking {\n"
           "  cost.effort = %.17g * integral(sum(m in muscles: (volume_fraction(m) * activation(m))^2))\n%s\n}\n", w, extra);
  return load(src);
}

/* Case 01's model and its walking trial (IK, GRF, ID) */
static DataTrial *load_case01(OsimModel **m) {
  HlError oe;
  assert_int_equal(osim_read_file(oracle_file(CASE "model/subject01.osim"), m, &oe), 0);
  DataTrialSpec ds;
  data_trial_spec_defaults(&ds);
  ds.kinematics = oracle_file(CASE "reference/IK/subject01_walk_IK.mot");
  ds.grf = oracle_file(CASE "input/subject01_walk_grf.mot");
  ds.moments = oracle_file(CASE "reference/ID/subject01_walk_ID.sto");
  ds.body_mass = osim_total_mass(*m);
  DataTrial *tr = NULL;
  HlError de;
  assert_int_equal(data_trial_load(&ds, &tr, &de), 0);
  return tr;
}

static void test_track_cost(void **state) {
  (void)state;
  OsimModel *m = NULL;
  DataTrial *tr = load_case01(&m);
  TrackSpec s;
  HlError err = {0};
  assert_int_equal(track_spec_defaults(&s, m, tr, &err), 0);
  s.t0 = 0.60, s.t1 = 0.70;
  assert_int_equal(track_spec_add_muscles(&s, 200, &err), 0);
  assert_true(s.muscles.n > 0);
  enum { NP = 3 };
  double builtin[NP], plan[3][NP];
  s.solver.N = 3;
  if (track_objective_sample(&s, NP, 7, builtin, &err)) fail_msg("%s", err.msg);
  /* the protocol's terms compile to the built-in cost: equal at random points */
  const double w[3] = {1, 0, 3};
  for (int k = 0; k < 3; k++) {
    LangStudy *st = load_protocol(w[k], "");
    if (track_spec_from_plan(&s, lang_study_plan(st), 0, -1, &err)) fail_msg("%s", err.msg);
    assert_int_equal(s.solver.N, 50);
    assert_non_null(s.problem);
    s.solver.N = 3;
    if (track_objective_sample(&s, NP, 7, plan[k], &err)) fail_msg("%s", err.msg);
    s.problem = NULL;
    lang_study_free(st);
  }
  for (int i = 0; i < NP; i++) {
    assert_true(builtin[i] > 0);
    close_to(plan[0][i], builtin[i], "protocol cost vs built-in cost");
    /* the effort weight enters linearly: J(3) - J(1) = 2 (J(1) - J(0)), and effort is not 0 */
    assert_true(plan[0][i] - plan[1][i] > 1e-6 * plan[0][i]);
    assert_true(fabs((plan[2][i] - plan[0][i]) - 2 * (plan[0][i] - plan[1][i])) <= 1e-9 * plan[2][i]);
  }
  /* a bound the builder fixes, an unknown field, a constraint */
  const char *bad[][2] = {{"  bounds.tendon_force = [0, 4]", "t.study:4:25: error: problem 'tracking': bounds.tendon_force = [0, 4] (SI) is not supported: this version fixes it at [0, 5]"},
                          {"  muscle.stiffness = 3", "t.study:4:22: error: problem 'tracking': unknown field 'muscle.stiffness' (the tracking problem reads mesh, degree"},
                          {"  torque_actuator.delay = 35 N", "t.study:4:27: error: problem 'tracking': 'torque_actuator.delay' must be a time (e.g. 15 ms), but its unit is N"},
                          {"  solver.linear_solver = \"ma27\"", "solver.linear_solver = \"ma27\" is not supported (expected mumps; the IPOPT build)"},
                          {"  bounds.reserve = [-50 N*m, 40 N*m]", "'bounds.reserve' must be symmetric, [-r, r] with r > 0, found [-50, 40] N*m"},
                          {"  model.knot_smoothing = -1 deg", "'model.knot_smoothing' must be 0 (OpenSim's splines exactly) or a positive width"},
                          {"  solver.hessian = \"bfgs\"", "solver.hessian = \"bfgs\" is not supported (expected exact|limited-memory"},
                          {"  periodic = 1", "t.study:4:14: error: problem 'tracking': 'periodic' must be true or false, found a number"},
                          {"  periodic_free = [\"pelvis_tx\"]", "t.study:4:19: error: problem 'tracking': 'periodic_free' needs 'periodic = true'"},
                          {"  periodic = false\n  periodic_free = [\"pelvis_tx\"]", "t.study:5:19: error: problem 'tracking': 'periodic_free' needs 'periodic = true'"},
                          {"  periodic = true\n  periodic_free = [\"pelvis_xx\"]", "t.study:5:19: error: problem 'tracking': periodic_free[0]: no coordinate 'pelvis_xx' in the model"},
                          {"  solver.limited_memory_max_history = 2.5", "'solver.limited_memory_max_history' must be a whole number in 1..100"},
                          {"  solver.limited_memory_max_history = 0", "'solver.limited_memory_max_history' must be a whole number in 1..100"}};
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    LangStudy *st = load_protocol(1, bad[i][0]);
    hl_error_clear(&err);
    assert_true(track_spec_from_plan(&s, lang_study_plan(st), 0, -1, &err) < 0);
    if (!strstr(shown(&err), bad[i][1])) fail_msg("got '%s'\nexpected '%s'", shown(&err), bad[i][1]);
    lang_study_free(st);
  }
  s.periodicity.on = 0; /* the cases above may have set periodicity before failing */
  memset(s.periodicity.free, 0, (size_t)m->ncoords);
  /* periodicity with the forward translation left free */
  {
    LangStudy *sp = load_protocol(1, "  periodic = true\n  periodic_free = [\"pelvis_tx\"]");
    if (track_spec_from_plan(&s, lang_study_plan(sp), 0, -1, &err)) fail_msg("%s", err.msg);
    assert_int_equal(s.periodicity.on, 1);
    for (int c = 0; c < m->ncoords; c++) assert_int_equal(s.periodicity.free[c], c == osim_find_coord(m, "pelvis_tx"));
    s.periodicity.on = 0, s.periodicity.free[osim_find_coord(m, "pelvis_tx")] = 0;
    lang_study_free(sp);
  }
  /* a study may ask for the exact Hessian instead of the protocol's L-BFGS */
  LangStudy *se = load_protocol(1, "  solver.hessian = \"exact\"");
  if (track_spec_from_plan(&s, lang_study_plan(se), 0, -1, &err)) fail_msg("%s", err.msg);
  assert_true(s.solver.lbfgs == 0);
  lang_study_free(se);
  se = load_protocol(1, "  solver.limited_memory_max_history = 8");
  if (track_spec_from_plan(&s, lang_study_plan(se), 0, -1, &err)) fail_msg("%s", err.msg);
  assert_true(s.solver.lbfgs_history == 8);
  s.solver.lbfgs_history = 0; /* track_spec_from_plan sets only the fields the study has */
  lang_study_free(se);
  /* mapped constants, and a constraint of the study bounding the objective (knee within 60 deg) */
  LangStudy *st = load_protocol(1, "  torque_actuator.delay = 50 ms\n  torque_actuator.max_torque = 200 N*m\n"
                                   "  torque_actuator.activation_weight = 0.5\n  bounds.reserve = [-30 N*m, 30 N*m]\n"
                                   "  muscle.tendon_stiffness = 30\n  solver.print_level = 2\n  model.knot_smoothing = 0.5 deg\n"
                                   "  constraints.knee = q(\"knee_angle_r\") >= -60 deg");
  if (track_spec_from_plan(&s, lang_study_plan(st), 0, -1, &err)) fail_msg("%s", err.msg);
  assert_true(fabs(s.tau_act - 0.05) < 1e-15 && fabs(s.w_act - 0.5) < 1e-15 && fabs(s.res_bound - 30) < 1e-12);
  assert_true(fabs(s.tmax[osim_find_coord(m, "lumbar_extension")] - 200) < 1e-12 && s.solver.print_level == 2);
  assert_true(fabs(s.fn_smooth - 0.5 * M_PI / 180) < 1e-15);
  assert_true(s.solver.lbfgs == 1); /* the protocol's solver.hessian = "limited-memory" (the paper's L-BFGS) */
  assert_true(s.solver.lbfgs_history == 0); /* the protocol keeps IPOPT's L-BFGS history (6) */
  for (int j = 0; j < s.muscles.n; j++) assert_true(s.muscles.mp[j].k_tendon == 30);
  /* the protocol's contact values reach the spec (FORMULATION.md 3, 6.5) */
  assert_true(s.contact.k == 1e6 && s.contact.c == 2 && s.contact.k_bounds[0] == 1e5 && s.contact.k_bounds[1] == 1e7);
  assert_true(s.contact.c_bounds[0] == 0.5 && s.contact.c_bounds[1] == 5 && fabs(s.contact.centre_bound - 0.025) < 1e-15);
  assert_true(s.contact.consts.mu_static == 0.8 && s.contact.consts.mu_viscous == 0.5 && s.contact.consts.v_trans == 0.2);
  assert_true(s.contact.consts.eps == 1e-5 && s.contact.consts.b_rate == 50 && s.contact.consts.b_depth == 300 && s.contact.consts.eps2 == 1e-16);
  s.solver.N = 3;
  double o[NP];
  if (track_objective_sample(&s, NP, 7, o, &err)) fail_msg("%s", err.msg);
  for (int i = 0; i < NP; i++) assert_true(fabs(o[i] - plan[0][i]) > 1e-9 * o[i]); /* w_act changed */
  lang_study_free(st);
  /* contact constants of a study; the radius reaches the spheres of the paper's layout */
  {
    TrackSpec s2;
    assert_int_equal(track_spec_defaults(&s2, m, tr, &err), 0);
    assert_true(track_spec_foot_layout(&s2, &err) > 0);
    s2.t0 = 0.60, s2.t1 = 0.70, s2.solver.N = 2;
    /* with contact spheres (u_GRF = sum of the sphere forces) the protocol's cost is still the built-in one */
    double oc[2][NP];
    if (track_objective_sample(&s2, NP, 3, oc[0], &err)) fail_msg("%s", err.msg);
    LangStudy *st2 = load_protocol(1, "");
    if (track_spec_from_plan(&s2, lang_study_plan(st2), 0, -1, &err)) fail_msg("%s", err.msg);
    s2.solver.N = 2;
    if (track_objective_sample(&s2, NP, 3, oc[1], &err)) fail_msg("%s", err.msg);
    for (int i = 0; i < NP; i++) close_to(oc[1][i], oc[0][i], "contact: protocol cost vs built-in cost");
    lang_study_free(st2);
    st2 = load_protocol(1, "  contact.radius = 30 mm\n  contact.stiffness = 2e6 N/m^2\n  bounds.sphere_offset = 1 cm");
    if (track_spec_from_plan(&s2, lang_study_plan(st2), 0, -1, &err)) fail_msg("%s", err.msg);
    for (int i = 0; i < s2.contact.nspheres; i++) assert_true(fabs(s2.contact.sphere[i].radius - 0.03) < 1e-15);
    assert_true(s2.contact.k == 2e6 && fabs(s2.contact.centre_bound - 0.01) < 1e-15);
    lang_study_free(st2);
    st2 = load_protocol(1, "  contact.spheres = [{body = \"toes\", x = 0 m, y = 0 m, z = 0 m}]");
    assert_true(track_spec_from_plan(&s2, lang_study_plan(st2), 0, -1, &err) < 0);
    assert_non_null(strstr(err.msg, "contact.spheres: 1 spheres given; this version builds the paper's 6 per foot"));
    lang_study_free(st2);
    st2 = load_protocol(1, "  contact.velocity_switch = 50 m/s");
    assert_true(track_spec_from_plan(&s2, lang_study_plan(st2), 0, -1, &err) < 0);
    assert_non_null(strstr(err.msg, "'contact.velocity_switch' must be s/m (e.g. 2 s/m), but its unit is m/s"));
    lang_study_free(st2);
    track_spec_free(&s2);
  }
  /* a term naming a muscle the model lacks fails the build with the study's place */
  st = load_protocol(1, "  cost.extra = integral(activation(\"vaslat_r\"))");
  if (track_spec_from_plan(&s, lang_study_plan(st), 0, -1, &err)) fail_msg("%s", err.msg);
  s.solver.N = 3;
  assert_true(track_objective_sample(&s, 1, 7, o, &err) < 0);
  if (!strstr(shown(&err), "t.study:4:25: error: cost.extra: activation(\"vaslat_r\"): unknown muscle 'vaslat_r'")) fail_msg("got '%s'", shown(&err));
  lang_study_free(st);
  track_spec_free(&s);
  data_trial_free(tr);
  osim_free(m);
}

/* A solve with the protocol and a study constraint: the knee is held 5 degrees more flexed than
 * measured at every mesh point, and the solution obeys it (torque-driven, short window). */
static void test_track_constraint_solve(void **state) {
  (void)state;
  OsimModel *m = NULL;
  DataTrial *tr = load_case01(&m);
  TrackSpec s;
  HlError err = {0};
  assert_int_equal(track_spec_defaults(&s, m, tr, &err), 0);
  /* with a term of weight 0 that would cost something: rotations tracked again, at weight 0 */
  LangStudy *st = load_protocol(1, "  constraints.knee = q(\"knee_angle_r\") <= q_ref(\"knee_angle_r\") - 5 deg\n"
                                   "  cost.rot_zero = 0 * integral(sum(c in rotations: ((q(c) - q_ref(c)) / paper.s_rot)^2))");
  if (track_spec_from_plan(&s, lang_study_plan(st), 0, -1, &err)) fail_msg("%s", err.msg);
  s.t0 = 0.60, s.t1 = 0.70, s.solver.N = 4, s.solver.guesses = TRACK_GUESS_DATA;
  TrackResult r;
  int rc = track_solve(&s, &r, &err);
  if (rc) fail_msg("%s %s", err.msg, r.message);
  int knee = osim_find_coord(m, "knee_angle_r");
  assert_int_equal(r.nt, r.N); /* the mesh points, where the constraint holds */
  for (int k = 0; k < r.nt; k++) {
    double d = r.q[k * r.ncoords + knee] - r.q_ref[k * r.ncoords + knee];
    assert_true(d <= -5 * M_PI / 180 + 1e-6);
  }
  /* the cost's terms: the study's, named and ordered as there, then the builder's torque
   * activation term; they add up to the objective */
  const HlProblem *P = &lang_study_plan(st)->problems[0];
  assert_int_equal(r.nterms, (int)P->ncosts + 1);
  double sum = 0, total = r.obj[r.guess];
  int rot = -1, rot0 = -1;
  for (int i = 0; i < r.nterms; i++) {
    assert_string_equal(r.term_name[i], i < (int)P->ncosts ? P->costs[i].name : "torque_activation");
    if (!strcmp(r.term_name[i], "rotations")) rot = i;
    if (!strcmp(r.term_name[i], "rot_zero")) rot0 = i;
    sum += r.term[i];
  }
  assert_true(fabs(sum - total) <= 1e-9 * fabs(total));
  assert_true(rot >= 0 && rot0 >= 0);
  assert_true(r.term[rot] > 0 && r.term[rot0] == 0);
  assert_true(r.term[r.nterms - 1] > 0);
  track_result_free(&r);
  lang_study_free(st);
  track_spec_free(&s);
  data_trial_free(tr);
  osim_free(m);
}

/* ---- errors ----------------------------------------------------------------------------------- */
/* Compiles the one cost term (or constraint) of `body` and expects an error containing want. */
static void expect_err(const char *body, int constraint, const char *want) {
  Fix *f = &F;
  fix_init(f, 3);
  char src[1024];
  snprintf(src, sizeof src, "problem p {\n  mesh = 5\n  cost.base = integral(q(\"hip_r\"))\n  %s\n}\n", body);
  LangStudy *s = load(src);
  const HlProblem *p = problem(s, "p");
  TrackExprTerm t[4];
  TrackExprPath c[4];
  HlError err = {0};
  int rc = constraint ? track_expr_path(p, &f->v, c, &err) : track_expr_cost(p, &f->v, t, &err);
  if (rc >= 0 || !strstr(shown(&err), want)) fail_msg("for %s\n  got rc %d '%s'\n  expected '%s'", body, rc, shown(&err), want);
  lang_study_free(s);
  fix_free(f);
}

static void test_errors(void **state) {
  (void)state;
  expect_err("cost.x = integral(q(\"nope\")^2)", 0, "t.study:4:21: error: cost.x: q(\"nope\"): unknown coordinate 'nope' (the model has 6 coordinates)");
  expect_err("cost.x = integral(activation(\"vaslat_r\"))", 0, "t.study:4:21: error: cost.x: activation(\"vaslat_r\"): unknown muscle 'vaslat_r'");
  expect_err("cost.x = integral(grf(4) / 1 N)", 0, "t.study:4:21: error: cost.x: grf(4): this problem has 3 ground reaction components (expected 0..2)");
  expect_err("cost.x = integral(reserve(5) / 1 N*m)", 0, "reserve(5): this problem has 2 reserve actuators (expected 0..1)");
  expect_err("cost.x = integral(q_ref(\"locked\"))", 0, "t.study:4:21: error: cost.x: q_ref of 'locked' is not available: the trial has no reference data for it");
  expect_err("cost.x = integral(qdot_ref(\"hip_r\") * 1 s)", 0, "qdot_ref of 'hip_r' is not available");
  /* a missing quantity read by name inside a set sum is still an error */
  expect_err("cost.x = integral(sum(m in muscles: activation(m) * q_ref(\"locked\")))", 0, "q_ref of 'locked' is not available");
  expect_err("cost.x = q(\"hip_r\")^2 * 1 s", 0,
             "t.study:4:25: error: cost.x: expected a constant times integral(...) (or a sum of such), found q(\"hip_r\")^2 * 1 s");
  expect_err("cost.x = 3", 0, "found the plain number 3; a constant term does not change the solution");
  expect_err("cost.x = q(\"hip_r\") * integral(q(\"knee_r\"))", 0, "the factor of an integral must be a constant (a weight)");
  expect_err("cost.x = integral(q(\"hip_r\")) + q(\"knee_r\") * 1 s", 0, "expected a constant times integral(...) (or a sum of such), found q(\"knee_r\") * 1 s");
  expect_err("cost.x = integral(q(\"hip_r\")) * integral(q(\"knee_r\")) / 1 s", 0, "a product of two integrals cannot be transcribed");
  expect_err("cost.x = integral(integral(q(\"hip_r\")) / 1 s)", 0, "integral(...) inside integral(...)");
  expect_err("cost.x = integral(sum(c in coordinates: (q(c) - q_ref(c))^2))", 0,
             "cost.x: the summand is plain for 'pelvis_tilt' but m^2 for 'pelvis_tx'; sum over rotations and over translations separately");
  expect_err("cost.x = integral(sum(c in coordinates: c * 1))", 0, "'c' stands for a member of coordinates, not a number");
  expect_err("cost.x = integral(q(\"hip_r\") / bound_scale(q(\"hip_r\")))", 0, "bound_scale(q): q2 is not a bounded variable of this problem");
  expect_err("constraints.k = integral(q(\"hip_r\")) <= 1 s", 1, "constraints.k: constraints hold at every mesh point");
  expect_err("constraints.k = q(\"locked\") <= q_ref(\"locked\")", 1, "q_ref of 'locked' is not available");
}

/* hand-built trees the language would not produce: the checks still hold */
static void test_errors_handmade(void **state) {
  (void)state;
  Fix *f = &F;
  fix_init(f, 3);
  HlError err = {0};
  Sx y;
  HlExpr q = {.op = HL_EX_Q, .name = "hip_r", .index = -1, .loc = {"h.study", 2, 3}};
  HlExpr kin = {.op = HL_EX_CONST, .value = 2, .loc = {"h.study", 2, 9}};
  kin.dim.e[HL_DIM_M] = 1;
  const HlExpr *args[2] = {&q, &kin};
  HlExpr add = {.op = HL_EX_ADD, .nargs = 2, .args = args, .loc = {"h.study", 2, 5}};
  assert_true(track_expr_eval(&add, &f->v, &y, &err) < 0);
  assert_string_equal(shown(&err), "h.study:2:5: error: cannot add plain and m");
  HlExpr unbound = {.op = HL_EX_ACTIVATION, .var = 7, .var_name = "m", .index = -1, .loc = {"h.study", 3, 1}};
  assert_true(track_expr_eval(&unbound, &f->v, &y, &err) < 0);
  assert_non_null(strstr(shown(&err), "h.study:3:1: error: activation(m): its set variable is not bound by an enclosing sum"));
  TrackExprVars nov = {0};
  assert_true(track_expr_eval(&q, &nov, &y, &err) < 0);
  fix_free(f);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_ops_and_sets),
      cmocka_unit_test(test_cowburn2024_two_feet),
      cmocka_unit_test(test_cowburn2024_one_foot),
      cmocka_unit_test(test_changed_weight),
      cmocka_unit_test(test_track_cost),
      cmocka_unit_test(test_track_constraint_solve),
      cmocka_unit_test(test_errors),
      cmocka_unit_test(test_errors_handmade),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
