/* nlp.c: NLP assembled from blocks of local functions; global sparse patterns and evaluation. */
#include "hypoload/nlp.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "hypoload/arena.h"
#include "nlp_impl.h"

typedef struct {
  NlpFn fn;
  int *out_row;      /* n_out */
  double *out_scale; /* n_out */
  char *name;
  int has_obj, has_con;
  /* instances */
  int n_inst, cap_inst;
  int *row0, *node;      /* n_inst */
  double *weight;        /* n_inst */
  double *b;             /* n_inst * n_in */
  int *ptr;              /* n_inst * (n_in+1), absolute offsets into var/coef */
  int *var;              /* nterms */
  double *coef;
  int nterms, cap_terms;
  /* scatter maps (built by finalize), entries in traversal order per instance */
  int *jm_start;         /* n_inst+1 into jm_* */
  int *jm_e, *jm_dst;    /* local nnz index, global jac index */
  double *jm_coef;
  int *gm_start;         /* n_inst+1 into gm_* (objective gradient) */
  int *gm_e, *gm_dst;
  double *gm_coef;
  int *hm_start;         /* n_inst+1 into hm_* */
  int *hm_e, *hm_dst;
  double *hm_coef;
} Block;

struct NlpProblem {
  int n, m;
  double *zl, *zu, *gl, *gu;
  Block *blk;
  int n_blk, cap_blk;
  int finalized;
  int jac_nnz, hess_nnz, has_hess;
  int *jac_row, *jac_col, *hess_row, *hess_col;
  int *row_blk, *row_inst, *row_out; /* m: first producer of each row */
  char **var_name;                   /* n or NULL */
  /* workspace sized at finalize */
  double *w, *out, *lv, *jv, *hv;
  double eval_s, eval_cpu_s;
  int sx_nx;                         /* nlp_from_sx: number of x inputs before the parameters */
  void **owned;                      /* nlp_own */
  void (**owned_free)(void *);
  int n_owned;
};

#define NLP_STATUS_NAME(name, code, msg) case code: return #name;
const char *nlp_status_name(int status) {
  switch (status) { NLP_STATUS_LIST(NLP_STATUS_NAME) }
  return "NLP_UNKNOWN";
}
#undef NLP_STATUS_NAME
#define NLP_STATUS_MSG(name, code, msg) case code: return msg;
const char *nlp_status_message(int status) {
  switch (status) { NLP_STATUS_LIST(NLP_STATUS_MSG) }
  return "unknown status";
}
#undef NLP_STATUS_MSG

double nlp_cpu_now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

double nlp_now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Grows *p (element size sz) so that it holds at least need elements. */
static int grow(void *p, int *cap, int need, size_t sz) {
  if (need <= *cap) return 0;
  int nc = *cap ? *cap : 8;
  while (nc < need) {
    if (nc > INT32_MAX / 2) return HL_ERR_LIMIT;
    nc *= 2;
  }
  void *q = hl_realloc(*(void **)p, (size_t)nc * sz);
  if (!q) return HL_ERR_NOMEM;
  *(void **)p = q;
  *cap = nc;
  return 0;
}

NlpProblem *nlp_new(int n, int m) {
  if (n < 0 || m < 0) return NULL;
  NlpProblem *P = hl_calloc(1, sizeof *P);
  if (!P) return NULL;
  P->n = n;
  P->m = m;
  P->zl = hl_malloc(sizeof(double) * (size_t)(n + 1));
  P->zu = hl_malloc(sizeof(double) * (size_t)(n + 1));
  P->gl = hl_calloc((size_t)m + 1, sizeof(double));
  P->gu = hl_calloc((size_t)m + 1, sizeof(double));
  if (!P->zl || !P->zu || !P->gl || !P->gu) return nlp_free(P);
  for (int i = 0; i < n; i++) {
    P->zl[i] = -NLP_INF;
    P->zu[i] = NLP_INF;
  }
  return P;
}

static void block_free(Block *B) {
  void *ptrs[] = {B->out_row, B->out_scale, B->name, B->row0, B->node, B->weight, B->b,
                  B->ptr, B->var, B->coef, B->jm_start, B->jm_e, B->jm_dst, B->jm_coef,
                  B->gm_start, B->gm_e, B->gm_dst, B->gm_coef, B->hm_start, B->hm_e,
                  B->hm_dst, B->hm_coef};
  for (size_t i = 0; i < sizeof ptrs / sizeof ptrs[0]; i++) hl_free(ptrs[i]);
}

