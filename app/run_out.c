/* run_out.c: the output folder of a run: hypoload's ownership marker and the lock that keeps two
 * runs out of one folder. */
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <string.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include "hypoload/fs.h"
#include "run.h"
#include "run_impl.h"

static const char marker_text[] =
    "This folder is written by hypoload (hypoload run / report): results, report and cache.\n";

/* Is dir empty (no entry but . and ..)? 1, 0, or -1 when it cannot be listed. */
static int dir_empty(const char *dir) {
  DIR *d = opendir(dir);
  if (!d) return -1;
  struct dirent *e;
  int empty = 1;
  while (empty && (e = readdir(d)))
    if (strcmp(e->d_name, ".") && strcmp(e->d_name, "..")) empty = 0;
  closedir(d);
  return empty;
}

static int is_kind(const char *dir, const char *name, mode_t kind) {
  char p[4096];
  struct stat st;
  snprintf(p, sizeof p, "%s/%s", dir, name);
  return lstat(p, &st) == 0 && (st.st_mode & S_IFMT) == kind;
}

int run_out_claim(const char *dir, int force, int *lock_fd, HlError *err) {
  *lock_fd = -1;
  struct stat st;
  int existed = stat(dir, &st) == 0;
  if (existed && !S_ISDIR(st.st_mode))
    return hl_error(err, HL_ERR_INPUT, "%s: the output folder is not a directory", dir);
  HlError fe;
  if (!existed && fs_mkdir_p(dir, 0755, &fe) != HL_OK)
    return hl_error(err, HL_ERR_INPUT, "%s: cannot create: %s", fe.file, strerror(errno));
  /* Ours: the marker, or (folders of hypoload before the marker) a manifest and a cache. */
  int ours = is_kind(dir, RUN_OUT_MARKER, S_IFREG) ||
             (is_kind(dir, "manifest.json", S_IFREG) && is_kind(dir, "cache", S_IFDIR));
  if (!ours) {
    int empty = dir_empty(dir);
    if (empty < 0) return hl_error(err, HL_ERR_INPUT, "%s: cannot list: %s", dir, strerror(errno));
    if (!empty && !force)
      return hl_error(err, HL_ERR_INPUT,
                      "%s: the folder exists, is not empty and was not made by hypoload; give another "
                      "--out, or --force to write into it", dir);
  }
  char p[4096];
  snprintf(p, sizeof p, "%s/%s", dir, RUN_OUT_LOCK);
  int fd = open(p, O_RDWR | O_CREAT | O_NOFOLLOW | O_CLOEXEC, 0644);
  if (fd < 0) return hl_error(err, HL_ERR_INPUT, "%s: cannot create: %s", p, strerror(errno));
  if (flock(fd, LOCK_EX | LOCK_NB)) {
    int busy = errno == EWOULDBLOCK;
    int saved = errno;
    close(fd);
    if (busy)
      return hl_error(err, HL_ERR_INPUT, "%s: another hypoload run is using this folder (it holds %s); "
                      "wait for it to end or give another --out", dir, p);
    return hl_error(err, HL_ERR_INPUT, "%s: cannot lock: %s", p, strerror(saved));
  }
  if (!ours) {
    snprintf(p, sizeof p, "%s/%s", dir, RUN_OUT_MARKER);
    if (run_write_atomic(p, marker_text, sizeof marker_text - 1)) {
      int saved = errno;
      close(fd);
      return hl_error(err, HL_ERR_INPUT, "%s: cannot write: %s", p, strerror(saved));
    }
  }
  *lock_fd = fd;
  return HL_OK;
}

void run_out_release(int lock_fd) {
  if (lock_fd >= 0) close(lock_fd); /* closing the descriptor drops the flock */
}
