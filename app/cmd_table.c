/* cmd_table.c: `hypoload table FILE [--summary]` — what hypoload reads from a data file (.mot,
 * .sto, .trc, .csv, and .c3d with --trc/--mot to write the OpenSim files). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "hypoload/term.h"
#include "cli.h"
#include "hypoload/c3d.h"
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

#define TABLE_USAGE "usage: hypoload table FILE [--summary] [--degrees] [--pipeline NAME [--cutoff HZ] [--mass KG]]\n" \
  "       hypoload table FILE.c3d [--summary] [--rotate x-90[,y90...]] [--feet] [--trc OUT.trc] [--mot OUT.mot]\n" \
  "                               [--pipeline NAME [--cutoff HZ] [--mass KG]]\n"

/* --pipeline: apply a named pipeline to every column; report how far it moves each signal. */
static int show_pipeline(const DataTable *t, const char *name, double cutoff, double mass) {
  DataPipeline p;
  if (data_pipeline_named(name, &p)) {
    fprintf(stderr, "hypoload table: unknown pipeline '%s'; expected cowburn2024, opensim or none\n", name);
    return CLI_USER_ERROR;
  }
  if (cutoff >= 0) p.cutoff = cutoff;
  if (!(mass > 0)) p.normalise_forces = 0;
  DataRole role = DATA_ROLE_KINEMATICS;
  for (size_t c = 0; c < t->ncols; c++)
    if (strcmp(t->units[c], "N") == 0) role = DATA_ROLE_FORCES;
  DataReference *r;
  HlError err = {0};
  int st = data_reference_build(t, NULL, 0, role, &p, mass * 9.81, &r, &err);
  if (st) {
    fprintf(stderr, "%s\n", err.msg);
    return st == HL_ERR_NOMEM ? CLI_INTERNAL_ERROR : CLI_USER_ERROR;
  }
  printf("pipeline: %s, cut-off %.4g Hz%s, %s; %zu output rows from %.8g s\n", name, p.cutoff,
         p.normalise_forces ? ", forces in BW" : "", role == DATA_ROLE_FORCES ? "forces" : "kinematics",
         r->ngrid, r->ngrid ? r->grid[0] : 0.0);
  printf("%-36s %-6s %14s %14s %14s\n", "column", "unit", "rms change", "max change", "max |d/dt|");
  for (size_t c = 0; c < t->ncols; c++) {
    const double *x = data_table_col(t, c);
    double scale = strcmp(r->units[c], "BW") == 0 ? 1.0 / (mass * 9.81) : 1.0, se = 0, mx = 0, dmax = 0;
    for (size_t i = 0; i < t->nrows; i++) {
      double d[3];
      data_reference_eval(r, c, t->time[i], 1, d);
      double e = d[0] - x[i] * scale;
      se += e * e;
      if (fabs(e) > mx) mx = fabs(e);
      if (fabs(d[1]) > dmax) dmax = fabs(d[1]);
    }
    char nm[256], un[64]; /* names and units come from the file: no control characters */
    printf("%-36s %-6s %14.6g %14.6g %14.6g\n", term_safe(r->names[c], nm, sizeof nm),
           *r->units[c] ? term_safe(r->units[c], un, sizeof un) : "-",
           sqrt(se / (double)t->nrows), mx, dmax);
  }
  data_reference_free(r);
  return CLI_OK;
}

/* Gait events in each vertical ground reaction force column, and the columns (with their range
 * and gaps under --summary). */
static void show_events_columns(const DataTable *t, int summary) {
  /* gait events, where the table has vertical ground reaction forces */
  for (size_t c = 0; c < t->ncols; c++) {
    size_t l = strlen(t->names[c]);
    if (l < 8 || strcmp(t->names[c] + l - 8, "force_vy") != 0) continue;
    Arena a;
    arena_init(&a);
    DataEvents ev;
    if (data_events_detect(t->time, data_table_col(t, c), t->nrows, NULL, &a, &ev) == 0) {
      char nm[256];
      printf("events:   %s: %zu touchdowns", term_safe(t->names[c], nm, sizeof nm), ev.ntd);
      for (size_t k = 0; k < ev.ntd && k < 8; k++) printf("%s%.4g", k ? ", " : " at ", ev.td[k]);
      printf("%s; %zu take-offs (%g N threshold)\n", ev.ntd > 8 ? ", ..." : "", ev.nto, DATA_STANCE_N);
    }
    arena_free(&a);
  }
  if (summary) {
    printf("%-36s %-8s %14s %14s %6s\n", "column", "unit", "min", "max", "gaps");
    for (size_t c = 0; c < t->ncols; c++) {
      double mn, mx;
      size_t ng;
      column_stats(t, c, &mn, &mx, &ng);
      char nm[256], un[64];
      printf("%-36s %-8s %14.6g %14.6g %6zu\n", term_safe(t->names[c], nm, sizeof nm),
             *t->units[c] ? term_safe(t->units[c], un, sizeof un) : "-", mn, mx, ng);
    }
  } else {
    for (size_t c = 0; c < t->ncols; c++) {
      char nm[256], un[64];
      printf("%s%s [%s]", c % 4 ? "  " : (c ? "\n          " : "names:    "), term_safe(t->names[c], nm, sizeof nm),
             *t->units[c] ? term_safe(t->units[c], un, sizeof un) : "-");
    }
    printf("\n");
  }
}