int nlp_own(NlpProblem *P, void *obj, void (*fn)(void *)) {
  void **o = hl_realloc(P->owned, sizeof(void *) * (size_t)(P->n_owned + 1));
  if (!o) return HL_ERR_NOMEM;
  P->owned = o;
  void (**f)(void *) = hl_realloc(P->owned_free, sizeof(*f) * (size_t)(P->n_owned + 1));
  if (!f) return HL_ERR_NOMEM;
  P->owned_free = f;
  P->owned[P->n_owned] = obj;
  P->owned_free[P->n_owned++] = fn;
  return 0;
}

int nlp_set_param(NlpProblem *P, int j, double value) {
  if (P->n_blk < 1 || j < 0) return HL_ERR_INPUT;
  return nlp_set_instance_const(P, 0, 0, P->sx_nx + j, value);
}

void nlp_set_sx_nx(NlpProblem *P, int nx) { P->sx_nx = nx; }

NlpProblem *nlp_free(NlpProblem *P) {
  if (!P) return NULL;
  for (int i = P->n_owned - 1; i >= 0; i--) P->owned_free[i](P->owned[i]);
  hl_free(P->owned);
  hl_free(P->owned_free);
  for (int b = 0; b < P->n_blk; b++) block_free(&P->blk[b]);
  if (P->var_name)
    for (int i = 0; i < P->n; i++) hl_free(P->var_name[i]);
  void *ptrs[] = {P->zl, P->zu, P->gl, P->gu, P->blk, P->jac_row, P->jac_col, P->hess_row,
                  P->hess_col, P->row_blk, P->row_inst, P->row_out, P->var_name, P->w,
                  P->out, P->lv, P->jv, P->hv};
  for (size_t i = 0; i < sizeof ptrs / sizeof ptrs[0]; i++) hl_free(ptrs[i]);
  hl_free(P);
  return NULL;
}

int nlp_n(const NlpProblem *P) { return P->n; }
int nlp_m(const NlpProblem *P) { return P->m; }
double *nlp_zl(NlpProblem *P) { return P->zl; }
double *nlp_zu(NlpProblem *P) { return P->zu; }
double *nlp_gl(NlpProblem *P) { return P->gl; }
double *nlp_gu(NlpProblem *P) { return P->gu; }

static char *dupstr(const char *s) {
  if (!s) s = "";
  size_t n = strlen(s);
  char *d = hl_malloc(n + 1);
  if (d) memcpy(d, s, n + 1);
  return d;
}

int nlp_set_var_name(NlpProblem *P, int i, const char *name) {
  if (i < 0 || i >= P->n) return HL_ERR_INPUT;
  if (!P->var_name) {
    P->var_name = hl_calloc((size_t)P->n + 1, sizeof(char *));
    if (!P->var_name) return HL_ERR_NOMEM;
  }
  hl_free(P->var_name[i]);
  P->var_name[i] = dupstr(name);
  return P->var_name[i] ? 0 : HL_ERR_NOMEM;
}

int nlp_add_block(NlpProblem *P, const NlpFn *fn, const int *out_row, const double *out_scale,
                  const char *name) {
  if (P->finalized || !fn || !out_row || fn->n_in < 0 || fn->n_out < 1 || !fn->eval ||
      (fn->jac_nnz > 0 && (!fn->jac || !fn->jac_row || !fn->jac_col)) ||
      (fn->hess_nnz > 0 && (!fn->hess_row || !fn->hess_col)) || fn->jac_nnz < 0 ||
      fn->hess_nnz < 0)
    return HL_ERR_INPUT;
  for (int e = 0; e < fn->jac_nnz; e++)
    if (fn->jac_row[e] < 0 || fn->jac_row[e] >= fn->n_out || fn->jac_col[e] < 0 ||
        fn->jac_col[e] >= fn->n_in)
      return HL_ERR_INPUT;
  for (int e = 0; e < fn->hess_nnz; e++)
    if (fn->hess_col[e] < 0 || fn->hess_row[e] < fn->hess_col[e] || fn->hess_row[e] >= fn->n_in)
      return HL_ERR_INPUT;
  int rc;
  if ((rc = grow(&P->blk, &P->cap_blk, P->n_blk + 1, sizeof(Block))) != 0) return rc;
  Block *B = &P->blk[P->n_blk];
  memset(B, 0, sizeof *B);
  B->fn = *fn;
  B->out_row = hl_malloc(sizeof(int) * (size_t)fn->n_out);
  B->out_scale = hl_malloc(sizeof(double) * (size_t)fn->n_out);
  B->name = dupstr(name ? name : "block");
  if (!B->out_row || !B->out_scale || !B->name) {
    block_free(B);
    return HL_ERR_NOMEM;
  }
  for (int i = 0; i < fn->n_out; i++) {
    B->out_row[i] = out_row[i];
    B->out_scale[i] = out_scale ? out_scale[i] : 1.0;
    if (out_row[i] == NLP_ROW_OBJ) B->has_obj = 1;
    else if (out_row[i] >= 0) B->has_con = 1;
    else if (out_row[i] != NLP_ROW_NONE) {
      block_free(B);
      return HL_ERR_INPUT;
    }
  }
  return P->n_blk++;
}

