/* osim_ik_setup.h: OpenSim's InverseKinematicsTool setup (.xml) and IKTaskSet reader.
 *
 * osim_ik_setup_read_file() turns a setup document into plain C (the same reader conventions as
 * osim.h: libxml2, no printing, errors "file:line: message" naming the element). File names are
 * kept as written and also resolved as OpenSim does: relative to the setup file's folder (an
 * absolute name stays as it is). An <IKTaskSet file="tasks.xml"/> reference is read from that
 * file. Ownership: the setup owns everything it points to; osim_ik_setup_free() releases it. */
#ifndef HYPOLOAD_OSIM_IK_SETUP_H
#define HYPOLOAD_OSIM_IK_SETUP_H

#include <stdbool.h>

#include "hypoload/arena.h"
#include "hypoload/error.h"

/* IKCoordinateTask value_type (ORDER as ik.h's IkValueKind). */
typedef enum { OSIM_IK_DEFAULT_VALUE, OSIM_IK_MANUAL_VALUE, OSIM_IK_FROM_FILE } OsimIkValueType;

typedef struct OsimIkTask {
  const char *name;
  int line;
  bool is_marker;          /* IKMarkerTask; else IKCoordinateTask */
  bool apply;              /* default true */
  double weight;           /* default 0, as OpenSim 4 (a task without <weight> has no effect) */
  OsimIkValueType value_type; /* coordinate tasks; default default_value */
  double value;            /* manual_value, as written (rad or m) */
} OsimIkTask;

typedef struct {
  Arena arena;
  const char *file;         /* as given to the reader */
  const char *name;         /* the tool's name attribute, "" when none */
  const char *model_file;   /* resolved paths below; NULL when the element is absent or empty */
  const char *marker_file;
  const char *coordinate_file;
  const char *output_motion_file;
  const char *results_directory;
  double constraint_weight; /* INFINITY for "Inf" or when absent */
  double accuracy;          /* NaN when absent */
  double time_range[2];     /* NaN NaN when absent */
  int ntasks;
  OsimIkTask *tasks;
  int nwarnings; const char **warnings;
} OsimIkSetup;

int osim_ik_setup_read_file(const char *path, OsimIkSetup **out, HlError *err);
int osim_ik_setup_read_memory(const char *buf, size_t len, const char *name, OsimIkSetup **out, HlError *err);
OsimIkSetup *osim_ik_setup_free(OsimIkSetup *s); /* takes NULL, returns NULL */

#endif
