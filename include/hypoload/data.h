/* data.h: motion data — OpenSim tables, Butterworth filters, B-splines, GCV splines, gait
 * events, cropping and the trial pipelines that turn motion-capture files into the reference
 * trajectories a tracking problem follows.
 *
 * Units: everything handed out is SI (s, m, rad, N, N*m), except forces after a pipeline's
 * body-weight normalisation (unit "BW"). Degrees are converted to radians on read when a
 * header says inDegrees=yes (rotational columns only, see data_guess_unit); .trc marker
 * coordinates are converted from the file's Units (mm, cm, m) to m.
 *
 * Errors: every function that can fail returns an HL_* status (0 ok, < 0 failure) and, when
 * given an HlError, fills it with "file:line:col: what was expected". Library code never
 * prints. Ownership: a DataTable, DataSpline, DataReference or DataTrial is owned by the caller
 * and released with its _free function (which takes NULL and returns NULL). Inputs are never
 * modified or retained unless said so. */
#ifndef HYPOLOAD_DATA_H
#define HYPOLOAD_DATA_H

#include <stddef.h>

#include "hypoload/error.h"
#include "hypoload/arena.h"

/* ---------------------------------------------------------------------------------------- */
/* Tables                                                                                   */
/* ---------------------------------------------------------------------------------------- */

typedef enum { DATA_FMT_AUTO, DATA_FMT_STO, DATA_FMT_TRC, DATA_FMT_CSV, DATA_FMT_C3D } DataFormat;
typedef enum {
  DATA_HDR_NONE,    /* CSV: the first line holds the column labels */
  DATA_HDR_STORAGE, /* OpenSim Storage: title, version=, nRows=, nColumns=, inDegrees=, endheader */
  DATA_HDR_SIMM,    /* SIMM style: name, datacolumns, datarows, range, endheader */
  DATA_HDR_TRC      /* PathFileType marker header, two label lines */
} DataHeader;

/* A time series table. Column c's samples are data[c*nrows .. c*nrows + nrows-1]. */
typedef struct DataTable {
  Arena arena;        /* owns every string and array below */
  const char *path;   /* as given to the reader, or a label */
  const char *title;  /* first header line (Storage/SIMM name), "" if none */
  DataFormat format;
  DataHeader header;
  int in_degrees;     /* header said inDegrees: -1 absent, 0 no, 1 yes */
  size_t nrows;       /* samples */
  size_t ncols;       /* data columns, time excluded */
  const char **names; /* size ncols */
  const char **units; /* size ncols: SI unit after conversion ("rad", "m", "N", "N*m", "" unknown) */
  double *time;       /* size nrows, s, strictly increasing */
  double *data;       /* size nrows*ncols, column-major */
  size_t nkeys;       /* header key=value pairs, in file order */
  const char **keys, **values;
  size_t nnotes;      /* irregularities worth telling a user (not errors) */
  const char **notes;
  size_t ngaps;       /* missing values (.trc marker gaps), stored as NaN */
  const char *extra_header; /* written by data_table_write before a Storage file's endheader
                               (key=value lines, each ending in a newline); NULL none, and
                               never set by a reader */
  int digits;         /* significant digits data_table_write prints (1..17); 0 = 17, which
                         reads back exactly (never set by a reader) */
} DataTable;

typedef struct {
  DataFormat format;  /* DATA_FMT_AUTO: from the extension, then from the content */
  int keep_degrees;   /* 1: do not convert degrees to radians */
} DataReadOptions;

/* Reads a .mot/.sto (either header dialect), .trc, .csv or .c3d file (format DATA_FMT_C3D or the
 * extension .c3d: its markers, as data_table_read_c3d with DATA_C3D_MARKERS and no rotation).
 * opt may be NULL. */
int data_table_read(const char *path, const DataReadOptions *opt, DataTable **out,
                    HlError *err);
/* Which table of a C3D file data_table_read_c3d returns (include/hypoload/c3d.h, docs/DATA.md). */
typedef enum {
  DATA_C3D_MARKERS, /* the markers in the .trc layout (<label>_x/_y/_z, m; gaps NaN) */
  DATA_C3D_FORCES,  /* the force plates in OpenSim's GRF layout; a centre of pressure that is
                       undefined (below the threshold) is 0, as in the .mot files OpenSim reads */
  DATA_C3D_ANALOG   /* the scaled analog channels */
} DataC3dPart;
/* One table of a C3D file, its axes turned by rotation ("x-90", data_c3d_rotation; NULL: none);
 * the C3D reader's notes become the table's. HL_ERR_INPUT when the file has no such table. */
