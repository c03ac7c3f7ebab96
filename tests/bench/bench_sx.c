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
  HlError err = {0};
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

/* ---- instruction counts (make bench-sx-callgrind): one named function per kernel, so that
 * callgrind_annotate --inclusive=yes gives noise-free instructions per call ------------------ */
enum { CG_CALLS = 100 };
static volatile int cg_tag;
#define CG_KERNEL(name)                                                           \
  __attribute__((noinline)) static void cg_##name(Kernel k, void *ctx) {         \
    cg_tag = __COUNTER__; /* distinct bodies: keeps the linker from folding them */ \
    for (int i = 0; i < CG_CALLS; i++) k(ctx);                                   \
  }
CG_KERNEL(hand)
CG_KERNEL(f_vm)
CG_KERNEL(f_gen)
CG_KERNEL(jac_vm)
CG_KERNEL(jac_gen)
CG_KERNEL(hess_vm)
CG_KERNEL(hess_gen)

static int callgrind_chain(int n, const SxCodegenOpts *co) {
  HlError err = {0};
  SxFunc *F[2] = {chain_func(n, &err), chain_func(n, &err)};
  SxFunc *J[2] = {sx_func_jacobian(F[0], 0, 0, &err), sx_func_jacobian(F[0], 0, 0, &err)};
  SxFunc *H[2] = {sx_func_hessian(F[0], 0, 0, &err), sx_func_hessian(F[0], 0, 0, &err)};
  if (!H[0] || !H[1]) return 1;
  if (sx_func_compile(F[1], co, &err) || sx_func_compile(J[1], co, &err) || sx_func_compile(H[1], co, &err))
    fprintf(stderr, "bench_sx: codegen: %s\n", err.msg);
  double x[3 * CHAIN_MAXN], lam[CHAIN_MAXN], tau[CHAIN_MAXN], *o = malloc(20000 * sizeof *o);
  double *w = malloc(200000 * sizeof *w);
  chain_point(n, x);
  for (int i = 0; i < n; i++) lam[i] = 1;
  HandCtx hc = {n, x, tau};
  cg_hand(k_hand, &hc);
  EvalCtx c = {F[0], 1, {x, lam}, {o}, w};
  cg_f_vm(k_eval, &c);
  c.f = F[1], c.vm = 0;
  cg_f_gen(k_eval, &c);
  c.f = J[0], c.vm = 1;
  cg_jac_vm(k_eval, &c);
  c.f = J[1], c.vm = 0;
  cg_jac_gen(k_eval, &c);
  c.f = H[0], c.vm = 1;
  cg_hess_vm(k_eval, &c);
  c.f = H[1], c.vm = 0;
  cg_hess_gen(k_eval, &c);
  for (int k = 0; k < 2; k++) {
    sx_func_free(F[k]);
    sx_func_free(J[k]);
    sx_func_free(H[k]);
  }
  free(o);
  free(w);
  return 0;
}

/* arithmetic only (+ - * / fmax), values kept bounded: measures dispatch, not libm */
static void arith_dag(SxGraph *g, Rng *r, const Sx *x, uint32_t nodes, Sx *out, Sx *pool, uint32_t cap) {
  uint32_t np = 0;
  for (int k = 0; k < 16; k++) pool[np++] = x[k];
  while (sx_graph_size(g) < nodes && np < cap) {
    uint32_t w = np < 64 ? np : 64;
    Sx a = pool[np - 1 - rng_u32(r) % w], b = pool[np - 1 - rng_u32(r) % w], y;
    switch (rng_u32(r) % 5) {
    case 0: y = sx_mulc(sx_add(a, b), 0.5); break;
    case 1: y = sx_mul(a, b); break;
    case 2: y = sx_sub(a, b); break;
    case 3: y = sx_div(a, sx_addc(sx_sq(b), 1.0)); break;
    default: y = sx_fmax(a, sx_neg(b)); break;
    }
    pool[np++] = y;
  }
  for (int k = 0; k < 8; k++) out[k] = pool[np - 1 - (uint32_t)k];
}

