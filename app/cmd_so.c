/* cmd_so.c: `hypoload so MODEL.osim --coordinates IK.mot [--loads L.xml] -o SO.sto`: static
 * optimisation frame by frame like OpenSim's StaticOptimization analysis (activation exponent 2,
 * the model's force set plus any --actuators file, rigid-tendon muscles), written in its
 * _activation / _force layout. Kinematics as `hypoload id`: the data module's "opensim" pipeline
 * (OpenSim's padded low-pass when --filter is given, quintic splines for q, qd, qdd). The
 * optimisation itself is the so library's (so_trial_solve); this file reads and writes. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "cli_fail.h"
#include "cmd_id.h"
#include "hypoload/arena.h"
#include "hypoload/fs.h"
#include "hypoload/data.h"
#include "hypoload/error.h"
#include "hypoload/model.h"
#include "hypoload/osim.h"
#include "hypoload/so.h"

static const char *usage =
    "usage: hypoload so MODEL.osim --coordinates IK.mot [--loads ExternalLoads.xml]\n"
    "                   [--actuators ForceSet.xml] [--filter HZ] [--from T0] [--to T1] [--step N]\n"
    "                   [--physiology degroote|thelen|off] [--moment-arms] [--compare REF.sto] -o SO.sto\n"
    "  writes the activations to SO.sto and the forces to SO_force.sto (OpenSim's\n"
    "  StaticOptimization _activation and _force layouts). --physiology off: F = a * F_M0;\n"
    "  otherwise F = a * F_M0 f_L f_V cos(alpha) with a rigid tendon (default degroote).\n"
    "  --filter: OpenSim's low-pass of the coordinates (default off, as OpenSim's AnalyzeTool).\n"
    "  --step N: every N-th frame (OpenSim's step_interval).\n"
    "  Muscle generalized forces come from the path's tension applied at its points, as OpenSim\n"
    "  applies it; --moment-arms uses -dl/dq instead (the same except over ellipsoids).\n"
    "  --compare REF.sto: an OpenSim _activation.sto of the same case; prints how well its\n"
    "  controls meet these constraints, its cost against ours, and the differences.\n"
    "  --compare-forces REF_force.sto: the same from its forces (controls = F / F_opt).\n";

typedef struct {
  char *merged;
  OsimModel *m;
  ModelTree *t;
  DataTable *kin;
  DataReference *kref;
  ModelCliLoads loads;
  SoTrial *so;
  SoTrialResult res;
} Job;

static void job_free(Job *j) {
  so_trial_result_free(&j->res);
  so_trial_free(j->so);
  data_reference_free(j->kref);
  data_table_free(j->kin);
  model_cli_loads_free(&j->loads);
  model_tree_free(j->t);
  osim_free(j->m);
  hl_free(j->merged);
}

/* The whole file (NUL-terminated), or NULL when it cannot be read. */
static char *slurp(const char *path, size_t *len) {
  char *buf = NULL;
  return fs_read_file(path, NULL, &buf, len, NULL) == HL_OK ? buf : NULL;
}

/* The model's text with the objects of a ForceSet file added (osim_merge_force_set). */
static int merge_actuators(const char *model, const char *acts, char **out, size_t *outlen) {
  size_t ml = 0, al = 0;
  char *mt = slurp(model, &ml), *at = slurp(acts, &al);
  if (!mt || !at) {
    hl_free(mt), hl_free(at);
    return cli_fail("so", CLI_USER_ERROR, "cannot read '%s'", !mt ? model : acts);
  }
  HlError me;
  int st = osim_merge_force_set(mt, ml, at, acts, out, outlen, &me);
  hl_free(mt), hl_free(at);
  if (st) return cli_fail("so", st == HL_ERR_NOMEM ? CLI_INTERNAL_ERROR : CLI_USER_ERROR, "%s", me.msg);
  return 0;
}

typedef struct {
  const char *model, *coords, *loads, *acts, *outp;
  double filter, from, to;
  int step;
  SoMode mode;
  int arms; /* 0: generalized forces from the path's point forces (as OpenSim); 1: -dl/dq */
  const char *compare; /* a reference _activation.sto to check against our constraints */
  int compare_forces;  /* the reference holds forces (_force.sto): controls = F / F_opt */
} Args;

/* The exit code of a library status. */
static int exit_code(int st) {
  if (st == HL_ERR_NUMERIC) return CLI_SOLVER_FAILURE;
  if (st == HL_ERR_NOMEM || st == HL_ERR_INTERNAL) return CLI_INTERNAL_ERROR;
  return CLI_USER_ERROR;
}

static void loads_at(double t, double *ld, void *ud) { model_cli_loads_eval(ud, t, ld); }