int data_table_read_c3d(const char *path, DataC3dPart part, const char *rotation, DataTable **out,
                        HlError *err);
/* Same, from memory (text need not be NUL-terminated); name is used in messages. */
int data_table_parse(const char *name, const char *text, size_t len, const DataReadOptions *opt,
                     DataTable **out, HlError *err);
DataTable *data_table_free(DataTable *t);
/* A new zero-filled table with the given labels (copied); units may be NULL. */
DataTable *data_table_new(size_t nrows, size_t ncols, const char *const *names,
                          const char *const *units);
/* Index of the column with this exact name, or -1. */
long data_table_find(const DataTable *t, const char *name);
static inline double *data_table_col(const DataTable *t, size_t c) { return t->data + c * t->nrows; }
/* Writes OpenSim Storage (.sto/.mot, version=1), CSV or .trc (by extension). in_degrees = 1
 * writes "rad" columns in degrees and says inDegrees=yes. A .trc needs <marker>_x/_y/_z column
 * triples in m (written in mm; NaN becomes an empty field, a gap). */
int data_table_write(const DataTable *t, const char *path, int in_degrees, HlError *err);
/* SI unit guessed from an OpenSim column name, given whether the header says degrees:
 * ..._tx/_ty/_tz (coordinate translations) and ..._px/py/pz m; names with "force" N;
 * "torque"/"moment" N*m; speeds (suffix _u, /speed) and accelerations per s; anything
 * else "rad" when in_degrees, else "". */
const char *data_guess_unit(const char *name, int in_degrees, int *is_angle);

/* ---------------------------------------------------------------------------------------- */
/* Butterworth low-pass filters                                                             */
/* ---------------------------------------------------------------------------------------- */

#define DATA_BUTTER_MAX_ORDER 16
/* Cascade of second-order sections (a first-order section has b[2] = a[2] = 0), each
 * H_k(z) = (b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2), a[k][0] = 1. */
typedef struct {
  int order;
  int nsec;
  double fc, fs; /* Hz */
  double b[DATA_BUTTER_MAX_ORDER / 2 + 1][3], a[DATA_BUTTER_MAX_ORDER / 2 + 1][3];
} DataButter;

/* Digital Butterworth low-pass of any order 1..16 by the bilinear transform with frequency
 * pre-warping, so |H(f)|^2 = 1 / (1 + (tan(pi f/fs) / tan(pi fc/fs))^(2 order)). */
int data_butter_lowpass(int order, double fc, double fs, DataButter *f);
/* |H| and phase (rad) of the cascade at frequency f (Hz). */
void data_butter_response(const DataButter *f, double freq, double *mag, double *phase);
/* One causal pass, state started at the steady state of x[0] (scipy's lfilter_zi * x[0]). */
void data_butter_pass(const DataButter *f, const double *x, size_t n, double *y);
/* Zero-lag forward-backward filtering (gain |H|^2, no phase shift). Edges: the signal is
 * extended at each end by odd reflection about its end value (2 x[0] - x[k]) over
 * padlen = 3 (order + 1) samples (scipy.signal.sosfiltfilt's default; fewer if n is short),
 * each pass starts from the steady state of its first padded value, then the padding is
 * dropped. y may alias x. work: data_filtfilt_work(f, n) doubles. Needs n >= 2. */
size_t data_filtfilt_work(const DataButter *f, size_t n);
int data_filtfilt(const DataButter *f, const double *x, size_t n, double *y, double *work);
/* OpenSim's Signal::LowpassIIR: a 3rd-order Butterworth (same design) run forwards and then
 * backwards as a direct-form recursion whose first 3 outputs of each pass are copies of the
 * input (no padding here: OpenSim pads the table first). work: n doubles. Needs n >= 4. */
int data_lowpass_opensim(double dt, double fc, const double *x, size_t n, double *y,
                         double *work);

/* ---------------------------------------------------------------------------------------- */
/* Splines (B-spline form; cubic B-splines and Woltring's GCV splines share it)              */
/* ---------------------------------------------------------------------------------------- */

typedef struct DataSpline {
  int degree;    /* k; order k+1 */
  size_t ncoef;  /* n coefficients */
  double *knots; /* size ncoef + degree + 1, non-decreasing */
  double *coef;  /* size ncoef */
} DataSpline;

