/* osim_scale.h: OpenSim's ScaleTool setup file (and ScaleSet files) read into plain C structs.
 *
 * A ScaleTool document holds the subject (mass, height, age), the GenericModelMaker (the
 * generic model and the marker set put on it), the ModelScaler (scaling order, MeasurementSet of
 * marker pairs and the bodies/axes each measurement scales, the manual ScaleSet, the static
 * trial and its time range, preserve_mass_distribution, output files) and the MarkerPlacer
 * (IKTaskSet, static trial, time range, output files). Sets may be given inline or as a
 * reference (<MeasurementSet file="x.xml"/>, as OpenSim allows). File names are resolved
 * relative to the setup file's folder, as OpenSim does; "" and "Unassigned" mean none (NULL).
 *
 * Errors: "file:line: <Element name="x">: what was found, what was expected" (osim.h style);
 * nothing is printed. Ownership: the setup owns everything it points to (osim_scale_setup_free). */
#ifndef HYPOLOAD_OSIM_SCALE_H
#define HYPOLOAD_OSIM_SCALE_H

#include <stdbool.h>
#include <stddef.h>

#include "hypoload/arena.h"
#include "hypoload/error.h"
#include "hypoload/osim_ik_setup.h" /* OsimIkTask: the MarkerPlacer's IKTaskSet */

typedef struct {
  const char *a, *b;         /* marker names */
} OsimMarkerPair;

typedef struct {
  const char *body;
  bool axis[3];              /* X, Y, Z: which of the body's factors the measurement sets */
} OsimBodyScale;

typedef struct {
  const char *name;
  int line;
  bool apply;
  int npairs;  OsimMarkerPair *pairs;
  int nbodies; OsimBodyScale *bodies;
} OsimMeasurement;

/* One <Scale> of a ScaleSet: the factors of a segment (body). */
typedef struct {
  const char *segment;
  int line;
  double s[3];
  bool apply;
} OsimScale;

typedef enum { OSIM_SCALE_MEASUREMENTS, OSIM_SCALE_MANUAL } OsimScaleStep;
enum { OSIM_SCALE_MAX_STEPS = 8 };

typedef struct {
  Arena arena;
  const char *file;          /* as given */
  const char *name;          /* the ScaleTool's name: the scaled model's name */
  double mass;               /* kg; <= 0 (or absent, -1): masses are not set to a total */
  double height, age;        /* informational (mm, years), NaN when absent */
  /* GenericModelMaker */
  const char *model_file;
  const char *marker_set_file;
  /* ModelScaler */
  bool scaler_apply;
  int norder;  OsimScaleStep order[OSIM_SCALE_MAX_STEPS];
  int nmeasurements; OsimMeasurement *measurements;
  int nscales; OsimScale *scales;        /* the manual ScaleSet */
  const char *marker_file;
  double time_range[2];      /* s; -inf, inf when absent */
  bool preserve_mass_distribution;
  const char *output_model_file, *output_scale_file;
  /* MarkerPlacer */
  bool placer_apply;
  int ntasks; OsimIkTask *tasks;          /* the IKTaskSet, read as osim_ik_setup.h reads it */
  const char *placer_marker_file, *coordinate_file;
  double placer_time_range[2];
  const char *output_motion_file, *placer_output_model_file, *output_marker_file;
  double max_marker_movement; /* m; < 0: no limit */
} OsimScaleSetup;

int osim_scale_setup_read(const char *path, OsimScaleSetup **out, HlError *err);
/* The same from memory; `name` is the file name used in messages and to resolve file names. */
int osim_scale_setup_read_memory(const char *buf, size_t len, const char *name,
                                 OsimScaleSetup **out, HlError *err);
OsimScaleSetup *osim_scale_setup_free(OsimScaleSetup *s); /* takes NULL, returns NULL */

/* A ScaleSet document (a ModelScaler's manual set, or the output_scale_file layout): its
 * scales (arena a) in *out, their count in *n. */
int osim_scale_set_read(const char *path, Arena *a, OsimScale **out, int *n, HlError *err);

/* The measurements of a MeasurementSet document (or of a ScaleTool setup's ModelScaler) into
 * `into`, replacing the ones it had (strings in into's arena). */
int osim_measurement_set_read(const char *path, OsimScaleSetup *into, HlError *err);

#endif
