/* test_lang_util.h: helpers shared by the interpreter's unit tests (load a buffer, collect
 * diagnostics, look up plan globals). */
#ifndef TEST_LANG_UTIL_H
#define TEST_LANG_UTIL_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hypoload/arena.h"
#include "hypoload/lang.h"
#include "hypoload/plan.h"

typedef struct {
  char text[65536]; /* rendered diagnostics, concatenated */
  size_t n;
  int count;
  char first[512];  /* "line:col: message" of the first diagnostic */
} Diags;

static inline void tl_sink(const LangDiag *d, void *ud) {
  Diags *g = ud;
  if (g->count == 0) snprintf(g->first, sizeof g->first, "%d:%d: %s", d->line, d->col, d->message);
  g->count++;
  size_t l = strlen(d->rendered);
  if (g->n + l < sizeof g->text) {
    memcpy(g->text + g->n, d->rendered, l);
    g->n += l;
    g->text[g->n] = '\0';
  }
}

/* Load src as "t.study"; diagnostics into g; returns the status. *out may be NULL. */
static inline LangStatus tl_load(const char *src, Diags *g, LangStudy **out, unsigned flags) {
  memset(g, 0, sizeof *g);
  LangOptions o;
  memset(&o, 0, sizeof o);
  o.sink = tl_sink;
  o.sink_ud = g;
  o.flags = flags | LANG_NO_IMPORTS;
  LangStudy *s = NULL;
  LangStatus st = lang_load_buffer("t.study", src, strlen(src), &o, &s);
  if (out) *out = s;
  else lang_study_free(s);
  return st;
}

static inline const HlPVal *tl_global(const HlPlan *p, const char *name) { return plan_field(p->globals, name); }

/* SI value of the numeric global `name`; NAN when absent */
static inline double tl_num(const HlPlan *p, const char *name) {
  const HlPVal *v = tl_global(p, name);
  return v && v->kind == HL_PV_NUM ? v->num : NAN;
}

#endif