static int run(Job *j, const Args *A) {
  HlError oe;
  HlError me;
  HlError de;
  HlError he;
  if (A->acts) {
    size_t len = 0;
    int mr = merge_actuators(A->model, A->acts, &j->merged, &len);
    if (mr) return mr;
    if (osim_read_memory(j->merged, len, A->model, &j->m, &oe)) return cli_fail("so", CLI_USER_ERROR, "%s (with the actuators of %s)", oe.msg, A->acts);
  } else if (osim_read_file(A->model, &j->m, &oe)) {
    return cli_fail("so", CLI_USER_ERROR, "%s", oe.msg);
  }
  const OsimModel *m = j->m;
  if (model_tree_new(m, &j->t, &me)) return cli_fail("so", CLI_USER_ERROR, "%s: %s", A->model, me.msg);
  if (!(j->so = so_trial_new(m, j->t, A->mode, &he))) return cli_fail("so", exit_code(he.code), "%s", he.msg);
  DataReadOptions ro = {DATA_FMT_AUTO, 1};
  if (data_table_read(A->coords, &ro, &j->kin, &de)) return cli_fail("so", CLI_USER_ERROR, "%s", de.msg);
  const DataTable *k = j->kin;
  const int n = m->ncoords;
  int has[n > 0 ? n : 1];
  double scale[n > 0 ? n : 1];
  const char *names[n > 0 ? n : 1];
  int nused = 0, missing = 0;
  for (int c = 0; c < n; c++) {
    long col = model_cli_coord_column(k, m->coords[c].name);
    if (col < 0 && !m->coords[c].locked && j->t->coupled[c] < 0) {
      fprintf(stderr, "hypoload so: %s: no column for coordinate '%s' of %s\n", A->coords, m->coords[c].name, A->model);
      missing++;
    }
    scale[c] = model_cli_coord_scale(k, &m->coords[c]);
    has[c] = col >= 0;
    if (col >= 0) names[nused++] = k->names[col];
  }
  if (missing) return cli_fail("so", CLI_USER_ERROR, "%s: coordinate column(s) missing", A->coords);
  DataPipeline pl;
  data_pipeline_named("opensim", &pl);
  pl.cutoff = A->filter > 0 ? A->filter : 0;
  if (data_reference_build(k, names, (size_t)nused, DATA_ROLE_KINEMATICS, &pl, 0, &j->kref, &de))
    return cli_fail("so", CLI_USER_ERROR, "%s", de.msg);
  if (A->loads) {
    int dropped;
    HlError le;
    if (model_cli_loads_read(m, A->loads, SO_TRIAL_MAX_LOADS / 2, &j->loads, &dropped, &le))
      return cli_fail("so", CLI_USER_ERROR, "%s", le.msg);
    if (dropped) return cli_fail("so", CLI_USER_ERROR, "%s: too many ExternalForces", A->loads);
  }
  SoTrialInput in = {.kin_name = A->coords, .kin = j->kref, .kin_has = has, .kin_scale = scale,
                     .nloads = j->loads.n, .loads = j->loads.spec, .loads_eval = loads_at, .loads_ud = &j->loads,
                     .moment_arms = A->arms, .from = A->from, .to = A->to, .step = A->step,
                     .compare = A->compare, .compare_forces = A->compare_forces};
  SoTrialResult *R = &j->res;
  int st = so_trial_solve(j->so, &in, R, &he);
  if (R->ref_missing)
    for (int i = 0; i < R->nact; i++)
      if (R->ref_missing[i]) fprintf(stderr, "hypoload so: warning: %s has no column '%s' (taken as 0)\n", A->compare, R->names[i]);
  if (st < 0) return cli_fail("so", exit_code(st), "%s", he.msg);
  for (int i = 0; i < R->nmus; i++)
    if (R->slack_frames[i]) {
      const OsimMuscle *mu = &m->muscles[R->muscle[i]];
      fprintf(stderr, "hypoload so: warning: %s:%d: muscle '%s': tendon_slack_length %g m is longer than its "
              "path (%g m at t = %g s) in %d frame(s); it gives no force there\n", m->file, mu->line, mu->name,
              mu->tendon_slack_length, R->slack_l[i], R->slack_t[i], R->slack_frames[i]);
    }
  if (R->nshort) {
    char a[32], bb[320];
    snprintf(a, sizeof a, "%d", R->nshort);
    snprintf(bb, sizeof bb, "%.3g on %s at t = %.6g s", R->short_max, m->coords[R->short_coord].name, R->short_t);
    fprintf(stderr, "hypoload so: warning: %s frame(s): the actuators cannot meet the inverse-dynamics "
            "forces within their bounds (largest shortfall %s); those rows hold the closest solution\n", a, bb);
  }
  if (A->compare) {
    int cmp_n = R->ref_frames;
    printf("compare %s: %d frames matched by time\n", A->compare, cmp_n);
    printf("  reference controls against these constraints: largest residual %.3g (N*m or N), %s at t = %.6g s\n",
           R->ref_resid, R->ref_resid_coord >= 0 ? m->coords[R->ref_resid_coord].name : "-", R->ref_resid_t);
    printf("  cost sum(x^2) ours / reference: mean %.6f, min %.6f, max %.6f\n", cmp_n ? R->ratio_sum / cmp_n : NAN,
           R->ratio_min, R->ratio_max);
    for (int i = 0; i < R->nact; i++)
      printf("  %-24s rms %.3e  max %.3e\n", R->names[i], cmp_n ? sqrt(R->diff2[i] / cmp_n) : NAN, R->diff_max[i]);
  }
  char fpath[4096];
  size_t ol = strlen(A->outp);
  const char *dot = ol > 4 && strcmp(A->outp + ol - 4, ".sto") == 0 ? A->outp + ol - 4 : A->outp + ol;
  snprintf(fpath, sizeof fpath, "%.*s_force.sto", (int)(dot - A->outp), A->outp);
  if (data_table_write(R->act, A->outp, 0, &de) || data_table_write(R->frc, fpath, 0, &de))
    return cli_fail("so", CLI_USER_ERROR, "%s", de.msg);
  return CLI_OK;
}

