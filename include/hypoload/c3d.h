/* c3d.h: reading C3D motion-capture files (the C3D.org user guide's format) into the tables the
 * data module uses: markers in the .trc layout, force-plate loads in OpenSim's GRF .mot layout
 * and the analog channels as recorded.
 *
 * What is read: the header block, the parameter section (groups and parameters of every type,
 * arrays of up to 7 dimensions, locked names), the processor formats Intel (84), DEC (85, with
 * VAX F-floats) and SGI/MIPS (86, big-endian), integer data scaled by POINT:SCALE and float data,
 * 3-D points with their residual word (negative: the marker is missing in that frame, stored as
 * NaN), analog channels scaled by ANALOG:GEN_SCALE, SCALE and OFFSET, and force platforms of types
 * 1 to 4. docs/DATA.md ("C3D") gives the conventions and the plate equations.
 *
 * Units: markers and plate geometry are converted from POINT:UNITS to m; forces are in N,
 * moments in N*m (moment channels whose ANALOG:UNITS say "Nmm" are divided by 1000; without a
 * unit the point unit is assumed), the analog table keeps the scaled channel values in the
 * file's ANALOG:UNITS.
 *
 * Errors: HL_ERR_SYNTAX for a malformed or truncated file, HL_ERR_UNSUPPORTED for a valid file
 * hypoload does not handle (e.g. an unknown processor type, a plate type above 4), each with a
 * message naming the file and what was expected. Every count and offset is checked against the
 * file size before anything is allocated. Ownership: a C3dData belongs to the caller. */
#ifndef HYPOLOAD_C3D_H
#define HYPOLOAD_C3D_H

#include <stddef.h>

#include "hypoload/data.h"
#include "hypoload/error.h"

typedef struct {
  double threshold; /* N: below this vertical force (|Fz| of the plate) the centre of pressure is
                       NaN and the free moment 0 (default DATA_STANCE_N) */
  double rot[9];    /* lab -> output rotation, row-major, applied to markers, forces, centres of
                       pressure and moments (default identity; see data_c3d_rotation) */
} C3dOptions;
void data_c3d_defaults(C3dOptions *o);
/* Parses a rotation: axis rotations "x-90", "x-90,y180", "z90 y-90" ... (axis x, y or z, angle
 * in degrees), applied in the order written about the fixed lab axes, so "x-90,z90" is
 * Rz(90) Rx(-90). "none" or "" is the identity. R is row-major. 0, or HL_ERR_INPUT. */
int data_c3d_rotation(const char *spec, double R[9], HlError *err);

/* One force platform, in SI units and lab coordinates. */
typedef struct {
  int type;            /* 1..4 (C3D user guide) */
  double corners[12];  /* m: corners 1..4, x y z each; corner 1 in the plate's +x +y quadrant,
                          2 in -x +y, 3 in -x -y, 4 in +x -y */
  double origin[3];    /* m, plate frame: types 2 and 4: the centre of the working surface from
                          the transducer origin (z <= 0, the plate's z points down into it);
                          type 3: Kistler's a, b, az0 */
  double cal[36];      /* type 4: loads = cal * channels, cal[i + 6 j] = row i, column j */
  size_t channel[8];   /* 0-based analog channels used: 6 (types 1, 2, 4) or 8 (type 3) */
} C3dPlate;

/* The ground reaction on the body standing on plate p from its scaled channel values ch (N, N*m,
 * m as said above; 6 or 8 values): out[0..2] force (N), out[3..5] centre of pressure (m, on the
 * working surface), out[6..8] free moment (N*m, along the plate normal), all in the lab frame.
 * Below the threshold (|Fz| < threshold) the centre of pressure is NaN and the free moment 0. */
void data_c3d_plate_wrench(const C3dPlate *p, const double *ch, double threshold, double out[9]);

typedef struct C3dData {
  Arena arena;
  const char *path;
  int processor;          /* 84 Intel, 85 DEC, 86 SGI/MIPS */
  int is_float;           /* data stored as floats (POINT:SCALE < 0) */
  double point_scale;     /* POINT:SCALE */
  double point_rate;      /* Hz */
  double analog_rate;     /* Hz (0 without analog channels) */
  size_t analog_per_frame;/* analog samples per 3-D frame */
  long first_frame, last_frame; /* 1-based frame numbers */
  size_t npoints, nanalog, nframes, nplates;
  const char *point_units;/* as written ("mm") */
  double rot[9];          /* the lab -> output rotation applied (C3dOptions.rot) */
  double threshold;       /* N, C3dOptions.threshold */
  C3dPlate *plates;       /* size nplates */
  DataTable *markers;     /* .trc layout: <label>_x/_y/_z in m, gaps NaN; time from the first frame */
  DataTable *analog;      /* scaled channels at the analog rate (NULL without channels) */
  DataTable *forces;      /* GRF .mot layout at the analog rate (NULL without plates): per plate
                             ground_force_vx/vy/vz, ground_force_px/py/pz, ground_torque_x/y/z,
                             prefixed "" for plate 1, "1_" for plate 2, "2_" ... (OpenSim's example
                             files); CoP NaN below the threshold */
  size_t nnotes;
  const char **notes;     /* things worth telling a user (not errors) */
  const struct C3dParamSet *params; /* the parameter section, for data_c3d_param_num */
} C3dData;

