/* adapt_impl.h: helpers shared by the files of the adaptation module (not public). */
#ifndef HYPOLOAD_ADAPT_IMPL_H
#define HYPOLOAD_ADAPT_IMPL_H

#include <stddef.h>

#include "hypoload/adapt.h"
#include "hypoload/arena.h"

/* The laws of the registry (ORDER ADAPT_LAWS in adapt_law.c). */
extern const AdaptLaw adapt_law_wisdom2015;
extern const AdaptLaw adapt_law_wisdom2015_disuse;

/* Eq. 5's growth rate, shared by both laws: (1/tau) u^delta (f - F0) for f > F0, with
 * u = (c_max - c)/(c_max - 1) clamped to [0, inf): growth stops at c_max. */
double adapt_wisdom_rate(const AdaptParams *p, double c, double f);
/* Eq. 5's closed form c(sigma) from c = 1 (adapt_wisdom_c with p's parameters), shared by both
 * laws (the disuse law has no loss without rest). */
double adapt_wisdom_c_of_stimulus(const AdaptParams *p, double sigma);



#endif
