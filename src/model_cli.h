/* model_cli.h: helpers shared by the model subcommands (id, bodykin). */
#ifndef HYPOLOAD_MODEL_CLI_H
#define HYPOLOAD_MODEL_CLI_H
#include "hypoload/data.h"
/* Column of a coordinate: its name, or a 4.x state path ending in "/<name>/value" or "/<name>"; -1 if none. */
long model_cli_coord_column(const DataTable *t, const char *name);
#endif
