/* osim_impl.h: XML helpers shared by the .osim and ExternalLoads readers (libxml2 DOM). */
#ifndef HYPOLOAD_OSIM_IMPL_H
#define HYPOLOAD_OSIM_IMPL_H

#include <libxml/tree.h>
#include <stdbool.h>

#include "hypoload/error.h"
#include "hypoload/osim.h"

/* Reading context: the first error wins; warnings accumulate (growable array of strings). */
typedef struct {
  Arena *arena;
  const char *file;
  HlError *err;
  int status;
  const char ***warnings; /* -> owner's warnings array */
  int *nwarnings;
  int wcap;
} OsimRd;

/* Parse buf into a DOM (no network, big line numbers, no printing); NULL and err on failure. */
xmlDoc *osim_xml_parse(OsimRd *rd, const char *buf, size_t len);
/* Read a whole file into memory (hl_malloc; caller hl_free); NULL and err on failure. */
char *osim_slurp(OsimRd *rd, const char *path, size_t *len);

int osim_line(const xmlNode *n);
const char *osim_name_attr(const xmlNode *n); /* "" when absent */
bool osim_is(const xmlNode *n, const char *name);
xmlNode *osim_child(const xmlNode *n, const char *name);   /* first element child so named */
/* A socket property: <name> (4.x) or <name_connectee_name> (4.0 pre-release, Version 305xx). */
xmlNode *osim_socket(const xmlNode *n, const char *name);
xmlNode *osim_first_elem(const xmlNode *n);                 /* first element child */
xmlNode *osim_next_elem(const xmlNode *n);                  /* next element sibling */
const char *osim_text(const xmlNode *n);                    /* text content (first text node), "" */
/* Trimmed copy of a child's text into the arena; NULL when the child is absent. */
const char *osim_child_str(OsimRd *rd, const xmlNode *n, const char *name);
/* Numbers in the text of n: parses up to max, returns how many were found, -1 on junk. */
int osim_nums(const char *s, double *out, int max);
/* Exactly k numbers from child `name` into out; absent child leaves out untouched (returns 0).
 * Returns 1 when read, -1 (error recorded) when present but malformed. */
int osim_child_vec(OsimRd *rd, const xmlNode *n, const char *name, double *out, int k);
int osim_child_num(OsimRd *rd, const xmlNode *n, const char *name, double *out);
int osim_child_bool(OsimRd *rd, const xmlNode *n, const char *name, bool *out);

/* Record an error (first one kept) naming the element, its name attribute and the line. */
int osim_fail(OsimRd *rd, const xmlNode *n, int code, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
void osim_warn(OsimRd *rd, const xmlNode *n, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

/* The tasks of an <IKTaskSet> element appended to *tasks (growable, hl_free; *cap its capacity):
 * the IK setup's and the ScaleTool MarkerPlacer's task sets (osim_ik_setup.c). */
struct OsimIkTask;
void osim_ik_tasks_parse(OsimRd *rd, const xmlNode *set, struct OsimIkTask **tasks, int *ntasks, int *cap);

/* Generic growable array push: returns a pointer to the new zeroed slot, NULL on OOM. */
void *osim_push(void **arr, int *n, int *cap, size_t size);

#endif
