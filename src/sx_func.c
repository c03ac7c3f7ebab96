/* sx_func.c: functions — compile outputs to a flat tape, the tape VM, batches, symbolic calls. */
#include <pthread.h>
#include <stdio.h>
#include <string.h>

#include "sx_impl.h"

/* ---- hashing of the tape (the code-cache key) ------------------------------------------------ */
static uint64_t fnv(uint64_t h, const void *p, size_t n) {
  const unsigned char *c = p;
  for (size_t k = 0; k < n; k++) {
    h ^= c[k];
    h *= 0x100000001b3ULL;
  }
  return h;
}

static void hash_tape(SxFunc *f) {
  uint64_t h = 0xcbf29ce484222325ULL, h2 = 0x84222325cbf29ce4ULL;
  uint32_t hdr[3] = {(uint32_t)f->n_in, (uint32_t)f->n_out, f->nw};
  h = fnv(h, hdr, sizeof hdr);
  h = fnv(h, f->in_size, (size_t)f->n_in * sizeof *f->in_size);
  h = fnv(h, f->out_size, (size_t)f->n_out * sizeof *f->out_size);
  for (uint32_t k = 0; k < f->ntape; k++) {
    const SxInstr *I = &f->tape[k];
    uint32_t v[4] = {I->op | (uint32_t)I->c << 8, I->res, I->u.i.a, I->u.i.b};
    h = fnv(h, v, sizeof v);
    h2 = (h2 ^ (((uint64_t)v[0] << 48) ^ ((uint64_t)v[1] << 24) ^ v[2] ^ ((uint64_t)v[3] << 36))) *
         0x9e3779b97f4a7c15ULL;
    h2 ^= h2 >> 29;
  }
  f->hash = h;
  f->hash2 = h2;
}

/* ---- creation ---------------------------------------------------------------------------------- */
static SxFunc *func_alloc(const char *name, int n_in, int n_out) {
  SxFunc *f = hl_calloc(1, sizeof *f);
  if (!f) return NULL;
  arena_init(&f->arena);
  f->n_in = n_in;
  f->n_out = n_out;
  f->name = arena_strdup(&f->arena, name ? name : "f");
  f->in_name = arena_calloc(&f->arena, (size_t)n_in + 1, sizeof(char *));
  f->out_name = arena_calloc(&f->arena, (size_t)n_out + 1, sizeof(char *));
  f->in_size = arena_calloc(&f->arena, (size_t)n_in + 1, sizeof(uint32_t));
  f->out_size = arena_calloc(&f->arena, (size_t)n_out + 1, sizeof(uint32_t));
  f->out_sp = arena_calloc(&f->arena, (size_t)n_out + 1, sizeof(SxCsc *));
  if (!f->name || !f->in_name || !f->out_name || !f->in_size || !f->out_size || !f->out_sp)
    return sx_func_free(f);
  return f;
}

SxFunc *sx_func_free(SxFunc *f) {
  if (!f) return NULL;
  for (int i = 0; i < f->n_out; i++)
    if (f->out_sp) sx_csc_free(f->out_sp[i]);
  sx_codegen_unload(f);
  arena_free(&f->arena);
  hl_free(f);
  return NULL;
}

static const char *vname(const SxVec *v, int i, char *buf, size_t n, const char *kind) {
  if (v->name) return v->name;
  snprintf(buf, n, "%s%d", kind, i);
  return buf;
}

