/* plan_out.c: the study plan as readable text (hypoload check) and as JSON (hypoload plan). */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "lang_impl.h"

void lang_fmt_num(double x, char *buf, size_t n);

typedef struct {
  char *p;
  size_t n, cap;
  bool fail;
} Out;

static void put(Out *o, const char *s, size_t n) {
  if (o->fail) return;
  if (o->n + n + 1 > o->cap) {
    size_t cap = o->cap ? o->cap : 4096;
    while (cap < o->n + n + 1) cap *= 2;
    char *q = hl_realloc(o->p, cap);
    if (!q) {
      o->fail = true;
      return;
    }
    o->p = q;
    o->cap = cap;
  }
  memcpy(o->p + o->n, s, n);
  o->n += n;
  o->p[o->n] = '\0';
}

static void puts_(Out *o, const char *s) { put(o, s, strlen(s)); }

static void printf_(Out *o, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void printf_(Out *o, const char *fmt, ...) {
  char buf[1024];
  va_list ap;
  va_start(ap, fmt);
  int n = vsnprintf(buf, sizeof buf, fmt, ap);
  va_end(ap);
  if (n < 0) return;
  if ((size_t)n < sizeof buf) {
    put(o, buf, (size_t)n);
    return;
  }
  char *big = hl_malloc((size_t)n + 1);
  if (!big) {
    o->fail = true;
    return;
  }
  va_start(ap, fmt);
  vsnprintf(big, (size_t)n + 1, fmt, ap);
  va_end(ap);
  put(o, big, (size_t)n);
  hl_free(big);
}

static char *finish(Out *o, size_t *len) {
  if (o->fail || !o->p) {
    if (!o->fail && !o->p) {
      char *e = hl_malloc(1);
      if (e) e[0] = '\0';
      if (len) *len = 0;
      return e;
    }
    hl_free(o->p);
    if (len) *len = 0;
    return NULL;
  }
  if (len) *len = o->n;
  return o->p;
}

static const struct { const char *name; int arity; } ops[] = {
#define OP_ROW(name, spelling, arity) {spelling, arity},
    HL_EXPR_OPS(OP_ROW)
#undef OP_ROW
};
static const char *const sets[] = {
#define SET_ROW(name, spelling) spelling,
    HL_SETS(SET_ROW)
#undef SET_ROW
};

const char *plan_expr_op_name(HlExprOp op) { return op < HL_EX_COUNT ? ops[op].name : "?"; }
const char *plan_set_name(HlSetKind s) { return s < HL_SET_COUNT ? sets[s] : "?"; }

/* SI spelling of a dimension (units.c) */
const char *dim_si_text(HlDim d, char *buf, size_t n);

/* ---- expressions in study syntax ------------------------------------------------------------ */
static int prec(const HlExpr *e) {
  switch (e->op) {
  case HL_EX_LE: case HL_EX_GE: case HL_EX_EQ: return 1;
  case HL_EX_ADD: case HL_EX_SUB: case HL_EX_ADDN: return 2;
  case HL_EX_MUL: case HL_EX_DIV: return 3;
  case HL_EX_NEG: return 4;
  case HL_EX_POW: return 5;
  default: return 6;
  }
}

static void num_text(Out *o, double v, HlDim d) {
  char b[64], u[96];
  lang_fmt_num(v, b, sizeof b);
  puts_(o, b);
  dim_si_text(d, u, sizeof u);
  if (u[0]) {
    puts_(o, " ");
    puts_(o, u);
  }
}

static void expr_text(Out *o, const HlExpr *e) {
  if (o->fail) return;
  if (e->op >= HL_EX_Q && e->op <= HL_EX_VOLUME_FRACTION) {
    puts_(o, ops[e->op].name);
    puts_(o, "(");
    if (e->name) printf_(o, "\"%s\"", e->name);
    else if (e->var) puts_(o, e->var_name ? e->var_name : "?");
    else printf_(o, "%d", e->index);
    puts_(o, ")");
    return;
  }
  switch (e->op) {
  case HL_EX_CONST: {
    bool paren = e->value < 0;
    if (paren) puts_(o, "(");
    if (e->unit) {
      char b[64];
      lang_fmt_num(e->value / e->unit_factor, b, sizeof b);
      printf_(o, "%s %s", b, e->unit);
    } else {
      num_text(o, e->value, e->dim);
    }
    if (paren) puts_(o, ")");
    return;
  }
  case HL_EX_INDEX: puts_(o, e->var_name ? e->var_name : "?"); return;
  case HL_EX_SUM:
    printf_(o, "sum(%s in %s: ", e->var_name ? e->var_name : "?", plan_set_name(e->set));
    expr_text(o, e->args[0]);
    puts_(o, ")");
    return;
  case HL_EX_NEG: {
    puts_(o, "-");
    bool paren = prec(e->args[0]) < 5;
    if (paren) puts_(o, "(");
    expr_text(o, e->args[0]);
    if (paren) puts_(o, ")");
    return;
  }
  case HL_EX_ADDN:
    for (uint32_t i = 0; i < e->nargs; i++) {
      if (i) puts_(o, " + ");
      expr_text(o, e->args[i]);
    }
    return;
  default: break;
  }
  if (ops[e->op].arity == 1 || e->op == HL_EX_MIN || e->op == HL_EX_MAX) {
    puts_(o, ops[e->op].name);
    puts_(o, "(");
    for (uint32_t i = 0; i < e->nargs; i++) {
      if (i) puts_(o, ", ");
      expr_text(o, e->args[i]);
    }
    puts_(o, ")");
    return;
  }
  int p = prec(e);
  const HlExpr *a = e->args[0], *b = e->args[1];
  bool pa = prec(a) < p || (e->op == HL_EX_POW && prec(a) <= p);
  bool pb = prec(b) < p || (prec(b) == p && e->op != HL_EX_ADD && e->op != HL_EX_MUL && e->op != HL_EX_POW);
  if (pa) puts_(o, "(");
  expr_text(o, a);
  if (pa) puts_(o, ")");
  printf_(o, e->op == HL_EX_POW ? "%s" : " %s ", ops[e->op].name);
  if (pb) puts_(o, "(");
  expr_text(o, b);
  if (pb) puts_(o, ")");
}

char *plan_expr_text(const HlExpr *e, size_t *len) {
  Out o = {0};
  expr_text(&o, e);
  return finish(&o, len);
}

/* ---- JSON ------------------------------------------------------------------------------------ */
static void jstr(Out *o, const char *s) {
  if (!s) {
    puts_(o, "null");
    return;
  }
  puts_(o, "\"");
  const char *run = s;
  for (const unsigned char *p = (const unsigned char *)s; *p; p++) {
    if (*p == 0xc2 && p[1] >= 0x80 && p[1] <= 0x9f) { /* a C1 control: escaped, so the JSON shown
                                                       * on a terminal cannot drive it */
      put(o, run, (size_t)((const char *)p - run));
      char b[8];
      snprintf(b, sizeof b, "\\u%04x", p[1]);
      puts_(o, b);
      p++;
      run = (const char *)p + 1;
      continue;
    }
    if (*p < 0x20 || *p == '"' || *p == '\\' || *p == 0x7f) {
      put(o, run, (size_t)((const char *)p - run));
      char b[8];
      switch (*p) {
      case '"': puts_(o, "\\\""); break;
      case '\\': puts_(o, "\\\\"); break;
      case '\n': puts_(o, "\\n"); break;
      case '\t': puts_(o, "\\t"); break;
      case '\r': puts_(o, "\\r"); break;
      default: snprintf(b, sizeof b, "\\u%04x", *p); puts_(o, b);
      }
      run = (const char *)p + 1;
    }
  }
  puts_(o, run);
  puts_(o, "\"");
}

static void jnum(Out *o, double v) {
  if (isnan(v) || isinf(v)) {
    puts_(o, "null");
    return;
  }
  char b[64];
  if (v == floor(v) && fabs(v) < 1e15) snprintf(b, sizeof b, "%.0f", v == 0 ? 0.0 : v);
  else snprintf(b, sizeof b, "%.17g", v);
  puts_(o, b);
}

static void jloc(Out *o, HlLoc l) {
  char b[1200];
  snprintf(b, sizeof b, "%.1000s:%d:%d", l.file ? l.file : "", l.line, l.col);
  jstr(o, b);
}

static void jexpr(Out *o, const HlExpr *e) {
  char u[96];
  puts_(o, "{\"op\": ");
  jstr(o, ops[e->op].name);
  printf_(o, ", \"unit\": ");
  jstr(o, dim_si_text(e->dim, u, sizeof u));
  if (e->op == HL_EX_CONST) {
    puts_(o, ", \"value\": ");
    jnum(o, e->value);
  }
  if (e->name) {
    puts_(o, ", \"name\": ");
    jstr(o, e->name);
  }
  if (e->op >= HL_EX_Q && e->op <= HL_EX_VOLUME_FRACTION && e->index >= 0) printf_(o, ", \"index\": %d", e->index);
  if (e->var) {
    printf_(o, ", \"var\": %d, \"var_name\": ", e->var);
    jstr(o, e->var_name);
  }
  if (e->op == HL_EX_SUM) {
    puts_(o, ", \"set\": ");
    jstr(o, plan_set_name(e->set));
  }
  if (e->nargs) {
    puts_(o, ", \"args\": [");
    for (uint32_t i = 0; i < e->nargs; i++) {
      if (i) puts_(o, ", ");
      jexpr(o, e->args[i]);
    }
    puts_(o, "]");
  }
  puts_(o, "}");
}

static void value_text(Out *o, const HlPVal *v);

static void jval(Out *o, const HlPVal *v) {
  char u[96];
  switch (v->kind) {
  case HL_PV_NUM:
    if (dim_zero(v->dim) && !v->unit) {
      jnum(o, v->num);
      return;
    }
    puts_(o, "{\"value\": ");
    jnum(o, v->num);
    puts_(o, ", \"unit\": ");
    jstr(o, dim_si_text(v->dim, u, sizeof u));
    if (v->unit) {
      puts_(o, ", \"written\": ");
      Out t = {0};
      value_text(&t, v);
      jstr(o, t.p ? t.p : "");
      hl_free(t.p);
    }
    puts_(o, "}");
    return;
  case HL_PV_BOOL: puts_(o, v->boolean ? "true" : "false"); return;
  case HL_PV_STR: jstr(o, v->str); return;
  case HL_PV_LIST:
    puts_(o, "[");
    for (size_t i = 0; i < v->n; i++) {
      if (i) puts_(o, ", ");
      jval(o, &v->items[i]);
    }
    puts_(o, "]");
    return;
  case HL_PV_REC: {
    puts_(o, "{");
    bool first = true;
    if (v->str) {
      puts_(o, "\"$type\": ");
      jstr(o, v->str);
      first = false;
    }
    for (size_t i = 0; i < v->n; i++) {
      if (!first) puts_(o, ", ");
      first = false;
      jstr(o, v->keys[i]);
      puts_(o, ": ");
      jval(o, &v->items[i]);
    }
    puts_(o, "}");
    return;
  }
  case HL_PV_EXPR: {
    puts_(o, "{\"expr\": ");
    size_t n;
    char *s = plan_expr_text(v->expr, &n);
    jstr(o, s ? s : "");
    hl_free(s);
    puts_(o, ", \"unit\": ");
    jstr(o, dim_si_text(v->expr->dim, u, sizeof u));
    puts_(o, "}");
    return;
  }
  case HL_PV_FUNC:
    puts_(o, "{\"function\": ");
    jstr(o, v->str);
    puts_(o, "}");
    return;
  }
}

static void jkey(Out *o, const char *k, bool first) {
  if (!first) puts_(o, ", ");
  jstr(o, k);
  puts_(o, ": ");
}

static void jfields(Out *o, const HlPVal *f) {
  jkey(o, "fields", false);
  if (f) jval(o, f);
  else puts_(o, "null");
}

char *plan_json(const HlPlan *p, size_t *len) {
  Out o = {0};
  char u[96];
  (void)u;
  puts_(&o, "{");
  jkey(&o, "file", true);
  jstr(&o, p->file);
  puts_(&o, ",\n \"subjects\": [");
  for (size_t i = 0; i < p->nsubjects; i++) {
    const HlSubject *s = &p->subjects[i];
    puts_(&o, i ? ",\n  {" : "\n  {");
    jkey(&o, "name", true);
    jstr(&o, s->name);
    jkey(&o, "mass_kg", false);
    jnum(&o, s->mass);
    jkey(&o, "height_m", false);
    jnum(&o, s->height);
    jkey(&o, "model", false);
    jstr(&o, s->model >= 0 ? p->models[s->model].name : NULL);
    jkey(&o, "specific_tension_Pa", false);
    jnum(&o, s->specific_tension);
    jkey(&o, "loc", false);
    jloc(&o, s->loc);
    jfields(&o, s->fields);
    puts_(&o, "}");
  }
  puts_(&o, "],\n \"models\": [");
  for (size_t i = 0; i < p->nmodels; i++) {
    const HlModel *m = &p->models[i];
    puts_(&o, i ? ",\n  {" : "\n  {");
    jkey(&o, "name", true);
    jstr(&o, m->name);
    jkey(&o, "kind", false);
    jstr(&o, m->kind == HL_MODEL_OSIM ? "osim" : "bundled");
    jkey(&o, "path", false);
    jstr(&o, m->path);
    jkey(&o, "resolved", false);
    jstr(&o, m->resolved);
    jfields(&o, m->fields);
    puts_(&o, "}");
  }
  puts_(&o, "],\n \"conditions\": [");
  for (size_t i = 0; i < p->nconditions; i++) {
    const HlCondition *c = &p->conditions[i];
    puts_(&o, i ? ",\n  {" : "\n  {");
    jkey(&o, "name", true);
    jstr(&o, c->name);
    jkey(&o, "gravity_m_s2", false);
    jnum(&o, c->gravity);
    jkey(&o, "support", false);
    if (c->support.kind == HL_SUPPORT_VERTICAL_FORCE) {
      puts_(&o, "{\"kind\": \"vertical_force\", \"body\": ");
      jstr(&o, c->support.body);
      puts_(&o, ", \"force_N\": ");
      jnum(&o, c->support.force);
      puts_(&o, "}");
    } else {
      puts_(&o, "null");
    }
    printf_(&o, ", \"first_trial\": %zu, \"ntrials\": %zu", c->first_trial, c->ntrials);
    jkey(&o, "problem", false);
    jstr(&o, c->problem >= 0 ? p->problems[c->problem].name : NULL);
    jfields(&o, c->fields);
    puts_(&o, "}");
  }
  puts_(&o, "],\n \"trials\": [");
  for (size_t i = 0; i < p->ntrials; i++) {
    const HlTrial *t = &p->trials[i];
    puts_(&o, i ? ",\n  {" : "\n  {");
    jkey(&o, "name", true);
    jstr(&o, t->name);
    jkey(&o, "condition", false);
    jstr(&o, p->conditions[t->condition].name);
    jkey(&o, "motion", false);
    jstr(&o, t->motion);
    jkey(&o, "grf", false);
    jstr(&o, t->grf);
    jkey(&o, "crop", false);
    if (t->crop.kind == HL_CROP_TOUCHDOWN_TO_TOUCHDOWN) {
      puts_(&o, "{\"kind\": \"touchdown_to_touchdown\", \"before_s\": ");
      jnum(&o, t->crop.before);
      puts_(&o, ", \"after_s\": ");
      jnum(&o, t->crop.after);
      puts_(&o, ", \"foot\": ");
      jstr(&o, t->crop.foot);
      puts_(&o, "}");
    } else {
      puts_(&o, "null");
    }
    jkey(&o, "matched", false);
    puts_(&o, t->matched ? "true" : "false");
    if (t->markers) { /* only for motion_capture trials: other plans stay as they were */
      jkey(&o, "markers", false);
      puts_(&o, "true");
      jkey(&o, "ik_setup", false);
      jstr(&o, t->ik_setup);
    }
    puts_(&o, "}");
  }
  puts_(&o, "],\n \"problems\": [");
  for (size_t i = 0; i < p->nproblems; i++) {
    const HlProblem *pr = &p->problems[i];
    puts_(&o, i ? ",\n  {" : "\n  {");
    jkey(&o, "name", true);
    jstr(&o, pr->name);
    printf_(&o, ", \"mesh\": %d, \"degree\": %d", pr->mesh, pr->degree);
    jkey(&o, "scheme", false);
    jstr(&o, pr->scheme);
    jkey(&o, "guesses", false);
    puts_(&o, "[");
    for (size_t g = 0; g < pr->nguesses; g++) {
      if (g) puts_(&o, ", ");
      jstr(&o, pr->guesses[g]);
    }
    puts_(&o, "]");
    jkey(&o, "tol", false);
    jnum(&o, pr->tol);
    printf_(&o, ", \"max_iter\": %d", pr->max_iter);
    for (int kind = 0; kind < 2; kind++) {
      size_t n = kind ? pr->nconstraints : pr->ncosts;
      jkey(&o, kind ? "constraints" : "costs", false);
      puts_(&o, "[");
      for (size_t k = 0; k < n; k++) {
        const char *name = kind ? pr->constraints[k].name : pr->costs[k].name;
        const HlExpr *e = kind ? pr->constraints[k].expr : pr->costs[k].expr;
        puts_(&o, k ? ",\n    {" : "\n    {");
        jkey(&o, "name", true);
        jstr(&o, name);
        jkey(&o, "text", false);
        size_t tl;
        char *t = plan_expr_text(e, &tl);
        jstr(&o, t ? t : "");
        hl_free(t);
        jkey(&o, "unit", false);
        char du[96];
        jstr(&o, dim_si_text(e->dim, du, sizeof du));
        jkey(&o, "tree", false);
        jexpr(&o, e);
        puts_(&o, "}");
      }
      puts_(&o, "]");
    }
    jfields(&o, pr->fields);
    puts_(&o, "}");
  }
  puts_(&o, "],\n \"adaptations\": [");
  for (size_t i = 0; i < p->nadaptations; i++) {
    const HlAdaptation *a = &p->adaptations[i];
    puts_(&o, i ? ",\n  {" : "\n  {");
    jkey(&o, "name", true);
    jstr(&o, a->name);
    jkey(&o, "model", false);
    jstr(&o, a->model);
    jkey(&o, "muscles", false);
    puts_(&o, "[");
    for (size_t k = 0; k < a->nmuscles; k++) {
      if (k) puts_(&o, ", ");
      jstr(&o, a->muscles[k]);
    }
    puts_(&o, "]");
    jkey(&o, "threshold", false);
    jnum(&o, a->threshold);
    jkey(&o, "target", false);
    jnum(&o, a->target);
    printf_(&o, ", \"reps_per_set\": %d, \"sessions_per_week\": %d", a->reps_per_set, a->sessions_per_week);
    jfields(&o, a->fields);
    puts_(&o, "}");
  }
  puts_(&o, "],\n \"reports\": [");
  for (size_t i = 0; i < p->nreports; i++) {
    const HlReport *r = &p->reports[i];
    puts_(&o, i ? ",\n  {" : "\n  {");
    jkey(&o, "name", true);
    jstr(&o, r->name);
    jkey(&o, "items", false);
    puts_(&o, "[");
    for (size_t k = 0; k < r->nitems; k++) {
      const HlReportItem *it = &r->items[k];
      static const char *const kinds[] = {"table", "figure", "prescription"};
      puts_(&o, k ? ", {" : "{");
      jkey(&o, "kind", true);
      jstr(&o, kinds[it->kind]);
      jkey(&o, "what", false);
      jstr(&o, it->what);
      jkey(&o, "args", false);
      puts_(&o, "[");
      for (size_t j = 0; j < it->nargs; j++) {
        if (j) puts_(&o, ", ");
        jstr(&o, it->args[j]);
      }
      puts_(&o, "]");
      jkey(&o, "by", false);
      jstr(&o, it->by);
      puts_(&o, "}");
    }
    puts_(&o, "]");
    jfields(&o, r->fields);
    puts_(&o, "}");
  }
  puts_(&o, "],\n \"jobs\": [");
  for (size_t i = 0; i < p->njobs; i++) {
    const HlJob *j = &p->jobs[i];
    puts_(&o, i ? ",\n  {" : "\n  {");
    jkey(&o, "key", true);
    jstr(&o, j->key);
    printf_(&o, ", \"subject\": %d, \"condition\": %d, \"trial\": %d, \"problem\": %d, \"guess\": ", j->subject, j->condition, j->trial, j->problem);
    jstr(&o, j->guess);
    puts_(&o, "}");
  }
  puts_(&o, "],\n \"globals\": ");
  if (p->globals) jval(&o, p->globals);
  else puts_(&o, "{}");
  puts_(&o, "}\n");
  return finish(&o, len);
}

/* ---- text ------------------------------------------------------------------------------------ */
static void value_text(Out *o, const HlPVal *v) {
  char b[64], u[96];
  switch (v->kind) {
  case HL_PV_NUM:
    if (v->unit) {
      lang_fmt_num(v->num / v->unit_factor, b, sizeof b);
      printf_(o, "%s %s", b, v->unit);
    } else {
      num_text(o, v->num, v->dim);
    }
    return;
  case HL_PV_BOOL: puts_(o, v->boolean ? "true" : "false"); return;
  case HL_PV_STR: printf_(o, "\"%s\"", v->str); return;
  case HL_PV_LIST:
    puts_(o, "[");
    for (size_t i = 0; i < v->n; i++) {
      if (i) puts_(o, ", ");
      value_text(o, &v->items[i]);
    }
    puts_(o, "]");
    return;
  case HL_PV_REC:
    if (v->str) puts_(o, v->str);
    puts_(o, v->str ? "(" : "{");
    for (size_t i = 0; i < v->n; i++) {
      if (i) puts_(o, ", ");
      printf_(o, "%s = ", v->keys[i]);
      value_text(o, &v->items[i]);
    }
    puts_(o, v->str ? ")" : "}");
    return;
  case HL_PV_EXPR: {
    expr_text(o, v->expr);
    const char *t = dim_si_text(v->expr->dim, u, sizeof u);
    if (t[0]) printf_(o, "   [%s]", t);
    return;
  }
  case HL_PV_FUNC: printf_(o, "<fn %s>", v->str); return;
  }
}

static void fields_text(Out *o, const HlPVal *f, const char *indent) {
  if (!f) return;
  for (size_t i = 0; i < f->n; i++) {
    if (!strcmp(f->keys[i], "directives")) continue;
    printf_(o, "%s%s = ", indent, f->keys[i]);
    value_text(o, &f->items[i]);
    puts_(o, "\n");
  }
}

char *plan_text(const HlPlan *p, size_t *len) {
  Out o = {0};
  char b[64], c[64];
  printf_(&o, "study %s\n", p->file);
  printf_(&o, "\nsubjects (%zu)\n", p->nsubjects);
  for (size_t i = 0; i < p->nsubjects; i++) {
    const HlSubject *s = &p->subjects[i];
    lang_fmt_num(s->mass, b, sizeof b);
    printf_(&o, "  subject %s: mass %s kg", s->name, b);
    if (!isnan(s->height)) {
      lang_fmt_num(s->height, c, sizeof c);
      printf_(&o, ", height %s m", c);
    }
    if (s->model >= 0) printf_(&o, ", model %s", p->models[s->model].name);
    if (!isnan(s->specific_tension)) {
      lang_fmt_num(s->specific_tension, c, sizeof c);
      printf_(&o, ", specific tension %s Pa", c);
    }
    puts_(&o, "\n");
    fields_text(&o, s->fields, "      ");
  }
  printf_(&o, "\nmodels (%zu)\n", p->nmodels);
  for (size_t i = 0; i < p->nmodels; i++) {
    const HlModel *m = &p->models[i];
    printf_(&o, "  model %s: %s %s\n", m->name, m->kind == HL_MODEL_OSIM ? "osim" : "bundled",
            m->kind == HL_MODEL_OSIM ? m->resolved : m->path);
  }
  printf_(&o, "\nconditions (%zu)\n", p->nconditions);
  for (size_t i = 0; i < p->nconditions; i++) {
    const HlCondition *cd = &p->conditions[i];
    lang_fmt_num(cd->gravity, b, sizeof b);
    printf_(&o, "  condition \"%s\": gravity %s m/s^2", cd->name, b);
    if (cd->support.kind == HL_SUPPORT_VERTICAL_FORCE) {
      lang_fmt_num(cd->support.force, c, sizeof c);
      printf_(&o, ", support %s N upward on %s", c, cd->support.body);
    }
    printf_(&o, ", %zu trial%s", cd->ntrials, cd->ntrials == 1 ? "" : "s");
    if (cd->problem >= 0) printf_(&o, ", problem %s", p->problems[cd->problem].name);
    puts_(&o, "\n");
    for (size_t t = cd->first_trial; t < cd->first_trial + cd->ntrials; t++) {
      const HlTrial *tr = &p->trials[t];
      printf_(&o, "    trial %s: %s", tr->name, tr->motion);
      if (tr->markers) printf_(&o, " (markers, IK %s)", tr->ik_setup ? tr->ik_setup : "with every model marker in it");
      if (tr->grf) printf_(&o, ", grf %s", tr->grf);
      if (tr->crop.kind == HL_CROP_TOUCHDOWN_TO_TOUCHDOWN) {
        lang_fmt_num(tr->crop.before, b, sizeof b);
        lang_fmt_num(tr->crop.after, c, sizeof c);
        printf_(&o, ", crop %s touchdown to touchdown (%s s before, %s s after)", tr->crop.foot, b, c);
      }
      puts_(&o, tr->matched ? "\n" : "  [no such file yet]\n");
    }
  }
  printf_(&o, "\nproblems (%zu)\n", p->nproblems);
  for (size_t i = 0; i < p->nproblems; i++) {
    const HlProblem *pr = &p->problems[i];
    printf_(&o, "  problem %s: mesh %d, %s degree %d, guesses", pr->name, pr->mesh, pr->scheme, pr->degree);
    for (size_t g = 0; g < pr->nguesses; g++) printf_(&o, "%s %s", g ? "," : "", pr->guesses[g]);
    if (!isnan(pr->tol)) {
      lang_fmt_num(pr->tol, b, sizeof b);
      printf_(&o, ", tol %s", b);
    }
    if (pr->max_iter) printf_(&o, ", max_iter %d", pr->max_iter);
    puts_(&o, "\n");
    for (size_t k = 0; k < pr->ncosts; k++) {
      printf_(&o, "    cost %s = ", pr->costs[k].name);
      expr_text(&o, pr->costs[k].expr);
      char u[96];
      const char *t = dim_si_text(pr->costs[k].expr->dim, u, sizeof u);
      printf_(&o, "   [%s]\n", t[0] ? t : "no unit");
    }
    for (size_t k = 0; k < pr->nconstraints; k++) {
      printf_(&o, "    constraint %s: ", pr->constraints[k].name);
      expr_text(&o, pr->constraints[k].expr);
      puts_(&o, "\n");
    }
    const HlPVal *f = pr->fields;
    for (size_t k = 0; f && k < f->n; k++) {
      const char *key = f->keys[k];
      if (!strcmp(key, "cost") || !strcmp(key, "constraints")) continue;
      printf_(&o, "      %s = ", key);
      value_text(&o, &f->items[k]);
      puts_(&o, "\n");
    }
  }
  printf_(&o, "\nadaptations (%zu)\n", p->nadaptations);
  for (size_t i = 0; i < p->nadaptations; i++) {
    const HlAdaptation *a = &p->adaptations[i];
    printf_(&o, "  adaptation %s: %zu muscle%s", a->name, a->nmuscles, a->nmuscles == 1 ? "" : "s");
    if (a->model) printf_(&o, ", model %s", a->model);
    puts_(&o, "\n");
    fields_text(&o, a->fields, "      ");
  }
  printf_(&o, "\nreports (%zu)\n", p->nreports);
  for (size_t i = 0; i < p->nreports; i++) {
    const HlReport *r = &p->reports[i];
    static const char *const kinds[] = {"table", "figure", "prescription"};
    printf_(&o, "  report %s: %zu item%s\n", r->name, r->nitems, r->nitems == 1 ? "" : "s");
    for (size_t k = 0; k < r->nitems; k++) {
      const HlReportItem *it = &r->items[k];
      printf_(&o, "    %s %s", kinds[it->kind], it->what);
      if (it->nargs) {
        puts_(&o, "(");
        for (size_t j = 0; j < it->nargs; j++) printf_(&o, "%s%s", j ? ", " : "", it->args[j]);
        puts_(&o, ")");
      }
      if (it->by) printf_(&o, " by %s", it->by);
      puts_(&o, "\n");
    }
    fields_text(&o, r->fields, "      ");
  }
  printf_(&o, "\njobs (%zu) = subjects x trials x guesses\n", p->njobs);
  for (size_t i = 0; i < p->njobs; i++) printf_(&o, "  %s\n", p->jobs[i].key);
  return finish(&o, len);
}
