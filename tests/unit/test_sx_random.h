/* test_sx_random.h: random expression DAGs for tests and benchmarks. Every op keeps values in a
 * bounded range for any input, so graphs of any depth stay finite. */
#ifndef TEST_SX_RANDOM_H
#define TEST_SX_RANDOM_H

#include <stdint.h>

#include "hypoload/sx.h"

typedef struct {
  uint64_t s;
} Rng;

static inline uint32_t rng_u32(Rng *r) {
  r->s = r->s * 6364136223846793005ULL + 1442695040888963407ULL;
  return (uint32_t)(r->s >> 33);
}
static inline double rng_unif(Rng *r, double lo, double hi) {
  return lo + (hi - lo) * (rng_u32(r) / 2147483648.0);
}

/* One random op on operands a, b (values assumed within about [-2, 2]). */
static inline Sx random_op(Rng *r, Sx a, Sx b) {
  switch (rng_u32(r) % 22) {
  case 0: return sx_mulc(sx_add(a, b), 0.5);
  case 1: return sx_mulc(sx_mul(a, b), 0.5);
  case 2: return sx_sin(a);
  case 3: return sx_cos(a);
  case 4: return sx_tanh(sx_add(a, b));
  case 5: return sx_atan(a);
  case 6: return sx_div(a, sx_addc(sx_sq(b), 1.0));
  case 7: return sx_addc(sx_sqrt(sx_addc(sx_sq(a), 1.0)), -1.0);
  case 8: return sx_log(sx_addc(sx_sq(a), 1.0));
  case 9: return sx_exp(sx_neg(sx_sq(a)));
  case 10: return sx_fmax(a, b);
  case 11: return sx_fmin(a, b);
  case 12: return sx_if_else(sx_lt(a, b), sx_mul(a, b), sx_sin(b));
  case 13: return sx_asinh(a);
  case 14: return sx_erf(a);
  case 15: return sx_mulc(sx_sq(a), 0.5);
  case 16: return sx_mulc(sx_sub(a, b), 0.5);
  case 17: return sx_atan2(a, sx_addc(sx_cos(b), 1.5));
  case 18: return sx_mulc(sx_pow(sx_addc(sx_sin(a), 1.5), b), 0.5);
  case 19: return sx_mulc(sx_powc(a, 3), 0.2);
  case 20: return sx_tan(sx_mulc(a, 0.5));
  default: return sx_mul(sx_cos(a), sx_sin(b));
  }
}

/* Grow a DAG over nin symbols x until it has about `nodes` graph nodes; operands are drawn from
 * the last `window` values (small window: sparse, banded dependencies). Writes nout outputs
 * picked from the values (the last one always included). Returns the number of values made. */
static inline uint32_t random_dag(SxGraph *g, Rng *r, uint32_t nin, const Sx *x, uint32_t nodes,
                                  uint32_t window, uint32_t nout, Sx *out, Sx *pool, uint32_t poolcap) {
  uint32_t np = 0;
  for (uint32_t k = 0; k < nin && np < poolcap; k++) pool[np++] = x[k];
  while (sx_graph_size(g) < nodes && np < poolcap) {
    uint32_t w = window < np ? window : np;
    Sx a = pool[np - 1 - rng_u32(r) % w], b = pool[np - 1 - rng_u32(r) % w];
    if (rng_u32(r) % 8 == 0) b = x[rng_u32(r) % nin]; /* now and then reach back to an input */
    pool[np++] = random_op(r, a, b);
  }
  for (uint32_t k = 0; k < nout; k++) out[k] = k + 1 == nout ? pool[np - 1] : pool[rng_u32(r) % np];
  return np;
}

#endif
