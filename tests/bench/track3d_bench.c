/* track3d_bench.c: times one tracking solve at a given model scale for docs/PERFORMANCE.md
 * "Tracking at 3-D scale" (make bench-track3d): NLP construction, iterations, CPU per
 * iteration, IPOPT's own split of its time (NLP evaluations, linear solver) and peak memory.
 * Usage (from the project root):
 *   track3d_bench CASE [T0 T1 [N [SAMPLES]]]
 * CASE hopper2d  the bundled planar model (6 coordinates, 15 muscles, 6 contact spheres) on the
 *                synthetic 0.5 s bounce of make bench-track (T0 T1 ignored);
 *      case01    oracle case 01, gait10dof18musc (10 coordinates, 18 muscles), GRF applied
 *                from its ExternalLoads file, lab inverse dynamics tracked;
 *      case03    oracle case 03, gait2392 (23 coordinates, 92 muscles), GRF from
 *                foot_floor_loads.xml, no inverse dynamics file.
 * T0 T1: window in s; 0 0 = one gait cycle (right touchdown to the next). N mesh intervals (50);
 * SAMPLES surrogate fitting poses (5000, a study's default). The oracle is read from
 * $HYPOLOAD_ORACLE (default ../shared/oracle); without it the program says so and exits 77.
 * Environment: TRACK_PRINT (IPOPT print level on stdout), TRACK_MAXITER, TRACK_IPOPT="k=v ...".
 * Output: readable lines, then one machine-readable line starting "track3d ". */
#define _GNU_SOURCE
#include <link.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "hypoload/track.h"
#include "../validation/track_hopper.h"

static double wall_now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static double cpu_now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

/* the BLAS this process loaded: the path of the first object named like libblas or openblas */
static int find_blas(struct dl_phdr_info *info, size_t size, void *data) {
  (void)size;
  char *out = data;
  const char *n = info->dlpi_name;
  if (!out[0] && n && (strstr(n, "libblas") || strstr(n, "openblas") || strstr(n, "blis"))) snprintf(out, 512, "%s", n);
  return 0;
}

static const char *blas_label(const char *path) {
  if (strstr(path, "openblas")) return "openblas";
  if (strstr(path, "blis")) return "blis";
  return "reference";
}

/* The value of IPOPT's timing statistic `name` (user + sys CPU seconds) in its output file, or
 * NAN: lines "name.....: 1.234 (sys: 0.010 wall: 1.250)". */
static double ipopt_timing(const char *file, const char *name) {
  FILE *f = fopen(file, "r");
  if (!f) return NAN;
  char line[512];
  double v = NAN;
  size_t n = strlen(name);
  while (fgets(line, sizeof line, f)) {
    const char *p = line;
    while (*p == ' ') p++;
    if (strncmp(p, name, n) || p[n] != '.') continue;
    const char *c = strchr(p, ':');
    double u, s;
    if (c && sscanf(c + 1, " %lf (sys: %lf", &u, &s) == 2) v = u + s;
  }
  fclose(f);
  return v;
}

static char oracle_path[16][4096];
static int oracle_next;
static const char *oracle(const char *rel) {
  const char *d = getenv("HYPOLOAD_ORACLE");
  char *b = oracle_path[oracle_next++ % 16];
  snprintf(b, sizeof oracle_path[0], "%s/%s", d && *d ? d : "../shared/oracle", rel);
  return b;
}

