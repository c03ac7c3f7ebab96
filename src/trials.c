/* trials.c: plan trials -> DataTrialSpec -> data_trial_load (see trials.h). */
#include "trials_impl.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "hypoload/fs.h"

int trials_error(HlError *e, int code, const HlTrial *t, const char *cond, const HlLoc *loc, const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  hl_verror(e, code, fmt, ap);
  va_end(ap);
  hl_error_prefix(e, "trial '%s' (condition '%s'): ", t->name ? t->name : "?", cond ? cond : "?");
  hl_error_locate(e, loc && loc->file && loc->line ? *loc : t->loc);
  return code;
}

/* A problem with trial t, at its declaration in the study. */
#define trial_error(e, code, t, cond, ...) trials_error(e, code, t, cond, NULL, __VA_ARGS__)

static const char *condition_name(const HlPlan *p, const HlTrial *t) {
  return t->condition >= 0 && (size_t)t->condition < p->nconditions ? p->conditions[t->condition].name : NULL;
}

int trials_spec(const HlPlan *p, size_t i, int subject, DataTrialSpec *s, HlError *err) {
  const HlTrial *t = &p->trials[i];
  const char *cond = condition_name(p, t);
  data_trial_spec_defaults(s);
  s->name = t->name;
  s->kinematics = t->motion;
  s->grf = t->grf;
  if (t->crop.kind == HL_CROP_TOUCHDOWN_TO_TOUCHDOWN) {
    s->crop = data_crop_td_to_td(t->crop.before, t->crop.after);
    s->foot = t->crop.foot;
  } else {
    s->crop.kind = DATA_CROP_NONE;
  }
  if (subject < 0 && p->nsubjects) subject = 0;
  if (subject >= 0 && (size_t)subject < p->nsubjects && p->subjects[subject].mass > 0)
    s->body_mass = p->subjects[subject].mass;
  const HlPVal *pv = cond && t->condition >= 0 ? plan_field(p->conditions[t->condition].fields, "pipeline") : NULL;
  if (pv) {
    if (pv->kind != HL_PV_STR || data_pipeline_named(pv->str, &s->pipeline) != HL_OK) {
      return trial_error(err, HL_ERR_INPUT, t, cond,
                         "unknown pipeline%s%s (expected \"cowburn2024\", \"opensim\" or \"none\")",
                         pv->kind == HL_PV_STR ? " " : "", pv->kind == HL_PV_STR ? pv->str : "");
    }
  }
  if (!(s->body_mass > 0)) s->pipeline.normalise_forces = 0;
  return HL_OK;
}

int trials_condition_file(const HlPlan *p, size_t i, const char *key, char *out, size_t cap) {
  const HlTrial *t = &p->trials[i];
  if (t->condition < 0 || (size_t)t->condition >= p->nconditions) return 0;
  const HlPVal *v = plan_field(p->conditions[t->condition].fields, key);
  if (!v) return 0;
  if (v->kind != HL_PV_STR || !v->str[0]) return -1;
  const char *slash = p->file ? strrchr(p->file, '/') : NULL;
  size_t k = 0;
  if (v->str[0] != '/' && slash) k = (size_t)snprintf(out, cap, "%.*s/", (int)(slash - p->file), p->file);
  for (const char *q = v->str; *q && k + 1 < cap; q++) {
    if (!strncmp(q, "{trial}", 7)) {
      k += (size_t)snprintf(out + k, cap - k, "%s", t->name ? t->name : "");
      q += 6;
    } else {
      out[k++] = *q;
    }
  }
  if (k >= cap) k = cap - 1;
  out[k] = 0;
  return 1;
}

/* The support force recorded with the plates: a GRF column naming the support system. */
static const char *support_column(const DataTable *g) {
  for (size_t c = 0; c < g->ncols; c++) {
    const char *nm = g->names[c];
    for (const char *q = nm; *q; q++)
      if (!strncasecmp(q, "support", 7) || !strncasecmp(q, "bwss", 4)) return nm;
  }
  return NULL;
}

/* A marker trial: its IK solved into ik_dir (NULL: a temporary folder, *tmp set to it) and the
 * .mot made the spec's kinematics. 0, or the entry failed. */