int nlp_add_instance(NlpProblem *P, int block, int row0, double weight, const NlpInMap *map,
                     int node) {
  if (P->finalized || block < 0 || block >= P->n_blk || !map) return HL_ERR_INPUT;
  Block *B = &P->blk[block];
  int n_in = B->fn.n_in;
  int k = B->n_inst;
  int nt = map->ptr ? map->ptr[n_in] : 0;
  if (map->ptr) {
    if (map->ptr[0] != 0 || (nt > 0 && (!map->var || !map->coef))) return HL_ERR_INPUT;
    for (int c = 0; c < n_in; c++)
      if (map->ptr[c + 1] < map->ptr[c]) return HL_ERR_INPUT;
  }
  if (k + 1 > B->cap_inst) {
    int nc = B->cap_inst ? 2 * B->cap_inst : 8;
    if (nc > INT32_MAX / (n_in + 2)) return HL_ERR_LIMIT;
    int *r0 = hl_realloc(B->row0, sizeof(int) * (size_t)nc);
    if (!r0) return HL_ERR_NOMEM;
    B->row0 = r0;
    int *nd = hl_realloc(B->node, sizeof(int) * (size_t)nc);
    if (!nd) return HL_ERR_NOMEM;
    B->node = nd;
    double *wt = hl_realloc(B->weight, sizeof(double) * (size_t)nc);
    if (!wt) return HL_ERR_NOMEM;
    B->weight = wt;
    double *bb = hl_realloc(B->b, sizeof(double) * (size_t)nc * (size_t)(n_in + 1));
    if (!bb) return HL_ERR_NOMEM;
    B->b = bb;
    int *pp = hl_realloc(B->ptr, sizeof(int) * (size_t)nc * (size_t)(n_in + 1));
    if (!pp) return HL_ERR_NOMEM;
    B->ptr = pp;
    B->cap_inst = nc;
  }
  int ct = B->cap_terms, rc;
  if ((rc = grow(&B->var, &ct, B->nterms + nt, sizeof(int))) != 0) return rc;
  ct = B->cap_terms;
  if ((rc = grow(&B->coef, &ct, B->nterms + nt, sizeof(double))) != 0) return rc;
  B->cap_terms = ct;
  B->row0[k] = row0;
  B->node[k] = node;
  B->weight[k] = weight;
  int *ptr = B->ptr + (size_t)k * (n_in + 1);
  for (int c = 0; c < n_in; c++) {
    B->b[(size_t)k * n_in + c] = map->b ? map->b[c] : 0.0;
    ptr[c] = B->nterms + (map->ptr ? map->ptr[c] : 0);
  }
  ptr[n_in] = B->nterms + nt;
  for (int a = 0; a < nt; a++) {
    B->var[B->nterms + a] = map->var[a];
    B->coef[B->nterms + a] = map->coef[a];
  }
  B->nterms += nt;
  B->n_inst++;
  return 0;
}

int nlp_set_instance_const(NlpProblem *P, int block, int instance, int c, double b) {
  if (block < 0 || block >= P->n_blk) return HL_ERR_INPUT;
  Block *B = &P->blk[block];
  if (instance < 0 || instance >= B->n_inst || c < 0 || c >= B->fn.n_in) return HL_ERR_INPUT;
  B->b[(size_t)instance * B->fn.n_in + c] = b;
  return 0;
}

/* ---- finalize: global patterns from the local ones -------------------------------------- */

typedef struct {
  uint64_t key;
  int idx; /* position in the entry list */
} KeyIdx;

static int cmp_key(const void *a, const void *b) {
  const KeyIdx *x = a, *y = b;
  if (x->key != y->key) return x->key < y->key ? -1 : 1;
  return x->idx < y->idx ? -1 : x->idx > y->idx;
}

/* Entry lists while building: one array each, in traversal order. */
typedef struct {
  int *e, *dst;
  double *coef;
  uint64_t *key;
  int n, cap;
} EntryList;

static int entry_push(EntryList *L, int e, uint64_t key, double coef) {
  if (L->n == L->cap) {
    int nc = L->cap ? 2 * L->cap : 1024;
    if (L->cap > INT32_MAX / 2) return HL_ERR_LIMIT;
    int *ne = hl_realloc(L->e, sizeof(int) * (size_t)nc);
    if (!ne) return HL_ERR_NOMEM;
    L->e = ne;
    double *ncf = hl_realloc(L->coef, sizeof(double) * (size_t)nc);
    if (!ncf) return HL_ERR_NOMEM;
    L->coef = ncf;
    uint64_t *nk = hl_realloc(L->key, sizeof(uint64_t) * (size_t)nc);
    if (!nk) return HL_ERR_NOMEM;
    L->key = nk;
    L->cap = nc;
  }
  L->e[L->n] = e;
  L->coef[L->n] = coef;
  L->key[L->n] = key;
  L->n++;
  return 0;
}

