/* test_lang_import.c: import resolution (relative, then stdlib), aliases, cycles, errors inside
 * imports, and block inheritance with `extends` (copy, override, dotted paths, wrong kinds). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmocka.h>

#include "test_lang_util.h"

static char dir[256];

static void write_file(const char *rel, const char *text) {
  char p[512];
  snprintf(p, sizeof p, "%s/%s", dir, rel);
  char *slash = strrchr(p, '/');
  *slash = '\0';
  char cmd[600];
  snprintf(cmd, sizeof cmd, "mkdir -p '%s'", p);
  assert_int_equal(system(cmd), 0);
  *slash = '/';
  FILE *f = fopen(p, "w");
  assert_non_null(f);
  fputs(text, f);
  fclose(f);
}

static LangStatus load(const char *rel, Diags *g, LangStudy **s) {
  memset(g, 0, sizeof *g);
  char p[512], lib[512];
  snprintf(p, sizeof p, "%s/%s", dir, rel);
  snprintf(lib, sizeof lib, "%s/lib", dir);
  LangOptions o;
  memset(&o, 0, sizeof o);
  o.sink = tl_sink;
  o.sink_ud = g;
  o.stdlib_dir = lib;
  *s = NULL;
  return lang_load_file(p, &o, s);
}

static int setup(void **state) {
  (void)state;
  snprintf(dir, sizeof dir, "/tmp/hl_lang_import_XXXXXX");
  assert_non_null(mkdtemp(dir));
  write_file("lib/protocols/base.study",
             "let w = [0.01, 1, 10]\n"
             "problem tracking {\n"
             "  mesh = 50\n"
             "  guesses = [\"data_informed\", \"zero\"]\n"
             "  cost.effort = w[1] * integral(sum(m in muscles: activation(m)^2))\n"
             "  cost.grf = w[1] * integral(sum(k in grf_components: ((grf(k) - grf_ref(k)) / 50 N)^2))\n"
             "  solver = {tol = 1e-4, max_iter = 100}\n"
             "}\n"
             "subject template { mass = 70 kg }\n");
  write_file("local/helper.study", "let answer = 42\nfn double(x) = 2 * x\n");
  return 0;
}

static int teardown(void **state) {
  (void)state;
  char cmd[300];
  snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
  return system(cmd);
}

static void test_import_relative_stdlib_and_alias(void **state) {
  (void)state;
  write_file("s1.study",
             "import \"stdlib/protocols/base\" as paper\n"
             "import \"local/helper\"\n"
             "import \"protocols/base.study\" as again\n"
             "let a = helper.answer\n"
             "let d = helper.double(4)\n"
             "let same = paper.w == again.w\n");
  Diags g;
  LangStudy *s;
  LangStatus st = load("s1.study", &g, &s);
  if (st) fprintf(stderr, "%s", g.text);
  assert_int_equal(st, LANG_OK);
  const HlPlan *p = lang_study_plan(s);
  assert_true(tl_num(p, "a") == 42 && tl_num(p, "d") == 8);
  assert_true(tl_global(p, "same")->boolean);
  assert_int_equal(p->nproblems, 0); /* imported blocks do not enter the plan */
  assert_int_equal(p->nsubjects, 0);
  lang_study_free(s);
}