static int marker_kinematics(const HlPlan *p, size_t i, int subject, const char *ik_dir, char *tmp, size_t ntmp,
                             Arena *a, TrialsEntry *e, DataTrialSpec *spec) {
  const HlTrial *t = &p->trials[i];
  char why[300];
  const char *what;
  if (t->ik_setup && (what = fs_describe(t->ik_setup, why, sizeof why))) {
    e->state = TRIALS_MISSING;
    return trials_error(&e->err, HL_ERR_IO, t, e->condition, &t->ik_loc, "IK setup '%s' %s", t->ik_setup, what);
  }
  if (!ik_dir) {
    const char *td = getenv("TMPDIR");
    snprintf(tmp, ntmp, "%s/hypoload-ik-XXXXXX", td && *td ? td : "/tmp");
    if (!mkdtemp(tmp)) {
      tmp[0] = 0;
      e->state = TRIALS_FAILED;
      return trials_error(&e->err, HL_ERR_IO, t, e->condition, NULL, "cannot make a temporary folder for its IK");
    }
    ik_dir = tmp;
  }
  if (trials_ik(p, i, subject, ik_dir, a, &e->ik, &e->err)) {
    e->state = TRIALS_FAILED; /* the files exist (checked before): they cannot be used */
    return -1;
  }
  spec->kinematics = e->ik.mot;
  return 0;
}

/* The temporary IK folder of a marker trial, removed with its files. */
static void remove_tmp(char *tmp, TrialsEntry *e) {
  if (!tmp[0]) return;
  char f[4200];
  snprintf(f, sizeof f, "%s/%s", tmp, TRIALS_IK_MOT);
  remove(f);
  snprintf(f, sizeof f, "%s/%s", tmp, TRIALS_IK_ERRORS);
  remove(f);
  remove(tmp);
  e->ik.mot = e->ik.errors = NULL;
}

static void load_one(const HlPlan *p, size_t i, int subject, const char *ik_dir, Arena *a, TrialsEntry *e) {
  const HlTrial *t = &p->trials[i];
  e->trial = t;
  e->condition = condition_name(p, t);
  DataTrialSpec spec;
  HlError de = {0};
  if (trials_spec(p, i, subject, &spec, &e->err)) {
    e->state = TRIALS_FAILED;
    return;
  }
  char id[4096];
  int hid = trials_condition_file(p, i, "inverse_dynamics", id, sizeof id);
  if (hid < 0) {
    e->state = TRIALS_FAILED;
    trial_error(&e->err, HL_ERR_INPUT, t, e->condition,
                "the condition's inverse_dynamics must be a file name (\"{trial}\" stands for the trial's name)");
    return;
  }
  if (hid > 0 && !(spec.moments = arena_strdup(a, id))) {
    e->state = TRIALS_FAILED;
    trial_error(&e->err, HL_ERR_NOMEM, t, e->condition, "out of memory");
    return;
  }
  char xl[4096];
  const char *loads = trials_condition_file(p, i, "external_loads", xl, sizeof xl) > 0 ? xl : NULL;
  /* each input must be a regular file: say what it is otherwise (missing, a directory, a FIFO) */
  char why[300];
  const char *what = t->motion ? fs_describe(t->motion, why, sizeof why) : NULL;
  const char *missing = what ? t->motion : NULL;
  if (!missing && t->grf && (what = fs_describe(t->grf, why, sizeof why))) missing = t->grf;
  if (!missing && spec.moments && (what = fs_describe(spec.moments, why, sizeof why))) missing = spec.moments;
  if (!missing && loads && t->grf && (what = fs_describe(loads, why, sizeof why))) missing = loads;
  if (missing) {
    e->state = TRIALS_MISSING;
    trial_error(&e->err, HL_ERR_IO, t, e->condition, "%s file '%s' %s",
                missing == t->motion ? (t->matched ? "motion" : "no motion file matches; motion")
                : missing == t->grf ? "ground reaction" : missing == loads ? "external loads" : "inverse dynamics",
                missing, what);
    return;
  }
  /* the force file as the lab's files say: feet, event columns, C3D plates */
  DataTable *g = NULL;
  if (trials_grf_prepare(p, i, &spec, a, &g, &e->events_from, &e->err)) {
    e->state = TRIALS_FAILED;
    return;
  }
  char tmp[4096] = "";
  if (t->markers && marker_kinematics(p, i, subject, ik_dir, tmp, sizeof tmp, a, e, &spec)) {
    data_table_free(g);
    remove_tmp(tmp, e);
    return;
  }
  if (g && g->format != DATA_FMT_C3D) { /* the BWSS column, when the force file has one */
    const char *c = support_column(g);
    if (c && (e->support_column = arena_strdup(a, c))) {
      spec.support = spec.grf;
      spec.support_column = e->support_column;
    }
  }
  int st = data_trial_load(&spec, &e->data, &de);
  data_table_free(g);
  remove_tmp(tmp, e);
  if (st != HL_OK) {
    e->state = TRIALS_FAILED;
    /* the data module's message already names the trial and its file */
    hl_error_at(&e->err, st, t->loc, "condition '%s': %s", e->condition ? e->condition : "?", de.msg);
    return;
  }
  e->state = TRIALS_LOADED;
  hl_error_clear(&e->err);
}

