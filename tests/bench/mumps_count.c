/* mumps_count.c: an LD_PRELOAD shim that counts and times MUMPS's calls (analysis,
 * factorization, solve) inside a process, for docs/PERFORMANCE.md "Tracking at 3-D scale".
 * Build: make build/rel/mumps_count.so (mk/track3d.mk). Use:
 *   LD_PRELOAD=build/rel/mumps_count.so build/rel/track3d_bench case03 0.6 1.0 20
 * At exit it writes to stderr one line "mumps_count analyses=... factorizations=... solves=...
 * rhs=... analysis_cpu_s=... factor_cpu_s=... solve_cpu_s=... order=... factor_entries=...
 * factor_flops=... neg_pivots_last=...": the calls of each phase (job 1, 2, 3; the combined jobs
 * 4, 5, 6 count in each phase they include), the CPU seconds inside them, the KKT order and, from
 * the last factorization, MUMPS's estimated factor entries (INFOG(29)), its flops (RINFOG(3)) and
 * the negative pivots it found (INFOG(12)). With MUMPS_COUNT_TRACE=FILE every factorization
 * also writes one line "factorization K neg_pivots P order N" to FILE (IPOPT's inertia test wants
 * as many negative pivots as the NLP has constraints; more means it will regularise the
 * Hessian). Only this bench tool prints; nothing of it is linked into the program. */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include <dmumps_c.h>

static long n_ana, n_fac, n_sol, n_rhs;
static double t_ana, t_fac, t_sol, flops;
static long order, entries, negpiv;
static void (*real_dmumps)(DMUMPS_STRUC_C *);
static FILE *trace;

static double cpu_now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

void dmumps_c(DMUMPS_STRUC_C *id) {
  if (!real_dmumps) *(void **)&real_dmumps = dlsym(RTLD_NEXT, "dmumps_c");
  int job = id->job;
  double c0 = cpu_now();
  real_dmumps(id);
  double dt = cpu_now() - c0;
  int ana = job == 1 || job == 4 || job == 6, fac = job == 2 || job == 4 || job == 5 || job == 6;
  int sol = job == 3 || job == 5 || job == 6;
  /* a combined job's time goes to its last phase */
  if (sol) t_sol += dt;
  else if (fac) t_fac += dt;
  else if (ana) t_ana += dt;
  n_ana += ana, n_fac += fac, n_sol += sol;
  if (sol) n_rhs += id->nrhs > 0 ? id->nrhs : 1;
  if (ana || fac) order = id->n;
  if (fac) entries = id->infog[28], flops = id->rinfog[2], negpiv = id->infog[11];
  if (fac && !trace && getenv("MUMPS_COUNT_TRACE")) trace = fopen(getenv("MUMPS_COUNT_TRACE"), "w");
  if (fac && trace) fprintf(trace, "factorization %ld neg_pivots %d order %d\n", n_fac, id->infog[11], id->n);
}

__attribute__((destructor)) static void report(void) {
  if (trace) fclose(trace);
  if (!n_ana && !n_fac && !n_sol) return;
  fprintf(stderr,
          "mumps_count analyses=%ld factorizations=%ld solves=%ld rhs=%ld analysis_cpu_s=%.3f factor_cpu_s=%.3f "
          "solve_cpu_s=%.3f order=%ld factor_entries=%ld factor_flops=%.4g neg_pivots_last=%ld\n",
          n_ana, n_fac, n_sol, n_rhs, t_ana, t_fac, t_sol, order, entries, flops, negpiv);
}