static void entry_free(EntryList *L) {
  hl_free(L->e);
  hl_free(L->dst);
  hl_free(L->coef);
  hl_free(L->key);
}

/* Numbers the distinct keys of L in sorted order (L->dst), returns the count or HL_ERR_NOMEM,
 * and fills (*rows, *cols) = key / stride, key % stride for each distinct key. */
static int number_keys(EntryList *L, uint64_t stride, int **rows, int **cols) {
  KeyIdx *ki = hl_malloc(sizeof(KeyIdx) * (size_t)(L->n + 1));
  L->dst = hl_malloc(sizeof(int) * (size_t)(L->n + 1));
  if (!ki || !L->dst) {
    hl_free(ki);
    return HL_ERR_NOMEM;
  }
  for (int i = 0; i < L->n; i++) {
    ki[i].key = L->key[i];
    ki[i].idx = i;
  }
  qsort(ki, (size_t)L->n, sizeof(KeyIdx), cmp_key);
  int nd = 0;
  for (int i = 0; i < L->n; i++) {
    if (i == 0 || ki[i].key != ki[i - 1].key) nd++;
    L->dst[ki[i].idx] = nd - 1;
  }
  *rows = hl_malloc(sizeof(int) * (size_t)(nd + 1));
  *cols = hl_malloc(sizeof(int) * (size_t)(nd + 1));
  if (!*rows || !*cols) {
    hl_free(ki);
    return HL_ERR_NOMEM;
  }
  nd = 0;
  for (int i = 0; i < L->n; i++)
    if (i == 0 || ki[i].key != ki[i - 1].key) {
      (*rows)[nd] = (int)(ki[i].key / stride);
      (*cols)[nd] = (int)(ki[i].key % stride);
      nd++;
    }
  hl_free(ki);
  return nd;
}

/* Moves the entries [from, L->n) of list L into the block's map arrays (e, dst, coef). */
static int take_map(EntryList *L, int **e, int **dst, double **coef) {
  size_t n = (size_t)L->n + 1;
  *e = hl_malloc(sizeof(int) * n);
  *dst = hl_malloc(sizeof(int) * n);
  *coef = hl_malloc(sizeof(double) * n);
  if (!*e || !*dst || !*coef) return HL_ERR_NOMEM;
  return 0;
}

/* Frees what a failed nlp_finalize may have left, so that it can run again. */
static void unfinalize(NlpProblem *P) {
  void **pp[] = {(void **)&P->jac_row, (void **)&P->jac_col, (void **)&P->hess_row,
                 (void **)&P->hess_col, (void **)&P->row_blk, (void **)&P->row_inst,
                 (void **)&P->row_out, (void **)&P->w, (void **)&P->out, (void **)&P->lv,
                 (void **)&P->jv, (void **)&P->hv};
  for (size_t i = 0; i < sizeof pp / sizeof pp[0]; i++) {
    hl_free(*pp[i]);
    *pp[i] = NULL;
  }
  for (int b = 0; b < P->n_blk; b++) {
    Block *B = &P->blk[b];
    void **bp[] = {(void **)&B->jm_start, (void **)&B->jm_e, (void **)&B->jm_dst,
                   (void **)&B->jm_coef, (void **)&B->gm_start, (void **)&B->gm_e,
                   (void **)&B->gm_dst, (void **)&B->gm_coef, (void **)&B->hm_start,
                   (void **)&B->hm_e, (void **)&B->hm_dst, (void **)&B->hm_coef};
    for (size_t i = 0; i < sizeof bp / sizeof bp[0]; i++) {
      hl_free(*bp[i]);
      *bp[i] = NULL;
    }
  }
}

