/* data_cli.c: `hypoload table FILE [--summary]` — what hypoload reads from a data file. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "hypoload/data.h"

static const char *format_name(const DataTable *t) {
  switch (t->header) {
  case DATA_HDR_STORAGE: return "OpenSim Storage (.mot/.sto)";
  case DATA_HDR_SIMM: return "SIMM-style motion (.mot)";
  case DATA_HDR_TRC: return "marker trajectories (.trc)";
  case DATA_HDR_NONE: return t->format == DATA_FMT_CSV ? "CSV" : "headerless table";
  }
  return "?";
}

static void column_stats(const DataTable *t, size_t c, double *mn, double *mx, size_t *ngap) {
  const double *x = data_table_col(t, c);
  *mn = INFINITY;
  *mx = -INFINITY;
  *ngap = 0;
  for (size_t r = 0; r < t->nrows; r++) {
    if (isnan(x[r])) {
      (*ngap)++;
      continue;
    }
    if (x[r] < *mn) *mn = x[r];
    if (x[r] > *mx) *mx = x[r];
  }
}

int cli_table(int argc, char **argv) {
  const char *path = NULL;
  int summary = 0, degrees = 0;
  for (int i = 1; i < argc; i++) {
    if (strcmp(argv[i], "--summary") == 0) summary = 1;
    else if (strcmp(argv[i], "--degrees") == 0) degrees = 1;
    else if (argv[i][0] == '-' && argv[i][1]) {
      fprintf(stderr, "hypoload table: unknown option '%s'\nusage: hypoload table FILE [--summary] [--degrees]\n", argv[i]);
      return CLI_USER_ERROR;
    } else if (!path) path = argv[i];
    else {
      fprintf(stderr, "hypoload table: more than one file given ('%s')\n", argv[i]);
      return CLI_USER_ERROR;
    }
  }
  if (!path) {
    fprintf(stderr, "usage: hypoload table FILE [--summary] [--degrees]\n");
    return CLI_USER_ERROR;
  }
  DataTable *t = NULL;
  DataError err = {0};
  DataReadOptions opt = {.format = DATA_FMT_AUTO, .keep_degrees = degrees};
  int st = data_table_read(path, &opt, &t, &err);
  if (st) {
    fprintf(stderr, "%s\n", err.msg);
    return st == DATA_ERR_NOMEM ? CLI_INTERNAL_ERROR : CLI_USER_ERROR;
  }
  double t0 = t->time[0], t1 = t->time[t->nrows - 1];
  printf("file:     %s\n", t->path);
  printf("format:   %s%s%s\n", format_name(t), *t->title ? ", title: " : "", t->title);
  printf("rows:     %zu\n", t->nrows);
  printf("columns:  %zu (+ time)\n", t->ncols);
  printf("time:     %.6g .. %.6g s (%.6g s", t0, t1, t1 - t0);
  if (t->nrows > 1) printf(", mean step %.6g s = %.6g Hz", (t1 - t0) / (double)(t->nrows - 1),
                           (double)(t->nrows - 1) / (t1 - t0));
  printf(")\n");
  printf("degrees:  %s\n", t->in_degrees < 0 ? "not stated" : t->in_degrees ? "inDegrees=yes" : "inDegrees=no");
  for (size_t i = 0; i < t->nnotes; i++) printf("note:     %s\n", t->notes[i]);
  if (summary) {
    printf("%-36s %-8s %14s %14s %6s\n", "column", "unit", "min", "max", "gaps");
    for (size_t c = 0; c < t->ncols; c++) {
      double mn, mx;
      size_t ng;
      column_stats(t, c, &mn, &mx, &ng);
      printf("%-36s %-8s %14.6g %14.6g %6zu\n", t->names[c], *t->units[c] ? t->units[c] : "-", mn, mx, ng);
    }
  } else {
    for (size_t c = 0; c < t->ncols; c++)
      printf("%s%s [%s]", c % 4 ? "  " : (c ? "\n          " : "names:    "), t->names[c],
             *t->units[c] ? t->units[c] : "-");
    printf("\n");
  }
  data_table_free(t);
  return CLI_OK;
}
