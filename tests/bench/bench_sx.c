/* bench_sx.c: benchmarks of the numeric core (make bench-sx): the planar-chain inverse dynamics
 * of ../shared/bench/CHAIN.md (function, sparse Jacobian, Lagrangian Hessian; tape VM, generated
 * code, hand-written C), VM throughput on a random graph, memory and construction scaling. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "hypoload/arena.h"
#include "hypoload/sx.h"
#include "test_sx_chain.h"
#include "test_sx_random.h"

static double now_ns(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec * 1e9 + t.tv_nsec;
}

static int cmp_d(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

typedef void (*Kernel)(void *ctx);
static volatile double sink;

/* median over rounds of the mean time per call within a round, after a warm-up */
static double time_ns(Kernel k, void *ctx) {
  enum { ROUNDS = 41 };
  double t0 = now_ns();
  long reps = 0;
  while (now_ns() - t0 < 2e6) { /* warm-up, and calibrate a ~1 ms round */
    k(ctx);
    reps++;
  }
  long per = reps / 2 > 1 ? reps / 2 : 1;
  double r[ROUNDS];
  for (int i = 0; i < ROUNDS; i++) {
    double a = now_ns();
    for (long j = 0; j < per; j++) k(ctx);
    r[i] = (now_ns() - a) / per;
  }
  qsort(r, ROUNDS, sizeof *r, cmp_d);
  return r[ROUNDS / 2];
}

typedef struct {
  const SxFunc *f;
  int vm;
  const double *in[2];
  double *out[1];
  double *w;
} EvalCtx;

static void k_eval(void *p) {
  EvalCtx *c = p;
  if (c->vm)
    sx_func_eval_vm(c->f, c->in, c->out, c->w);
  else
    sx_func_eval(c->f, c->in, c->out, c->w);
  sink = c->out[0][0];
}

typedef struct {
  int n;
  const double *x;
  double *tau;
} HandCtx;
static void k_hand(void *p) {
  HandCtx *c = p;
  chain_hand(c->n, c->x, c->tau);
  sink = c->tau[0];
}

static double time_func(const SxFunc *f, int vm, const double *x, const double *lam) {
  EvalCtx c = {f, vm, {x, lam}, {NULL}, NULL};
  uint32_t no = sx_func_out_size(f, 0);
  c.out[0] = malloc((no + 1) * sizeof(double));
  c.w = malloc(sx_func_work(f) * sizeof(double));
  double t = time_ns(k_eval, &c);
  free(c.out[0]);
  free(c.w);
  return t;
}

static double loadavg(void) {
  double l = -1;
  FILE *fp = fopen("/proc/loadavg", "r");
  if (fp) {
    if (fscanf(fp, "%lf", &l) != 1) l = -1;
    fclose(fp);
  }
  return l;
}