int nlp_finalize(NlpProblem *P, HlError *err) {
  if (P->finalized) return 0;
  unfinalize(P);
  int rc = HL_ERR_INTERNAL;
  int max_in = 1, max_out = 1, max_jac = 1, max_hess = 1;
  EntryList J = {0}, G = {0}, H = {0};
  /* per-block offsets into the shared lists */
  int nb = P->n_blk;
  int *jst = NULL, *gst = NULL, *hst = NULL;
  size_t tot_inst = 0;
  for (int b = 0; b < nb; b++) tot_inst += (size_t)P->blk[b].n_inst + 1;
  jst = hl_malloc(sizeof(int) * (tot_inst + 1));
  gst = hl_malloc(sizeof(int) * (tot_inst + 1));
  hst = hl_malloc(sizeof(int) * (tot_inst + 1));
  P->row_blk = hl_malloc(sizeof(int) * ((size_t)P->m + 1));
  P->row_inst = hl_malloc(sizeof(int) * ((size_t)P->m + 1));
  P->row_out = hl_malloc(sizeof(int) * ((size_t)P->m + 1));
  if (!jst || !gst || !hst || !P->row_blk || !P->row_inst || !P->row_out) {
    rc = hl_error(err, HL_ERR_NOMEM, "nlp: out of memory building the problem");
    goto done;
  }
  for (int r = 0; r < P->m; r++) P->row_blk[r] = -1;
  P->has_hess = 1;
  uint64_t n = (uint64_t)(P->n > 0 ? P->n : 1);
  size_t pos = 0;
  for (int b = 0; b < nb; b++) {
    Block *B = &P->blk[b];
    const NlpFn *f = &B->fn;
    if (f->n_in > max_in) max_in = f->n_in;
    if (f->n_out > max_out) max_out = f->n_out;
    if (f->jac_nnz > max_jac) max_jac = f->jac_nnz;
    if (f->hess_nnz > max_hess) max_hess = f->hess_nnz;
    if (!f->hess && f->hess_nnz > 0) P->has_hess = 0;
    for (int k = 0; k < B->n_inst; k++, pos++) {
      const int *ptr = B->ptr + (size_t)k * (f->n_in + 1);
      for (int a = ptr[0]; a < ptr[f->n_in]; a++)
        if (B->var[a] < 0 || B->var[a] >= P->n) {
          rc = hl_error(err, HL_ERR_INPUT,
                        "nlp: block '%s' instance %d refers to variable %d (the problem has %d)",
                        B->name, k, B->var[a], P->n);
          goto done;
        }
      for (int i = 0; i < f->n_out; i++) {
        if (B->out_row[i] < 0) continue;
        int r = B->row0[k] + B->out_row[i];
        if (r < 0 || r >= P->m) {
          rc = hl_error(err, HL_ERR_INPUT,
                        "nlp: block '%s' instance %d output %d goes to row %d (the problem has %d)",
                        B->name, k, i, r, P->m);
          goto done;
        }
        if (P->row_blk[r] < 0) {
          P->row_blk[r] = b;
          P->row_inst[r] = k;
          P->row_out[r] = i;
        }
      }
      jst[pos] = J.n;
      gst[pos] = G.n;
      hst[pos] = H.n;
      for (int e = 0; e < f->jac_nnz; e++) {
        int i = f->jac_row[e], c = f->jac_col[e];
        int orow = B->out_row[i];
        if (orow == NLP_ROW_NONE) continue;
        for (int a = ptr[c]; a < ptr[c + 1]; a++) {
          double cf = B->coef[a] * B->out_scale[i];
          if (orow == NLP_ROW_OBJ) {
            if (entry_push(&G, e, (uint64_t)B->var[a], cf * B->weight[k])) goto oom;
          } else {
            uint64_t R = (uint64_t)(B->row0[k] + orow);
            if (entry_push(&J, e, R * n + (uint64_t)B->var[a], cf)) goto oom;
          }
        }
      }
      for (int e = 0; e < f->hess_nnz; e++) {
        int c1 = f->hess_row[e], c2 = f->hess_col[e];
        for (int a1 = ptr[c1]; a1 < ptr[c1 + 1]; a1++)
          /* A diagonal local entry (c, c) expands into the symmetric a1 x a2 block: take each
           * unordered pair once. An off-diagonal one stands for (c1,c2) and (c2,c1): every
           * ordered pair lands in the lower triangle once, or twice on the diagonal. */
          for (int a2 = ptr[c2]; a2 < (c1 == c2 ? a1 + 1 : ptr[c2 + 1]); a2++) {
            int v1 = B->var[a1], v2 = B->var[a2];
            double cf = B->coef[a1] * B->coef[a2];
            if (v1 == v2 && (c1 != c2 || a1 != a2)) cf *= 2;
            uint64_t hi = (uint64_t)(v1 > v2 ? v1 : v2), lo = (uint64_t)(v1 > v2 ? v2 : v1);
            if (entry_push(&H, e, hi * n + lo, cf)) goto oom;
          }
      }
    }
    jst[pos] = J.n;
    gst[pos] = G.n;
    hst[pos] = H.n;
    pos++;
  }
  for (int r = 0; r < P->m; r++)
    if (P->row_blk[r] < 0) {
      rc = hl_error(err, HL_ERR_INPUT, "nlp: constraint row %d is produced by no block", r);
      goto done;
    }
  P->jac_nnz = number_keys(&J, n, &P->jac_row, &P->jac_col);
  P->hess_nnz = number_keys(&H, n, &P->hess_row, &P->hess_col);
  if (P->jac_nnz < 0 || P->hess_nnz < 0) goto oom;
  /* hand each block its slice of the entry lists */
  pos = 0;
  for (int b = 0; b < nb; b++) {
    Block *B = &P->blk[b];
    int ni = B->n_inst;
    B->jm_start = hl_malloc(sizeof(int) * (size_t)(ni + 1));
    B->gm_start = hl_malloc(sizeof(int) * (size_t)(ni + 1));
    B->hm_start = hl_malloc(sizeof(int) * (size_t)(ni + 1));
    if (!B->jm_start || !B->gm_start || !B->hm_start) goto oom;
    int j0 = jst[pos], g0 = gst[pos], h0 = hst[pos];
    for (int k = 0; k <= ni; k++) {
      B->jm_start[k] = jst[pos + k] - j0;
      B->gm_start[k] = gst[pos + k] - g0;
      B->hm_start[k] = hst[pos + k] - h0;
    }
    int nj = jst[pos + ni] - j0, ng = gst[pos + ni] - g0, nh = hst[pos + ni] - h0;
    EntryList tmp;
    tmp.n = nj;
    if (take_map(&tmp, &B->jm_e, &B->jm_dst, &B->jm_coef)) goto oom;
    for (int i = 0; i < nj; i++) {
      B->jm_e[i] = J.e[j0 + i];
      B->jm_dst[i] = J.dst[j0 + i];
      B->jm_coef[i] = J.coef[j0 + i];
    }
    tmp.n = ng;
    if (take_map(&tmp, &B->gm_e, &B->gm_dst, &B->gm_coef)) goto oom;
    for (int i = 0; i < ng; i++) {
      B->gm_e[i] = G.e[g0 + i];
      B->gm_dst[i] = (int)G.key[g0 + i];
      B->gm_coef[i] = G.coef[g0 + i];
    }
    tmp.n = nh;
    if (take_map(&tmp, &B->hm_e, &B->hm_dst, &B->hm_coef)) goto oom;
    for (int i = 0; i < nh; i++) {
      B->hm_e[i] = H.e[h0 + i];
      B->hm_dst[i] = H.dst[h0 + i];
      B->hm_coef[i] = H.coef[h0 + i];
    }
    pos += (size_t)ni + 1;
  }
  P->w = hl_malloc(sizeof(double) * (size_t)max_in);
  P->out = hl_malloc(sizeof(double) * (size_t)max_out);
  P->lv = hl_malloc(sizeof(double) * (size_t)max_out);
  P->jv = hl_malloc(sizeof(double) * (size_t)max_jac);
  P->hv = hl_malloc(sizeof(double) * (size_t)max_hess);
  if (!P->w || !P->out || !P->lv || !P->jv || !P->hv) goto oom;
  P->finalized = 1;
  rc = HL_OK;
  goto done;
oom:
  rc = hl_error(err, HL_ERR_NOMEM, "nlp: out of memory building the problem's sparsity");
done:
  entry_free(&J);
  entry_free(&G);
  entry_free(&H);
  hl_free(jst);
  hl_free(gst);
  hl_free(hst);
  return rc;
}

