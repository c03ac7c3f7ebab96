/* fs.h: the small filesystem helpers every layer shares (create a directory tree, read a file). */
#ifndef HYPOLOAD_FS_H
#define HYPOLOAD_FS_H

#include <stdbool.h>
#include <stddef.h>
#include <sys/types.h>
#include "hypoload/error.h"

/* Creates dir and its missing parents with permissions mode (like `mkdir -p`); a directory
 * that already exists is fine. Fails with HL_ERR_IO naming the directory it could not create
 * (e->file is that directory), HL_ERR_LIMIT for a path longer than 4095 bytes. errno is left as
 * the failing call set it. */
int fs_mkdir_p(const char *dir, mode_t mode, HlError *e);

/* How fs_read_file reads; NULL: any file, no size limit. */
typedef struct {
  size_t max_bytes;  /* refuse larger files (HL_ERR_LIMIT); 0: no limit */
  bool regular_only; /* refuse pipes, devices and directories (HL_ERR_LIMIT) */
} FsReadOpts;

/* Reads the whole file at path into *data (hl_malloc'd, NUL-terminated after *len bytes; free
 * with hl_free). On failure *data is NULL and e (may be NULL) says why, with e->file = path:
 * HL_ERR_IO "cannot open: <reason>" or "read error", HL_ERR_NOMEM "out of memory",
 * HL_ERR_LIMIT "not a regular file or too large". errno is left as the failing call set it. */
int fs_read_file(const char *path, const FsReadOpts *opt, char **data, size_t *len, HlError *e);

/* Is path (symbolic links followed) a regular file of at most max_bytes bytes (0: any size)?
 * HL_OK, or e (may be NULL; e->file = path, the message without the path) says what it is:
 * HL_ERR_IO "does not exist" / "cannot open: <reason>", HL_ERR_INPUT "is a FIFO, not a regular
 * file" (likewise "is a device", "is a directory", "is a socket"), HL_ERR_LIMIT "is larger than
 * N bytes". Reading a FIFO or a device as an input would block or never end: check first. */
int fs_check_regular(const char *path, size_t max_bytes, HlError *e);

#endif
