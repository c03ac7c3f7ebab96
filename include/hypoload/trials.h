/* trials.h: the trials of a study plan turned into motion data (issue 7, "Trials in the study").
 *
 * The interpreter has already resolved each `motion_files(...)` glob per condition and paired
 * every kinematics file with its force file by the wildcard parts (HlTrial). This module maps
 * each HlTrial onto a DataTrialSpec (docs/DATA.md, "From the study plan"), loads it with
 * data_trial_load (the named pipeline, default cowburn2024) and keeps, per trial, either the
 * reference trajectories a problem tracks (angles, GRF, support force) with their summary
 * (duration, events, contact time, hop frequency), or an error located at the trial's
 * declaration in the study.
 *
 * Mapping: name, motion and grf as in the plan; the crop rule's before/after/foot; the body
 * mass of the job's subject (no subject: forces stay in N); the pipeline named by the
 * condition's optional `pipeline` field ("cowburn2024", "opensim", "none"), else cowburn2024;
 * the support force from a GRF column whose name contains "support" or "bwss" (the BWSS load
 * cell recorded with the plates), else none (the condition's constant support needs no data).
 * Inverse dynamics (the moments a problem tracks) come from the condition's optional field
 * `inverse_dynamics = "path"` (relative to the study file; "{trial}" stands for the trial's
 * name, e.g. "id/{trial}_ID.sto"); without it moments stay NULL.
 *
 * Library code: nothing here prints; `hypoload check` prints the entries (app/cmd_check.c). */
#ifndef HYPOLOAD_TRIALS_H
#define HYPOLOAD_TRIALS_H

#include "hypoload/error.h"
#include "hypoload/arena.h"
#include "hypoload/data.h"
#include "hypoload/plan.h"
#include "hypoload/scale.h"

typedef enum {
  TRIALS_LOADED,   /* data holds the references */
  TRIALS_MISSING,  /* a data file does not exist (a note in check, an error in strict mode) */
  TRIALS_FAILED    /* the files exist but cannot be used (format, no events): an error */
} TrialsState;

/* ---- marker trials (motion_capture) ----
 * A trial from motion_capture(...) names a marker file (.trc). Loading it first solves inverse
 * kinematics (ik.h) with the subject's model: the tasks of the trial's IK setup (OpenSim's
 * InverseKinematicsTool .xml: its IKTaskSet and time_range; marker tasks naming markers the model
 * lacks are left out, as OpenSim does), else every model marker that the .trc has, weight 1. The
 * coordinates are written as TRIALS_IK_MOT and the marker errors per frame as TRIALS_IK_ERRORS
 * (ik_write_mot, ik_write_errors) into a folder, and the .mot is the trial's kinematics from then
 * on (the pipeline, crop and events as for an IK .mot). */
#define TRIALS_IK_MOT "ik.mot"
#define TRIALS_IK_ERRORS "ik_marker_errors.sto"
typedef struct {
  int solved;             /* 1: IK was solved (a marker trial) */
  size_t nframes, nundetermined, nunconverged;
  int nmarkers;           /* marker tasks */
  double rms;             /* m: sqrt(sum of squared marker errors / markers), over every frame */
  double max;             /* m: the largest marker error of any frame */
  const char *max_marker; /* its marker ("" when none) */
  double max_time;        /* s: its frame */
  const char *mot, *errors; /* the files written (in a temporary folder for trials_load: removed) */
} TrialsIk;
/* Solve plan trial i's IK for subject s (-1: the first subject) into dir; out's strings in a.
 * Errors located at the trial (or its `ik` field): no model, unreadable setup / model / .trc, a
 * task marker absent from the .trc (HL_ERR_REF), no marker at all, from_file coordinate tasks. */
int trials_ik(const HlPlan *p, size_t i, int subject, const char *dir, Arena *a, TrialsIk *out, HlError *err);
/* A folder holding a marker trial's solved IK for reuse (the runner's IK stage, plan.h
 * ik_stages): TRIALS_IK_MOT, TRIALS_IK_ERRORS and TRIALS_IK_SUMMARY (ik's figures, written by
 * trials_ik_write_summary). With p->ik_stages[subject * ntrials + i] set, trials_ik copies the two
 * files into dir and reads the figures instead of solving (a stage it cannot read is an error at
 * the trial). */
#define TRIALS_IK_SUMMARY "ik_summary.txt"
int trials_ik_write_summary(const TrialsIk *ik, const char *dir, HlError *err);
/* The .osim file of subject s's model (-1: the first subject), or NULL. */
const char *trials_model_file(const HlPlan *p, int subject);