int nlp_jac_nnz(const NlpProblem *P) { return P->jac_nnz; }
int nlp_hess_nnz(const NlpProblem *P) { return P->hess_nnz; }
int nlp_has_hess(const NlpProblem *P) { return P->has_hess; }
void nlp_jac_pattern(const NlpProblem *P, const int **row, const int **col) {
  *row = P->jac_row;
  *col = P->jac_col;
}
void nlp_hess_pattern(const NlpProblem *P, const int **row, const int **col) {
  *row = P->hess_row;
  *col = P->hess_col;
}

/* ---- evaluation ------------------------------------------------------------------------- */

/* w = b + A z for instance k of block B. */
static void gather(const Block *B, int k, const double *z, double *w) {
  int n_in = B->fn.n_in;
  const double *b = B->b + (size_t)k * n_in;
  const int *ptr = B->ptr + (size_t)k * (n_in + 1);
  for (int c = 0; c < n_in; c++) {
    double s = b[c];
    for (int a = ptr[c]; a < ptr[c + 1]; a++) s += B->coef[a] * z[B->var[a]];
    w[c] = s;
  }
}

/* Maps a callback's return to the evaluation status: 1 recoverable, -1 fatal. */
static int cb_status(int rc) { return rc == 0 ? 0 : rc > 0 ? 1 : -1; }