int main(int argc, char **argv) {
  if (argc < 2) {
    fprintf(stderr, "usage: track3d_bench hopper2d|case01|case03 [T0 T1 [N [SAMPLES]]]\n");
    return 2;
  }
  const char *cs = argv[1];
  double t0 = argc > 3 ? atof(argv[2]) : 0, t1 = argc > 3 ? atof(argv[3]) : 0;
  int N = argc > 4 ? atoi(argv[4]) : 50, samples = argc > 5 ? atoi(argv[5]) : 5000;
  int hopper = strcmp(cs, "hopper2d") == 0;
  const char *model, *kin = NULL, *grf = NULL, *loads = NULL, *moments = NULL;
  if (hopper) {
    model = "stdlib/models/hopper2d.osim";
  } else if (strcmp(cs, "case01") == 0) {
    model = oracle("01_gait10dof18musc_walk/model/subject01.osim");
    kin = oracle("01_gait10dof18musc_walk/reference/IK/subject01_walk_IK.mot");
    grf = oracle("01_gait10dof18musc_walk/input/subject01_walk_grf.mot");
    loads = oracle("01_gait10dof18musc_walk/input/subject01_walk_grf.xml");
    moments = oracle("01_gait10dof18musc_walk/reference/ID/subject01_walk_ID.sto");
  } else if (strcmp(cs, "case03") == 0) {
    model = oracle("03_joint_reaction_gait2392/model/subject01_simbody_adjusted_StaticOp.osim");
    kin = oracle("03_joint_reaction_gait2392/input/subject01_walk1_Kinematics.sto");
    grf = oracle("03_joint_reaction_gait2392/input/subject01_walk1_grf.mot");
    loads = oracle("03_joint_reaction_gait2392/input/foot_floor_loads.xml");
  } else {
    fprintf(stderr, "track3d_bench: unknown case '%s' (expected hopper2d, case01 or case03)\n", cs);
    return 2;
  }
  struct stat st;
  if (!hopper && stat(model, &st) != 0) {
    printf("SKIP: %s: the OpenSim oracle data are absent (set HYPOLOAD_ORACLE)\n", cs);
    return 77;
  }
  char blas[512] = "";
  dl_iterate_phdr(find_blas, blas);
  double w0 = wall_now(), c0 = cpu_now();
  OsimModel *m = NULL;
  HlError e = {0};
  if (osim_read_file(model, &m, &e)) {
    fprintf(stderr, "%s\n", e.msg);
    return 1;
  }
  DataTrial htr, *tr = NULL;
  OsimExternalLoads *L = NULL;
  if (hopper) {
    if (hopper_trial(m, 0.5, 101, 0.25, 0.01, 0, &htr)) {
      fprintf(stderr, "track3d_bench: synthetic trial failed\n");
      return 1;
    }
    tr = &htr;
  } else {
    DataTrialSpec ds;
    data_trial_spec_defaults(&ds);
    ds.name = cs, ds.kinematics = kin, ds.grf = grf, ds.moments = moments;
    ds.body_mass = osim_total_mass(m);
    ds.crop = t1 > t0 ? (DataCrop){.kind = DATA_CROP_NONE} : data_crop_td_to_td(0, 0);
    if (data_trial_load(&ds, &tr, &e) || osim_loads_read_file(loads, &L, &e)) {
      fprintf(stderr, "%s\n", e.msg);
      return 1;
    }
  }
  TrackSpec s;
  if (track_spec_defaults(&s, m, tr, &e) || (L && track_spec_set_loads(&s, L, &e))) {
    fprintf(stderr, "%s\n", e.msg);
    return 1;
  }
  if (t1 > t0) s.t0 = t0, s.t1 = t1;
  else if (!hopper) s.t0 = tr->summary.analysis0, s.t1 = tr->summary.analysis1;
  double load_s = wall_now() - w0, load_cpu = cpu_now() - c0;
  w0 = wall_now(), c0 = cpu_now();
  if (m->nmuscles > 0 && track_spec_add_muscles(&s, samples, &e)) {
    fprintf(stderr, "%s\n", e.msg);
    return 1;
  }
  double fit_s = wall_now() - w0, fit_cpu = cpu_now() - c0;
  s.solver.N = N, s.solver.guesses = TRACK_GUESS_DATA, s.solver.codegen = 0;
  s.solver.print_level = getenv("TRACK_PRINT") ? atoi(getenv("TRACK_PRINT")) : 0;
  if (getenv("TRACK_MAXITER")) s.solver.max_iter = atoi(getenv("TRACK_MAXITER"));
  /* NLP construction: graphs, derivatives, transcription, data at every point (timed alone) */
  TrackProblem *TP = NULL;
  w0 = wall_now(), c0 = cpu_now();
  if (track_problem_new(&s, &TP, &e)) {
    fprintf(stderr, "%s\n", e.msg);
    return 1;
  }
  double build_s = wall_now() - w0, build_cpu = cpu_now() - c0;
  NlpProblem *P = ocp_nlp(track_problem_ocp(TP));
  int nv = nlp_n(P), nc = nlp_m(P), jnz = nlp_jac_nnz(P), hnz = nlp_hess_nnz(P);
  track_problem_free(TP);
  /* IPOPT's own timing split goes to a file of its output */
  char ofile[64];
  snprintf(ofile, sizeof ofile, "/tmp/track3d_bench.%ld.txt", (long)getpid());
  NlpOption xo[40] = {{"output_file", ofile}, {"file_print_level", "5"}, {"print_timing_statistics", "yes"}};
  int nxo = 3;
  char xbuf[1024] = "";
  if (getenv("TRACK_IPOPT")) snprintf(xbuf, sizeof xbuf, "%s", getenv("TRACK_IPOPT"));
  for (char *tok = strtok(xbuf, " "); tok && nxo < 40; tok = strtok(NULL, " ")) {
    char *eq = strchr(tok, '=');
    if (!eq) continue;
    *eq = 0;
    xo[nxo++] = (NlpOption){tok, eq + 1};
  }
  s.solver.ipopt_options = xo, s.solver.n_ipopt_options = nxo;
  TrackResult r;
  int rc = track_solve(&s, &r, &e);
  if (rc < 0) {
    fprintf(stderr, "%s\n", e.msg);
    return 3;
  }
  /* IPOPT 3.11 times MUMPS's factorizations inside the augmented-system solves, not alone */
  double lin = ipopt_timing(ofile, "StdAugSystemSolverMultiSolve"), sym = ipopt_timing(ofile, "LinearSystemSymbolicFactorization");
  double back = ipopt_timing(ofile, "LinearSystemBackSolve"), fev = ipopt_timing(ofile, "Function Evaluations");
  unlink(ofile);
  struct rusage ru;
  getrusage(RUSAGE_SELF, &ru);
  double rss_mb = ru.ru_maxrss / 1024.0; /* ru_maxrss is in KiB on Linux */
  int it = r.iters[0];
  double cpu = r.cpu_s[0], ev = r.eval_cpu_s[0];
  if (isnan(lin)) lin = 0;
  printf("%s: %d coordinates, %d muscles, %d spheres, window [%.3f, %.3f] s, N = %d; BLAS %s\n", cs, m->ncoords, s.muscles.n,
         s.contact.nspheres * (s.grf_mode == TRACK_GRF_CONTACT), s.t0, s.t1, N, blas[0] ? blas : "(none loaded)");
  printf("NLP %d variables, %d constraints, Jacobian %d, Hessian (lower) %d nonzeros\n", nv, nc, jnz, hnz);
  printf("load %.2f s (%.2f CPU); surrogates %.2f s (%.2f CPU); NLP construction %.2f s (%.2f CPU)\n", load_s, load_cpu, fit_s,
         fit_cpu, build_s, build_cpu);
  printf("solve: %d iterations, %.2f s CPU (%.4f s/iter), %.2f s wall; NLP evaluations %.2f s CPU (%.0f%%; IPOPT's "
         "count %.2f s), linear solver (MUMPS: symbolic %.2f, factorizations and solves) %.2f s CPU (%.0f%%; back-solves "
         "alone %.2f), rest of IPOPT %.2f s\n",
         it, cpu, it ? cpu / it : 0, r.solve_s[0], ev, cpu > 0 ? 100 * ev / cpu : 0, fev, sym, lin, cpu > 0 ? 100 * lin / cpu : 0,
         back, cpu - ev - lin);
  printf("peak memory (maxrss) %.0f MB\n", rss_mb);
  printf("%.300s\n", r.message);
  printf("track3d case=%s blas=%s ncoords=%d nmuscles=%d N=%d vars=%d cons=%d jac_nnz=%d hess_nnz=%d iters=%d status=%d "
         "cost=%.10g cpu_s=%.3f s_per_iter=%.4f eval_cpu_s=%.3f linsolve_cpu_s=%.3f build_s=%.3f fit_s=%.3f maxrss_mb=%.0f\n",
         cs, blas_label(blas), m->ncoords, s.muscles.n, N, nv, nc, jnz, hnz, it, r.nlp_status[0], r.obj[0], cpu, it ? cpu / it : 0, ev,
         lin, build_s, fit_s, rss_mb);
  track_result_free(&r);
  track_spec_free(&s);
  if (hopper) hopper_trial_free(&htr);
  else data_trial_free(tr);
  osim_loads_free(L);
  osim_free(m);
  return rc ? 4 : 0;
}