DataSpline *data_spline_free(DataSpline *s);
/* Value and derivatives 0..nd (nd <= 7; those above the degree are 0) at x; outside the knot
 * range the end polynomial pieces are extended. */
void data_spline_eval(const DataSpline *s, double x, int nd, double *d);
/* Cubic interpolating B-spline with not-a-knot ends (reproduces cubics exactly; error
 * O(h^4)). t strictly increasing, n >= 2 (n = 2, 3 give a line or parabola). */
int data_bspline_interp(const double *t, const double *y, size_t n, DataSpline **out);
/* Cubic B-spline least-squares fit on nint uniform intervals over [t[0], t[n-1]], with
 * smoothing penalty lambda * integral (s'')^2 (lambda = 0: plain least squares, exact on
 * cubics when n >= nint + 3). w may be NULL (unit weights). */
int data_bspline_fit(const double *t, const double *y, const double *w, size_t n, size_t nint,
                     double lambda, DataSpline **out);

/* Woltring's (1986) generalized cross-validatory spline: the natural spline of degree 2m-1
 * minimising sum w_i (y_i - s(t_i))^2 + p * integral (s^(m))^2. m = 2 cubic, 3 quintic. */
typedef enum {
  DATA_GCV_INTERP, /* p = 0: the natural interpolating spline (OpenSim's error_variance = 0) */
  DATA_GCV_GIVEN_P, /* val = p */
  DATA_GCV_GCV,     /* p minimising the GCV criterion */
  DATA_GCV_DOF      /* p giving val effective degrees of freedom (trace of the hat matrix) */
} DataGcvMode;
typedef struct {
  double p;        /* smoothing parameter used */
  double gcv;      /* GCV criterion (RSS/n) / (1 - dof/n)^2; 0 when interpolating */
  double dof;      /* trace of the influence matrix */
  double rss;      /* weighted residual sum of squares */
} DataGcvInfo;
int data_gcvspl(const double *t, const double *y, const double *w, size_t n, int m,
                DataGcvMode mode, double val, DataSpline **out, DataGcvInfo *info);

/* ---------------------------------------------------------------------------------------- */
/* Gait events and cropping                                                                 */
/* ---------------------------------------------------------------------------------------- */

/* N: the vertical GRF above which a foot counts as in contact. The one value of this rule:
 * the event detector's default threshold, the tracker's stance threshold (TRACK_STANCE_N) and the
 * contact intervals of a synthesised hop all use it. */
#define DATA_STANCE_N 20.0

typedef struct {
  double threshold;  /* N; touchdown when vertical GRF rises through it (default DATA_STANCE_N) */
  double hysteresis; /* N; contact ends only below threshold - hysteresis (default 5 N) */
  double min_contact;/* s; shorter contacts are ignored as noise (default 0.02 s) */
  double min_flight; /* s; shorter gaps between contacts are bridged (default 0.02 s) */
} DataEventOptions;
void data_event_defaults(DataEventOptions *o);

typedef struct {
  size_t ntd, nto;
  double *td; /* touchdown times, s, increasing */
  double *to; /* take-off times, s, increasing */
} DataEvents;
/* Finds events in a vertical force signal; times are interpolated linearly at the threshold
 * crossing. A contact already under way at t[0] gives a take-off but no touchdown. The arrays
 * come from arena a. */
int data_events_detect(const double *t, const double *fy, size_t n, const DataEventOptions *o,
                       Arena *a, DataEvents *ev);

typedef enum { DATA_CROP_NONE, DATA_CROP_TD_TO_TD } DataCropKind;
typedef struct {
  DataCropKind kind;
  double before;  /* s before the first touchdown (default 0.15) */
  double after;   /* s after the next touchdown (default 0.15, spec section 10 OPEN 3) */
  int which;      /* use the which-th usable cycle (0 = first) */
} DataCrop;
/* touchdown_to_touchdown(before = 0.15 s): the study language's cropping rule. */
DataCrop data_crop_td_to_td(double before, double after);
/* Window [t0, t1] to simulate and [a0, a1] = [TD_k, TD_k+1] to analyse. Fails with
 * HL_ERR_EVENTS when no cycle fits inside [tmin, tmax] with its margins. */
int data_crop_window(const DataCrop *c, const DataEvents *ev, double tmin, double tmax,
                     double *t0, double *t1, double *a0, double *a1);

