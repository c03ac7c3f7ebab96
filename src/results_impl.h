/* results_impl.h: helpers shared by the results module's files. */
#ifndef HYPOLOAD_RESULTS_IMPL_H
#define HYPOLOAD_RESULTS_IMPL_H

#include "hypoload/results.h"

#define RESULTS_FORMAT "hypoload-results"
#define RESULTS_SCHEMA_VERSION 1

/* Label of muscle m, "sum" for m = nmuscles. */
static inline const char *results_muscle_label(const Results *r, size_t m) {
  return m < r->nmuscles ? r->muscle_names[m] : "sum";
}

#endif
