/* scale.h: marker-based scaling of a generic model to a subject, as OpenSim's ScaleTool does.
 *
 * Two steps. scale_compute() turns a ScaleTool setup (osim_scale.h) and a static trial (a .trc
 * read by data.h, in m) into per-body X/Y/Z factors: the steps of the setup's scaling order in
 * turn; a measurement's factor is the mean over its marker pairs of (pair distance in the static
 * trial, averaged over the frames of the time range) / (the same distance between the model's
 * markers in the default pose), and it sets the axes of the bodies the measurement names; the
 * manual ScaleSet then sets (replaces) the factors of its segments. Bodies no step names keep
 * 1 1 1. scale_model() applies factors to a model in place, as OpenSim's Model::scale:
 *   - lengths in a body scale by its factors: mass centre, the joint frames (parent frame by the
 *     parent's factors, child frame by the child's), markers (contact spheres are markers named
 *     contact_sphere*, so they move too), path points (conditional points; moving points'
 *     functions become MultiplierFunctions), wrap objects (origin, and radius/length/dimensions
 *     along the object's own axes), a CustomJoint's translation functions (times |axis| . s of the
 *     parent, except the identity LinearFunction of a translational coordinate), the scale factor
 *     of a coupler whose dependent coordinate is translational (uniform factors only);
 *   - masses: with preserve_mass_distribution every mass is multiplied by subject mass / model
 *     mass; without it each body's mass is first multiplied by sx sy sz (and its inertia by the
 *     cylinder rule of OpenSim's Body::scaleInertialProperties), then all by the ratio to the
 *     subject mass; mass <= 0 keeps the total. Inertias follow each mass change; under
 *     preserve_mass_distribution they are not also scaled by length^2 (what OpenSim 4.0-4.4
 *     write, and the reference data hold) unless inertia_geometric is set (OpenSim >= 4.5);
 *   - every muscle's optimal fibre length and tendon slack length are multiplied by the ratio of
 *     its muscle-tendon length in the default pose after / before scaling (OpenSim's postScale).
 * Errors (HL_ERR_*, message naming the file, element and what was expected): a measurement
 * marker absent from the model or the trial, no usable frame in the time range, coinciding
 * markers (zero distance), an unknown body in the manual ScaleSet, non-finite factors. A body of
 * a measurement's BodyScaleSet that the model lacks is a warning (OpenSim ignores it as well).
 * Nothing is printed. */
#ifndef HYPOLOAD_SCALE_H
#define HYPOLOAD_SCALE_H

#include <stdbool.h>

#include "hypoload/arena.h"
#include "hypoload/data.h"
#include "hypoload/error.h"
#include "hypoload/ik.h"
#include "hypoload/osim.h"
#include "hypoload/osim_scale.h"

enum { SCALE_MAX_WARNINGS = 32 };

typedef struct {
  const char *name;       /* borrowed from the setup */
  double factor;          /* mean ratio over the pairs */
  int npairs;
  double *model;          /* npairs: model distance, default pose, m */
  double *experimental;   /* npairs: mean distance in the trial, m */
  int nframes;            /* frames averaged (gaps left out) */
} ScaleMeasured;

typedef struct {
  Arena arena;
  int nbodies;
  double *s;              /* 3 per model body (0 = ground): X Y Z factors */
  int nmeasured;
  ScaleMeasured *measured;
  int first_frame, last_frame; /* trial rows averaged (OpenSim's findFrameRange); -1 without one */
  int nwarnings;
  const char *warnings[SCALE_MAX_WARNINGS]; /* e.g. a measurement naming a body the model lacks
                                               (OpenSim skips it too); further ones are dropped */
  /* filled by scale_model */
  int nmuscles;
  double *length_ratio;   /* per muscle: default-pose length after / before (NaN: not scaled) */
  int skipped_wraps;      /* wrap objects of kinds the path module lacks, left out of lengths */
  double mass_before, mass_after; /* kg */
} ScaleResult;

/* Factors for model m (with the marker set already on it) from setup and the static trial trc
 * (may be NULL when no step is "measurements"). *out: free with scale_result_free. */
int scale_compute(const OsimModel *m, const OsimScaleSetup *setup, const DataTable *trc,
                  ScaleResult **out, HlError *err);
ScaleResult *scale_result_free(ScaleResult *r); /* takes NULL, returns NULL */

typedef struct {
  bool preserve_mass_distribution;
  double mass;            /* subject mass, kg; <= 0 keeps the model's total */
  bool inertia_geometric; /* also scale inertias by length^2 under preserve_mass_distribution */
} ScaleOptions;

/* Applies r->s to m in place (new functions live in m's arena); fills r's muscle ratios. */
int scale_model(OsimModel *m, ScaleResult *r, const ScaleOptions *opt, HlError *err);