static int is_c3d(const char *path) {
  size_t n = strlen(path);
  return n > 4 && strcasecmp(path + n - 4, ".c3d") == 0;
}

typedef struct {
  const char *pipeline;
  double cutoff, mass;
} TablePipe;

/* FILE.c3d: what the reader found; --feet gives the plates to the feet; --pipeline runs on the
 * forces (and the markers when they have no gaps); --trc/--mot write the markers and forces for
 * OpenSim. */
static int show_c3d(const char *path, int summary, const char *rotate, int feet, const TablePipe *pp, const char *trc,
                    const char *mot) {
  C3dOptions o;
  data_c3d_defaults(&o);
  HlError err = {0};
  if (data_c3d_rotation(rotate, o.rot, &err)) {
    fprintf(stderr, "hypoload table: %s\n", err.msg);
    return CLI_USER_ERROR;
  }
  C3dData *d;
  int st = data_c3d_read(path, &o, &d, &err);
  if (st) {
    fprintf(stderr, "%s\n", err.msg);
    return st == HL_ERR_NOMEM ? CLI_INTERNAL_ERROR : CLI_USER_ERROR;
  }
  static const char *const proc[] = {"Intel", "DEC", "SGI/MIPS"};
  printf("file:     %s\n", d->path);
  printf("format:   C3D, %s processor, %s data (scale %g)\n", proc[d->processor - 84],
         d->is_float ? "float" : "integer", d->point_scale);
  printf("frames:   %zu (frames %ld .. %ld) at %g Hz, time %.6g .. %.6g s\n", d->nframes, d->first_frame,
         d->last_frame, d->point_rate, d->markers->time[0], d->markers->time[d->nframes - 1]);
  printf("markers:  %zu (POINT:UNITS %s, stored in m), %zu gaps\n", d->npoints, d->point_units, d->markers->ngaps);
  printf("analog:   %zu channels at %g Hz (%zu samples per frame)\n", d->nanalog, d->analog_rate, d->analog_per_frame);
  for (size_t i = 0; i < d->nplates; i++)
    printf("plate:    %zu: type %d, channels %zu..%zu\n", i + 1, d->plates[i].type, d->plates[i].channel[0] + 1,
           d->plates[i].channel[d->plates[i].type == 3 ? 7 : 5] + 1);
  if (d->nplates)
    printf("forces:   lab frame%s; centre of pressure undefined below %g N\n", rotate ? " rotated" : "", o.threshold);
  for (size_t i = 0; i < d->nnotes; i++) printf("note:     %s\n", d->notes[i]);
  int rc = CLI_OK;
  if (feet) {
    DataTable *T;
    C3dFeetInfo fi;
    if ((st = data_c3d_feet(d, NULL, &T, &fi, &err))) {
      fprintf(stderr, "%s\n", err.msg);
      data_c3d_free(d);
      return st == HL_ERR_NOMEM ? CLI_INTERNAL_ERROR : CLI_USER_ERROR;
    }
    printf("feet:     %zu right and %zu left foot markers; %zu plate contacts: %zu to the right foot, %zu to the left "
           "(nearest foot to the centre of pressure); columns ground_* right, 1_ground_* left\n",
           fi.nmarkers[0], fi.nmarkers[1], fi.ncontacts, fi.nassigned[0], fi.nassigned[1]);
    data_table_free(d->forces);
    d->forces = T;
  }
  if (d->npoints) show_events_columns(d->markers, summary);
  if (d->forces) show_events_columns(d->forces, summary);
  if (d->analog && summary) show_events_columns(d->analog, summary);
  if (pp->pipeline && d->forces) { /* an undefined centre of pressure is 0, as in the .mot written */
    DataTable *F = d->forces;
    for (size_t k = 0; k < F->nrows * F->ncols; k++)
      if (isnan(F->data[k])) F->data[k] = 0;
    rc = show_pipeline(F, pp->pipeline, pp->cutoff, pp->mass);
  }
  if (pp->pipeline && !rc && d->npoints) {
    if (d->markers->ngaps)
      printf("pipeline: not run on the markers: %zu gaps (a pipeline needs complete columns; fill them first)\n",
             d->markers->ngaps);
    else rc = show_pipeline(d->markers, pp->pipeline, pp->cutoff, pp->mass);
  }
  if (trc && (st = data_table_write(d->markers, trc, 0, &err)) == 0) printf("wrote:    %s\n", trc);
  if (trc && st) {
    fprintf(stderr, "%s\n", err.msg);
    rc = CLI_USER_ERROR;
  }
  if (mot && !d->forces) {
    fprintf(stderr, "hypoload table: %s has no force platforms; no %s written\n", path, mot);
    rc = CLI_USER_ERROR;
  } else if (mot && (st = data_c3d_write_forces(d, mot, &err)) == 0) printf("wrote:    %s\n", mot);
  else if (mot) {
    fprintf(stderr, "%s\n", err.msg);
    rc = CLI_USER_ERROR;
  }
  data_c3d_free(d);
  return rc;
}

