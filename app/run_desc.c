/* run_desc.c: job selection (--only) and each job's description, whose SHA-256 is its cache key. */
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "hypoload/arena.h"
#include "run.h"
#include "hypoload/trials.h"
#include "hypoload/version.h"
#include "run_impl.h"

void runbuf_put(RunBuf *b, const char *s, size_t n) {
  if (b->oom) return;
  if (b->n + n + 1 > b->cap) {
    size_t cap = b->cap ? b->cap : 1024;
    while (cap < b->n + n + 1) cap *= 2;
    char *t = hl_realloc(b->s, cap);
    if (!t) { b->oom = 1; return; }
    b->s = t;
    b->cap = cap;
  }
  memcpy(b->s + b->n, s, n);
  b->n += n;
  b->s[b->n] = 0;
}

void runbuf_puts(RunBuf *b, const char *s) { runbuf_put(b, s, strlen(s)); }

void runbuf_printf(RunBuf *b, const char *fmt, ...) {
  char tmp[512];
  va_list ap;
  va_start(ap, fmt);
  int n = vsnprintf(tmp, sizeof tmp, fmt, ap);
  va_end(ap);
  if (n < 0) { b->oom = 1; return; }
  runbuf_put(b, tmp, (size_t)n < sizeof tmp ? (size_t)n : sizeof tmp - 1);
}

void runbuf_json_str(RunBuf *b, const char *s) {
  if (!s) { runbuf_puts(b, "null"); return; }
  runbuf_put(b, "\"", 1);
  for (const unsigned char *p = (const unsigned char *)s; *p; p++) {
    if (*p == '"' || *p == '\\') { runbuf_put(b, "\\", 1); runbuf_put(b, (const char *)p, 1); }
    else if (*p == '\n') runbuf_puts(b, "\\n");
    else if (*p == '\t') runbuf_puts(b, "\\t");
    else if (*p < 0x20) runbuf_printf(b, "\\u%04x", *p);
    else runbuf_put(b, (const char *)p, 1);
  }
  runbuf_put(b, "\"", 1);
}

void runbuf_json_num(RunBuf *b, double x) {
  if (!isfinite(x)) runbuf_puts(b, "null");
  else runbuf_printf(b, "%.17g", x);
}

void runbuf_free(RunBuf *b) {
  hl_free(b->s);
  b->s = NULL;
  b->n = b->cap = 0;
}

/* ---- --only KEY=VALUE ------------------------------------------------------------------- */
int run_job_matches(const HlPlan *p, const HlJob *j, const char *const *filters, size_t nfilters,
                    HlError *err) {
  for (size_t i = 0; i < nfilters; i++) {
    const char *f = filters[i], *eq = strchr(f, '=');
    if (!eq) {
      hl_error(err, HL_ERR_INPUT, "--only '%s': expected KEY=VALUE (e.g. condition=0.17 g)", f);
      return RUN_FILTER_BAD;
    }
    size_t kl = (size_t)(eq - f);
    const char *v = eq + 1, *have;
    if (kl == 7 && !strncmp(f, "subject", kl)) have = j->subject >= 0 ? p->subjects[j->subject].name : "";
    else if (kl == 9 && !strncmp(f, "condition", kl)) have = p->conditions[j->condition].name;
    else if (kl == 5 && !strncmp(f, "trial", kl)) have = p->trials[j->trial].name;
    else if (kl == 7 && !strncmp(f, "problem", kl)) have = p->problems[j->problem].name;
    else if (kl == 5 && !strncmp(f, "guess", kl)) have = j->guess;
    else if (kl == 3 && !strncmp(f, "key", kl)) have = j->key;
    else {
      hl_error(err, HL_ERR_INPUT, "--only '%s': unknown key '%.*s' (expected subject, condition, trial, "
               "problem, guess or key)", f, (int)kl, f);
      return RUN_FILTER_BAD;
    }
    if (strcmp(have ? have : "", v)) return 0;
  }
  return 1;
}

/* ---- description ------------------------------------------------------------------------ */
static void put_dim(RunBuf *b, HlDim d) {
  runbuf_put(b, "[", 1);
  for (int i = 0; i < HL_NDIM; i++) runbuf_printf(b, i ? ",%d" : "%d", d.e[i]);
  runbuf_put(b, "]", 1);
}

static void put_expr(RunBuf *b, const HlExpr *e) {
  size_t len;
  char *t = e ? plan_expr_text(e, &len) : NULL;
  if (e && !t) { b->oom = 1; return; }
  runbuf_json_str(b, t);
  hl_free(t);
}

/* A field value as written, canonical: the plan's values are bounded in depth by the
 * interpreter, so recursion is safe. skip: a record key left out (NULL: none). */