SxFunc *sx_func_new(const char *name, int n_in, const SxVec *in, int n_out, const SxVec *out,
                    HlError *err) {
  char nb[32];
  if (n_in < 0 || n_out < 0 || (n_in && !in) || (n_out && !out)) {
    hl_error(err, HL_ERR_INPUT, "sx_func_new '%s': expected input and output arrays", name ? name : "f");
    return NULL;
  }
  /* find the graph and check every expression belongs to it */
  SxGraph *g = NULL;
  for (int pass = 0; pass < 2; pass++) {
    int nv = pass ? n_out : n_in;
    const SxVec *vv = pass ? out : in;
    for (int i = 0; i < nv; i++) {
      if (vv[i].n && !vv[i].x) {
        hl_error(err, HL_ERR_INPUT, "sx_func_new '%s': %s '%s' has no elements array", name ? name : "f",
                   pass ? "output" : "input", vname(&vv[i], i, nb, sizeof nb, pass ? "o" : "i"));
        return NULL;
      }
      for (uint32_t k = 0; k < vv[i].n; k++) {
        Sx x = vv[i].x[k];
        if (!g && x.g) g = x.g;
        if (g && x.g && x.g->status) {
          hl_error(err, x.g->status, "sx_func_new '%s': graph error: %s", name ? name : "f", x.g->err);
          return NULL;
        }
        if (!sx_valid(x) || x.g != g) {
          hl_error(err, HL_ERR_GRAPH, "sx_func_new '%s': %s '%s'[%u] is %s", name ? name : "f",
                     pass ? "output" : "input", vname(&vv[i], i, nb, sizeof nb, pass ? "o" : "i"), k,
                     sx_valid(x) ? "from another graph" : "an invalid expression");
          return NULL;
        }
      }
    }
  }
  SxFunc *f = func_alloc(name, n_in, n_out);
  if (!f) {
    hl_error(err, HL_ERR_NOMEM, "sx_func_new: out of memory");
    return NULL;
  }
  uint32_t nin_tot = 0, nout_tot = 0;
  for (int i = 0; i < n_in; i++) {
    f->in_size[i] = in[i].n;
    f->in_name[i] = arena_strdup(&f->arena, vname(&in[i], i, nb, sizeof nb, "i"));
    nin_tot += in[i].n;
  }
  for (int i = 0; i < n_out; i++) {
    f->out_size[i] = out[i].n;
    f->out_name[i] = arena_strdup(&f->arena, vname(&out[i], i, nb, sizeof nb, "o"));
    nout_tot += out[i].n;
  }
  for (int i = 0; i < n_in; i++)
    if (!f->in_name[i]) goto oom;
  for (int i = 0; i < n_out; i++)
    if (!f->out_name[i]) goto oom;
  if (!g) { /* no expressions at all: an empty tape */
    hash_tape(f);
    return f;
  }

  uint32_t nn = g->n;
  uint32_t *inpos = hl_malloc((size_t)nn * sizeof *inpos);
  uint32_t *uses = hl_calloc(nn, sizeof *uses);
  uint32_t *slot = hl_malloc((size_t)nn * sizeof *slot);
  uint32_t *ohead = hl_malloc((size_t)nn * sizeof *ohead);
  uint32_t *user = hl_malloc((size_t)nn * sizeof *user); /* last user; fusion target */
  uint32_t *onext = hl_malloc(((size_t)nout_tot + 1) * sizeof *onext);
  uint32_t *oflat = hl_malloc(((size_t)nout_tot + 1) * 2 * sizeof *oflat); /* (output, element) */
  uint32_t *roots = hl_malloc(((size_t)nout_tot + 1) * sizeof *roots);
  uint32_t *freest = NULL, *order = NULL;
  long norder = -1;
  int ok = 0;
  if (!inpos || !uses || !slot || !ohead || !onext || !oflat || !roots || !user) goto oom2;
  memset(inpos, 0xff, (size_t)nn * sizeof *inpos);
  memset(ohead, 0xff, (size_t)nn * sizeof *ohead);
  uint32_t flat = 0;
  for (int i = 0; i < n_in; i++)
    for (uint32_t k = 0; k < in[i].n; k++, flat++) {
      uint32_t id = in[i].x[k].id;
      if (g->node[id].op != SX_OP_SYM) {
        char pb[64];
        sx_print(in[i].x[k], pb, sizeof pb);
        hl_error(err, HL_ERR_INPUT, "sx_func_new '%s': input '%s'[%u] must be a symbol, got %s", f->name,
                   f->in_name[i], k, pb);
        goto fail;
      }
      if (inpos[id] != SX_NONE) {
        hl_error(err, HL_ERR_INPUT, "sx_func_new '%s': symbol '%s' appears twice among the inputs ('%s'[%u])",
                   f->name, g->symname[g->node[id].a], f->in_name[i], k);
        goto fail;
      }
      inpos[id] = ((uint32_t)i << 24) | k; /* input index (< 256) and element */
      if (i >= 256 || k >= (1u << 24)) {
        hl_error(err, HL_ERR_INPUT, "sx_func_new '%s': too many inputs (at most 256 of 2^24 elements)", f->name);
        goto fail;
      }
    }
  flat = 0;
  for (int i = 0; i < n_out; i++)
    for (uint32_t k = 0; k < out[i].n; k++, flat++) {
      uint32_t id = out[i].x[k].id;
      roots[flat] = id;
      oflat[2 * flat] = (uint32_t)i;
      oflat[2 * flat + 1] = k;
      onext[flat] = ohead[id];
      ohead[id] = flat;
      uses[id]++;
    }
  norder = sx_topo(g, nout_tot, roots, &order);
  if (norder < 0) goto oom2;
  for (long t = 0; t < norder; t++) {
    uint32_t v = order[t];
    const SxNode *nd = &g->node[v];
    if (nd->op == SX_OP_SYM && inpos[v] == SX_NONE) {
      /* name an output that needs it */
      const char *oname = "?";
      uint32_t oel = 0;
      for (uint32_t r = 0; r < nout_tot; r++) {
        Sx e = sx_mk(g, roots[r]), s = sx_mk(g, v);
        if (sx_depends(e, s)) {
          oname = f->out_name[oflat[2 * r]];
          oel = oflat[2 * r + 1];
          break;
        }
      }
      hl_error(err, HL_ERR_REF, "sx_func_new '%s': output '%s'[%u] depends on symbol '%s', which is not an input",
                 f->name, oname, oel, g->symname[nd->a]);
      goto fail;
    }
    if (nd->op == SX_OP_CONST || nd->op == SX_OP_SYM) continue;
    uses[nd->a]++;
    user[nd->a] = v;
    if (sx_op_info[nd->op].arity == 2) {
      uses[nd->b]++;
      user[nd->b] = v;
    }
  }
  /* Fusion: a MUL used once, by an ADD or SUB, becomes part of that instruction. slot[] marks
   * it: SX_NONE - 1 = "fused into its user" (it gets no slot of its own); one operand per user.
   * The 24-bit c field bounds the slots, hence the size check. */
  const uint32_t FUSED = SX_NONE - 1;
  memset(slot, 0xff, (size_t)nn * sizeof *slot);
  if (norder < (1L << 24) - 1)
    for (long t = 0; t < norder; t++) {
      uint32_t m = order[t];
      if (g->node[m].op != SX_OP_MUL || uses[m] != 1 || ohead[m] != SX_NONE) continue;
      uint32_t v = user[m], uop = g->node[v].op;
      if (uop != SX_OP_ADD && uop != SX_OP_SUB) continue;
      if (g->node[v].a == g->node[v].b) continue;
      uint32_t other = g->node[v].a == m ? g->node[v].b : g->node[v].a;
      if (slot[other] == FUSED) continue; /* the user already fuses its other operand */
      slot[m] = FUSED;
    }
  f->ntape = (uint32_t)norder + nout_tot;
  f->tape = arena_alloc(&f->arena, ((size_t)f->ntape + 1) * sizeof *f->tape);
  freest = hl_malloc(((size_t)norder + 1) * sizeof *freest);
  if (!f->tape || !freest) goto oom2;
  uint32_t nfree = 0, nw = 0, pc = 0, nops = 0;
  for (long t = 0; t < norder; t++) {
    uint32_t v = order[t];
    const SxNode *nd = &g->node[v];
    if (slot[v] == FUSED) continue; /* emitted with its user */
    SxInstr *I = &f->tape[pc++];
    I->op = nd->op;
    I->c = 0;
    int fa = nd->op == SX_OP_ADD || nd->op == SX_OP_SUB ? (slot[nd->a] == FUSED ? 1 : slot[nd->b] == FUSED ? 2 : 0) : 0;
    if (fa) {
      /* a*b + o, a*b - o or o - a*b from the fused MUL m and the other operand o */
      uint32_t m = fa == 1 ? nd->a : nd->b, o = fa == 1 ? nd->b : nd->a;
      const SxNode *mn = &g->node[m];
      I->op = nd->op == SX_OP_ADD ? SX_OP_MULADD : fa == 1 ? SX_OP_MULSUB : SX_OP_SUBMUL;
      I->u.i.a = slot[mn->a];
      I->u.i.b = slot[mn->b];
      I->c = slot[o];
      if (--uses[mn->a] == 0) freest[nfree++] = slot[mn->a];
      if (--uses[mn->b] == 0) freest[nfree++] = slot[mn->b];
      if (--uses[o] == 0) freest[nfree++] = slot[o];
      nops++;
    } else if (nd->op == SX_OP_CONST) {
      I->u.c = sx_node_const(nd);
    } else if (nd->op == SX_OP_SYM) {
      I->op = SX_OP_INPUT;
      I->u.i.a = inpos[v] >> 24;
      I->u.i.b = inpos[v] & 0xffffff;
    } else {
      /* operands die here: release their slots first so the result may reuse one */
      I->u.i.a = slot[nd->a];
      I->u.i.b = slot[nd->b];
      if (--uses[nd->a] == 0) freest[nfree++] = slot[nd->a];
      if (sx_op_info[nd->op].arity == 2 && --uses[nd->b] == 0) freest[nfree++] = slot[nd->b];
      nops++;
    }
    uint32_t s = nfree ? freest[--nfree] : nw++;
    slot[v] = s;
    I->res = s;
    for (uint32_t o = ohead[v]; o != SX_NONE; o = onext[o]) {
      SxInstr *O = &f->tape[pc++];
      O->op = SX_OP_OUTPUT;
      O->res = oflat[2 * o];
      O->u.i.a = s;
      O->u.i.b = oflat[2 * o + 1];
      if (--uses[v] == 0) freest[nfree++] = s;
    }
  }
  f->ntape = pc;
  f->nw = nw;
  f->nops = nops;
  hash_tape(f);
  ok = 1;
  goto done;
oom2:
  hl_error(err, HL_ERR_NOMEM, "sx_func_new '%s': out of memory compiling the tape", f->name);
fail:
done: /* one exit: the workspace is freed on success and failure alike */
  hl_free(user);
  hl_free(inpos);
  hl_free(uses);
  hl_free(slot);
  hl_free(ohead);
  hl_free(onext);
  hl_free(oflat);
  hl_free(roots);
  hl_free(freest);
  hl_free(order);
  return ok ? f : sx_func_free(f);
oom:
  hl_error(err, HL_ERR_NOMEM, "sx_func_new: out of memory");
  return sx_func_free(f);
}

