/* test_lang_plan.c: symbolic expressions in problem blocks, the plan's typed blocks, trials
 * from motion_files, strict mode, jobs, JSON output, and failing allocations. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <unistd.h>

#include <cmocka.h>

#include "test_lang_util.h"
#include "run.h"

static const char *study =
    "let w = [0.01, 1, 10]\n"
    "subject P01 {\n"
    "  mass = 79.9 kg\n"
    "  height = 1.82 m\n"
    "  model = osim(\"models/m.osim\")\n"
    "  muscle_strength = by_volume(specific_tension = 60 N/cm^2)\n"
    "}\n"
    "for g in [0.17, 1] {\n"
    "  condition \"{g} g\" {\n"
    "    gravity = 1 g0\n"
    "    support = vertical_force(on = \"pelvis\", size = (1 - g) * P01.mass * 1 g0)\n"
    "    trials = motion_files(\"data/hop_{g}g_*.mot\", grf = \"data/hop_{g}g_*_grf.mot\",\n"
    "                          crop = touchdown_to_touchdown(before = 150 ms))\n"
    "  }\n"
    "}\n"
    "problem tracking {\n"
    "  mesh = 50\n"
    "  guesses = [\"data_informed\", \"zero\"]\n"
    "  cost.effort = w[1] * integral(sum(m in muscles: (volume_fraction(m) * activation(m))^2))\n"
    "  cost.knee = integral(((q(\"knee_angle_r\") - q_ref(\"knee_angle_r\")) / 2 deg)^2)\n"
    "  cost.pelvis = integral(((q(\"pelvis_ty\") - q_ref(\"pelvis_ty\")) / 0.02 m)^2)\n"
    "  cost.grf = integral(sum(k in [0, 1]: ((grf(k) - grf_ref(k)) / 50 N)^2))\n"
    "  cost.moments = w[2] * integral(sum(j in non_pelvis_coordinates: ((moment(j) - moment_ref(j)) / 28.6 N*m)^2))\n"
    "  constraints.knee_limit = q(\"knee_angle_r\") <= 120 deg\n"
    "  solver = {tol = 1e-4, max_iter = 10000}\n"
    "}\n"
    "adaptation quads {\n"
    "  muscles = [\"vaslat_r\", \"recfem_r\"]\n"
    "  threshold = 0.2\n"
    "  target = 3.37 %\n"
    "  reps_per_set = 12\n"
    "  sessions_per_week = 3\n"
    "}\n"
    "report hopping {\n"
    "  table grf(peak, impulse) by condition\n"
    "  figure curves(angles, moments) by condition\n"
    "  prescription quads\n"
    "  title = \"Hopping \\\"in\\\" hypogravity\\n\"\n"
    "}\n";

static void test_plan_symbolic_expressions(void **state) {
  (void)state;
  Diags g;
  LangStudy *s;
  LangStatus st = tl_load(study, &g, &s, 0);
  if (st) fprintf(stderr, "%s", g.text);
  assert_int_equal(st, LANG_OK);
  const HlProblem *pr = &lang_study_plan(s)->problems[0];
  assert_int_equal(pr->ncosts, 5);
  /* effort: MUL(CONST 1, INTEGRAL(SUM_muscles(POW(MUL(VF(m), ACT(m)), 2)))) */
  const HlExpr *e = pr->costs[0].expr;
  assert_int_equal(e->op, HL_EX_MUL);
  assert_int_equal(e->args[0]->op, HL_EX_CONST);
  const HlExpr *in = e->args[1];
  assert_int_equal(in->op, HL_EX_INTEGRAL);
  assert_int_equal(in->dim.e[HL_DIM_S], 1); /* integral multiplies by s */
  const HlExpr *sum = in->args[0];
  assert_int_equal(sum->op, HL_EX_SUM);
  assert_int_equal(sum->set, HL_SET_MUSCLES);
  assert_true(sum->var > 0);
  const HlExpr *pw = sum->args[0];
  assert_int_equal(pw->op, HL_EX_POW);
  const HlExpr *act = pw->args[0]->args[1];
  assert_int_equal(act->op, HL_EX_ACTIVATION);
  assert_int_equal(act->var, sum->var); /* bound by the sum */
  assert_null(act->name);
  /* knee: rotation in rad, scaled by 2 deg -> plain; pelvis_ty: translation in m */
  const HlExpr *knee = pr->costs[1].expr->args[0]->args[0]->args[0]->args[0];
  assert_int_equal(knee->op, HL_EX_Q);
  assert_string_equal(knee->name, "knee_angle_r");
  assert_true(knee->dim.e[0] == 0);
  const HlExpr *ty = pr->costs[2].expr->args[0]->args[0]->args[0]->args[0];
  assert_int_equal(ty->dim.e[HL_DIM_M], 1);
  /* a list sum is unrolled: grf(0) and grf(1) */
  size_t n;
  char *t = plan_expr_text(pr->costs[3].expr, &n);
  assert_string_equal(t, "integral(((grf(0) - grf_ref(0)) / 50 N)^2 + ((grf(1) - grf_ref(1)) / 50 N)^2)");
  hl_free(t);
  t = plan_expr_text(pr->costs[4].expr, &n);
  assert_string_equal(t, "10 * integral(sum(j in non_pelvis_coordinates: ((moment(j) - moment_ref(j)) / 28.6 N*m)^2))");
  hl_free(t);
  assert_int_equal(pr->nconstraints, 1);
  assert_int_equal(pr->constraints[0].expr->op, HL_EX_LE);
  assert_true(fabs(pr->constraints[0].expr->args[1]->value - 120 * M_PI / 180) < 1e-12);
  lang_study_free(s);
}

