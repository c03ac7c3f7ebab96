/* cmd_ik.c: `hypoload ik MODEL.osim --markers X.trc [--setup Setup_IK.xml] [--time t0,t1]
 * [--coordinates Q.sto] -o IK.mot`: inverse kinematics like OpenSim's tool (docs/IK.md). Writes
 * the coordinates (.mot, degrees) and, beside them, <stem>_marker_errors.sto. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "hypoload/arena.h"
#include "hypoload/data.h"
#include "hypoload/ik.h"
#include "hypoload/model.h"
#include "hypoload/osim.h"
#include "hypoload/osim_ik_setup.h"

static const char *usage =
    "usage: hypoload ik MODEL.osim --markers X.trc [--setup Setup_IK.xml] [--time T0,T1]\n"
    "                   [--coordinates Q.sto] -o IK.mot\n"
    "  MODEL, --markers, --time, --coordinates and -o default to the setup's model_file, marker_file,\n"
    "  time_range, coordinate_file and output_motion_file. Without a setup every model marker found\n"
    "  in the .trc is a task of weight 1. Also writes <stem of -o>_marker_errors.sto.\n";

__attribute__((format(printf, 1, 2))) static int ERR(const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  fputs("hypoload ik: ", stderr);
  vfprintf(stderr, fmt, ap);
  fputc('\n', stderr);
  va_end(ap);
  return CLI_USER_ERROR;
}

static int report(const HlError *e) {
  char buf[4096];
  hl_error_format(e, buf, sizeof buf);
  fprintf(stderr, "hypoload ik: %s", buf);
  return e->code == HL_ERR_NOMEM || e->code == HL_ERR_INTERNAL ? CLI_INTERNAL_ERROR : CLI_USER_ERROR;
}

/* OUT without its extension + "_marker_errors.sto". */
static char *errors_path(const char *out) {
  size_t n = strlen(out);
  const char *dot = strrchr(out, '.');
  size_t base = dot && !strchr(dot, '/') ? (size_t)(dot - out) : n;
  char *s = hl_malloc(base + 32);
  if (s) snprintf(s, base + 32, "%.*s_marker_errors.sto", (int)base, out);
  return s;
}