/* ---- queries ------------------------------------------------------------------------------- */
const char *sx_func_name(const SxFunc *f) { return f->name; }
int sx_func_n_in(const SxFunc *f) { return f->n_in; }
int sx_func_n_out(const SxFunc *f) { return f->n_out; }
uint32_t sx_func_in_size(const SxFunc *f, int i) { return i >= 0 && i < f->n_in ? f->in_size[i] : 0; }
uint32_t sx_func_out_size(const SxFunc *f, int i) { return i >= 0 && i < f->n_out ? f->out_size[i] : 0; }
const char *sx_func_in_name(const SxFunc *f, int i) { return i >= 0 && i < f->n_in ? f->in_name[i] : NULL; }
const char *sx_func_out_name(const SxFunc *f, int i) { return i >= 0 && i < f->n_out ? f->out_name[i] : NULL; }
int sx_func_in_index(const SxFunc *f, const char *name) {
  for (int i = 0; i < f->n_in; i++)
    if (name && !strcmp(f->in_name[i], name)) return i;
  return -1;
}
int sx_func_out_index(const SxFunc *f, const char *name) {
  for (int i = 0; i < f->n_out; i++)
    if (name && !strcmp(f->out_name[i], name)) return i;
  return -1;
}
const SxCsc *sx_func_out_sparsity(const SxFunc *f, int i) {
  return i >= 0 && i < f->n_out ? f->out_sp[i] : NULL;
}
uint32_t sx_func_n_instr(const SxFunc *f) { return f->nops; }
uint64_t sx_func_hash(const SxFunc *f) { return f->hash; }
/* nw slots, then room for the per-point pointer arrays of batch evaluation */
size_t sx_func_work(const SxFunc *f) { return (size_t)f->nw + (size_t)f->n_in + (size_t)f->n_out + 1; }

