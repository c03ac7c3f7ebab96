/* results_impl.h: helpers shared by the results module's files. */
#ifndef HYPOLOAD_RESULTS_IMPL_H
#define HYPOLOAD_RESULTS_IMPL_H

#include "hypoload/results.h"

#include <string.h>

#define RESULTS_FORMAT "hypoload-results"
#define RESULTS_SCHEMA_VERSION 1

/* Label of muscle m, "sum" for m = nmuscles. */
static inline const char *results_muscle_label(const Results *r, size_t m) {
  return m < r->nmuscles ? r->muscle_names[m] : "sum";
}

/* The name of value i of a name table (n names), "unknown" outside it; and the value of a name,
 * -1 when the table has none (the job statuses and the traffic lights). */
static inline const char *results_name_of(const char *const *names, size_t n, size_t i) {
  return i < n ? names[i] : "unknown";
}
static inline int results_name_parse(const char *const *names, size_t n, const char *name) {
  for (size_t i = 0; i < n; i++)
    if (strcmp(names[i], name) == 0) return (int)i;
  return -1;
}

#endif