/* Every model marker with x/y/z columns in the table, weight 1. */
int cli_ik(int argc, char **argv) {
  const char *model = NULL, *markers = NULL, *setup = NULL, *times = NULL, *coordf = NULL, *outp = NULL;
  for (int i = 1; i < argc; i++) {
    const char *a = argv[i];
    int has = i + 1 < argc;
    if (!strcmp(a, "-h") || !strcmp(a, "--help")) return fputs(usage, stdout), CLI_OK;
    else if (!strcmp(a, "--markers") && has) markers = argv[++i];
    else if (!strcmp(a, "--setup") && has) setup = argv[++i];
    else if (!strcmp(a, "--time") && has) times = argv[++i];
    else if (!strcmp(a, "--coordinates") && has) coordf = argv[++i];
    else if (!strcmp(a, "-o") && has) outp = argv[++i];
    else if (a[0] == '-') return fprintf(stderr, "hypoload ik: unknown or incomplete option '%s'\n%s", a, usage), CLI_USER_ERROR;
    else if (!model) model = a;
    else return fprintf(stderr, "hypoload ik: unexpected argument '%s'\n%s", a, usage), CLI_USER_ERROR;
  }
  OsimIkSetup *su = NULL;
  OsimModel *m = NULL;
  ModelTree *tr = NULL;
  DataTable *trc = NULL, *cq = NULL;
  IkSolver *s = NULL;
  IkResult *res = NULL;
  char *errp = NULL;
  Arena a;
  arena_init(&a);
  HlError e = {0};
  int rc = CLI_USER_ERROR;
  double t0 = 1, t1 = 0; /* t0 > t1: every frame */
  if (setup) {
    if (osim_ik_setup_read_file(setup, &su, &e)) { rc = report(&e); goto done; }
    for (int i = 0; i < su->nwarnings; i++) fprintf(stderr, "%s\n", su->warnings[i]);
    if (!model) model = su->model_file;
    if (!markers) markers = su->marker_file;
    if (!coordf) coordf = su->coordinate_file;
    if (!outp) outp = su->output_motion_file;
    if (!isnan(su->time_range[0])) t0 = su->time_range[0], t1 = su->time_range[1];
  }
  if (!model || !markers || !outp) {
    fputs(setup ? "hypoload ik: the setup does not name every input; give MODEL, --markers and -o\n" : "", stderr);
    fputs(usage, stderr);
    goto done;
  }
  if (times) {
    char *end;
    t0 = strtod(times, &end);
    if (*end != ',' || (t1 = strtod(end + 1, &end), *end) || !(t0 <= t1)) {
      ERR("--time '%s': expected T0,T1 with T0 <= T1 (seconds)", times);
      goto done;
    }
  }
  if (osim_read_file(model, &m, &e)) { rc = report(&e); goto done; }
  for (int i = 0; i < m->nwarnings; i++) fprintf(stderr, "%s\n", m->warnings[i]);
  if (model_tree_new(m, &tr, &e)) { hl_error_prefix(&e, "%s: ", model); rc = report(&e); goto done; }
  if (data_table_read(markers, &(DataReadOptions){DATA_FMT_TRC, 0}, &trc, &e)) { rc = report(&e); goto done; }
  for (size_t i = 0; i < trc->nnotes; i++) fprintf(stderr, "hypoload ik: %s: note: %s\n", markers, trc->notes[i]);
  if (coordf && data_table_read(coordf, NULL, &cq, &e)) { rc = report(&e); goto done; }
  IkTasks tk = {0};
  if (su) {
    const char **skipped;
    int nskipped;
    if (ik_tasks_from_osim(m, su->file, su->tasks, su->ntasks, &a, &tk, &skipped, &nskipped, &e)) { rc = report(&e); goto done; }
    for (int i = 0; i < nskipped; i++)
      fprintf(stderr, "hypoload ik: %s: warning: marker task '%s' is not in the model's marker set; ignored\n", setup, skipped[i]);
    for (int i = 0; i < tk.ncoords; i++)
      if (tk.coords[i].kind == IK_VALUE_FROM_FILE && !cq) {
        ERR("%s: coordinate task '%s' takes its value from_file, but no coordinate_file is given (--coordinates)", setup, tk.coords[i].name);
        goto done;
      }
    if (isfinite(su->constraint_weight) && m->ncouplers)
      fprintf(stderr, "hypoload ik: note: constraint_weight %g: hypoload enforces the coupler constraints exactly\n", su->constraint_weight);
  } else if (ik_tasks_every_marker(m, trc, &a, &tk)) {
    ERR("out of memory");
    rc = CLI_INTERNAL_ERROR;
    goto done;
  }
  if (tk.nmarkers == 0) { ERR("%s: no marker of the model is in %s", model, markers); goto done; }
  if (ik_new(tr, &tk, &s, &e)) { rc = report(&e); goto done; }
  if (ik_solve_table(s, trc, cq, t0, t1, &res, &e)) { rc = report(&e); goto done; }
  if (ik_write_mot(s, res, outp, &e)) { rc = report(&e); goto done; }
  if (!(errp = errors_path(outp))) { ERR("out of memory"); rc = CLI_INTERNAL_ERROR; goto done; }
  if (ik_write_errors(s, res, errp, &e)) { rc = report(&e); goto done; }
  double rms_sum = 0, rms_max = 0, err_max = 0;
  int iters = 0;
  for (size_t k = 0; k < res->nframes; k++) {
    rms_sum += res->info[k].rms, iters += res->info[k].iterations;
    if (res->info[k].rms > rms_max) rms_max = res->info[k].rms;
    if (res->info[k].max > err_max) err_max = res->info[k].max;
  }
  printf("ik: %zu frames, %d markers, %d free coordinates; marker RMS mean %.4g m, worst %.4g m; largest error %.4g m\n",
         res->nframes, ik_nmarkers(s), ik_nfree(s), rms_sum / (double)res->nframes, rms_max, err_max);
  printf("ik: wrote %s and %s\n", outp, errp);
  if (res->nundetermined) {
    fprintf(stderr, "hypoload ik: warning: %zu frame(s) with too few markers to determine every coordinate "
                    "(their undetermined coordinates are held from the previous frame; status 1 in %s):",
            res->nundetermined, errp);
    size_t shown = 0;
    for (size_t k = 0; k < res->nframes && shown < 20; k++)
      if (res->info[k].status & IK_FRAME_UNDETERMINED) fprintf(stderr, " t=%g", res->time[k]), shown++;
    fputs(res->nundetermined > shown ? " ...\n" : "\n", stderr);
  }
  if (res->nunconverged)
    fprintf(stderr, "hypoload ik: warning: %zu frame(s) stopped at the iteration limit (status 2 in %s)\n",
            res->nunconverged, errp);
  rc = CLI_OK;
done:
  hl_free(errp);
  ik_result_free(res);
  ik_free(s);
  data_table_free(trc), data_table_free(cq);
  model_tree_free(tr);
  osim_free(m);
  osim_ik_setup_free(su);
  arena_free(&a);
  return rc;
}
