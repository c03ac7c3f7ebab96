/* cmd_id.h: helpers shared by the model subcommands (id, bodykin, so): coordinate columns, loads. */
#ifndef HYPOLOAD_MODEL_CLI_H
#define HYPOLOAD_MODEL_CLI_H
#include <stddef.h>

#include "hypoload/data.h"
#include "hypoload/model.h"
#include "hypoload/osim.h"
/* The one rule for finding a coordinate in a table's columns. Its value: the coordinate's name,
 * or a 4.x state path ending in "/<name>/value" or "/<name>"; -1 if none. */
long model_cli_coord_column(const DataTable *t, const char *name);
/* The factor to SI of coordinate q's column in table t, as OpenSim reads it: pi/180 for a
 * rotational coordinate of an inDegrees=yes table, else 1 (a coupled coordinate, such as
 * Rajagopal's knee_angle_r_beta, stays as written). */
double model_cli_coord_scale(const DataTable *t, const OsimCoordinate *q);
/* Its speed: "<name>_u" (3.x states), a 4.x state path ending in "/<name>/speed", else the value
 * rule (Kinematics_u files name speeds like coordinates); -1 if none. */
long model_cli_speed_column(const DataTable *t, const char *name);

enum { MODEL_CLI_MAX_LOADS = 64 };
/* The applied forces of an ExternalLoads file, ready for model_id_func_new: per force its
 * ModelLoadSpec and the column in gref of each point, force and torque component (-1: none). */
typedef struct {
  OsimExternalLoads *L;
  DataTable *grf;        /* the loads file's datafile */
  DataReference *gref;   /* its columns in use (OpenSim pipeline); NULL when none */
  int n;
  ModelLoadSpec spec[MODEL_CLI_MAX_LOADS];
  long col[MODEL_CLI_MAX_LOADS][9];
} ModelCliLoads;
/* Reads path and its datafile for model m, taking at most max (<= MODEL_CLI_MAX_LOADS) forces;
 * *dropped counts the applied forces beyond that. HL_OK, or a negative code with err: the
 * reader's (HL_ERR_IO, HL_ERR_SYNTAX, ...), HL_ERR_INPUT (no <datafile>), HL_ERR_REF (a body or
 * column the model or the file lacks). l keeps what was read: free it with
 * model_cli_loads_free either way. */
int model_cli_loads_read(const OsimModel *m, const char *path, int max, ModelCliLoads *l, int *dropped,
                         HlError *err);
/* The loads at time t: 9 per force (point, force, torque; 0 where the file has no column). */
void model_cli_loads_eval(const ModelCliLoads *l, double t, double *ld);
void model_cli_loads_free(ModelCliLoads *l);
#endif