int trials_load(const HlPlan *p, int subject, TrialsSet **out) {
  *out = NULL;
  Arena a;
  arena_init(&a);
  TrialsSet *s = arena_calloc(&a, 1, sizeof *s);
  TrialsEntry *e = s && p->ntrials ? arena_calloc(&a, p->ntrials, sizeof *e) : NULL;
  if (!s || (p->ntrials && !e)) {
    arena_free(&a);
    return HL_ERR_NOMEM;
  }
  s->arena = a;
  s->n = p->ntrials;
  s->e = e;
  for (size_t i = 0; i < s->n; i++) {
    load_one(p, i, subject, NULL, &s->arena, &s->e[i]);
    s->nloaded += s->e[i].state == TRIALS_LOADED;
    s->nmissing += s->e[i].state == TRIALS_MISSING;
    s->nfailed += s->e[i].state == TRIALS_FAILED;
  }
  *out = s;
  return HL_OK;
}

int trials_load_one(const HlPlan *p, size_t i, int subject, TrialsSet **out) {
  return trials_load_one_in(p, i, subject, NULL, out);
}

int trials_load_one_in(const HlPlan *p, size_t i, int subject, const char *ik_dir, TrialsSet **out) {
  *out = NULL;
  if (i >= p->ntrials) return HL_ERR_INPUT;
  Arena a;
  arena_init(&a);
  TrialsSet *s = arena_calloc(&a, 1, sizeof *s);
  TrialsEntry *e = s ? arena_calloc(&a, 1, sizeof *e) : NULL;
  if (!e) {
    arena_free(&a);
    return HL_ERR_NOMEM;
  }
  s->arena = a;
  s->n = 1;
  s->e = e;
  load_one(p, i, subject, ik_dir, &s->arena, e);
  s->nloaded = e->state == TRIALS_LOADED;
  s->nmissing = e->state == TRIALS_MISSING;
  s->nfailed = e->state == TRIALS_FAILED;
  *out = s;
  return HL_OK;
}

TrialsSet *trials_free(TrialsSet *s) {
  if (s) {
    for (size_t i = 0; i < s->n; i++) data_trial_free(s->e[i].data);
    Arena a = s->arena;
    arena_free(&a);
  }
  return NULL;
}

const char *trials_state_word(TrialsState st) {
  return st == TRIALS_LOADED ? "loaded" : st == TRIALS_MISSING ? "missing" : "failed";
}

int trials_write(const TrialsSet *s, const char *dir, double dt, HlError *err) {
  char path[4096];
  snprintf(path, sizeof path, "%s/trials_summary.txt", dir);
  FILE *f = fopen(path, "w");
  if (!f) {
    if (err) {
      err->code = HL_ERR_IO;
      snprintf(err->msg, sizeof err->msg, "%.500s: cannot write", path);
    }
    return HL_ERR_IO;
  }
  int st = HL_OK;
  for (size_t i = 0; i < s->n; i++) {
    const TrialsEntry *e = &s->e[i];
    char line[600];
    if (e->state == TRIALS_LOADED) {
      data_trial_summary_format(e->data, line, sizeof line);
      fprintf(f, "%s\t%s\t%s\n", e->condition ? e->condition : "", trials_state_word(e->state), line);
      if (!st) st = data_trial_write(e->data, dir, dt, err);
    } else if (e->err.file[0]) {
      fprintf(f, "%s\t%s\t%s:%d:%d: %s\n", e->condition ? e->condition : "", trials_state_word(e->state), e->err.file,
              e->err.line, e->err.col, e->err.msg);
    } else {
      fprintf(f, "%s\t%s\t%s\n", e->condition ? e->condition : "", trials_state_word(e->state), e->err.msg);
    }
  }
  if (fclose(f) != 0 && !st) {
    if (err) {
      err->code = HL_ERR_IO;
      snprintf(err->msg, sizeof err->msg, "%.500s: write failed", path);
    }
    st = HL_ERR_IO;
  }
  return st;
}

/* The first cost term of the trial's problem that tracks the ID moments, or NULL: a trial
 * without inverse dynamics leaves it with nothing to track (the term is 0), which check says. */
const char *trials_moment_term(const HlPlan *p, const HlTrial *t) {
  if (t->condition < 0 || (size_t)t->condition >= p->nconditions) return NULL;
  int pi = p->conditions[t->condition].problem;
  if (pi < 0 || (size_t)pi >= p->nproblems) return NULL;
  const HlProblem *pr = &p->problems[pi];
  for (size_t k = 0; k < pr->ncosts; k++)
    if (plan_expr_has_op(pr->costs[k].expr, HL_EX_MOMENT_REF)) return pr->costs[k].name;
  return NULL;
}
