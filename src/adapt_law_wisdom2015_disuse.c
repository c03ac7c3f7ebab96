/* adapt_law_wisdom2015_disuse.c: Eq. 5 plus first-order disuse decay between sessions.
 *
 * While exercising the law is Eq. 5. Between sessions, c relaxes towards a floor:
 * dc/dt = -k (c - floor) for c > floor (k = disuse_rate per day), modelling deconditioning in
 * hypogravity between training sessions. With k = 0 (the default) it is exactly wisdom2015. */
#include "adapt_impl.h"

static double disuse_rest(const AdaptParams *p, double c) {
  if (c <= p->disuse_floor) return 0;
  return -(p->disuse_rate / ADAPT_SECONDS_PER_DAY) * (c - p->disuse_floor);
}

static int disuse_active(const AdaptParams *p) { return p->disuse_rate > 0; }

static int disuse_check(const AdaptParams *p, HlError *err) {
  if (1 + p->target >= p->c_max)
    return hl_error(err, ADAPT_UNREACHABLE,
                      "the target +%g %% is not below c_max = %g: Eq. 5 never gets there",
                      100 * p->target, p->c_max);
  if (p->disuse_floor >= 1 + p->target && p->disuse_rate > 0)
    return hl_error(err, ADAPT_BAD_INPUT,
                      "the disuse floor %g must lie below the target 1 + %g", p->disuse_floor, p->target);
  return ADAPT_OK;
}

const AdaptLaw adapt_law_wisdom2015_disuse = {
    .name = "wisdom2015_disuse",
    .summary = "Eq. 5 while exercising; between sessions dc/dt = -k (c - floor) (k = 0: Eq. 5)",
    .rate = adapt_wisdom_rate,
    .rest_rate = disuse_rest,
    .rest_active = disuse_active,
    .check = disuse_check,
    .c_of_stimulus = adapt_wisdom_c_of_stimulus, /* no rest: Eq. 5 */
};