/* ---- the tape VM: one loop, one switch ------------------------------------------------------
 * With GCC or Clang the same loop dispatches through a table of label addresses instead of the
 * switch: each handler then ends in its own indirect jump, which the branch predictor learns per
 * op, 10-25% faster on the chain benchmark (docs/PERFORMANCE.md). Both are generated from
 * SX_OP_LIST, so they cannot disagree; -DSX_VM_SWITCH selects the portable switch. */
#if defined(__GNUC__) && !defined(SX_VM_SWITCH)
void sx_func_eval_vm(const SxFunc *f, const double *const *in, double *const *out, double *w) {
  static const void *const lab[SX_OP_NTAPE] = {
      [SX_OP_CONST] = &&L_CONST, [SX_OP_SYM] = &&L_END, [SX_OP_INPUT] = &&L_INPUT, [SX_OP_OUTPUT] = &&L_OUTPUT,
      [SX_OP_MULADD] = &&L_MULADD, [SX_OP_MULSUB] = &&L_MULSUB, [SX_OP_SUBMUL] = &&L_SUBMUL,
#define SX_VM_LAB(nm, ar, ex, d1a, d1b, d2aa, d2ab, d2bb, comm) [SX_OP_##nm] = &&L_##nm,
      SX_OP_LIST(SX_VM_LAB)
#undef SX_VM_LAB
  };
  const SxInstr *I = f->tape, *end = f->tape + f->ntape;
#define NEXT                 \
  do {                       \
    if (++I == end) return;  \
    goto *lab[I->op];        \
  } while (0)
  if (I == end) return;
  goto *lab[I->op];
L_CONST:
  w[I->res] = I->u.c;
  NEXT;
L_INPUT : {
  const double *p = in ? in[I->u.i.a] : NULL;
  w[I->res] = p ? p[I->u.i.b] : 0.0;
  NEXT;
}
L_OUTPUT : {
  double *p = out ? out[I->res] : NULL;
  if (p) p[I->u.i.b] = w[I->u.i.a];
  NEXT;
}
L_MULADD:
  w[I->res] = w[I->u.i.a] * w[I->u.i.b] + w[I->c];
  NEXT;
L_MULSUB:
  w[I->res] = w[I->u.i.a] * w[I->u.i.b] - w[I->c];
  NEXT;
L_SUBMUL:
  w[I->res] = w[I->c] - w[I->u.i.a] * w[I->u.i.b];
  NEXT;
#define SX_VM_G(nm, ar, ex, d1a, d1b, d2aa, d2ab, d2bb, comm) \
  L_##nm : {                                                  \
    double a = w[I->u.i.a], b = w[I->u.i.b];                  \
    (void)b;                                                  \
    w[I->res] = ex;                                           \
    NEXT;                                                     \
  }
  SX_OP_LIST(SX_VM_G)