/* ---------------------------------------------------------------------------------------- */
/* Pipelines, references and trials                                                          */
/* ---------------------------------------------------------------------------------------- */

/* "cowburn2024" (the paper, spec section 6.1): kinematics, GRF and support force low-passed
 *   by the zero-lag Butterworth (order 2, 6 Hz, data_filtfilt; moments, which come from inverse
 *   dynamics of filtered data, are only interpolated), after a
 *   cubic B-spline resampling onto a uniform grid when the file's times are not uniform;
 *   the filtered samples are interpolated by a cubic not-a-knot B-spline, whose derivatives
 *   give velocities and accelerations; force columns (unit N) are divided by body weight.
 * "opensim" (OpenSim's InverseDynamicsTool, reproduced to 5e-9 N*m on case 05): kinematics are
 *   padded by n/2 rows of odd reflection, resampled at the smallest time step with a quintic
 *   interpolating spline when not uniform, filtered by OpenSim's 3rd-order IIR forwards and
 *   backwards (data_lowpass_opensim), and interpolated by the quintic natural GCV spline
 *   (cut-off <= 0: the quintic spline of the raw samples, as the tool does unfiltered);
 *   forces and moments are interpolated by cubic natural GCV splines (ExternalForce), not
 *   filtered, and stay in N.
 * "none": cubic not-a-knot B-spline interpolation of the raw samples. */
typedef enum { DATA_PIPE_COWBURN2024, DATA_PIPE_OPENSIM, DATA_PIPE_NONE } DataPipelineKind;
typedef struct {
  DataPipelineKind kind;
  double cutoff;       /* Hz, <= 0 disables filtering (default 6) */
  int order;           /* Butterworth order of the paper path (default 2) */
  int normalise_forces;/* divide force columns by body weight (paper default 1) */
} DataPipeline;
/* Fills p from a name ("cowburn2024"/"paper", "opensim", "none") with that path's defaults;
 * the caller may then change cutoff/order. */
int data_pipeline_named(const char *name, DataPipeline *p);

/* What a table holds; OpenSim's ID tool treats them differently (it filters only kinematics). */
typedef enum { DATA_ROLE_KINEMATICS, DATA_ROLE_FORCES, DATA_ROLE_MOMENTS } DataRole;

/* Smooth trajectories: one spline per column, in SI (or BW) units, valid on [t0, t1]. */
typedef struct DataReference {
  Arena arena;
  size_t ncols;
  const char **names, **units;
  DataSpline **splines; /* size ncols */
  double t0, t1;        /* the span to use (the crop window after data_trial_load) */
  size_t ngrid;         /* the pipeline's own sample times inside the data span: the */
  double *grid;         /* original times, or OpenSim's resampled grid (its output rows) */
} DataReference;
DataReference *data_reference_free(DataReference *r);
long data_reference_find(const DataReference *r, const char *name);
/* d[0..nd]: value and derivatives (nd <= 2) of column c at t. */
void data_reference_eval(const DataReference *r, size_t c, double t, int nd, double *d);
/* Applies pipeline p to the columns cols (NULL = all) of table tab over its whole time span.
 * body_weight (N) is used when p->normalise_forces; force columns (unit N) become BW. */
int data_reference_build(const DataTable *tab, const char *const *cols, size_t ncols,
                         DataRole role, const DataPipeline *p, double body_weight,
                         DataReference **out, HlError *err);
/* The reference sampled at n times: value/first/second derivative tables (any may be NULL). */
int data_reference_sample(const DataReference *r, const double *t, size_t n, DataTable **q,
                          DataTable **qd, DataTable **qdd);

/* Wildcard patterns: '*' matches any run of characters and '?' one character, neither one a
 * '/'. data_wild_match returns 1 when s matches pattern and appends what each wildcard matched,
 * in order, to cap (size capsize; NULL: not wanted), each followed by '\x1f'. A capsize below
 * DATA_WILD_CAP may be too small for long names: the match then fails. */
#define DATA_WILD_CAP 1024
int data_wild_match(const char *pattern, const char *s, char *cap, size_t capsize);
/* pattern with its wildcards replaced, in order, by the captures cap of data_wild_match
 * (wildcards beyond the captures are kept as written), into out (size outsize): "hop_*_grf.mot"
 * with the captures of "hop_*.mot" on hop_01.mot gives hop_01_grf.mot. 0, or -1 when out is
 * too small. */
