/* cmd_paths.c: `hypoload paths MODEL.osim --coordinates FILE [-o OUT.sto]
 * [--moment-arms C1,C2,...] [--skip-unsupported-wraps]` — muscle-tendon lengths (and moment
 * arms) along a motion, in OpenSim's MuscleAnalysis layout; with `--fit C1,C2,...` also the
 * polynomial surrogates over those coordinates, a per-muscle fit report and a cache. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "hypoload/arena.h"
#include "hypoload/data.h"
#include "hypoload/osim.h"
#include "hypoload/path.h"

static void usage(void) {
  fprintf(stderr, "usage: hypoload paths MODEL.osim --coordinates FILE [-o OUT.sto] "
                  "[--moment-arms COORD[,COORD...]] [--path-forces] [--skip-unsupported-wraps] [--opensim-cylinders]\n"
                  "       hypoload paths MODEL.osim --fit COORD[,COORD...] [--coordinates FILE] "
                  "[--samples N] [--report FIT.md] [--cache FIT.txt]\n");
}

/* Coordinate list "a,b,c" -> indices; 0 on success, else prints which name is unknown. */
static int parse_coords(const OsimModel *m, const char *arg, const char *opt, int *out, int *n) {
  char buf[2048];
  snprintf(buf, sizeof buf, "%s", arg);
  *n = 0;
  for (char *tok = strtok(buf, ","); tok; tok = strtok(NULL, ",")) {
    int c = osim_find_coord(m, tok);
    if (c < 0) {
      fprintf(stderr, "hypoload paths: %s: '%s' is not a coordinate of %s\n", opt, tok, m->file);
      return -1;
    }
    if (*n < m->ncoords) out[(*n)++] = c;
  }
  return 0;
}

/* Surrogates over the --fit coordinates (path_fit_ranges, path_fit_cached) and their Markdown
 * report. */
static int fit_and_report(const OsimModel *m, const PathSet *ps, PathModelFk *fk,
                          const PathMotion *mot, const int *coords, int nc, int samples,
                          const char *report, const char *cache) {
  double lo[64], hi[64];
  unsigned char strat[64];
  if (nc > 64) {
    fprintf(stderr, "hypoload paths: --fit: at most 64 coordinates\n");
    return CLI_USER_ERROR;
  }
  path_fit_ranges(m, mot, nc, coords, lo, hi);
  for (int j = 0; j < nc; j++) strat[j] = 1;
  double *q0 = hl_malloc(sizeof(double) * (size_t)m->ncoords);
  PathSurrogate *sur = hl_calloc((size_t)m->nmuscles, sizeof *sur);
  int rc = CLI_INTERNAL_ERROR;
  if (!q0 || !sur) {
    fprintf(stderr, "hypoload paths: out of memory\n");
    goto done;
  }
  for (int c = 0; c < m->ncoords; c++) q0[c] = m->coords[c].default_value;
  PathFitSpec spec = {.n_coords = nc, .coords = coords, .lo = lo, .hi = hi, .stratified = strat,
                      .n_samples = samples, .seed = 1, .poly = path_poly_default_options()};
  PathFitCacheInfo info;
  HlError e = {0};
  int st = path_fit_cached(ps, path_model_fk, fk, q0, &spec, cache, sur, &info, &e);
  if (info.load_error.code < 0)
    fprintf(stderr, "hypoload paths: warning: %s; fitting again\n", info.load_error.msg);
  if (st != 0) {
    fprintf(stderr, "%s\n", e.msg);
    rc = CLI_USER_ERROR;
    goto done;
  }
  if (info.save_error.code < 0) fprintf(stderr, "hypoload paths: warning: %s\n", info.save_error.msg);
  FILE *f = fopen(report, "w");
  if (!f) {
    fprintf(stderr, "hypoload paths: cannot write %s\n", report);
    rc = CLI_USER_ERROR;
    goto done;
  }
  fprintf(f, "# Polynomial surrogates of %s\n\n%d poses over", m->file, samples);
  for (int j = 0; j < nc; j++) fprintf(f, " %s [%.4g, %.4g]", m->coords[coords[j]].name, lo[j], hi[j]);
  fprintf(f, "%s.\nErrors on the fitting poses; thresholds 3 mm RMS (docs/FORMULATION.md 5.3).\n\n", info.from_cache ? " (from the cache)" : "");
  fprintf(f, "| muscle | coordinates | order | RMS length (mm) | max length (mm) | worst RMS moment arm (mm) | max moment arm (mm) | status |\n");
  fprintf(f, "|---|---|---|---|---|---|---|---|\n");
  int unmet = 0, none = 0;
  for (int k = 0; k < m->nmuscles; k++) {
    const PathSurrogate *o = &sur[k];
    fprintf(f, "| %s | ", m->muscles[k].name);
    if (o->status == PATH_SURROGATE_NONE) {
      fprintf(f, "none | | | | | | spans none |\n");
      none++;
      continue;
    }
    double rd = 0, md = 0;
    for (int u = 0; u < o->n_dof; u++) {
      fprintf(f, "%s%s", u ? ", " : "", m->coords[o->coord[u]].name);
      rd = rd > o->fit.rms_arm[u] ? rd : o->fit.rms_arm[u];
      md = md > o->fit.max_arm[u] ? md : o->fit.max_arm[u];
    }
    fprintf(f, " | %d | %.3f | %.3f | %.3f | %.3f | %s |\n", o->fit.order, 1e3 * o->fit.rms_length,
            1e3 * o->fit.max_length, 1e3 * rd, 1e3 * md, o->status != PATH_SURROGATE_OK ? "above threshold" : "ok");
    unmet += o->status == PATH_SURROGATE_UNMET;
  }
  fclose(f);
  fprintf(stderr, "hypoload paths: %d muscles fitted (%d above the thresholds at order 9, %d spanning none); report %s\n",
          m->nmuscles - none, unmet, none, report);
  rc = CLI_OK;
done:
  hl_free(q0), hl_free(sur);
  return rc;
}

