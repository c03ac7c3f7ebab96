/* cmd_check.c: `hypoload check STUDY` and `hypoload plan STUDY --json`. */
#include <stdbool.h>
#include <stdlib.h>
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "cli_stdlib.h"
#include "hypoload/arena.h"
#include "hypoload/fs.h"
#include "hypoload/lang.h"
#include "hypoload/term.h"
#include "run.h"
#include "run_impl.h"
#include "run_track.h"
#include "hypoload/trials.h"

typedef struct {
  int errors;
} SinkState;

static void to_stderr(const LangDiag *d, void *ud) {
  SinkState *s = ud;
  if (d->level == LANG_DIAG_ERROR) s->errors++;
  term_fputs(d->rendered, stderr); /* quotes the study: its text cannot drive the terminal */
}

static int usage(const char *cmd, const char *args) {
  fprintf(stderr, "usage: hypoload %s %s\n", cmd, args);
  return CLI_USER_ERROR;
}

/* The "trials data" section of check: one summary line per loaded trial and a note per missing
 * file on stdout, an error (like the language's diagnostics) per trial that cannot be used on
 * stderr. strict: missing files are errors. Returns the number of errors. */
static int print_trials(const HlPlan *p, int strict) {
  if (!p->ntrials) return 0;
  TrialsSet *s;
  if (trials_load(p, -1, &s) != HL_OK) {
    fprintf(stderr, "hypoload check: out of memory loading the trials\n");
    return 1;
  }
  int errors = 0;
  TermNames tn = {0}, *T = &tn; /* names and paths from the study and its files: terminal-safe */
  printf("\ntrials data (%zu loaded, %zu missing, %zu failed; pipeline as each condition says, default cowburn2024)\n",
         s->nloaded, s->nmissing, s->nfailed);
  for (size_t i = 0; i < s->n; i++) {
    const TrialsEntry *e = &s->e[i];
    tn.next = 0;
    const char *cond = term_name(T, e->condition ? e->condition : "");
    if (e->state == TRIALS_LOADED) {
      char line[600];
      data_trial_summary_format(e->data, line, sizeof line);
      const char *mt = e->data->moments ? NULL : trials_moment_term(p, e->trial);
      printf("  [%s] ", cond);
      term_fputs(line, stdout);
      printf("%s%s", e->support_column ? ", support from " : "", term_name(T, e->support_column));
      if (e->events_from) printf(", events from %s", term_name(T, e->events_from));
      if (e->ik.solved) {
        printf("; IK of %zu frames (%d markers): marker error RMS %.2f mm, max %.2f mm (%s at %.3f s)", e->ik.nframes,
               e->ik.nmarkers, 1e3 * e->ik.rms, 1e3 * e->ik.max, term_name(T, e->ik.max_marker), e->ik.max_time);
        if (e->ik.nundetermined) printf(", %zu frames with too few markers", e->ik.nundetermined);
        if (e->ik.nunconverged) printf(", %zu frames not converged", e->ik.nunconverged);
      }
      if (mt) printf("; note: no inverse dynamics (the condition's inverse_dynamics), so cost.%s tracks no moments (0)", mt);
      putchar('\n');
    } else if (e->state == TRIALS_MISSING && !strict) {
      /* a note in the section, not a diagnostic: without --strict a missing file is expected */
      const HlError *m = &e->err;
      printf("  [%s] %s: not loaded, note: ", cond, term_name(T, e->trial->name));
      if (m->file[0]) printf("%s:%d:%d: ", term_name(T, m->file), m->line, m->col);
      printf("file missing: %s (needed to run; 'check --strict' makes it an error)\n", term_name(T, m->msg));
    } else {
      char text[2 * HL_ERROR_MSG_MAX];
      hl_error_format(&e->err, text, sizeof text);
      printf("  [%s] %s: %s\n", cond, term_name(T, e->trial->name), trials_state_word(e->state));
      term_fputs(text, stderr);
      errors++;
    }
  }
  trials_free(s);
  return errors;
}

/* The "scaling" section of check: each subject with a scaled(...) model scaled as run scales it,
 * into a temporary folder (dirs[si], removed by the caller after the trials are loaded) whose
 * scaled model the plan then points at (the trials' inverse kinematics use it). Returns the
 * number of errors; a missing file is a note (with --strict the language has made it an error). */
