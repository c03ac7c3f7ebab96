/* adapt_law_wisdom2015.c: Eq. 5 of Cowburn et al. 2024 (Wisdom et al. 2015), growth only. */
#include <math.h>

#include "adapt_impl.h"

double adapt_wisdom_rate(const AdaptParams *p, double c, double f) {
  double excess = f - p->threshold;
  if (excess <= 0) return 0; /* below 20 % 1RM: no stimulus, and no loss (the paper's model) */
  double u = (p->c_max - c) / (p->c_max - 1);
  if (u <= 0) return 0;      /* at or beyond CSAmax: saturated (also guards pow of u < 0) */
  return pow(u, p->delta) * excess / p->tau;
}

static int wisdom_check(const AdaptParams *p, HlError *err) {
  if (1 + p->target >= p->c_max)
    return hl_error(err, ADAPT_UNREACHABLE,
                      "the target +%g %% is not below c_max = %g: Eq. 5 never gets there",
                      100 * p->target, p->c_max);
  return ADAPT_OK;
}

double adapt_wisdom_c_of_stimulus(const AdaptParams *p, double sigma) {
  return adapt_wisdom_c(p->tau, p->delta, p->c_max, sigma);
}

const AdaptLaw adapt_law_wisdom2015 = {
    .name = "wisdom2015",
    .summary = "Eq. 5: dc/dt = (1/tau) ((c_max - c)/(c_max - 1))^delta (F - F0) for F > F0; no loss",
    .rate = adapt_wisdom_rate,
    .rest_rate = NULL,
    .rest_active = NULL,
    .check = wisdom_check,
    .c_of_stimulus = adapt_wisdom_c_of_stimulus,
};