/* The factors in OpenSim's ScaleSet layout (the ScaleTool's output_scale_file), ground first,
 * then the bodies in model order. */
int scale_set_write(const OsimModel *m, const ScaleResult *r, const char *path, HlError *err);

/* ---- marker placement (the ScaleTool's MarkerPlacer) -------------------------------------
 * The static pose: the marker tasks of the setup's IKTaskSet (those the model has; coordinate
 * tasks with their default or manual values) solved by inverse kinematics (ik.h) once, from the
 * default pose, on the trial's markers averaged over the rows within placer_time_range (clamped
 * to the trial, OpenSim's averageRow). Then every marker of the model that is not fixed and is in
 * the trial moves to its experimental position averaged over OpenSim's findFrameRange of that
 * range (gaps left out), expressed in its body at the static pose. max_marker_movement > 0: a
 * marker moving more than that (any axis) within the range is an error, as in OpenSim.
 * An empty IKTaskSet stands for every model marker the trial has, weight 1 (as IK without a
 * setup). Coordinate tasks from_file (and a coordinate_file) are not supported: they are left out. A pose
 * the tasks do not determine is solved all the same (its undetermined coordinates stay at their
 * defaults, as OpenSim's assembler leaves them): info.status has IK_FRAME_UNDETERMINED. */
typedef struct {
  int ncoords;
  double *q;              /* ncoords: the static pose, rad or m (hl_malloc: scale_placement_clear) */
  double time;            /* s: the start of the time range, the pose's time */
  IkFrameInfo info;       /* IK marker errors of the static pose, before the markers move */
  const char *max_marker; /* the marker of info.max (a name of the model's), NULL when none */
  int nmoved;             /* markers moved */
  double max_move;        /* m: the largest move */
  const char *max_move_marker;
  int nskipped;           /* marker tasks naming markers the model lacks (left out) */
  int nfrom_file;         /* coordinate tasks from_file left out */
} ScalePlacement;

/* Places m's markers (in place). mot_path non-NULL: the static pose written there as IK writes its
 * coordinates (ik_write_mot: degrees). */
int scale_place_markers(OsimModel *m, const OsimScaleSetup *su, const DataTable *trc,
                        const char *mot_path, ScalePlacement *out, HlError *err);
void scale_placement_clear(ScalePlacement *p);

/* ---- the whole ScaleTool run (scale_subject.c) --------------------------------------------
 * The generic model (su->model_file) read with the marker set (su->marker_set_file) put on it;
 * the factors (scale_compute, on su->marker_file when the order has measurements), the model
 * scaled (scale_model; not when the ModelScaler has apply false: the factors stay 1 1 1), then
 * the markers placed (scale_place_markers on the placer's marker_file, else the scaler's) when
 * the MarkerPlacer applies and opt->place. With opt->write_outputs the setup's output files are
 * written as OpenSim's ScaleTool writes them: output_model_file (the scaled model before the
 * markers move), output_scale_file, output_motion_file (the static pose) and the placer's
 * output_model_file. Errors name the file and what is wrong ("generic model: ...", "marker set:
 * ..."); nothing is printed. */
typedef struct {
  bool inertia_geometric; /* ScaleOptions.inertia_geometric */
  bool place;             /* run the MarkerPlacer when the setup applies it */
  bool write_outputs;     /* write the setup's output files */
} ScaleSubjectOptions;

typedef struct {
  OsimModel *model;       /* the scaled (and placed) model */
  char *doc;              /* doc_len bytes: the generic model's document with the marker set on */
  size_t doc_len;         /*   it, the source the writer edits (osim_write.h) */
  ScaleResult *res;       /* the factors, measurements, masses, muscle ratios */
  bool scaled;            /* false: the ModelScaler has apply false (the model stays unscaled) */
  bool placed;            /* the markers were placed: placement holds the static pose */
  ScalePlacement placement;
  const char *name;       /* the scaled model's name (the setup's), or NULL: the generic one's */
  OsimScaleSetup *setup;  /* NULL, or a setup the caller hands over: freed with the subject (the
                             measurements' names are borrowed from the setup) */
} ScaleSubject;

/* An empty setup (no steps, no files, masses kept in their distribution, every time), for a
 * caller that fills it; `label` names it in messages. NULL when out of memory. */
OsimScaleSetup *scale_setup_new(const char *label);
int scale_subject(const OsimScaleSetup *su, const ScaleSubjectOptions *opt, ScaleSubject **out,
                  HlError *err);
/* The scaled model written as an .osim (to a file, or into *out: hl_free). */
int scale_subject_write(const ScaleSubject *s, const char *path, HlError *err);
int scale_subject_write_memory(const ScaleSubject *s, char **out, size_t *len, HlError *err);
ScaleSubject *scale_subject_free(ScaleSubject *s); /* takes NULL, returns NULL */

#endif