/* Reads a C3D file; opt may be NULL (defaults). */
int data_c3d_read(const char *path, const C3dOptions *opt, C3dData **out, HlError *err);
/* Same, from memory; name is used in messages. */
int data_c3d_parse(const char *name, const unsigned char *buf, size_t len, const C3dOptions *opt,
                   C3dData **out, HlError *err);
C3dData *data_c3d_free(C3dData *d);

/* ---- the load on each foot (src/data_c3d_feet.c) ----
 * Without an ExternalLoads file to say which plate loads which foot, each plate's contact periods
 * (the stance rule of data_events_detect with ev, default DATA_STANCE_N and its hysteresis, on
 * the plate's vertical force) are given to the foot whose markers are nearest its mean centre of
 * pressure over the period (horizontal distance to the mean of the foot's markers over the
 * period). Foot markers are those whose label names a side and a part of the foot (data_c3d_foot_
 * marker). The loads of the plates on one foot are summed into one force, applied at the point of
 * the floor where the summed moment leaves only a vertical free moment: with h the vertical-force-
 * weighted mean height of the plates' centres of pressure and M = sum(P_i x F_i + T_i),
 * P = ((M_z + h F_x)/F_y, h, (h F_z - M_x)/F_y), T_y = M_y - (P_z F_x - P_x F_z) (one plate:
 * its own centre of pressure and free moment). Where the foot's vertical force is below the
 * threshold its centre of pressure and free moment are 0. The output is OpenSim's two-foot GRF
 * layout at the analog rate: ground_force_v?, ground_force_p?, ground_torque_? for the right foot,
 * the same prefixed "1_" for the left (the layout of OpenSim's example files, whose
 * ExternalLoads apply the first to calcn_r and the second to calcn_l).
 * Needs the output frame to be OpenSim's, y up (the plates' normal along y after d->rot; a Z-up
 * lab needs the rotation x-90): HL_ERR_INPUT otherwise, and when the file has no plates or no
 * foot marker of either side. */
typedef struct {
  size_t nmarkers[2];   /* foot markers found: right, left */
  size_t ncontacts;     /* plate contact periods */
  size_t nassigned[2];  /* of them, given to the right foot, the left foot */
} C3dFeetInfo;
/* 0 when every plate's normal lies along y in the output frame (OpenSim's vertical, after
 * d->rot), else HL_ERR_INPUT naming the plate and suggesting the rotation. */
int data_c3d_check_vertical(const C3dData *d, HlError *err);
int data_c3d_feet(const C3dData *d, const DataEventOptions *ev, DataTable **out, C3dFeetInfo *info,
                  HlError *err);
/* The side of a foot marker from its label: 0 right, 1 left, -1 not a foot marker. A foot marker
 * names a side (a leading R or L before the part, "R_"/"L_", "right"/"left", or a trailing
 * "_R"/"_L"; a "Subject:" prefix is skipped) and a part of the foot: heel (HEE, HEEL), toe (TOE),
 * ankle (ANK), malleolus (MAL), metatarsals (MT, MET, FM), calcaneus (CAL, FCC) or FOOT. Case is
 * ignored: RHEE, LTOE, R_HEEL, heel_l, LeftToe are foot markers; RKNE, LASI are not. */
int data_c3d_foot_marker(const char *label);

/* Writes d->forces (which must exist) as an OpenSim GRF file (Storage version 1, .mot/.sto by
 * the path): the centres of pressure that are NaN below the threshold are written as 0, the
 * convention of OpenSim's GRF files (its readers refuse NaN). */
int data_c3d_write_forces(const C3dData *d, const char *path, HlError *err);

/* The value of parameter GROUP:NAME (case-insensitive) as numbers: up to max values into v,
 * returns how many the parameter has, or -1 when it is absent or of type char. */
long data_c3d_param_num(const C3dData *d, const char *group, const char *name, double *v, size_t max);

#endif
