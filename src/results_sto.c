/* results_sto.c: a trial's result series as an OpenSim Storage file (.sto). */
#include <stdio.h>
#include <string.h>

#include "hypoload/data.h"
#include "hypoload/results.h"

int results_write_sto(const ResultsJob *j, const char *path, HlError *err) {
  const ResultsSeries *s = &j->series;
  int st = HL_OK;
  if (s->nrows == 0 || s->ncols == 0) {
    if (err) {
      err->code = HL_ERR_INPUT;
      snprintf(err->msg, sizeof err->msg, "%s: trial %s has no series to write", path, j->trial);
    }
    return HL_ERR_INPUT;
  }
  /* labels "group.name" (as the data module's references file), so the GUI shows the role */
  Arena a;
  arena_init(&a);
  const char **labels = arena_calloc(&a, s->ncols, sizeof *labels);
  const char **units = arena_calloc(&a, s->ncols, sizeof *units);
  DataTable *t = NULL;
  if (!labels || !units) goto nomem;
  for (size_t c = 0; c < s->ncols; c++) {
    size_t n = strlen(s->groups[c]) + strlen(s->names[c]) + 2;
    char *l = arena_alloc(&a, n);
    if (!l) goto nomem;
    if (*s->groups[c]) snprintf(l, n, "%s.%s", s->groups[c], s->names[c]);
    else snprintf(l, n, "%s", s->names[c]);
    labels[c] = l;
    units[c] = s->units[c];
  }
  t = data_table_new(s->nrows, s->ncols, labels, units);
  if (!t) goto nomem;
  memcpy(t->time, s->time, s->nrows * sizeof *s->time);
  memcpy(t->data, s->data, s->nrows * s->ncols * sizeof *s->data);
  char title[256];
  snprintf(title, sizeof title, "%s_%s_%s", j->subject, j->condition, j->trial);
  t->title = arena_strdup(&t->arena, title);
  HlError de;
  if (!t->title) goto nomem;
  if (j->check.done) { /* the credibility check (docs/RESULTS.md), one line each, no newline inside */
    const char *why = j->check.reason ? j->check.reason : "";
    size_t n = strlen(why) + 64;
    char *h = arena_alloc(&t->arena, n);
    if (!h) goto nomem;
    int w = snprintf(h, n, "hypoload_check=%s\nhypoload_check_reason=", results_light_name(j->check.light));
    for (const char *p = why; w >= 0 && (size_t)w < n - 2 && *p; p++) h[w++] = *p == '\n' || *p == '\r' ? ' ' : *p;
    h[w++] = '\n', h[w] = 0;
    t->extra_header = h;
  }
  /* inDegrees=no: OpenSim's readers would convert every non-coordinate column (muscle forces,
   * moments) from degrees too if the header said yes */
  if (data_table_write(t, path, 0, &de) < 0) {
    st = de.code == HL_ERR_NOMEM ? HL_ERR_NOMEM : HL_ERR_IO;
    if (err) {
      err->code = st;
      snprintf(err->msg, sizeof err->msg, "%s", de.msg);
    }
  }
  data_table_free(t);
  arena_free(&a);
  return st;
nomem:
  data_table_free(t);
  arena_free(&a);
  if (err) {
    err->code = HL_ERR_NOMEM;
    snprintf(err->msg, sizeof err->msg, "%s: out of memory", path);
  }
  return HL_ERR_NOMEM;
}