int data_wild_fill(const char *pattern, const char *cap, char *out, size_t outsize);

/* Glob resolution and pairing. Files matching kin_glob are paired with the files matching
 * other_glob whose wildcard parts ('*', '?') are the same: "hop_*.mot" and "hop_*_grf.mot"
 * pair hop_01.mot with hop_01_grf.mot. Relative patterns are taken from base_dir (may be
 * NULL). Unmatched partners are NULL. */
typedef struct {
  size_t n;
  const char **kin;   /* size n, sorted */
  const char **other; /* size n, NULL when no partner */
} DataPairs;
int data_glob_pairs(const char *base_dir, const char *kin_glob, const char *other_glob, Arena *a,
                    DataPairs *out, HlError *err);

typedef struct {
  const char *name;        /* trial name used in messages (default: kinematics file stem) */
  const char *kinematics;  /* IK .mot (joint angles) */
  const char *grf;         /* GRF .mot, may be NULL */
  const char *moments;     /* ID .sto, may be NULL */
  const char *support;     /* support-system load cell file, may be NULL */
  const char *support_column; /* its force column (NULL: first column with unit N) */
  const char *event_column;/* vertical GRF column for events (NULL: data_find_vertical_force) */
  const char *const *event_columns; /* size nevent_columns: several vertical GRF columns whose
                              sum gives the events (several plates under one foot); used when
                              event_column is NULL and nevent_columns > 0 */
  size_t nevent_columns;
  const DataTable *grf_table; /* the GRF already read (a C3D's plates, the feet composed from
                              them): used instead of reading grf, which then only names it in
                              messages; not freed */
  const char *foot;        /* "right" (default when NULL) or "left": the foot whose touchdowns crop */
  DataPipeline pipeline;
  DataCrop crop;
  DataEventOptions events;
  double body_mass;        /* kg; body weight = body_mass * 9.81 N (spec: BW at 1 g) */
} DataTrialSpec;
void data_trial_spec_defaults(DataTrialSpec *s);
/* The vertical GRF column of a foot ("right"/"left"; NULL = right) among the columns ending in
 * "force_vy": one naming the side ("right"/"left", or starting "r_"/"l_") first; else OpenSim's
 * numbering (the unprefixed "ground_force_vy" is the first force, "1_ground_force_vy" the
 * second: right, then left, as in the example ExternalLoads files); else the first or second
 * such column. -1 when there is none. */
long data_find_vertical_force(const DataTable *grf, const char *foot);

typedef struct {
  double duration;       /* s, whole recording */
  double window0, window1;   /* s, cropped simulation window */
  double analysis0, analysis1; /* s, [TD1, TD2] */
  size_t ntouchdowns, ntakeoffs;
  double contact_time;   /* s, mean stance duration of complete contacts (0 if none) */
  double cycle_time;     /* s, mean TD-to-TD interval */
  double hop_frequency;  /* Hz, 1 / cycle_time (stride frequency for walking) */
} DataTrialSummary;

typedef struct DataTrial {
  Arena arena;
  const char *name;
  double body_weight;      /* N (body_mass * 9.81): multiply a "BW" column by it to get N */
  DataReference *angles;   /* coordinates (rad, m) */
  DataReference *grf;      /* all GRF columns (BW or N, m, N*m); NULL without GRF */
  DataReference *support;  /* one column "support_force" (BW or N); NULL without */
  DataReference *moments;  /* ID generalised forces; NULL without */
  DataEvents events;
  DataTrialSummary summary;
} DataTrial;
DataTrial *data_trial_free(DataTrial *t);
/* Reads the files, detects events on the GRF, applies the crop and the pipeline. A trial with
 * a crop rule but no detectable cycle fails with HL_ERR_EVENTS and a message naming it. */
int data_trial_load(const DataTrialSpec *spec, DataTrial **out, HlError *err);
/* One line: "name: 1.23 s, 3 touchdowns, 2 take-offs, contact 0.61 s, 0.93 Hz, window ...". */
int data_trial_summary_format(const DataTrial *t, char *buf, size_t size);
/* Writes the run outputs of a trial into dir: <name>_references.sto (every reference column,
 * prefixed by its group: angles., grf., support., moments.; sampled every dt seconds over the
 * window; angles in degrees as OpenSim expects) and <name>_summary.txt (the summary line and
 * the event times). */
int data_trial_write(const DataTrial *t, const char *dir, double dt, HlError *err);

#endif
