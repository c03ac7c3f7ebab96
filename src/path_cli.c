/* path_cli.c: `hypoload paths MODEL.osim --coordinates FILE [-o OUT.sto]
 * [--moment-arms C1,C2,...] [--skip-unsupported-wraps]` — muscle-tendon lengths (and moment
 * arms) along a motion, in OpenSim's MuscleAnalysis layout. */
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
                  "[--moment-arms COORD[,COORD...]] [--skip-unsupported-wraps]\n");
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
  int flags = 0;
  for (int i = 1; i < argc; i++) {
    if (strcmp(argv[i], "--coordinates") == 0 && i + 1 < argc) motion = argv[++i];
    else if (strcmp(argv[i], "-o") == 0 && i + 1 < argc) out = argv[++i];
    else if (strcmp(argv[i], "--moment-arms") == 0 && i + 1 < argc) arms_arg = argv[++i];
    else if (strcmp(argv[i], "--skip-unsupported-wraps") == 0) flags |= PATH_SKIP_UNSUPPORTED_WRAPS;
    else if (argv[i][0] != '-' && !model_path) model_path = argv[i];
    else {
      fprintf(stderr, "hypoload paths: unexpected argument '%s'\n", argv[i]);
      usage();
      return CLI_USER_ERROR;
    }
  }
  if (!model_path || !motion) {
    usage();
    return CLI_USER_ERROR;
  }
  int rc = CLI_USER_ERROR;
  OsimModel *m = NULL;
  OsimErr oe = {0};
  DataTable *mot = NULL, *res = NULL;
  DataError de = {0};
  PathSet *ps = NULL;
  PathModelFk *fk = NULL;
  char msg[640];
  int *arm_coords = NULL, narm = 0;
  long *qcol = NULL;
  double *q = NULL, *work = NULL, *l = NULL, *arm = NULL;
  DataTable **arm_tabs = NULL;
  if (osim_read_file(model_path, &m, &oe) != 0) {
    fprintf(stderr, "%s\n", oe.msg);
    goto done;
  }
  if (data_table_read(motion, NULL, &mot, &de) != 0) {
    fprintf(stderr, "%s\n", de.msg);
    goto done;
  }
  int skipped = 0;
  if (path_set_new(m, flags, &ps, &skipped, msg, sizeof msg) != 0) {
    fprintf(stderr, "%s\n", msg);
    goto done;
  }
  if (skipped) fprintf(stderr, "hypoload paths: warning: %d unsupported wrap object reference%s ignored\n", skipped, skipped == 1 ? "" : "s");
  if (path_model_fk_new(m, &fk, msg, sizeof msg) != 0) {
    fprintf(stderr, "%s\n", msg);
    goto done;
  }
  /* moment-arm coordinates */
  arm_coords = hl_calloc((size_t)m->ncoords + 1, sizeof(int));
  if (!arm_coords) goto oom;
  if (arms_arg) {
    char buf[1024];
    snprintf(buf, sizeof buf, "%s", arms_arg);
    for (char *tok = strtok(buf, ","); tok; tok = strtok(NULL, ",")) {
      int c = osim_find_coord(m, tok);
      if (c < 0) {
        fprintf(stderr, "hypoload paths: --moment-arms: '%s' is not a coordinate of %s\n", tok, model_path);
        goto done;
      }
      if (narm < m->ncoords) arm_coords[narm++] = c;
    }
  }
  qcol = hl_malloc(sizeof(long) * (size_t)(m->ncoords ? m->ncoords : 1));
  q = hl_malloc(sizeof(double) * (size_t)(m->ncoords ? m->ncoords : 1));
  work = hl_malloc(sizeof(double) * path_eval_work(ps));
  l = hl_malloc(sizeof(double) * (size_t)(m->nmuscles ? m->nmuscles : 1));
  arm = hl_malloc(sizeof(double) * (size_t)(m->nmuscles ? m->nmuscles : 1) * (size_t)(narm ? narm : 1));
  if (!qcol || !q || !work || !l || !arm) goto oom;
  int missing = 0;
  for (int c = 0; c < m->ncoords; c++) {
    qcol[c] = find_coord_column(mot, m, c);
    if (qcol[c] < 0 && m->coords[c].motion != OSIM_MOTION_COUPLED) missing++;
  }
  if (missing) fprintf(stderr, "hypoload paths: note: %d coordinate%s not in %s kept at default values\n", missing, missing == 1 ? "" : "s", motion);
  const char **names = hl_malloc(sizeof(char *) * (size_t)(m->nmuscles ? m->nmuscles : 1));
  if (!names) goto oom;
  for (int k = 0; k < m->nmuscles; k++) names[k] = m->muscles[k].name;
  res = data_table_new(mot->nrows, (size_t)m->nmuscles, names, NULL);
  arm_tabs = hl_calloc((size_t)(narm ? narm : 1), sizeof *arm_tabs);
  for (int a = 0; a < narm && arm_tabs; a++) arm_tabs[a] = data_table_new(mot->nrows, (size_t)m->nmuscles, names, NULL);
  hl_free(names);
  if (!res || !arm_tabs) goto oom;
  res->title = "Length";
  for (size_t r = 0; r < mot->nrows; r++) {
    for (int c = 0; c < m->ncoords; c++)
      q[c] = qcol[c] >= 0 ? data_table_col(mot, (size_t)qcol[c])[r] : m->coords[c].default_value;
    path_apply_couplers(m, q);
    if (path_eval_all(ps, path_model_fk, fk, q, narm, arm_coords, l, narm ? arm : NULL, NULL, NULL,
                      work, msg, sizeof msg) != 0) {
      fprintf(stderr, "%s (time %g s in %s)\n", msg, mot->time[r], motion);
      goto done;
    }
    res->time[r] = mot->time[r];
    for (int k = 0; k < m->nmuscles; k++) data_table_col(res, (size_t)k)[r] = l[k];
    for (int a = 0; a < narm; a++) {
      arm_tabs[a]->time[r] = mot->time[r];
      for (int k = 0; k < m->nmuscles; k++) data_table_col(arm_tabs[a], (size_t)k)[r] = arm[(size_t)k * narm + a];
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
  hl_free(arm_coords), hl_free(qcol), hl_free(q), hl_free(work), hl_free(l), hl_free(arm);
  path_model_fk_free(fk);
  path_set_free(ps);
  osim_free(m);
  return rc;
}
