/* ik.h: inverse kinematics from marker positions: per frame a weighted least-squares problem over
 * the model's free coordinates, like OpenSim's InverseKinematicsTool (docs/IK.md).
 *
 * Per frame, with q the model coordinates (model->coords order, rad or m):
 *
 *     min_q  sum_i w_i |x_i(q) - m_i|^2  +  sum_j w_j (q_j - r_j)^2
 *
 * x_i(q) the model marker i in ground (model_kin), m_i its measured position (m, ground), r_j the
 * value of coordinate task j. Locked coordinates are held at a fixed value (their default unless
 * set), coupled coordinates follow their CoordinateCouplerConstraint exactly (model_couple), and
 * clamped coordinates stay within their range (bounds on the problem). The free coordinates are
 * the others. Marker positions and their exact Jacobian come from one compiled expression graph
 * (built once by ik_new); each frame is a bounded Levenberg-Marquardt (Gauss-Newton) solve,
 * warm-started from the coordinates given. A missing marker (NaN) drops out of its frame; a frame
 * whose markers and coordinate tasks do not determine every free coordinate is flagged
 * (IK_FRAME_UNDETERMINED): its undetermined directions stay at the starting values.
 *
 * Ownership: an IkSolver borrows its ModelTree (and so the OsimModel), which must outlive it; it
 * copies the tasks. ik_solve_frame never allocates, so one solver can be used frame after frame;
 * one solver is used from one thread at a time. Errors: HL_* statuses, err filled (may be NULL).
 *
 * API stability: this header is used by the scaling (marker placement); it is only extended. */
#ifndef HYPOLOAD_IK_H
#define HYPOLOAD_IK_H

#include <stddef.h>

#include "hypoload/data.h"
#include "hypoload/error.h"
#include "hypoload/model.h"

/* Where a coordinate task's value comes from (OpenSim IKCoordinateTask value_type). */
typedef enum {
  IK_VALUE_DEFAULT,   /* the coordinate's default value in the model */
  IK_VALUE_MANUAL,    /* IkCoordTask.value */
  IK_VALUE_FROM_FILE  /* a coordinates table, per frame (ik_solve_frame's coord_ref) */
} IkValueKind;

typedef struct {
  const char *name;   /* a marker of the model's marker set (copied) */
  double weight;      /* >= 0; 0 leaves the marker out of the problem and of the errors */
} IkMarkerTask;

typedef struct {
  const char *name;   /* a coordinate of the model (copied) */
  double weight;      /* >= 0, on (q - value)^2 in rad^2 or m^2 */
  IkValueKind kind;
  double value;       /* IK_VALUE_MANUAL: rad or m */
} IkCoordTask;

typedef struct {
  int nmarkers;
  const IkMarkerTask *markers;
  int ncoords;
  const IkCoordTask *coords;
  double accuracy;    /* convergence: largest step of a coordinate, rad or m; <= 0: 1e-8 */
  int max_iter;       /* Levenberg-Marquardt iterations per start; <= 0: 200 */
  int restarts;       /* extra headings of a cold frame (ik_solve_frame cold = 1); < 0: none, 0: 7 */
} IkTasks;

typedef struct IkSolver IkSolver;

/* Per-frame status bits (IkFrameInfo.status; 0 = solved). */
enum {
  IK_FRAME_UNDETERMINED = 1,  /* too few markers (and coordinate tasks) for the free coordinates */
  IK_FRAME_NOT_CONVERGED = 2  /* max_iter reached before the step fell below accuracy */
};

typedef struct {
  int status;          /* IK_FRAME_* bits */
  int nmarkers;        /* markers in the problem this frame (weight > 0, not missing) */
  int iterations;      /* Levenberg-Marquardt iterations (all starts) */
  double cost;         /* the weighted objective at the solution */
  double sq_error;     /* sum over those markers of |x_i - m_i|^2, m^2 (total_squared_error) */
  double rms;          /* sqrt(sq_error / nmarkers), m (marker_error_RMS) */
  double max;          /* largest |x_i - m_i|, m (marker_error_max) */
  int max_marker;      /* its task index (ik_marker_name), -1 when no marker */
} IkFrameInfo;

/* Compile the problem for the model tree and the tasks. Fails (HL_ERR_REF) on a task naming a
 * marker or coordinate the model lacks, HL_ERR_INPUT on negative weights. */
int ik_new(const ModelTree *t, const IkTasks *tasks, IkSolver **out, HlError *err);
IkSolver *ik_free(IkSolver *s); /* takes NULL, returns NULL */

const ModelTree *ik_tree(const IkSolver *s);       /* the tree the solver was built for */
int ik_nmarkers(const IkSolver *s);                 /* marker tasks, in IkTasks order */
const char *ik_marker_name(const IkSolver *s, int i);
int ik_nfree(const IkSolver *s);                    /* free coordinates */
int ik_is_free(const IkSolver *s, int coord);       /* 1 when the solver moves that coordinate */
/* Set the value a locked coordinate is held at (default: its default value); HL_ERR_INPUT when
 * coord is not locked. */
int ik_set_locked(IkSolver *s, int coord, double value, HlError *err);