static int eval_values(NlpProblem *P, const double *z, double *f, double *g) {
  if (f) *f = 0;
  if (g)
    for (int r = 0; r < P->m; r++) g[r] = 0;
  for (int b = 0; b < P->n_blk; b++) {
    Block *B = &P->blk[b];
    if (!((f && B->has_obj) || (g && B->has_con))) continue;
    for (int k = 0; k < B->n_inst; k++) {
      gather(B, k, z, P->w);
      int rc = cb_status(B->fn.eval(B->fn.ctx, P->w, P->out));
      if (rc) return rc;
      for (int i = 0; i < B->fn.n_out; i++) {
        int orow = B->out_row[i];
        double v = P->out[i] * B->out_scale[i];
        if (!isfinite(P->out[i])) return 1;
        if (orow == NLP_ROW_OBJ) {
          if (f) *f += B->weight[k] * v;
        } else if (orow >= 0 && g) {
          g[B->row0[k] + orow] += v;
        }
      }
    }
  }
  return 0;
}

int nlp_eval_f(NlpProblem *P, const double *z, double *f) {
  double t = nlp_now(), c = nlp_cpu_now();
  int rc = eval_values(P, z, f, NULL);
  P->eval_s += nlp_now() - t;
  P->eval_cpu_s += nlp_cpu_now() - c;
  return rc;
}

int nlp_eval_g(NlpProblem *P, const double *z, double *g) {
  double t = nlp_now(), c = nlp_cpu_now();
  int rc = eval_values(P, z, NULL, g);
  P->eval_s += nlp_now() - t;
  P->eval_cpu_s += nlp_cpu_now() - c;
  return rc;
}

int nlp_eval_grad(NlpProblem *P, const double *z, double *grad) {
  double t = nlp_now(), c0 = nlp_cpu_now();
  int rc = 0;
  for (int i = 0; i < P->n; i++) grad[i] = 0;
  for (int b = 0; b < P->n_blk && !rc; b++) {
    Block *B = &P->blk[b];
    if (!B->has_obj || !B->fn.jac_nnz) continue;
    for (int k = 0; k < B->n_inst; k++) {
      if (B->gm_start[k] == B->gm_start[k + 1]) continue;
      gather(B, k, z, P->w);
      rc = cb_status(B->fn.jac(B->fn.ctx, P->w, P->jv));
      if (rc) break;
      for (int a = B->gm_start[k]; a < B->gm_start[k + 1]; a++)
        grad[B->gm_dst[a]] += B->gm_coef[a] * P->jv[B->gm_e[a]];
    }
  }
  for (int i = 0; i < P->n && !rc; i++)
    if (!isfinite(grad[i])) rc = 1;
  P->eval_s += nlp_now() - t;
  P->eval_cpu_s += nlp_cpu_now() - c0;
  return rc;
}

int nlp_eval_jac(NlpProblem *P, const double *z, double *jac_val) {
  double t = nlp_now(), c0 = nlp_cpu_now();
  int rc = 0;
  for (int i = 0; i < P->jac_nnz; i++) jac_val[i] = 0;
  for (int b = 0; b < P->n_blk && !rc; b++) {
    Block *B = &P->blk[b];
    if (!B->has_con || !B->fn.jac_nnz) continue;
    for (int k = 0; k < B->n_inst; k++) {
      if (B->jm_start[k] == B->jm_start[k + 1]) continue;
      gather(B, k, z, P->w);
      rc = cb_status(B->fn.jac(B->fn.ctx, P->w, P->jv));
      if (rc) break;
      for (int a = B->jm_start[k]; a < B->jm_start[k + 1]; a++)
        jac_val[B->jm_dst[a]] += B->jm_coef[a] * P->jv[B->jm_e[a]];
    }
  }
  for (int i = 0; i < P->jac_nnz && !rc; i++)
    if (!isfinite(jac_val[i])) rc = 1;
  P->eval_s += nlp_now() - t;
  P->eval_cpu_s += nlp_cpu_now() - c0;
  return rc;
}

int nlp_eval_hess(NlpProblem *P, const double *z, double sigma, const double *lambda,
                  double *hess_val) {
  double t = nlp_now(), c0 = nlp_cpu_now();
  int rc = 0;
  for (int i = 0; i < P->hess_nnz; i++) hess_val[i] = 0;
  if (!P->has_hess) rc = -1;
  for (int b = 0; b < P->n_blk && !rc; b++) {
    Block *B = &P->blk[b];
    if (!B->fn.hess_nnz) continue;
    for (int k = 0; k < B->n_inst; k++) {
      int any = 0;
      for (int i = 0; i < B->fn.n_out; i++) {
        int orow = B->out_row[i];
        double wi = orow == NLP_ROW_OBJ ? sigma * B->weight[k]
                    : orow >= 0         ? (lambda ? lambda[B->row0[k] + orow] : 0)
                                        : 0;
        P->lv[i] = wi * B->out_scale[i];
        any |= P->lv[i] != 0;
      }
      if (!any) continue;
      gather(B, k, z, P->w);
      rc = cb_status(B->fn.hess(B->fn.ctx, P->w, P->lv, P->hv));
      if (rc) break;
      for (int a = B->hm_start[k]; a < B->hm_start[k + 1]; a++)
        hess_val[B->hm_dst[a]] += B->hm_coef[a] * P->hv[B->hm_e[a]];
    }
  }
  for (int i = 0; i < P->hess_nnz && !rc; i++)
    if (!isfinite(hess_val[i])) rc = 1;
  P->eval_s += nlp_now() - t;
  P->eval_cpu_s += nlp_cpu_now() - c0;
  return rc;
}