#undef SX_VM_G
#undef NEXT
L_END:
  return;
}
#else
void sx_func_eval_vm(const SxFunc *f, const double *const *in, double *const *out, double *w) {
  const SxInstr *I = f->tape, *end = f->tape + f->ntape;
  for (; I != end; I++) {
    switch (I->op) {
    case SX_OP_CONST:
      w[I->res] = I->u.c;
      break;
    case SX_OP_SYM:
      break; /* never on a tape */
    case SX_OP_INPUT: {
      const double *p = in ? in[I->u.i.a] : NULL;
      w[I->res] = p ? p[I->u.i.b] : 0.0;
      break;
    }
    case SX_OP_OUTPUT: {
      double *p = out ? out[I->res] : NULL;
      if (p) p[I->u.i.b] = w[I->u.i.a];
      break;
    }
    case SX_OP_MULADD:
      w[I->res] = w[I->u.i.a] * w[I->u.i.b] + w[I->c];
      break;
    case SX_OP_MULSUB:
      w[I->res] = w[I->u.i.a] * w[I->u.i.b] - w[I->c];
      break;
    case SX_OP_SUBMUL:
      w[I->res] = w[I->c] - w[I->u.i.a] * w[I->u.i.b];
      break;
#define SX_VM_CASE(nm, ar, ex, d1a, d1b, d2aa, d2ab, d2bb, comm) \
  case SX_OP_##nm: {                                            \
    double a = w[I->u.i.a], b = w[I->u.i.b];                    \
    (void)b;                                                    \
    w[I->res] = ex;                                             \
    break;                                                      \
  }
      SX_OP_LIST(SX_VM_CASE)
#undef SX_VM_CASE
    }
  }
}

