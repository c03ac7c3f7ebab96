/* run_files.c: the runner's file primitives: whole writes, atomic replacement, flat directories
 * (a cache entry is one) removed without following links and synced. */
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "run_impl.h"

int run_fsync_dir(const char *dir) {
  int fd = open(dir, O_RDONLY | O_DIRECTORY);
  if (fd < 0) return -1;
  int rc = fsync(fd);
  close(fd);
  return rc;
}

int run_write_all(int fd, const char *p, size_t n) {
  while (n) {
    ssize_t w = write(fd, p, n);
    if (w < 0) { if (errno == EINTR) continue; return -1; }
    p += w; n -= (size_t)w;
  }
  return 0;
}

static void dir_of(const char *path, char *dir, size_t cap) {
  const char *sl = strrchr(path, '/');
  if (!sl) snprintf(dir, cap, ".");
  else snprintf(dir, cap, "%.*s", (int)(sl - path) > 0 ? (int)(sl - path) : 1, path);
}

int run_write_atomic(const char *path, const char *data, size_t n) {
  char tmp[4096], dir[4096];
  snprintf(tmp, sizeof tmp, "%s.tmp%ld", path, (long)getpid());
  int fd = open(tmp, O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) return -1;
  if (run_write_all(fd, data, n) || fsync(fd)) { close(fd); unlink(tmp); return -1; }
  close(fd);
  if (rename(tmp, path)) { unlink(tmp); return -1; }
  dir_of(path, dir, sizeof dir);
  return run_fsync_dir(dir);
}

/* Remove the directory name (relative to the directory at, or AT_FDCWD) and the entries in it
 * (cache entries are flat). Never follows a symbolic link: a link in name's place is left alone
 * (O_NOFOLLOW), a link inside is removed itself, not its target (unlinkat), and a subdirectory
 * stops the removal. 0 when the directory is gone. */
int run_rm_flat_dir_at(int at, const char *name) {
  int fd = openat(at, name, O_RDONLY | O_NOFOLLOW | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return -1;
  DIR *d = fdopendir(fd);
  if (!d) { close(fd); return -1; }
  struct dirent *e;
  while ((e = readdir(d))) {
    if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, "..")) continue;
    unlinkat(fd, e->d_name, 0);
  }
  closedir(d);
  return unlinkat(at, name, AT_REMOVEDIR);
}

void run_rm_flat_dir(const char *dir) { run_rm_flat_dir_at(AT_FDCWD, dir); }

/* fsync every file of a flat directory and the directory itself. */
int run_fsync_flat_dir(const char *dir) {
  DIR *d = opendir(dir);
  if (!d) return -1;
  struct dirent *e;
  char p[4096];
  int rc = 0;
  while ((e = readdir(d))) {
    if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, "..")) continue;
    snprintf(p, sizeof p, "%s/%s", dir, e->d_name);
    int fd = open(p, O_RDONLY);
    if (fd < 0 || fsync(fd)) rc = -1;
    if (fd >= 0) close(fd);
  }
  closedir(d);
  return rc | run_fsync_dir(dir);
}