int cli_table(int argc, char **argv) {
  const char *path = NULL, *pipeline = NULL, *rotate = NULL, *trc = NULL, *mot = NULL;
  int summary = 0, degrees = 0, feet = 0;
  double cutoff = -1, mass = 0;
  for (int i = 1; i < argc; i++) {
    if (strcmp(argv[i], "--summary") == 0) summary = 1;
    else if (strcmp(argv[i], "--degrees") == 0) degrees = 1;
    else if (strcmp(argv[i], "--feet") == 0) feet = 1;
    else if ((strcmp(argv[i], "--rotate") == 0 || strcmp(argv[i], "--trc") == 0 ||
              strcmp(argv[i], "--mot") == 0) && i + 1 < argc) {
      const char **dst = argv[i][2] == 'r' ? &rotate : argv[i][2] == 't' ? &trc : &mot;
      *dst = argv[++i];
    } else if ((strcmp(argv[i], "--pipeline") == 0 || strcmp(argv[i], "--cutoff") == 0 ||
              strcmp(argv[i], "--mass") == 0) && i + 1 < argc) {
      const char *opt = argv[i++];
      char *end;
      if (opt[2] == 'p') {
        pipeline = argv[i];
        continue;
      }
      double v = strtod(argv[i], &end);
      if (*end || !(v >= 0)) {
        fprintf(stderr, "hypoload table: %s expects a non-negative number, got '%s'\n", opt, argv[i]);
        return CLI_USER_ERROR;
      }
      if (opt[2] == 'c') cutoff = v;
      else mass = v;
    } else if (argv[i][0] == '-' && argv[i][1]) {
      fprintf(stderr, "hypoload table: unknown option '%s'\n" TABLE_USAGE, argv[i]);
      return CLI_USER_ERROR;
    } else if (!path) path = argv[i];
    else {
      fprintf(stderr, "hypoload table: more than one file given ('%s')\n", argv[i]);
      return CLI_USER_ERROR;
    }
  }
  if (!path) {
    fprintf(stderr, TABLE_USAGE);
    return CLI_USER_ERROR;
  }
  if (is_c3d(path) && degrees) {
    fprintf(stderr, "hypoload table: --degrees: a C3D file holds no angles (markers in m, forces in N, moments in N*m)\n");
    return CLI_USER_ERROR;
  }
  if (is_c3d(path)) return show_c3d(path, summary, rotate, feet, &(TablePipe){pipeline, cutoff, mass}, trc, mot);
  if (rotate || trc || mot || feet) {
    fprintf(stderr, "hypoload table: --rotate, --feet, --trc and --mot apply to .c3d files\n");
    return CLI_USER_ERROR;
  }
  DataTable *t = NULL;
  HlError err = {0};
  DataReadOptions opt = {.format = DATA_FMT_AUTO, .keep_degrees = degrees};
  int st = data_table_read(path, &opt, &t, &err);
  if (st) {
    fprintf(stderr, "%s\n", err.msg);
    return st == HL_ERR_NOMEM ? CLI_INTERNAL_ERROR : CLI_USER_ERROR;
  }
  double t0 = t->time[0], t1 = t->time[t->nrows - 1];
  printf("file:     %s\n", t->path);
  printf("format:   %s%s", format_name(t), *t->title ? ", title: " : "");
  for (const char *c = t->title; *c; c++) putchar(*c == '\t' ? ' ' : *c);
  putchar('\n');
  printf("rows:     %zu\n", t->nrows);
  printf("columns:  %zu (+ time)\n", t->ncols);
  printf("time:     %.6g .. %.6g s (%.6g s", t0, t1, t1 - t0);
  if (t->nrows > 1) printf(", mean step %.6g s = %.6g Hz", (t1 - t0) / (double)(t->nrows - 1),
                           (double)(t->nrows - 1) / (t1 - t0));
  printf(")\n");
  printf("degrees:  %s\n", t->in_degrees < 0 ? "not stated" : t->in_degrees ? "inDegrees=yes" : "inDegrees=no");
  for (size_t i = 0; i < t->nnotes; i++) printf("note:     %s\n", t->notes[i]);
  show_events_columns(t, summary);
  int rc = pipeline ? show_pipeline(t, pipeline, cutoff, mass) : CLI_OK;
  data_table_free(t);
  return rc;
}