/* Column of coordinate c in the motion: "<coord>" (IK .mot) or "<joint>/<coord>/value" (states). */
static long find_coord_column(const DataTable *t, const OsimModel *m, int c) {
  long col = data_table_find(t, m->coords[c].name);
  if (col >= 0) return col;
  char lab[512];
  snprintf(lab, sizeof lab, "%s/%s/value", m->joints[m->coords[c].joint].name, m->coords[c].name);
  return data_table_find(t, lab);
}

int cli_paths(int argc, char **argv) {
  const char *model_path = NULL, *motion = NULL, *out = "lengths.sto", *arms_arg = NULL;
  const char *fit_arg = NULL, *report = "fit.md", *cache = NULL;
  int flags = 0, samples = 5000, path_forces = 0;
  for (int i = 1; i < argc; i++) {
    if (strcmp(argv[i], "--coordinates") == 0 && i + 1 < argc) motion = argv[++i];
    else if (strcmp(argv[i], "-o") == 0 && i + 1 < argc) out = argv[++i];
    else if (strcmp(argv[i], "--moment-arms") == 0 && i + 1 < argc) arms_arg = argv[++i];
    else if (strcmp(argv[i], "--skip-unsupported-wraps") == 0) flags |= PATH_SKIP_UNSUPPORTED_WRAPS;
    else if (strcmp(argv[i], "--opensim-cylinders") == 0) flags |= PATH_OPENSIM_CYLINDERS;
    else if (strcmp(argv[i], "--path-forces") == 0) path_forces = 1;
    else if (strcmp(argv[i], "--fit") == 0 && i + 1 < argc) fit_arg = argv[++i];
    else if (strcmp(argv[i], "--report") == 0 && i + 1 < argc) report = argv[++i];
    else if (strcmp(argv[i], "--cache") == 0 && i + 1 < argc) cache = argv[++i];
    else if (strcmp(argv[i], "--samples") == 0 && i + 1 < argc) {
      char *end;
      long v = strtol(argv[++i], &end, 10);
      if (*end || v < 10 || v > 1000000) {
        fprintf(stderr, "hypoload paths: --samples %s (expected an integer from 10 to 1000000)\n", argv[i]);
        return CLI_USER_ERROR;
      }
      samples = (int)v;
    }
    else if (argv[i][0] != '-' && !model_path) model_path = argv[i];
    else {
      fprintf(stderr, "hypoload paths: unexpected argument '%s'\n", argv[i]);
      usage();
      return CLI_USER_ERROR;
    }
  }
  if (!model_path || (!motion && !fit_arg)) {
    usage();
    return CLI_USER_ERROR;
  }
  int rc = CLI_USER_ERROR;
  OsimModel *m = NULL;
  HlError oe = {0};
  DataTable *mot = NULL, *res = NULL;
  HlError de = {0};
  PathSet *ps = NULL;
  PathModelFk *fk = NULL;
  HlError pe = {0};
  int *arm_coords = NULL, narm = 0;
  long *qcol = NULL;
  const double **qv = NULL;
  double *l = NULL, *arm = NULL;
  DataTable **arm_tabs = NULL;
  if (osim_read_file(model_path, &m, &oe) != 0) {
    fprintf(stderr, "%s\n", oe.msg);
    goto done;
  }
  if (motion && data_table_read(motion, NULL, &mot, &de) != 0) {
    fprintf(stderr, "%s\n", de.msg);
    goto done;
  }
  int skipped = 0;
  if (path_set_new(m, flags, &ps, &skipped, &pe) != 0) {
    fprintf(stderr, "%s\n", pe.msg);
    goto done;
  }
  if (skipped) fprintf(stderr, "hypoload paths: warning: %d unsupported wrap object reference%s ignored\n", skipped, skipped == 1 ? "" : "s");
  if (path_model_fk_new(m, &fk, &pe) != 0) {
    fprintf(stderr, "%s\n", pe.msg);
    goto done;
  }
  /* moment-arm coordinates */
  arm_coords = hl_calloc((size_t)m->ncoords + 1, sizeof(int));
  if (!arm_coords) goto oom;
  if (arms_arg && parse_coords(m, arms_arg, "--moment-arms", arm_coords, &narm) != 0) goto done;
  qcol = hl_malloc(sizeof(long) * (size_t)(m->ncoords ? m->ncoords : 1));
  qv = hl_calloc((size_t)(m->ncoords ? m->ncoords : 1), sizeof *qv);
  if (!qcol || !qv) goto oom;
  int missing = 0;
  for (int c = 0; c < m->ncoords; c++) {
    qcol[c] = mot ? find_coord_column(mot, m, c) : -1;
    if (qcol[c] < 0 && m->coords[c].motion != OSIM_MOTION_COUPLED) missing++;
    if (qcol[c] >= 0) qv[c] = data_table_col(mot, (size_t)qcol[c]);
  }
  PathMotion pm = {.name = motion, .n_frames = mot ? mot->nrows : 0, .time = mot ? mot->time : NULL, .q = qv};
  if (fit_arg) {
    int *fc = hl_malloc(sizeof(int) * (size_t)(m->ncoords ? m->ncoords : 1)), nfc = 0;
    if (!fc) goto oom;
    if (parse_coords(m, fit_arg, "--fit", fc, &nfc) != 0) {
      hl_free(fc);
      goto done;
    }
    rc = fit_and_report(m, ps, fk, mot ? &pm : NULL, fc, nfc, samples, report, cache);
    hl_free(fc);
    if (rc != CLI_OK || !mot) goto done;
    rc = CLI_USER_ERROR;
  }
  if (missing && mot) fprintf(stderr, "hypoload paths: note: %d coordinate%s not in %s kept at default values\n", missing, missing == 1 ? "" : "s", motion);
  const size_t nm = (size_t)m->nmuscles;
  l = hl_malloc(sizeof(double) * (mot->nrows * nm + 1));
  arm = hl_malloc(sizeof(double) * (mot->nrows * nm * (size_t)narm + 1));
  if (!l || !arm) goto oom;
  int st = path_eval_motion(ps, path_model_fk, fk, &pm, narm, arm_coords, path_forces, l, arm, &pe);
  if (st == HL_ERR_NOMEM) goto oom;
  if (st != 0) {
    fprintf(stderr, "%s\n", pe.msg);
    goto done;
  }
  const char **names = hl_malloc(sizeof(char *) * (nm ? nm : 1));
  if (!names) goto oom;
  for (size_t k = 0; k < nm; k++) names[k] = m->muscles[k].name;
  res = data_table_new(mot->nrows, nm, names, NULL);
  arm_tabs = hl_calloc((size_t)(narm ? narm : 1), sizeof *arm_tabs);
  for (int a = 0; a < narm && arm_tabs; a++) arm_tabs[a] = data_table_new(mot->nrows, nm, names, NULL);
  hl_free(names);
  if (!res || !arm_tabs) goto oom;
  for (int a = 0; a < narm; a++)
    if (!arm_tabs[a]) goto oom;
  res->title = "Length";
  for (size_t r = 0; r < mot->nrows; r++) {
    res->time[r] = mot->time[r];
    for (size_t k = 0; k < nm; k++) data_table_col(res, k)[r] = l[r * nm + k];
    for (int a = 0; a < narm; a++) {
      arm_tabs[a]->time[r] = mot->time[r];
      for (size_t k = 0; k < nm; k++) data_table_col(arm_tabs[a], k)[r] = arm[(r * nm + k) * (size_t)narm + (size_t)a];
    }
  }
  if (data_table_write(res, out, 0, &de) != 0) {
    fprintf(stderr, "%s\n", de.msg);
    goto done;
  }
  for (int a = 0; a < narm; a++) {
    /* OUT.sto -> OUT_MomentArm_<coord>.sto, as MuscleAnalysis names them */
    char path[1024], title[256];
    const char *dot = strrchr(out, '.');
    int stem = dot ? (int)(dot - out) : (int)strlen(out);
    snprintf(path, sizeof path, "%.*s_MomentArm_%s%s", stem, out, m->coords[arm_coords[a]].name, dot ? dot : ".sto");
    snprintf(title, sizeof title, "MomentArm_%s", m->coords[arm_coords[a]].name);
    arm_tabs[a]->title = title;
    if (data_table_write(arm_tabs[a], path, 0, &de) != 0) {
      fprintf(stderr, "%s\n", de.msg);
      goto done;
    }
    arm_tabs[a]->title = "";
  }
  rc = CLI_OK;
  goto done;
oom:
  fprintf(stderr, "hypoload paths: out of memory\n");
  rc = CLI_INTERNAL_ERROR;
done:
  for (int a = 0; arm_tabs && a < narm; a++) data_table_free(arm_tabs[a]);
  hl_free(arm_tabs);
  data_table_free(res);
  data_table_free(mot);
  hl_free(arm_coords), hl_free(qcol), hl_free(qv), hl_free(l), hl_free(arm);
  path_model_fk_free(fk);
  path_set_free(ps);
  osim_free(m);
  return rc;
}
