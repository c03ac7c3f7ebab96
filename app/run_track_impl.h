/* run_track_impl.h: what the tracking executor's files share (app/run_track.c, app/run_sens.c):
 * one solved job's context, its Results, and the sensitivity re-solves and band. */
#ifndef HYPOLOAD_RUN_TRACK_IMPL_H
#define HYPOLOAD_RUN_TRACK_IMPL_H

#include "hypoload/adapt.h"
#include "hypoload/plan.h"
#include "hypoload/results.h"
#include "hypoload/track.h"
#include "hypoload/trials.h"
#include "run.h"

typedef struct {
  const HlPlan *p;
  const HlJob *hj;
  const OsimModel *m;
  const DataTrial *tr;
  const TrackSpec *s;
  const TrackResult *r;
  int converged;
  double mass;
  const char *side;
  const TrialsIk *ik;     /* a marker trial's inverse kinematics (ik->solved = 0 otherwise) */
} JobCtx;

/* The job of x as a Results with one job (results.h), analyses filled (run_track.c). */
int track_run_job_results(const JobCtx *x, Results **out, HlError *err);
/* The quadriceps stimulus S = integral (F - F0)+ over job j's analysis window, F the series
 * column (group, name); NaN when the job has none (run_track.c). */
double track_run_job_stimulus(const ResultsJob *j, const char *group, const char *name, double f0);
/* F0 of the plan's first adaptation block (the default when it has none). */
double track_run_plan_threshold(const HlPlan *p);

/* The prescription of every condition of r with the quadriceps curves taken from the kept jobs'
 * series column (group, name) and the threshold multiplied by f0_factor (run_track.c): ap the
 * parameters used (calibrated), rx[c] / has[c] per condition (has 0: none, e.g. a job without
 * the column). note (cap bytes) says why a step was skipped. HL_OK or HL_ERR_NOMEM. */
int track_run_prescribe_with(const HlPlan *p, const Results *r, const char *group, const char *name, double f0_factor,
                             AdaptParams *ap, AdaptPrescription *rx, int *has, char *note, size_t cap);

/* ---- sensitivity (run_sens.c, docs/RESULTS.md "Sensitivity to the assumptions") ---------- */
/* Series group of the re-solves' quadriceps curves; column names are the assumption's label. */
#define TRACK_SENS_GROUP "sensitivity"
/* "tendon_stiffness +20%" for assumption param (PlanSensParam) changed by sign * change. */
void track_sens_label(char *buf, size_t cap, int param, int sign, double change);
/* Re-solves job x (converged, solved from spec s) with each model assumption ps asks for moved
 * by -x and +x, warm-started, and puts into R's job the findings (checks.sensitivity) and the
 * re-solves' quadriceps curves (series group TRACK_SENS_GROUP). IPOPT's logs go to the job's
 * folder (ipopt_sens_<assumption>_<minus|plus>.txt). Returns 0 or < 0 (err). */
int track_sens_job(const JobCtx *x, const TrackSpec *s, const RunJob *job, const PlanSensitivity *ps, Results *R,
                   HlError *err);
/* The band over the assumptions of every condition of r with a prescription (ResultsSensBand),
 * from the re-solves' curves in the jobs' series and the threshold changes the conditions ask
 * for. note as track_run_prescribe_with. HL_OK or HL_ERR_NOMEM. */
int track_sens_band(const HlPlan *p, Results *r, char *note, size_t cap);

#endif
