/* osim_write.h: writing a model (.osim) back into the OpenSim document it was read from.
 *
 * osim_write_memory() parses the source document (with its whitespace and comments), reads it
 * once more as the original model and writes into it every value of m that differs from the
 * original: body masses, mass centres and inertias; joint frames (location_in_parent/location
 * in 2.x/3.x, the PhysicalOffsetFrames of a 4.x joint) and transform-axis functions; coordinate
 * defaults and ranges; coupler scale factors; marker locations and fixed flags; wrap-object
 * placement and dimensions; muscle parameters; path-point locations, ranges and moving-point
 * functions. A function that became scale * f is written as OpenSim does, the original element
 * moved inside a <MultiplierFunction> (or an existing multiplier's <scale> updated); any other
 * changed function is written out whole. Everything hypoload does not model (geometry,
 * appearance, controllers, probes, unknown forces, comments) stays as it was, so OpenSim opens
 * the result, and osim_read_memory on it gives m back (numbers are written with 17 digits).
 * Points given in a 4.x offset frame are written in that frame's coordinates.
 *
 * Errors: a model whose element counts differ from the source's (HL_ERR_INPUT), a changed offset
 * of a joint whose frame is a body itself or a chain of offset frames (HL_ERR_UNSUPPORTED). */
#ifndef HYPOLOAD_OSIM_WRITE_H
#define HYPOLOAD_OSIM_WRITE_H

#include <stddef.h>

#include "hypoload/error.h"
#include "hypoload/osim.h"

typedef struct {
  const char *name;           /* the model's new name attribute; NULL keeps it */
  const double *frame_scale;  /* 3 per body (model order), or NULL: the factors a scaling applied
                                 to m, for what m does not hold but OpenSim scales with the
                                 body: display geometry scale_factors, the translations of offset
                                 frames among a 4.x body's <components> */
} OsimWriteOptions;

/* HL_OK with *out (NUL-terminated, hl_free it) and *outlen. opt may be NULL. */
int osim_write_memory(const OsimModel *m, const char *src, size_t src_len,
                      const OsimWriteOptions *opt, char **out, size_t *outlen, HlError *err);
int osim_write_file(const OsimModel *m, const char *src, size_t src_len,
                    const OsimWriteOptions *opt, const char *path, HlError *err);

/* The model's text with the markers of a MarkerSet document added (OpenSim's GenericModelMaker
 * marker_set_file): a model marker of the same name is replaced, others are appended, each
 * written in the model's layout (4.x socket_parent_frame or 2.x/3.x body). Markers may be in
 * either layout. HL_OK with *out (NUL-terminated, hl_free) and *outlen. */
int osim_merge_marker_set(const char *model_xml, size_t model_len, const char *markers_xml,
                          size_t markers_len, const char *markers_name, char **out,
                          size_t *outlen, HlError *err);

#endif