static SxFunc *random_func_kind(uint32_t nodes, uint64_t seed, int arith, size_t *graph_bytes, double *build_ns) {
  SxGraph *g = sx_graph_new();
  Rng r = {seed};
  Sx x[16], out[8];
  uint32_t cap = nodes + 64;
  Sx *pool = malloc(cap * sizeof *pool);
  sx_sym_vec(g, "x", 16, x);
  double t0 = now_ns();
  if (arith)
    arith_dag(g, &r, x, nodes, out, pool, cap);
  else
    random_dag(g, &r, 16, x, nodes, 64, 8, out, pool, cap);
  *build_ns = now_ns() - t0;
  *graph_bytes = sx_graph_bytes(g);
  SxFunc *f = sx_func_new("rand", 1, &(SxVec){"x", 16, x}, 1, &(SxVec){"y", 8, out}, NULL);
  free(pool);
  sx_graph_free(g);
  return f;
}
static SxFunc *random_func(uint32_t nodes, uint64_t seed, size_t *graph_bytes, double *build_ns) {
  return random_func_kind(nodes, seed, 0, graph_bytes, build_ns);
}

int main(int argc, char **argv) {
  SxCodegenOpts co = {argc > 1 ? argv[1] : NULL, NULL, NULL};
  if (argc > 3 && !strcmp(argv[2], "--callgrind")) return callgrind_chain(atoi(argv[3]), &co);
  printf("# bench_sx: load average at start %.2f (2-core VM shared with other jobs)\n", loadavg());
  if (bench_chain(10, &co) || bench_chain(37, &co)) return 1;
  /* batch: the chain (n = 10, VM) at 2,000 points, in one thread and split over two */
  {
    enum { NP = 2000 };
    SxFunc *fb = chain_func(10, NULL);
    double *X = malloc(NP * 30 * sizeof *X), *T = malloc(NP * 10 * sizeof *T);
    double *w = malloc(2 * sx_func_work(fb) * sizeof *w);
    for (int p = 0; p < NP; p++) chain_point(10, X + 30 * p), X[30 * p] += 1e-4 * p;
    const double *bi[1] = {X};
    double *bo[1] = {T}, tb[2];
    for (int th = 1; th <= 2; th++) {
      double best = 1e30;
      for (int rep = 0; rep < 15; rep++) {
        double t0 = now_ns();
        sx_func_eval_batch(fb, NP, bi, NULL, bo, NULL, th, w);
        double t1 = now_ns() - t0;
        if (t1 < best) best = t1;
      }
      tb[th - 1] = best;
    }
    printf("batch chain n=10 points=%d threads1_ns_per_point=%.1f threads2_ns_per_point=%.1f speedup=%.2f\n", NP,
           tb[0] / NP, tb[1] / NP, tb[0] / tb[1]);
    free(X);
    free(T);
    free(w);
    sx_func_free(fb);
  }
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
  f = random_func_kind(10000, 7, 1, &gb, &bns);
  t = time_func(f, 1, x, NULL);
  printf("vm arith nodes=10000 instr=%u ns_per_instr=%.2f eval_ns=%.0f work_doubles=%zu\n", sx_func_n_instr(f),
         t / sx_func_n_instr(f), t, sx_func_work(f));
  sx_func_free(f);
  /* memory and construction time, 10^4 .. 10^6 nodes; built twice, the second time into memory
   * the allocator already has (the first build pays the kernel's page faults) */
  for (uint32_t n = 10000; n <= 1000000; n *= 10) {
    double bns2;
    f = random_func(n, 11, &gb, &bns);
    sx_func_free(f);
    f = random_func(n, 11, &gb, &bns2);
    printf("graph nodes=%u build_ms=%.1f ns_per_node=%.1f (warm %.1f) graph_bytes=%zu bytes_per_node=%.1f tape_instr=%u\n",
           n, bns / 1e6, bns / n, bns2 / n, gb, (double)gb / n, sx_func_n_instr(f));
    sx_func_free(f);
  }
  printf("# load average at end %.2f\n", loadavg());
  return 0;
}
