/* nlp_impl.h: what the NLP backends share with nlp.c (not part of the public API). */
#ifndef HYPOLOAD_NLP_IMPL_H
#define HYPOLOAD_NLP_IMPL_H

#include "hypoload/nlp.h"

/* Max violation of bounds and constraints at z (g evaluated by the caller); row or var of the
 * worst one through *worst_row (>= 0) or *worst_var (>= 0), the other set to -1. */
double nlp_violation(const NlpProblem *P, const double *z, const double *g, int *worst_row,
                     int *worst_var);
/* res->message = status message plus the worst violation when infeasible. */
void nlp_result_message(NlpProblem *P, NlpResult *res, const char *detail);
/* Value of option key in opt (NULL if absent). */
const char *nlp_option(const NlpSolveOptions *opt, const char *key);

/* nlp_from_sx: where the parameters start among the block's inputs. */
void nlp_set_sx_nx(NlpProblem *P, int nx);

#endif
