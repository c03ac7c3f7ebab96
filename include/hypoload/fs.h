/* fs.h: the small filesystem helpers every layer shares (create a directory tree, read a file). */
#ifndef HYPOLOAD_FS_H
#define HYPOLOAD_FS_H

#include <stdbool.h>
#include <stdio.h>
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

/* ---- inputs: regular files of bounded size (issue 23) --------------------------------------- */

/* The largest inputs hypoload reads: a generous cap that stops a device or a runaway file from
 * filling memory. */
#define FS_MAX_TABLE_BYTES ((size_t)1 << 30)  /* .mot/.sto/.trc/.csv tables: 1 GiB */
#define FS_MAX_MODEL_BYTES ((size_t)256 << 20) /* .osim models: 256 MiB */

/* What is at path when it is not a regular file, as a phrase that follows the file's name:
 * "does not exist", "is a directory", "is a FIFO (named pipe)", "is a character device",
 * "is a block device", "is a socket", "cannot be read: <reason>". NULL for a regular file
 * (a symlink to one included). The string is a literal or written into buf (size n). */
const char *fs_describe(const char *path, char *buf, size_t n);

/* Checks that path (symbolic links followed) is a regular file of at most max bytes (0: no
 * limit), the one check of every input: reading a FIFO or a device would block or never end,
 * so check before opening. Fails with e->file = path and e->msg: HL_ERR_IO "does not exist" (or "cannot be read: <reason>"), HL_ERR_INPUT
 * "is a directory, not a regular file" (FIFO, device...), HL_ERR_LIMIT "larger than the N MiB
 * limit for this kind of file". */
int fs_check_input(const char *path, size_t max, HlError *e);

/* ---- writing a file through a temporary renamed into place (issue 23) ------------------------ */

/* A temporary beside its target, created with O_CREAT | O_EXCL | O_NOFOLLOW under a name no
 * other process or call uses ("<target>.tmp-<pid>-<attempt>-<random>"): a symlink planted
 * beside the target is never followed, and concurrent writers never share a temporary. */
typedef struct {
  FILE *f;         /* write the contents here */
  char tmp[4200];  /* the temporary's path */
  char path[4096]; /* the target */
} FsTmp;

/* Opens a temporary for target path. Fails with HL_ERR_IO naming the temporary ("cannot
 * create"), HL_ERR_LIMIT for a path too long; errno is left as the failing call set it. */
int fs_tmp_open(FsTmp *t, const char *path, HlError *e);

/* Closes the temporary (after fsync when sync is true) and renames it over the target. On any
 * failure the temporary is removed and e says "write failed" or "cannot rename the temporary
 * file" naming the target; errno is left as the failing call set it. */
int fs_tmp_commit(FsTmp *t, bool sync, HlError *e);

/* Closes and removes the temporary without touching the target. */
void fs_tmp_abort(FsTmp *t);

#endif