int cli_so(int argc, char **argv) {
  Args A = {.filter = -1, .from = -INFINITY, .to = INFINITY, .step = 1, .mode = SO_DEGROOTE};
  for (int i = 1; i < argc; i++) {
    const char *a = argv[i];
    int has = i + 1 < argc;
    if (!strcmp(a, "-h") || !strcmp(a, "--help")) {
      fputs(usage, stdout);
      return CLI_OK;
    } else if ((!strcmp(a, "--coordinates") || !strcmp(a, "-c")) && has) A.coords = argv[++i];
    else if ((!strcmp(a, "--loads") || !strcmp(a, "--grf")) && has) A.loads = argv[++i];
    else if (!strcmp(a, "--actuators") && has) A.acts = argv[++i];
    else if (!strcmp(a, "-o") && has) A.outp = argv[++i];
    else if ((!strcmp(a, "--from") || !strcmp(a, "--to") || !strcmp(a, "--filter")) && has) {
      char *end;
      double v = strtod(argv[++i], &end);
      if (*end || !isfinite(v) || (a[2] == 'f' && a[3] == 'i' && !(v > 0 || v == -1))) {
        fprintf(stderr, "hypoload so: %s expects %s, got '%s'\n", a,
                a[3] == 'i' ? "a cut-off frequency in Hz (> 0) or -1 (off)" : "a time in s", argv[i]);
        return CLI_USER_ERROR;
      }
      if (a[3] == 'i') A.filter = v;
      else if (a[2] == 'f') A.from = v;
      else A.to = v;
    } else if (!strcmp(a, "--step") && has) {
      char *end;
      long v = strtol(argv[++i], &end, 10);
      if (*end || v < 1 || v > 1000000) {
        fprintf(stderr, "hypoload so: --step expects a positive whole number, got '%s'\n", argv[i]);
        return CLI_USER_ERROR;
      }
      A.step = (int)v;
    } else if ((!strcmp(a, "--compare") || !strcmp(a, "--compare-forces")) && has) {
      A.compare_forces = a[9] == '-';
      A.compare = argv[++i];
    } else if (!strcmp(a, "--moment-arms")) {
      A.arms = 1;
    } else if (!strcmp(a, "--physiology") && has) {
      const char *v = argv[++i];
      if (!strcmp(v, "degroote")) A.mode = SO_DEGROOTE;
      else if (!strcmp(v, "thelen")) A.mode = SO_THELEN;
      else if (!strcmp(v, "off")) A.mode = SO_NONPHYSIOLOGICAL;
      else {
        fprintf(stderr, "hypoload so: --physiology expects degroote, thelen or off, got '%s'\n", v);
        return CLI_USER_ERROR;
      }
    } else if (a[0] == '-') {
      fprintf(stderr, "hypoload so: unknown or incomplete option '%s'\n%s", a, usage);
      return CLI_USER_ERROR;
    } else if (!A.model) A.model = a;
    else if (!A.coords) A.coords = a;
    else {
      fprintf(stderr, "hypoload so: unexpected argument '%s'\n%s", a, usage);
      return CLI_USER_ERROR;
    }
  }
  if (!A.model || !A.coords || !A.outp) {
    fputs(usage, stderr);
    return CLI_USER_ERROR;
  }
  Job j;
  memset(&j, 0, sizeof j);
  int rc = run(&j, &A);
  job_free(&j);
  return rc;
}
