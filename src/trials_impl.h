/* trials_impl.h: what the files of the trials module share (trials.c, trials_grf.c). */
#ifndef HYPOLOAD_TRIALS_IMPL_H
#define HYPOLOAD_TRIALS_IMPL_H

#include "hypoload/trials.h"

/* "trial 'name' (condition 'c'): " + message, located at loc when it has a place, else at the
 * trial's declaration in the study. Returns code. */
int trials_error(HlError *e, int code, const HlTrial *t, const char *cond, const HlLoc *loc, const char *fmt, ...)
    __attribute__((format(printf, 6, 7)));

/* The force file of plan trial i as the lab's files say (docs/DATA.md "Feet and events"): read
 * (a .c3d through the condition's lab_rotation; its plates given to the feet by their markers
 * when neither an ExternalLoads file nor the study names the plates), the event columns of the crop
 * foot (the condition's event_column, else the force identifiers of that foot from foot_forces
 * or the external_loads file, summed, else OpenSim's column names) set in spec, and every force
 * identifier checked against the file. *grf is the table spec->grf_table points to (free it
 * after data_trial_load); *events_from says what the events come from (arena a). A problem:
 * TRIALS_FAILED's error in err, located at the condition field at fault. */
int trials_grf_prepare(const HlPlan *p, size_t i, DataTrialSpec *spec, Arena *a, DataTable **grf,
                       const char **events_from, HlError *err);

#endif