#endif

void sx_func_eval(const SxFunc *f, const double *const *in, double *const *out, double *w) {
  if (f->gen)
    f->gen(in, out, w);
  else
    sx_func_eval_vm(f, in, out, w);
}

/* ---- batches --------------------------------------------------------------------------------- */
typedef struct {
  const SxFunc *f;
  uint32_t p0, p1;
  const double *const *in;
  const size_t *in_stride;
  double *const *out;
  const size_t *out_stride;
  double *w;
} BatchJob;

static void run_points(const BatchJob *j) {
  const SxFunc *f = j->f;
  double *w = j->w;
  /* pointer arrays live after the nw slots (sx_func_work reserves them) */
  const double **pin = (const double **)(void *)(w + f->nw);
  double **pout = (double **)(void *)(w + f->nw + f->n_in);
  for (uint32_t p = j->p0; p < j->p1; p++) {
    for (int i = 0; i < f->n_in; i++) {
      size_t st = j->in_stride ? j->in_stride[i] : f->in_size[i];
      pin[i] = j->in && j->in[i] ? j->in[i] + (size_t)p * st : NULL;
    }
    for (int i = 0; i < f->n_out; i++) {
      size_t st = j->out_stride ? j->out_stride[i] : f->out_size[i];
      pout[i] = j->out && j->out[i] ? j->out[i] + (size_t)p * st : NULL;
    }
    sx_func_eval(f, (const double *const *)pin, (double *const *)pout, w);
  }
}

static void *batch_thread(void *arg) {
  run_points(arg);
  return NULL;
}

enum { SX_MAX_THREADS = 64 };

int sx_func_eval_batch(const SxFunc *f, uint32_t npts, const double *const *in,
                       const size_t *in_stride, double *const *out, const size_t *out_stride,
                       int nthreads, double *w) {
  if (nthreads > SX_MAX_THREADS) nthreads = SX_MAX_THREADS;
  if (nthreads > (int)npts) nthreads = (int)npts;
  if (nthreads <= 1) {
    BatchJob j = {f, 0, npts, in, in_stride, out, out_stride, w};
    run_points(&j);
    return HL_OK;
  }
  BatchJob jobs[SX_MAX_THREADS];
  pthread_t tid[SX_MAX_THREADS];
  int started[SX_MAX_THREADS] = {0}, status = HL_OK;
  size_t wsz = sx_func_work(f);
  for (int t = 0; t < nthreads; t++) {
    BatchJob j = {f, (uint32_t)((uint64_t)npts * t / nthreads), (uint32_t)((uint64_t)npts * (t + 1) / nthreads),
                  in, in_stride, out, out_stride, w + (size_t)t * wsz};
    jobs[t] = j;
  }
  for (int t = 1; t < nthreads; t++)
    started[t] = pthread_create(&tid[t], NULL, batch_thread, &jobs[t]) == 0;
  run_points(&jobs[0]);
  for (int t = 1; t < nthreads; t++) {
    if (started[t])
      pthread_join(tid[t], NULL);
    else {
      run_points(&jobs[t]); /* could not start a thread: do its share here */
      status = HL_ERR_LIMIT;
    }
  }
  return status;
}