static int print_scaling(HlPlan *p, Arena *a, char **dirs) {
  int errors = 0, any = 0;
  HlModel *models = NULL;
  for (size_t si = 0; si < p->nsubjects; si++) {
    const HlSubject *s = &p->subjects[si];
    if (s->model < 0 || !p->models[s->model].scaling) continue;
    if (!any++) printf("\nscaling (a generic model fitted to each subject's static trial)\n");
    if (!models && (models = arena_alloc(a, sizeof *models * p->nmodels)))
      memcpy(models, p->models, sizeof *models * p->nmodels);
    /* a file of scaled(...) that is missing: a note (run mode: the language's error) */
    const HlScaling *sc = p->models[s->model].scaling;
    const char *const files[] = {sc->static_trial, sc->setup, sc->marker_set};
    const HlLoc *locs[] = {&sc->static_loc, &sc->setup_loc, &sc->marker_set_loc};
    char why[300];
    const char *what = NULL;
    size_t k = 0;
    for (; k < 3 && !what; k++)
      if (files[k]) what = fs_describe(files[k], why, sizeof why);
    if (what) {
      TermNames tn = {0};
      printf("  %s: not scaled, note: %s:%d:%d: file missing: '%s' %s (needed to run; 'check --strict' makes it an error)\n",
             s->name, term_name(&tn, locs[k - 1]->file), locs[k - 1]->line, locs[k - 1]->col,
             term_name(&tn, files[k - 1]), what);
      continue;
    }
    char tmpl[] = "/tmp/hypoload-check-XXXXXX";
    HlError e;
    ScaleSubject *sub = NULL;
    int st = !models ? hl_error(&e, HL_ERR_NOMEM, "out of memory")
           : !mkdtemp(tmpl) ? hl_error(&e, HL_ERR_IO, "cannot make a temporary folder")
                            : trials_scale(p, (int)si, tmpl, &sub, &e);
    if (models && tmpl[strlen(tmpl) - 1] != 'X') dirs[si] = arena_strdup(a, tmpl);
    if (st == HL_OK) {
      RunBuf b = {0};
      run_scale_summary(p, (int)si, sub, &b);
      if (b.s) term_fputs(b.s, stdout);
      runbuf_free(&b);
      char f[128];
      snprintf(f, sizeof f, "%s/" TRIALS_SCALE_MODEL, tmpl);
      models[s->model].resolved = arena_strdup(a, f);
    } else {
      char text[2 * HL_ERROR_MSG_MAX];
      hl_error_format(&e, text, sizeof text);
      printf("  %s: not scaled\n", s->name);
      term_fputs(text, stderr);
      errors++;
    }
    scale_subject_free(sub);
  }
  if (models) p->models = models;
  return errors;
}

/* check/plan: parse options, load, print. json selects the output form. */
static int run(int argc, char **argv, int json_cmd) {
  const char *path = NULL;
  bool json = false, strict = false;
  for (int i = 1; i < argc; i++) {
    if (!strcmp(argv[i], "--json")) json = true;
    else if (!strcmp(argv[i], "--strict")) strict = true;
    else if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
      printf("usage: hypoload %s STUDY%s [--strict]\n  --strict  referenced data files must exist (run mode)\n",
             argv[0], json_cmd ? " --json" : " [--json]");
      return CLI_OK;
    } else if (argv[i][0] == '-' && argv[i][1]) {
      fprintf(stderr, "hypoload %s: unknown option '%s'\n", argv[0], argv[i]);
      return CLI_USER_ERROR;
    } else if (path) {
      fprintf(stderr, "hypoload %s: only one study file, got '%s' and '%s'\n", argv[0], path, argv[i]);
      return CLI_USER_ERROR;
    } else {
      path = argv[i];
    }
  }
  if (!path) return usage(argv[0], json_cmd ? "STUDY --json [--strict]" : "STUDY [--json] [--strict]");
  if (json_cmd && !json) return usage(argv[0], "STUDY --json [--strict]");
  SinkState st = {0};
  char stdlib_buf[CLI_STDLIB_PATH_MAX];
  LangOptions opt = cli_lang_options(stdlib_buf);
  opt.sink = to_stderr;
  opt.sink_ud = &st;
  opt.flags = strict ? LANG_STRICT : 0;
  LangStudy *s = NULL;
  LangStatus rc = lang_load_file(path, &opt, &s);
  if (rc != LANG_OK) {
    if (rc == LANG_ENOMEM) return CLI_INTERNAL_ERROR;
    fprintf(stderr, "%d error%s\n", st.errors, st.errors == 1 ? "" : "s");
    return CLI_USER_ERROR;
  }
  /* the plan with its jobs (the runner's expansion), as run will see it */
  HlPlan plan = *lang_study_plan(s);
  Arena jobs;
  arena_init(&jobs);
  HlError je;
  int jst = run_jobs_expand(&plan, &jobs, &je);
  if (jst < 0) {
    lang_study_free(s);
    arena_free(&jobs);
    if (jst == HL_ERR_NOMEM) return fprintf(stderr, "hypoload %s: out of memory\n", argv[0]), CLI_INTERNAL_ERROR;
    char text[2 * HL_ERROR_MSG_MAX];
    hl_error_format(&je, text, sizeof text);
    term_fputs(text, stderr);
    fprintf(stderr, "1 error\n");
    return CLI_USER_ERROR;
  }
  size_t len;
  char *out = json ? plan_json(&plan, &len) : plan_text(&plan, &len);
  if (!out) {
    lang_study_free(s);
    arena_free(&jobs);
    fprintf(stderr, "hypoload %s: out of memory\n", argv[0]);
    return CLI_INTERNAL_ERROR;
  }
  /* the plan names what the study and its files name: terminal-safe (JSON escapes its own) */
  if (json) fwrite(out, 1, len, stdout);
  else term_fputs(out, stdout);
  hl_free(out);
  char **dirs = arena_calloc(&jobs, plan.nsubjects + 1, sizeof *dirs);
  int data_errors = json || !dirs ? 0 : print_scaling(&plan, &jobs, dirs);
  data_errors += json ? 0 : print_trials(&plan, strict);
  if (!json) track_run_check_subjects(&plan, stderr); /* the scaled models: still in dirs */
  for (size_t i = 0; dirs && i < plan.nsubjects; i++)
    if (dirs[i]) run_rm_flat_dir(dirs[i]);
  lang_study_free(s);
  arena_free(&jobs);
  if (data_errors) return fprintf(stderr, "%d error%s\n", data_errors, data_errors == 1 ? "" : "s"), CLI_USER_ERROR;
  return fflush(stdout) == 0 ? CLI_OK : CLI_INTERNAL_ERROR;
}

int cli_check(int argc, char **argv) { return run(argc, argv, 0); }
int cli_plan(int argc, char **argv) { return run(argc, argv, 1); }