static int bench_chain(int n, const SxCodegenOpts *co) {
  SxErr err = {0};
  double t0 = now_ns();
  SxFunc *f = chain_func(n, &err);
  double tb = now_ns();
  SxFunc *J = f ? sx_func_jacobian(f, 0, 0, &err) : NULL;
  double tj = now_ns();
  SxFunc *H = J ? sx_func_hessian(f, 0, 0, &err) : NULL;
  double th = now_ns();
  if (!H) {
    fprintf(stderr, "bench_sx: %s\n", err.msg);
    return 1;
  }
  SxFunc *fg = chain_func(n, &err), *Jg = sx_func_jacobian(fg, 0, 0, &err), *Hg = sx_func_hessian(fg, 0, 0, &err);
  double tc0 = now_ns();
  int rc = sx_func_compile(fg, co, &err) | sx_func_compile(Jg, co, &err) | sx_func_compile(Hg, co, &err);
  double tc = now_ns() - tc0;
  if (rc) fprintf(stderr, "bench_sx: codegen: %s (generated figures are the VM)\n", err.msg);
  double x[3 * CHAIN_MAXN], lam[CHAIN_MAXN], tau[CHAIN_MAXN];
  chain_point(n, x);
  for (int i = 0; i < n; i++) lam[i] = 1.0;
  HandCtx hc = {n, x, tau};
  double hand = time_ns(k_hand, &hc);
  double fvm = time_func(f, 1, x, lam), fgen = time_func(fg, 0, x, lam);
  double jvm = time_func(J, 1, x, lam), jgen = time_func(Jg, 0, x, lam);
  double hvm = time_func(H, 1, x, lam), hgen = time_func(Hg, 0, x, lam);
  double hand2 = time_ns(k_hand, &hc); /* again, to see drift within the run */
  printf("chain n=%d f_vm_ns=%.1f f_gen_ns=%.1f jac_vm_ns=%.1f jac_gen_ns=%.1f hess_vm_ns=%.1f hess_gen_ns=%.1f hand_ns=%.1f\n",
         n, fvm, fgen, jvm, jgen, hvm, hgen, hand);
  printf("#   ratios: f_vm/hand=%.2f f_gen/hand=%.2f jac_vm/f_vm=%.2f hess_vm/f_vm=%.2f jac_gen/f_gen=%.2f hess_gen/f_gen=%.2f"
         " (hand again %.1f ns)\n",
         fvm / hand, fgen / hand, jvm / fvm, hvm / fvm, jgen / fgen, hgen / fgen, hand2);
  printf("#   instructions: f=%u jac=%u (nnz %u) hess=%u (nnz %u, lower); build ms: f=%.2f jac=%.2f hess=%.2f; compile/load ms=%.0f\n",
         sx_func_n_instr(f), sx_func_n_instr(J), sx_func_out_sparsity(J, 0)->nnz, sx_func_n_instr(H),
         sx_func_out_sparsity(H, 0)->nnz, (tb - t0) / 1e6, (tj - tb) / 1e6, (th - tj) / 1e6, tc / 1e6);
  sx_func_free(f);
  sx_func_free(J);
  sx_func_free(H);
  sx_func_free(fg);
  sx_func_free(Jg);
  sx_func_free(Hg);
  return 0;
}

static SxFunc *random_func(uint32_t nodes, uint64_t seed, size_t *graph_bytes, double *build_ns) {
  SxGraph *g = sx_graph_new();
  Rng r = {seed};
  Sx x[16], out[8];
  uint32_t cap = nodes + 64;
  Sx *pool = malloc(cap * sizeof *pool);
  sx_sym_vec(g, "x", 16, x);
  double t0 = now_ns();
  random_dag(g, &r, 16, x, nodes, 64, 8, out, pool, cap);
  *build_ns = now_ns() - t0;
  *graph_bytes = sx_graph_bytes(g);
  SxFunc *f = sx_func_new("rand", 1, &(SxVec){"x", 16, x}, 1, &(SxVec){"y", 8, out}, NULL);
  free(pool);
  sx_graph_free(g);
  return f;
}

int main(int argc, char **argv) {
  SxCodegenOpts co = {argc > 1 ? argv[1] : NULL, NULL, NULL};
  printf("# bench_sx: load average at start %.2f (2-core VM shared with other jobs)\n", loadavg());
  if (bench_chain(10, &co) || bench_chain(37, &co)) return 1;
  /* VM throughput on a random 10,000-node graph */
  size_t gb;
  double bns;
  SxFunc *f = random_func(10000, 7, &gb, &bns);
  double x[16];
  for (int i = 0; i < 16; i++) x[i] = 0.1 * i - 0.7;
  double t = time_func(f, 1, x, NULL);
  printf("vm random nodes=10000 instr=%u ns_per_instr=%.2f eval_ns=%.0f work_doubles=%zu\n", sx_func_n_instr(f),
         t / sx_func_n_instr(f), t, sx_func_work(f));
  sx_func_free(f);
  /* memory and construction time, 10^4 .. 10^6 nodes */
  for (uint32_t n = 10000; n <= 1000000; n *= 10) {
    f = random_func(n, 11, &gb, &bns);
    printf("graph nodes=%u build_ms=%.1f ns_per_node=%.1f graph_bytes=%zu bytes_per_node=%.1f tape_instr=%u\n", n,
           bns / 1e6, bns / n, gb, (double)gb / n, sx_func_n_instr(f));
    sx_func_free(f);
  }
  printf("# load average at end %.2f\n", loadavg());
  return 0;
}