static void expect_first(const char *src, const char *first) {
  Diags g;
  assert_int_equal(tl_load(src, &g, NULL, 0), LANG_EUSER);
  if (strcmp(g.first, first)) fprintf(stderr, "got:  %s\nwant: %s\n", g.first, first);
  assert_string_equal(g.first, first);
}

static void test_plan_symbolic_errors(void **state) {
  (void)state;
  expect_first("problem p {\n mesh = 5\n cost.x = integral(q(\"knee_angle_r\") + grf(1))\n}\n",
               "3:38: cannot add a plain number q(\"knee_angle_r\") and a force (N) grf(1)");
  expect_first("problem p {\n mesh = 5\n cost.x = integral(grf(1))\n}\n",
               "3:11: cost term 'x' is an impulse (N*s); a cost term must be a plain number or the integral of one (unit s) - divide by a scale factor with the same unit");
  expect_first("let a = activation(\"vaslat_r\")\n", "1:9: activation is a model quantity: use it inside a problem block");
  expect_first("problem p {\n mesh = 5\n cost.x = sum(m in coordinates: activation(m))\n}\n",
               "3:44: activation needs a muscle, but 'm' runs over coordinates");
  expect_first("problem p {\n mesh = 5\n cost.x = integral(grf(6))\n}\n", "3:24: grf needs a ground reaction component (0..5)");
  expect_first("problem p {\n mesh = 5\n cost.x = integral(activation(\"a\") ^ activation(\"b\"))\n}\n",
               "3:36: the exponent of a symbolic expression must be a plain number");
  expect_first("problem p {\n mesh = 5\n cost.a = 1\n constraints.c = q(\"a\") + 1\n}\n",
               "4:18: constraint 'c' must be a comparison (a <= b, a >= b or a == b)");
  expect_first("subject s { mass = 1 kg\n extra = muscles }\n", "2:10: the model set 'muscles' is only meaningful in problem blocks");
}