static void put_val(RunBuf *b, const HlPVal *v, const char *skip) {
  if (!v) { runbuf_puts(b, "null"); return; }
  switch (v->kind) {
  case HL_PV_NUM:
    runbuf_puts(b, "{\"num\":"); runbuf_json_num(b, v->num);
    runbuf_puts(b, ",\"dim\":"); put_dim(b, v->dim); runbuf_puts(b, "}");
    break;
  case HL_PV_BOOL: runbuf_puts(b, v->boolean ? "true" : "false"); break;
  case HL_PV_STR: runbuf_json_str(b, v->str); break;
  case HL_PV_FUNC: runbuf_puts(b, "{\"func\":"); runbuf_json_str(b, v->str); runbuf_puts(b, "}"); break;
  case HL_PV_EXPR: runbuf_puts(b, "{\"expr\":"); put_expr(b, v->expr); runbuf_puts(b, "}"); break;
  case HL_PV_LIST:
    runbuf_puts(b, "[");
    for (size_t i = 0; i < v->n; i++) { if (i) runbuf_puts(b, ","); put_val(b, &v->items[i], NULL); }
    runbuf_puts(b, "]");
    break;
  case HL_PV_REC: {
    runbuf_puts(b, "{\"type\":"); runbuf_json_str(b, v->str);
    runbuf_puts(b, ",\"fields\":{");
    int first = 1;
    for (size_t i = 0; i < v->n; i++) {
      if (skip && !strcmp(v->keys[i], skip)) continue;
      if (!first) runbuf_puts(b, ",");
      first = 0;
      runbuf_json_str(b, v->keys[i]); runbuf_puts(b, ":"); put_val(b, &v->items[i], NULL);
    }
    runbuf_puts(b, "}}");
    break;
  }
  }
}

/* "name":{"path":..., "sha256":...}; HL_ERR_IO when the file cannot be read. */
static int put_file(RunBuf *b, const char *name, const char *path, HlError *err) {
  runbuf_json_str(b, name);
  runbuf_puts(b, ":");
  if (!path) { runbuf_puts(b, "null"); return 0; }
  char hex[65];
  int rc = run_sha256_file(path, hex, err);
  if (rc != HL_OK) return rc;
  runbuf_puts(b, "{\"path\":"); runbuf_json_str(b, path);
  runbuf_puts(b, ",\"sha256\":\""); runbuf_puts(b, hex); runbuf_puts(b, "\"}");
  return 0;
}

