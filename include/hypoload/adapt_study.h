/* adapt_study.h: the adaptation parameters of a study's `adaptation` block (the plan, plan.h)
 * mapped onto the adaptation model's structs (adapt.h). Kept apart from adapt.h so that the
 * model itself does not depend on the language's plan. */
#ifndef HYPOLOAD_ADAPT_STUDY_H
#define HYPOLOAD_ADAPT_STUDY_H

#include <stddef.h>

#include "hypoload/adapt.h"
#include "hypoload/arena.h"
#include "hypoload/plan.h"

/* Maps the block's fields onto p and calib (the fields it does not set keep their values) and
 * sets *calibrate: 1 when the block has calibration.* fields, 0 when it gives tau/delta without
 * them, unchanged otherwise. Errors (ADAPT_BAD_INPUT, ADAPT_NO_MEMORY) are located at the field. Strings and the
 * facts array are allocated from a. */
int adapt_study_params(const HlAdaptation *blk, Arena *a, AdaptParams *p, AdaptCalibSetup *calib, int *calibrate,
                       HlError *err);

#endif