double nlp_eval_seconds(const NlpProblem *P) { return P->eval_s; }
double nlp_eval_cpu_seconds(const NlpProblem *P) { return P->eval_cpu_s; }
void nlp_eval_reset(NlpProblem *P) { P->eval_s = P->eval_cpu_s = 0; }

void nlp_describe_row(const NlpProblem *P, int row, char *buf, size_t len) {
  if (row < 0 || row >= P->m || !P->row_blk) {
    snprintf(buf, len, "row %d", row);
    return;
  }
  const Block *B = &P->blk[P->row_blk[row]];
  int i = P->row_out[row], k = P->row_inst[row];
  const char *on = B->fn.out_names ? B->fn.out_names[i] : NULL;
  char outs[96];
  if (on) snprintf(outs, sizeof outs, "'%s'", on);
  else snprintf(outs, sizeof outs, "%d", i);
  if (B->node[k] >= 0)
    snprintf(buf, len, "constraint '%s' output %s at node %d", B->name, outs, B->node[k]);
  else
    snprintf(buf, len, "constraint '%s' output %s", B->name, outs);
}

void nlp_describe_var(const NlpProblem *P, int i, char *buf, size_t len) {
  if (P->var_name && i >= 0 && i < P->n && P->var_name[i])
    snprintf(buf, len, "variable '%s'", P->var_name[i]);
  else
    snprintf(buf, len, "variable %d", i);
}

double nlp_violation(const NlpProblem *P, const double *z, const double *g, int *worst_row,
                     int *worst_var) {
  double worst = 0;
  *worst_row = *worst_var = -1;
  for (int i = 0; i < P->n; i++) {
    double v = fmax(P->zl[i] - z[i], z[i] - P->zu[i]);
    if (v > worst) {
      worst = v;
      *worst_var = i;
    }
  }
  if (g)
    for (int r = 0; r < P->m; r++) {
      double v = fmax(P->gl[r] - g[r], g[r] - P->gu[r]);
      if (!(v <= worst)) { /* also catches NaN */
        worst = isnan(v) ? INFINITY : v;
        *worst_row = r;
        *worst_var = -1;
      }
    }
  return worst;
}

const char *nlp_option(const NlpSolveOptions *opt, const char *key) {
  if (!opt) return NULL;
  for (int i = 0; i < opt->n_options; i++)
    if (opt->options[i].key && strcmp(opt->options[i].key, key) == 0) return opt->options[i].value;
  return NULL;
}

void nlp_result_message(NlpProblem *P, NlpResult *res, const char *detail) {
  char where[256] = "";
  if (res->status == NLP_INFEASIBLE || res->status == NLP_RESTORATION_FAILED ||
      res->status == NLP_MAX_ITER || res->status == NLP_TIME_LIMIT) {
    double *g = hl_malloc(sizeof(double) * ((size_t)P->m + 1));
    if (g && eval_values(P, res->z, NULL, g) == 0) {
      int wr, wv;
      double v = nlp_violation(P, res->z, g, &wr, &wv);
      res->inf_pr = v;
      char what[192];
      if (wr >= 0) nlp_describe_row(P, wr, what, sizeof what);
      else nlp_describe_var(P, wv, what, sizeof what);
      if (v > 0 && (wr >= 0 || wv >= 0))
        snprintf(where, sizeof where, ": %s violated by %.3g", what, v);
    }
    hl_free(g);
  }
  snprintf(res->message, sizeof res->message, "%s%s%s%s", nlp_status_message(res->status),
           where, detail && *detail ? "; " : "", detail ? detail : "");
}

void nlp_progress_format(const NlpProgress *p, char *buf, size_t len) {
  snprintf(buf, len, "iter %4d%s obj %14.7e  inf_pr %8.2e  inf_du %8.2e  t %.2f s", p->iter,
           p->restoration ? "r" : " ", p->obj, p->inf_pr, p->inf_du, p->elapsed_s);
}