static void test_plan_blocks_trials_jobs(void **state) {
  (void)state;
  char dir[] = "/tmp/hl_lang_plan_XXXXXX";
  assert_non_null(mkdtemp(dir));
  char path[256], cmd[512];
  snprintf(cmd, sizeof cmd, "mkdir -p %s/data %s/models && cd %s/data && touch hop_0.17g_01.mot hop_0.17g_01_grf.mot "
           "hop_0.17g_02.mot hop_0.17g_02_grf.mot hop_1g_01.mot hop_1g_01_grf.mot", dir, dir, dir);
  assert_int_equal(system(cmd), 0);
  snprintf(path, sizeof path, "%s/s.study", dir);
  FILE *f = fopen(path, "w");
  assert_non_null(f);
  fputs(study, f);
  fclose(f);
  Diags g;
  memset(&g, 0, sizeof g);
  LangOptions o;
  memset(&o, 0, sizeof o);
  o.sink = tl_sink;
  o.sink_ud = &g;
  LangStudy *s;
  LangStatus st = lang_load_file(path, &o, &s);
  if (st) fprintf(stderr, "%s", g.text);
  assert_int_equal(st, LANG_OK);
  HlPlan plan = *lang_study_plan(s); /* with its jobs, as the runner expands them */
  Arena jobs;
  arena_init(&jobs);
  assert_int_equal(run_jobs_expand(&plan, &jobs, NULL), HL_OK);
  const HlPlan *p = &plan;
  assert_int_equal(p->nsubjects, 1);
  assert_true(fabs(p->subjects[0].specific_tension - 6e5) < 1e-6);
  assert_int_equal(p->subjects[0].model, 0);
  assert_int_equal(p->models[0].kind, HL_MODEL_OSIM);
  assert_int_equal(p->nconditions, 2);
  assert_int_equal(p->conditions[0].ntrials, 2);
  assert_int_equal(p->conditions[1].ntrials, 1);
  const HlTrial *t = &p->trials[1];
  assert_string_equal(t->name, "hop_0.17g_02");
  assert_true(t->matched);
  assert_non_null(strstr(t->grf, "data/hop_0.17g_02_grf.mot")); /* the '*' part carried over */
  assert_true(fabs(t->crop.before - 0.15) < 1e-15);
  assert_string_equal(t->crop.foot, "right");
  assert_int_equal(p->njobs, 3 * 2); /* 1 subject x 3 trials x 1 problem x 2 guesses */
  assert_string_equal(p->jobs[0].key, "P01/0.17 g/hop_0.17g_01/tracking/data_informed");
  assert_string_equal(p->jobs[5].key, "P01/1 g/hop_1g_01/tracking/zero");
  const HlAdaptation *a = &p->adaptations[0];
  assert_true(fabs(a->target - 0.0337) < 1e-15 && a->reps_per_set == 12 && a->nmuscles == 2);
  const HlReport *r = &p->reports[0];
  assert_int_equal(r->nitems, 3);
  assert_int_equal(r->items[0].kind, HL_REPORT_TABLE);
  assert_string_equal(r->items[0].what, "grf");
  assert_int_equal(r->items[0].nargs, 2);
  assert_string_equal(r->items[0].by, "condition");
  assert_int_equal(r->items[2].kind, HL_REPORT_PRESCRIPTION);
  assert_string_equal(r->items[2].what, "quads");
  /* JSON: stable order, strings escaped */
  char *j = plan_json(p, NULL);
  assert_non_null(j);
  const char *order[] = {"\"file\"", "\"subjects\"", "\"models\"", "\"conditions\"", "\"trials\"", "\"problems\"",
                         "\"adaptations\"", "\"reports\"", "\"jobs\"", "\"globals\""};
  const char *at = j;
  for (size_t i = 0; i < sizeof order / sizeof order[0]; i++) {
    const char *q = strstr(at, order[i]);
    assert_non_null(q);
    at = q;
  }
  assert_non_null(strstr(j, "\"title\": \"Hopping \\\"in\\\" hypogravity\\n\""));
  assert_non_null(strstr(j, "\"specific_tension\": {\"value\": 600000, \"unit\": \"Pa\", \"written\": \"60 N/cm^2\"}"));
  hl_free(j);
  char *txt = plan_text(p, NULL);
  assert_non_null(strstr(txt, "condition \"0.17 g\": gravity 9.80665 m/s^2, support 650.34760805 N upward on pelvis, 2 trials"));
  hl_free(txt);
  lang_study_free(s);
  arena_free(&jobs);
  /* strict (run) mode: the model file and the 0.17 g data are missing now */
  snprintf(cmd, sizeof cmd, "rm %s/data/hop_0.17g_01_grf.mot", dir);
  assert_int_equal(system(cmd), 0);
  memset(&g, 0, sizeof g);
  o.flags = LANG_STRICT;
  assert_int_equal(lang_load_file(path, &o, &s), LANG_EUSER);
  assert_non_null(strstr(g.text, "error: model file '"));
  assert_non_null(strstr(g.text, "data/hop_0.17g_01_grf.mot' does not exist"));
  snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
  assert_int_equal(system(cmd), 0);
}