/* ---- a scaled subject (scaled(...), plan.h HlScaling) ----
 * Subject s's generic model fitted to it by the ScaleTool run (scale.h scale_subject): the
 * scaling's setup when it names one (its generic model, static trial and outputs replaced by the
 * study's), the study's measurements in place of the setup's, its factors after them (a body of
 * the setup's ScaleSet replaced), its time range for both steps, the subject's mass (the mass
 * distribution kept unless the setup says otherwise) and name; the markers placed as the setup's
 * MarkerPlacer says, or, without a setup, whenever there is a static trial (every model marker
 * of the trial, weight 1), unless place_markers says otherwise. *out: scale_subject_free.
 * Errors are located in the study: a marker of a measurement absent from the trial or the model,
 * coinciding markers, a body the model lacks at the measurement or factor; an unreadable static
 * trial, setup or marker set at its field; anything else at the scaled(...) call. dir non-NULL:
 * the scaled (placed) model, the factors (OpenSim's ScaleSet layout) and the static pose (when
 * placed) are written there under the names below. */
#define TRIALS_SCALE_MODEL "scaled_model.osim"
#define TRIALS_SCALE_FACTORS "scale_factors.xml"
#define TRIALS_SCALE_POSE "static_pose.mot"
int trials_scale(const HlPlan *p, int subject, const char *dir, ScaleSubject **out, HlError *err);

typedef struct {
  const HlTrial *trial;   /* the plan's entry */
  const char *condition;  /* its condition's name */
  TrialsState state;
  DataTrial *data;        /* TRIALS_LOADED only */
  const char *support_column; /* GRF column used as the support force, or NULL */
  const char *events_from;    /* what the events come from ("grforce1_fy + grforce3_fy (right
                                 foot, external_loads)"), or NULL */
  TrialsIk ik;            /* a marker trial's inverse kinematics (ik.solved = 0 otherwise) */
  HlError err;            /* unless loaded: the code (HL_ERR_IO for a missing file, else the data
                             module's), "trial 'x' (condition 'c'): ..." at the trial's place */
} TrialsEntry;

typedef struct TrialsSet {
  Arena arena;
  size_t n;               /* = plan ntrials */
  TrialsEntry *e;         /* size n, plan order */
  size_t nloaded, nmissing, nfailed;
} TrialsSet;

/* The DataTrialSpec of plan trial i for subject s (-1: the plan's first subject, if any).
 * Strings point into the plan. Fails (HL_ERR_INPUT, message with the study line) for an
 * unknown pipeline name. */
int trials_spec(const HlPlan *p, size_t i, int subject, DataTrialSpec *spec, HlError *err);
/* Loads every trial of the plan (never stops at a bad one). *out is NULL only when out of memory
 * (HL_ERR_NOMEM). */
int trials_load(const HlPlan *p, int subject, TrialsSet **out);
/* The file a condition field names for plan trial i (key "inverse_dynamics", "external_loads"):
 * "{trial}" replaced by the trial's name, relative to the study file's directory. 1 with the
 * path in out; 0 when the condition has no such field; -1 when it is not a non-empty string. */
int trials_condition_file(const HlPlan *p, size_t i, const char *key, char *out, size_t cap);
/* Loads plan trial i only (a set with n = 1: e[0] is trial i), as trials_load does for each
 * trial; for a job, which needs one trial. HL_ERR_INPUT when i is out of range. */
int trials_load_one(const HlPlan *p, size_t i, int subject, TrialsSet **out);
/* As trials_load_one, a marker trial's IK written into ik_dir (kept: the runner's job folder);
 * trials_load and trials_load_one write it into a temporary folder and remove it. */
int trials_load_one_in(const HlPlan *p, size_t i, int subject, const char *ik_dir, TrialsSet **out);
TrialsSet *trials_free(TrialsSet *s);
/* Writes each loaded trial's outputs (data_trial_write: <name>_references.sto and
 * <name>_summary.txt, sampled every dt s) into dir, and trials_summary.txt listing every trial
 * with its state (an entry not loaded: "study:line:col: message"). */
int trials_write(const TrialsSet *s, const char *dir, double dt, HlError *err);

/* "loaded", "missing", "failed" */
const char *trials_state_word(TrialsState st);
/* The first cost term of trial t's problem that tracks the inverse-dynamics moments, or NULL: a
 * trial without inverse dynamics leaves that term nothing to track (it is 0). */
const char *trials_moment_term(const HlPlan *p, const HlTrial *t);

#endif