char *run_job_describe(const HlPlan *p, size_t index, const RunExecutor *ex, char hash[65],
                       size_t *len, HlError *err) {
  const HlJob *j = &p->jobs[index];
  const HlCondition *c = &p->conditions[j->condition];
  const HlTrial *t = &p->trials[j->trial];
  const HlProblem *pr = &p->problems[j->problem];
  const HlSubject *s = j->subject >= 0 ? &p->subjects[j->subject] : NULL;
  const HlModel *m = s && s->model >= 0 ? &p->models[s->model] : NULL;
  RunBuf b = {0};
  runbuf_puts(&b, "{\n \"format\": \"hypoload-job-1\",\n \"hypoload\": ");
  runbuf_json_str(&b, HYPOLOAD_VERSION);
  runbuf_puts(&b, ",\n \"executor\": {\"name\":");
  runbuf_json_str(&b, ex->name);
  runbuf_puts(&b, ",\"version\":");
  runbuf_json_str(&b, ex->version ? ex->version : "");
  runbuf_puts(&b, "},\n \"key\": ");
  runbuf_json_str(&b, j->key);
  runbuf_puts(&b, ",\n \"guess\": ");
  runbuf_json_str(&b, j->guess);
  runbuf_puts(&b, ",\n \"subject\": ");
  if (s) {
    runbuf_puts(&b, "{\"name\":"); runbuf_json_str(&b, s->name);
    runbuf_puts(&b, ",\"mass\":"); runbuf_json_num(&b, s->mass);
    runbuf_puts(&b, ",\"height\":"); runbuf_json_num(&b, s->height);
    runbuf_puts(&b, ",\"specific_tension\":"); runbuf_json_num(&b, s->specific_tension);
    runbuf_puts(&b, ",\"fields\":"); put_val(&b, s->fields, NULL);
    runbuf_puts(&b, "}");
  } else {
    runbuf_puts(&b, "null");
  }
  runbuf_puts(&b, ",\n \"model\": ");
  int bad = 0;
  if (m) {
    runbuf_puts(&b, "{\"name\":"); runbuf_json_str(&b, m->name);
    runbuf_puts(&b, ",\"kind\":"); runbuf_json_str(&b, m->kind == HL_MODEL_OSIM ? "osim" : "bundled");
    runbuf_puts(&b, ",");
    bad |= put_file(&b, "file", m->resolved, err);
    runbuf_puts(&b, ",\"fields\":"); put_val(&b, m->fields, NULL);
    runbuf_puts(&b, "}");
  } else {
    runbuf_puts(&b, "null");
  }
  /* The condition's `trials` field lists every trial: left out so that adding a trial to a
   * condition does not invalidate the others. */
  runbuf_puts(&b, ",\n \"condition\": {\"name\":"); runbuf_json_str(&b, c->name);
  runbuf_puts(&b, ",\"gravity\":"); runbuf_json_num(&b, c->gravity);
  runbuf_puts(&b, ",\"support\":{\"kind\":");
  runbuf_json_str(&b, c->support.kind == HL_SUPPORT_VERTICAL_FORCE ? "vertical_force" : "none");
  runbuf_puts(&b, ",\"body\":"); runbuf_json_str(&b, c->support.body);
  runbuf_puts(&b, ",\"force\":"); runbuf_json_num(&b, c->support.force);
  runbuf_puts(&b, "},\"fields\":"); put_val(&b, c->fields, "trials");
  runbuf_puts(&b, "}");
  runbuf_puts(&b, ",\n \"trial\": {\"name\":"); runbuf_json_str(&b, t->name);
  runbuf_puts(&b, ",");
  if (!bad) bad |= put_file(&b, "motion", t->motion, err);
  runbuf_puts(&b, ",");
  if (!bad) bad |= put_file(&b, "grf", t->grf, err);
  if (t->markers && !bad) { /* motion_capture: the motion is markers, solved with this IK setup */
    runbuf_puts(&b, ",\"markers\":true,");
    bad |= put_file(&b, "ik_setup", t->ik_setup, err);
  }
  /* files named by condition fields (inverse dynamics, external loads): only when present,
   * so that the descriptions of studies without them stay as they were */
  static const char *const cfile[] = {"inverse_dynamics", "external_loads"};
  for (size_t k = 0; k < 2 && !bad; k++) {
    char fp[4096];
    int h = trials_condition_file(p, (size_t)j->trial, cfile[k], fp, sizeof fp);
    if (h < 0) {
      hl_error(err, HL_ERR_INPUT, "%s:%d:%d: condition '%s': %s must be a file name", p->file, c->loc.line,
               c->loc.col, c->name, cfile[k]);
      bad = 1;
    } else if (h > 0) {
      runbuf_puts(&b, ",");
      bad |= put_file(&b, cfile[k], fp, err);
    }
  }
  runbuf_puts(&b, ",\"crop\":");
  if (t->crop.kind == HL_CROP_TOUCHDOWN_TO_TOUCHDOWN) {
    runbuf_puts(&b, "{\"kind\":\"touchdown_to_touchdown\",\"before\":"); runbuf_json_num(&b, t->crop.before);
    runbuf_puts(&b, ",\"after\":"); runbuf_json_num(&b, t->crop.after);
    runbuf_puts(&b, ",\"foot\":"); runbuf_json_str(&b, t->crop.foot); runbuf_puts(&b, "}");
  } else {
    runbuf_puts(&b, "null");
  }
  runbuf_puts(&b, "}");
  runbuf_puts(&b, ",\n \"problem\": {\"name\":"); runbuf_json_str(&b, pr->name);
  runbuf_printf(&b, ",\"mesh\":%d,\"degree\":%d,\"scheme\":", pr->mesh, pr->degree);
  runbuf_json_str(&b, pr->scheme);
  runbuf_puts(&b, ",\"tol\":"); runbuf_json_num(&b, pr->tol);
  runbuf_printf(&b, ",\"max_iter\":%d,\"costs\":[", pr->max_iter);
  for (size_t i = 0; i < pr->ncosts; i++) {
    runbuf_puts(&b, i ? ",\n   {\"name\":" : "\n   {\"name\":"); runbuf_json_str(&b, pr->costs[i].name);
    runbuf_puts(&b, ",\"expr\":"); put_expr(&b, pr->costs[i].expr); runbuf_puts(&b, "}");
  }
  runbuf_puts(&b, "],\"constraints\":[");
  for (size_t i = 0; i < pr->nconstraints; i++) {
    runbuf_puts(&b, i ? ",\n   {\"name\":" : "\n   {\"name\":"); runbuf_json_str(&b, pr->constraints[i].name);
    runbuf_puts(&b, ",\"expr\":"); put_expr(&b, pr->constraints[i].expr); runbuf_puts(&b, "}");
  }
  runbuf_puts(&b, "],\n  \"fields\":"); put_val(&b, pr->fields, NULL);
  runbuf_puts(&b, "}\n}\n");
  if (bad) { runbuf_free(&b); return NULL; }
  if (b.oom) {
    runbuf_free(&b);
    hl_error(err, HL_ERR_NOMEM, "out of memory describing job %s", j->key);
    return NULL;
  }
  run_sha256_hex(b.s, b.n, hash);
  if (len) *len = b.n;
  return b.s;
}