/* Every wildcard of the motion pattern carries over to the grf pattern, in order. */
static void test_plan_motion_files_two_wildcards(void **state) {
  (void)state;
  char dir[] = "/tmp/hl_lang_plan2_XXXXXX";
  assert_non_null(mkdtemp(dir));
  char path[256], cmd[512];
  snprintf(cmd, sizeof cmd, "mkdir -p %s/data && cd %s/data && touch s1_hop_01.mot s1_hop_01_grf.mot "
           "s2_hop_07.mot s2_hop_07_grf.mot", dir, dir);
  assert_int_equal(system(cmd), 0);
  snprintf(path, sizeof path, "%s/s.study", dir);
  FILE *f = fopen(path, "w");
  assert_non_null(f);
  fputs("condition c {\n  gravity = 1 g0\n"
        "  trials = motion_files(\"data/s*_hop_*.mot\", grf = \"data/s*_hop_*_grf.mot\")\n}\n", f);
  fclose(f);
  Diags g;
  memset(&g, 0, sizeof g);
  LangOptions o;
  memset(&o, 0, sizeof o);
  o.sink = tl_sink;
  o.sink_ud = &g;
  LangStudy *s;
  LangStatus st = lang_load_file(path, &o, &s);
  if (st) fprintf(stderr, "%s", g.text);
  assert_int_equal(st, LANG_OK);
  const HlPlan *p = lang_study_plan(s);
  assert_int_equal(p->ntrials, 2);
  assert_string_equal(p->trials[0].name, "s1_hop_01");
  assert_non_null(strstr(p->trials[0].grf, "data/s1_hop_01_grf.mot"));
  assert_string_equal(p->trials[1].name, "s2_hop_07");
  assert_non_null(strstr(p->trials[1].grf, "data/s2_hop_07_grf.mot"));
  lang_study_free(s);
  snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
  assert_int_equal(system(cmd), 0);
}

/* scaled(...): the generic model's entry named after the subject with its HlScaling; the
 * builtins' argument errors at their place. */
static void test_plan_scaled_subject(void **state) {
  (void)state;
  Diags g;
  LangStudy *s = NULL;
  const char *src =
      "model gen { source = bundled(\"hopper2d\") }\n"
      "subject S01 { mass = 72 kg\n model = scaled(gen, static = \"st.trc\", time = [0.5 s, 1 s],\n"
      "  measurements = {thigh = measure([\"a\", \"b\"], bodies = \"femur_r\", axes = \"XZ\"),\n"
      "                  shank = measure([[\"c\", \"d\"], [\"e\", \"f\"]], bodies = [\"tibia_r\", \"tibia_l\"])},\n"
      "  factors = {torso = 1.05, calcn_r = [1, 1.1, 1]}, place_markers = false) }\n";
  if (tl_load(src, &g, &s, 0) != LANG_OK) fail_msg("%s", g.text);
  const HlPlan *p = lang_study_plan(s);
  assert_int_equal(p->nmodels, 2);
  assert_null(p->models[0].scaling);
  const HlModel *m = &p->models[p->subjects[0].model];
  assert_string_equal(m->name, "S01.model");
  assert_int_equal(m->kind, HL_MODEL_BUNDLED);
  const HlScaling *sc = m->scaling;
  assert_non_null(sc);
  assert_non_null(strstr(sc->static_trial, "st.trc"));
  assert_null(sc->setup);
  assert_true(sc->time[0] == 0.5 && sc->time[1] == 1 && sc->place_markers == 0);
  assert_int_equal(sc->nmeasurements, 2);
  assert_string_equal(sc->measurements[0].name, "thigh");
  assert_true(sc->measurements[0].axis[0] && !sc->measurements[0].axis[1] && sc->measurements[0].axis[2]);
  assert_int_equal(sc->measurements[1].npairs, 2);
  assert_string_equal(sc->measurements[1].markers[3], "f");
  assert_int_equal(sc->measurements[1].nbodies, 2);
  assert_int_equal(sc->measurements[0].loc.line, 4);
  assert_int_equal(sc->nfactors, 2);
  assert_true(sc->factors[0].s[2] == 1.05 && sc->factors[1].s[1] == 1.1);
  lang_study_free(s);
  expect_first("subject s { mass = 1 kg\n model = scaled(bundled(\"x\")) }\n",
               "2:10: scaled: give the ScaleTool 'setup', 'measurements' or 'factors' (nothing says how to scale)");
  expect_first("subject s { mass = 1 kg\n model = scaled(\"x.osim\", factors = {a = 2}) }\n",
               "2:17: scaled: 'model' must be the generic model: a model block, osim(\"file.osim\") or bundled(\"name\"), found a string");
  expect_first("subject s { mass = 1 kg\n model = scaled(bundled(\"x\"), factors = {a = -2}) }\n",
               "2:46: scaled: the factor of 'a' must be a plain number > 0 or a list of three (X, Y, Z), found a plain number");
  expect_first("subject s { mass = 1 kg\n model = scaled(bundled(\"x\"), static = \"s.trc\", measurements = {t = measure([\"a\", \"b\"], bodies = \"f\", axes = \"XX\")}) }\n",
               "2:103: measure: 'axes' must name axes among X, Y and Z once each (\"XYZ\", \"Y\", \"XZ\"), found \"XX\"");
  expect_first("subject s { mass = 1 kg\n model = scaled(bundled(\"x\"), static = \"s.trc\", measurements = {t = 2}) }\n",
               "2:69: scaled: measurement 't' must be measure(pairs, bodies = ...), found a plain number");
  expect_first("subject s { mass = 1 kg\n model = scaled(bundled(\"x\"), static = \"s.trc\", measurements = {t = measure([\"a\"], bodies = \"f\")}) }\n",
               "2:77: measure: 'pairs' must be a pair of marker names [\"A\", \"B\"] or a list of pairs, found a list");
}

