/* run_track.h: the tracking solver (track.h) bound to the study runner (run.h) as its default
 * executor "track", and the study's results gathered from the runner's cache.
 *
 * One job = one trial of one subject solved from one guess (the plan has one job per guess).
 * The executor (run_track_executor, defined in app/run_track.c) loads the subject's .osim
 * model and the job's trial (trials_load_one), builds the TrackSpec (track_spec_defaults,
 * track_spec_set_loads for a condition's `external_loads` file, track_spec_add_muscles when the
 * model has muscles, track_spec_from_plan, and the condition's optional run settings `window`,
 * `surrogate.samples`, `muscles`), solves, and writes into the job's directory:
 *   ipopt.txt             IPOPT's output (iteration table and final statistics)
 *   job_result.json       a results.json (docs/RESULTS.md) holding this one job: status, IPOPT
 *                         status and iterations, cost, tracking RMSE, reserves, analyses, series
 *   series.sto            that job's series (results_write_sto)
 *   states.sto            q, qdot, muscle activations and normalised tendon forces
 *   controls.sto          qddot, reserve torques, GRF controls
 *   muscle_forces.sto     tendon, active and passive fibre forces (N), actuator torques
 *   joint_reactions.sto   per joint: force on the child by the parent and moment, ground frame
 * (docs/RUNNER.md, "The tracking executor").
 *
 * After the jobs, track_run_collect reads every job's cached job_result.json into one Results
 * (jobs without a cached result appear as not_run), marks the kept guess of each trial, computes
 * per-condition mean +- SD and, when the plan has an adaptation block, the prescription; and
 * track_run_publish writes DIR/results.json atomically and the report into DIR/report/. */
#ifndef HYPOLOAD_TRACK_RUN_H
#define HYPOLOAD_TRACK_RUN_H

#include <stddef.h>
#include <stdio.h>

#include "hypoload/plan.h"
#include "hypoload/report.h"
#include "hypoload/results.h"
#include "run.h"

/* Goes into every job's cache key: bump it whenever what a job computes or writes changes. */
#define TRACK_RUN_VERSION "6" /* 2: cost terms in the job record; 3: knot smoothing of the model
                                 functions (docs/TRACKING.md); 4: solver.hessian honoured;
                                 5: the subject's muscle_strength = by_volume(...) honoured;
                                 6: the mesh check on by default (check.mesh) */
#define TRACK_RUN_RECORD "job_result.json"

/* The executor "track" (version TRACK_RUN_VERSION): `hypoload run` puts it in RunConfig.executor
 * unless --executor names the test executor. */
const RunExecutor *run_track_executor(void);

/* `hypoload check`: for every subject with muscle_strength = by_volume(...), the model's muscles
 * that have no Handsfield volume fraction (a job tracking one fails), one warning line per subject
 * on out ("FILE:LINE:COL: warning: ..."). Returns the number of warnings. */
int track_run_check_subjects(const HlPlan *p, FILE *out);

/* The study's Results from the cache under out_dir (jobs of every subject, condition, trial and
 * guess of the plan; hashes computed with the default executor). Returns HL_OK, or a negative
 * HL_ERR_* code with err. On success err->msg may hold a note (code HL_OK): why the
 * prescription was skipped. */
int track_run_collect(const HlPlan *p, const char *out_dir, Results **out, HlError *err);
/* Writes out_dir/results.json (temporary + fsync + rename: a failure leaves the old file) and
 * the report (report_write plus trials/<job>.sto) into report_dir. Returns HL_OK, or a negative
 * HL_ERR_* code with err (HL_ERR_NOMEM out of memory, HL_ERR_TOOL the plotting library). */
int track_run_publish(const Results *r, const char *out_dir, const char *report_dir, HlError *err);
/* The report of r into dir: report_write with o (NULL: defaults) and, when sto, each kept job's
 * series as trials/<subject>_<condition>_<trial>_<guess>.sto. HL_OK, or a negative HL_ERR_* code
 * with err (HL_ERR_NOMEM out of memory, HL_ERR_TOOL the plotting library failed). */
int track_run_report(const Results *r, const ReportOptions *o, int sto, const char *dir, HlError *err);

#endif