/* Generate C for the solver's residual function, compile and load it (sx_func_compile: cached,
 * opts may be NULL); later solves use it. HL_OK, HL_INFO_FALLBACK when no compiler works (the
 * tape VM stays), < 0 on other failures (the VM stays). */
int ik_compile(IkSolver *s, const SxCodegenOpts *opts, HlError *err);

/* The model's default pose (ncoords): default values, clamped into range, couplers applied. */
void ik_default_pose(const IkSolver *s, double *q);

/* Solve one frame. markers: 3 per marker task (m, ground; NaN anywhere in a triple = missing).
 * coord_ref: ncoords values for IK_VALUE_FROM_FILE tasks (NaN or coord_ref NULL: that task is left
 * out this frame). q (ncoords): in, the start (cold = 0); out, the solution with locked and
 * coupled coordinates filled. cold = 1 ignores q: the joints on ground alone are fitted first (the
 * other coordinates at their defaults) from the default pose and from `restarts` other headings
 * (the rotation about the vertical turned by equal parts of a turn), then every coordinate from
 * the best of those. Returns HL_OK
 * (see info->status for undetermined or unconverged frames), HL_ERR_NUMERIC on NaN in the model's
 * values. info may be NULL. */
int ik_solve_frame(IkSolver *s, const double *markers, const double *coord_ref, double *q, int cold,
                   IkFrameInfo *info, HlError *err);

/* The tasks of an OpenSim IKTaskSet (osim_ik_setup.h): the tasks with apply = true, value types
 * mapped one to one. A marker task naming a marker the model lacks is left out, as OpenSim does,
 * and its name listed in *skipped (nskipped of them; may be NULL); a coordinate task naming an
 * unknown coordinate is an error (HL_ERR_REF, file:line of the task). Arrays come from arena a.
 * Accuracy, iterations and restarts are left at their defaults (0). */
struct OsimIkTask;
int ik_tasks_from_osim(const OsimModel *m, const char *file, const struct OsimIkTask *tasks, int ntasks, Arena *a,
                       IkTasks *out, const char ***skipped, int *nskipped, HlError *err);

/* The default tasks when no IK setup is given: every model marker whose columns (NAME_x...) the
 * marker table has, at weight 1, in model order. Arrays come from arena a; HL_ERR_NOMEM or HL_OK. */
int ik_tasks_every_marker(const OsimModel *m, const DataTable *markers, Arena *a, IkTasks *out);

/* The errors of one frame at given coordinates q (ncoords; the free ones are used, locked and
 * coupled ones taken as the solver would), without solving: info as ik_solve_frame fills it
 * (status 0, iterations 0). For comparing a pose found elsewhere (OpenSim's) on equal terms. */
void ik_frame_errors(IkSolver *s, const double *markers, const double *coord_ref, const double *q, IkFrameInfo *info);

/* The model's marker positions at q (ncoords, as ik_frame_errors reads it): 3 per marker task, m,
 * ground (for placing markers on a solved pose, as the ScaleTool's MarkerPlacer does). */
void ik_marker_positions(IkSolver *s, const double *q, double *pos);

/* ---- a whole trial ------------------------------------------------------------------------ */
typedef struct {
  size_t nframes;
  int ncoords;
  double *time;        /* nframes, s */
  double *q;           /* nframes * ncoords, row-major, rad or m */
  IkFrameInfo *info;   /* nframes */
  size_t nundetermined; /* frames with IK_FRAME_UNDETERMINED */
  size_t nunconverged;  /* frames with IK_FRAME_NOT_CONVERGED */
} IkResult;

/* The frames of a marker table (.trc read by data_table_read: columns <marker>_x/_y/_z in m)
 * with t0 <= time <= t1 (t0 > t1: every frame), each warm-started from the previous one (the
 * first cold). Every marker task must have its three columns in the table (HL_ERR_REF naming the
 * file and the marker otherwise). coords (may be NULL) gives the IK_VALUE_FROM_FILE values: its
 * columns named as the coordinates, in SI units, linearly interpolated at the frame times.
 * HL_ERR_INPUT when no frame is in the time range. */
int ik_solve_table(IkSolver *s, const DataTable *markers, const DataTable *coords, double t0, double t1,
                   IkResult **out, HlError *err);
IkResult *ik_result_free(IkResult *r); /* takes NULL, returns NULL */

/* The coordinates as OpenSim's IK writes them: a "Coordinates" .mot, inDegrees=yes (rotational
 * coordinates in degrees, translations in m), every model coordinate in model order. */
int ik_write_mot(const IkSolver *s, const IkResult *r, const char *path, HlError *err);
/* The marker errors per frame, OpenSim's _ik_marker_errors.sto (total_squared_error,
 * marker_error_RMS, marker_error_max, in m^2 and m) followed by three columns of hypoload's:
 * marker_error_max_index (1-based index into the marker list of the header, where
 * "marker<k>=<name>" names the markers; 0 when none), marker_count (markers in the frame) and
 * status (the IK_FRAME_* bits). */
int ik_write_errors(const IkSolver *s, const IkResult *r, const char *path, HlError *err);

#endif