static void test_import_cycles_and_errors(void **state) {
  (void)state;
  write_file("cyc/a.study", "import \"b\" as b\nlet x = 1\n");
  write_file("cyc/b.study", "import \"c\" as c\n");
  write_file("cyc/c.study", "import \"a\" as a\n");
  Diags g;
  LangStudy *s;
  assert_int_equal(load("cyc/a.study", &g, &s), LANG_EUSER);
  assert_non_null(strstr(g.text, "cyc/c.study:1:8: error: import cycle: a.study -> b.study -> c.study -> a.study\n"));
  write_file("self.study", "import \"self\" as me\n");
  assert_int_equal(load("self.study", &g, &s), LANG_EUSER);
  assert_non_null(strstr(g.first, "1:8: import cycle: self.study -> self.study"));
  write_file("missing.study", "import \"nowhere/x\" as x\n");
  assert_int_equal(load("missing.study", &g, &s), LANG_EUSER);
  assert_non_null(strstr(g.first, "1:8: cannot find import 'nowhere/x' (looked for "));
  write_file("broken/lib.study", "let bad = 1 m + 1 s\n");
  write_file("broken/main.study", "import \"lib\" as lib\nlet y = lib.bad\n");
  assert_int_equal(load("broken/main.study", &g, &s), LANG_EUSER);
  assert_non_null(strstr(g.text, "broken/lib.study:1:15: error: cannot add a length (m) and a time (s)"));
  assert_non_null(strstr(g.text, "broken/main.study:1:8: error: the imported file 'lib' has errors"));
  write_file("dup.study", "import \"local/helper\"\nimport \"local/helper\"\n");
  assert_int_equal(load("dup.study", &g, &s), LANG_EUSER);
  assert_non_null(strstr(g.first, "2:8: 'helper' is already defined (line 1)"));
  write_file("member.study", "import \"local/helper\"\nlet y = helper.nothing\n");
  assert_int_equal(load("member.study", &g, &s), LANG_EUSER);
  assert_non_null(strstr(g.first, "2:16: module has no field 'nothing' (fields: answer, double)"));
  write_file("inner.study", "for x in [1] {\n  import \"local/helper\"\n}\n");
  assert_int_equal(load("inner.study", &g, &s), LANG_EUSER);
  assert_non_null(strstr(g.first, "2:3: 'import' is only allowed at the top level of a file"));
}

static void test_extends_copies_and_overrides(void **state) {
  (void)state;
  write_file("ext.study",
             "import \"protocols/base\" as paper\n"
             "problem tracking extends paper.tracking {\n"
             "  mesh = 30\n"
             "  cost.effort = 10 * integral(sum(m in muscles: activation(m)^3))\n"
             "  solver.max_iter = 500\n"
             "}\n"
             "subject P01 extends paper.template { height = 1.8 m }\n");
  Diags g;
  LangStudy *s;
  LangStatus st = load("ext.study", &g, &s);
  if (st) fprintf(stderr, "%s", g.text);
  assert_int_equal(st, LANG_OK);
  const HlPlan *p = lang_study_plan(s);
  assert_int_equal(p->nproblems, 1);
  const HlProblem *pr = &p->problems[0];
  assert_int_equal(pr->mesh, 30);
  assert_int_equal(pr->nguesses, 2);
  assert_int_equal(pr->ncosts, 2);
  assert_string_equal(pr->costs[0].name, "effort");
  size_t n;
  char *t = plan_expr_text(pr->costs[0].expr, &n);
  assert_string_equal(t, "10 * integral(sum(m in muscles: activation(m)^3))");
  hl_free(t);
  assert_string_equal(pr->costs[1].name, "grf"); /* inherited */
  assert_int_equal(pr->max_iter, 500);           /* dotted override inside an inherited record */
  assert_true(pr->tol == 1e-4);                  /* the rest of the record is kept */
  assert_true(p->subjects[0].mass == 70 && p->subjects[0].height == 1.8);
  lang_study_free(s);
  write_file("ext_bad.study",
             "import \"protocols/base\" as paper\n"
             "problem p extends paper.template { mesh = 3 }\n"
             "problem q extends paper.w { mesh = 3 }\n"
             "problem r extends nothing { mesh = 3 }\n");
  assert_int_equal(load("ext_bad.study", &g, &s), LANG_EUSER);
  assert_int_equal(g.count, 3);
  assert_non_null(strstr(g.text, "2:19: error: a problem can only extend a problem block, but this is the subject block 'template'"));
  assert_non_null(strstr(g.text, "3:19: error: a problem can only extend a problem block, but this is a list"));
  assert_non_null(strstr(g.text, "4:19: error: unknown name 'nothing'"));
}

static void test_import_disabled_and_strict_files(void **state) {
  (void)state;
  Diags g;
  assert_int_equal(tl_load("import \"x\" as x\n", &g, NULL, 0), LANG_EUSER);
  assert_string_equal(g.first, "1:1: imports are disabled here");
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_import_relative_stdlib_and_alias),
      cmocka_unit_test(test_import_cycles_and_errors),
      cmocka_unit_test(test_extends_copies_and_overrides),
      cmocka_unit_test(test_import_disabled_and_strict_files),
  };
  return cmocka_run_group_tests(tests, setup, teardown);
}