static void test_plan_declaration_errors(void **state) {
  (void)state;
  expect_first("subject A { mass = 1 kg }\nsubject A { mass = 2 kg }\n", "2:9: 'A' is already defined (line 1); bindings cannot be changed");
  expect_first("for g in [1, 1] {\n condition \"{g} g\" { gravity = 1 g0 }\n}\n", "2:12: duplicate condition '1 g' (first declared at line 2)");
  expect_first("problem p { mesh = 2.5\n cost.a = 1 }\n", "1:20: 'mesh' must be a whole number, found 2.5");
  expect_first("problem p { mesh = 5\n guesses = [\"best\"]\n cost.a = 1 }\n", "2:12: unknown initial guess \"best\" (expected \"data_informed\" or \"zero\")");
  expect_first("adaptation a { muscles = [\"x\"]\n target = 3.37 N }\n", "2:11: 'target' must be a fraction or a percentage (e.g. 0.2 or 20 %), found a force (N)");
  expect_first("report r { table nonsense(peak) }\n", "1:12: unknown table 'nonsense' (expected grf, moments, joint_reactions, muscle_forces, activations, reserves, angles or tracking_errors)");
  expect_first("report r { prescription nobody }\n", "1:12: prescription 'nobody' names no adaptation block of this study");
  expect_first("subject s { mass = 1 kg\n table grf(peak) }\n", "2:8: expected '=' after the field name 'table', found name 'grf'");
  expect_first("condition c { gravity = 1 g0\n trials = 5 }\n", "2:11: 'trials' must be motion_files(...), motion_capture(...) or a list of them, found a plain number");
  expect_first("subject s { }\n", "1:9: subject 's' needs a field 'mass' (a mass (kg))");
}

/* Every allocation k = 1..N fails once: a clean LANG_ENOMEM (or success past the last), no leak. */
static void test_plan_failing_allocations(void **state) {
  (void)state;
  /* the study plus enough bindings to need many arena blocks and table growths */
  size_t cap = strlen(study) + 200000;
  char *src = malloc(cap);
  assert_non_null(src);
  strcpy(src, study);
  size_t len = strlen(src);
  for (int i = 0; i < 3000; i++)
    len += (size_t)snprintf(src + len, cap - len, "let v%d = {x = %d m, s = \"s{%d}\", l = [%d, %d]}\n", i, i, i, i, i + 1);
  int ok_runs = 0;
  long k;
  for (k = 1; k < 100000 && ok_runs == 0; k++) {
    Diags g;
    memset(&g, 0, sizeof g);
    LangOptions o;
    memset(&o, 0, sizeof o);
    o.sink = tl_sink;
    o.sink_ud = &g;
    o.flags = LANG_NO_IMPORTS;
    LangStudy *s = NULL;
    hl_alloc_fail_at(k);
    LangStatus st = lang_load_buffer("t.study", src, len, &o, &s);
    if (st == LANG_OK) {
      char *j = plan_json(lang_study_plan(s), NULL); /* may fail too: NULL, no leak */
      hl_free(j);
      lang_study_free(s);
      ok_runs++;
    } else {
      if (st != LANG_ENOMEM) fprintf(stderr, "k=%ld: status %d: %s\n", k, st, g.text);
      assert_int_equal(st, LANG_ENOMEM);
      assert_null(s);
      assert_non_null(strstr(g.text, "out of memory"));
    }
  }
  hl_alloc_fail_at(0);
  free(src);
  assert_int_equal(ok_runs, 1);
  fprintf(stderr, "failing allocations: %ld runs\n", k - 1);
  assert_true(k > 20); /* the study needs many allocations; each one was failed once */
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_plan_symbolic_expressions),
      cmocka_unit_test(test_plan_symbolic_errors),
      cmocka_unit_test(test_plan_blocks_trials_jobs),
      cmocka_unit_test(test_plan_motion_files_two_wildcards),
      cmocka_unit_test(test_plan_scaled_subject),
      cmocka_unit_test(test_plan_declaration_errors),
      cmocka_unit_test(test_plan_failing_allocations),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