/* ---- symbolic calls: replay the tape into a graph ------------------------------------------- */
int sx_func_call(const SxFunc *f, SxGraph *g, const Sx *const *in, Sx *const *out) {
  if (!g || g->status) return g ? g->status : HL_ERR_INPUT;
  for (int i = 0; i < f->n_in; i++)
    for (uint32_t k = 0; k < f->in_size[i]; k++)
      if (!in || !in[i] || !sx_valid(in[i][k]) || in[i][k].g != g) {
        sx_graph_fail(g, HL_ERR_GRAPH, "sx_func_call: an input is invalid or from another graph");
        return HL_ERR_GRAPH;
      }
  uint32_t *s = hl_malloc(((size_t)f->nw + 1) * sizeof *s);
  if (!s) {
    sx_graph_fail(g, HL_ERR_NOMEM, "sx_func_call: out of memory");
    return HL_ERR_NOMEM;
  }
  for (uint32_t k = 0; k < f->ntape && !g->status; k++) {
    const SxInstr *I = &f->tape[k];
    switch (I->op) {
    case SX_OP_CONST:
      s[I->res] = sx_num(g, I->u.c).id;
      break;
    case SX_OP_INPUT:
      s[I->res] = in[I->u.i.a][I->u.i.b].id;
      break;
    case SX_OP_OUTPUT:
      if (out && out[I->res]) out[I->res][I->u.i.b] = sx_mk(g, s[I->u.i.a]);
      break;
    case SX_OP_MULADD:
    case SX_OP_MULSUB:
    case SX_OP_SUBMUL: {
      uint32_t m = sx_node(g, SX_OP_MUL, s[I->u.i.a], s[I->u.i.b]).id, c = s[I->c];
      s[I->res] = I->op == SX_OP_MULADD   ? sx_node(g, SX_OP_ADD, m, c).id
                  : I->op == SX_OP_MULSUB ? sx_node(g, SX_OP_SUB, m, c).id
                                          : sx_node(g, SX_OP_SUB, c, m).id;
      break;
    }
    default:
      s[I->res] = sx_node(g, I->op, s[I->u.i.a], s[I->u.i.b]).id;
      break;
    }
  }
  hl_free(s);
  return g->status;
}

SxGraph *sx_func_expand(const SxFunc *f, Arena *ar, Sx ***in_sx, Sx ***out_sx, HlError *err) {
  SxGraph *g = sx_graph_new();
  Sx **xi = arena_calloc(ar, (size_t)f->n_in + 1, sizeof *xi);
  Sx **xo = arena_calloc(ar, (size_t)f->n_out + 1, sizeof *xo);
  if (!g || !xi || !xo) goto oom;
  for (int i = 0; i < f->n_in; i++) {
    xi[i] = arena_calloc(ar, (size_t)f->in_size[i] + 1, sizeof **xi);
    if (!xi[i]) goto oom;
    sx_sym_vec(g, f->in_name[i], f->in_size[i], xi[i]);
  }
  for (int i = 0; i < f->n_out; i++) {
    xo[i] = arena_calloc(ar, (size_t)f->out_size[i] + 1, sizeof **xo);
    if (!xo[i]) goto oom;
  }
  if (sx_func_call(f, g, (const Sx *const *)xi, xo)) goto oom;
  *in_sx = xi;
  *out_sx = xo;
  return g;
oom:
  hl_error(err, HL_ERR_NOMEM, "%s: out of memory expanding the function into a graph", f->name);
  sx_graph_free(g);
  return NULL;
}
