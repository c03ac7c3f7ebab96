/* fs.c: creating a directory tree and reading a whole file, with the failure in an HlError. */
#include "hypoload/fs.h"

#include <errno.h>
#include <fcntl.h>
#include <stdint.h>
#include <time.h>
#include <unistd.h>
#include <sys/random.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include "hypoload/arena.h"

enum { FS_PATH_MAX = 4096, FS_READ_CHUNK = 1 << 16 };

static int fail(HlError *e, int code, const char *path, int saved_errno, const char *fmt,
                const char *reason) {
  hl_error_at(e, code, (HlLoc){path, 0, 0}, fmt, reason);
  errno = saved_errno;
  return code;
}

int fs_mkdir_p(const char *dir, mode_t mode, HlError *e) {
  char buf[FS_PATH_MAX];
  size_t n = strlen(dir);
  if (n == 0) return fail(e, HL_ERR_IO, dir, ENOENT, "%s", "cannot create directory");
  if (n >= sizeof buf) return fail(e, HL_ERR_LIMIT, dir, ENAMETOOLONG, "%s", "path too long");
  memcpy(buf, dir, n + 1);
  for (char *p = buf + 1; *p; p++) {
    if (*p != '/') continue;
    *p = '\0';
    if (mkdir(buf, mode) != 0 && errno != EEXIST)
      return fail(e, HL_ERR_IO, buf, errno, "%s", "cannot create directory");
    *p = '/';
  }
  if (mkdir(buf, mode) != 0 && errno != EEXIST)
    return fail(e, HL_ERR_IO, dir, errno, "%s", "cannot create directory");
  return HL_OK;
}

int fs_read_file(const char *path, const FsReadOpts *opt, char **data, size_t *len, HlError *e) {
  *data = NULL;
  if (len) *len = 0;
  size_t max = opt ? opt->max_bytes : 0;
  size_t cap = FS_READ_CHUNK;
  if (opt && (opt->regular_only || max)) {
    struct stat st;
    if (stat(path, &st) != 0) return fail(e, HL_ERR_IO, path, errno, "cannot open: %s", strerror(errno));
    if ((opt->regular_only && !S_ISREG(st.st_mode)) || (max && (size_t)st.st_size > max))
      return fail(e, HL_ERR_LIMIT, path, errno, "%s", "not a regular file or too large");
    if (S_ISREG(st.st_mode)) cap = (size_t)st.st_size + 1;
  }
  FILE *f = fopen(path, "rb");
  if (!f) return fail(e, HL_ERR_IO, path, errno, "cannot open: %s", strerror(errno));
  size_t n = 0;
  char *buf = hl_malloc(cap);
  while (buf) {
    n += fread(buf + n, 1, cap - n, f);
    if (n < cap) break;
    if (max && cap > max) break; /* more than max bytes read: refused below */
    char *nb = hl_realloc(buf, cap * 2);
    if (!nb) {
      hl_free(buf);
      buf = NULL;
      break;
    }
    buf = nb;
    cap *= 2;
  }
  int bad = ferror(f), saved = errno;
  fclose(f);
  if (!buf) return fail(e, HL_ERR_NOMEM, path, ENOMEM, "%s", "out of memory");
  if (bad || (max && n > max)) {
    hl_free(buf);
    if (bad) return fail(e, HL_ERR_IO, path, saved, "%s", "read error");
    return fail(e, HL_ERR_LIMIT, path, EFBIG, "%s", "not a regular file or too large");
  }
  buf[n] = '\0';
  *data = buf;
  if (len) *len = n;
  return HL_OK;
}

/* ---- inputs: regular files of bounded size -------------------------------------------------- */

const char *fs_describe(const char *path, char *buf, size_t n) {
  struct stat st;
  if (stat(path, &st) != 0) {
    if (errno == ENOENT || errno == ENOTDIR) return "does not exist";
    snprintf(buf, n, "cannot be read: %s", strerror(errno));
    return buf;
  }
  if (S_ISREG(st.st_mode)) return NULL;
  if (S_ISDIR(st.st_mode)) return "is a directory";
  if (S_ISFIFO(st.st_mode)) return "is a FIFO (named pipe)";
  if (S_ISCHR(st.st_mode)) return "is a character device";
  if (S_ISBLK(st.st_mode)) return "is a block device";
  if (S_ISSOCK(st.st_mode)) return "is a socket";
  return "is not a regular file";
}

int fs_check_input(const char *path, size_t max, HlError *e) {
  char why[300];
  struct stat st;
  if (stat(path, &st) == 0 && S_ISREG(st.st_mode)) {
    if (!max || (uint64_t)st.st_size <= (uint64_t)max) return HL_OK;
    hl_error_at(e, HL_ERR_LIMIT, (HlLoc){path, 0, 0}, "larger than the %zu MiB limit for this kind of file", max >> 20);
    errno = EFBIG;
    return HL_ERR_LIMIT;
  }
  int saved = errno;
  const char *d = fs_describe(path, why, sizeof why);
  if (!d || !strncmp(d, "does not", 8) || !strncmp(d, "cannot", 6)) {
    hl_error_at(e, HL_ERR_IO, (HlLoc){path, 0, 0}, "%s", d ? d : "cannot be read");
    errno = saved;
    return HL_ERR_IO;
  }
  hl_error_at(e, HL_ERR_INPUT, (HlLoc){path, 0, 0}, "%s, not a regular file", d);
  errno = EINVAL;
  return HL_ERR_INPUT;
}

/* ---- writing a file through a temporary renamed into place ---------------------------------- */

enum { FS_TMP_ATTEMPTS = 64 };

int fs_tmp_open(FsTmp *t, const char *path, HlError *e) {
  t->f = NULL;
  t->tmp[0] = '\0';
  if (strlen(path) >= sizeof t->path) return fail(e, HL_ERR_LIMIT, path, ENAMETOOLONG, "%s", "path too long");
  snprintf(t->path, sizeof t->path, "%s", path);
  for (int attempt = 0; attempt < FS_TMP_ATTEMPTS; attempt++) {
    uint32_t rnd;
    if (getrandom(&rnd, sizeof rnd, GRND_NONBLOCK) != (ssize_t)sizeof rnd) {
      struct timespec ts;
      clock_gettime(CLOCK_MONOTONIC, &ts);
      rnd = (uint32_t)ts.tv_nsec ^ (uint32_t)(uintptr_t)t;
    }
    snprintf(t->tmp, sizeof t->tmp, "%s.tmp-%ld-%d-%08x", path, (long)getpid(), attempt, (unsigned)rnd);
    int fd = open(t->tmp, O_CREAT | O_EXCL | O_NOFOLLOW | O_WRONLY | O_CLOEXEC, 0644);
    if (fd < 0 && errno == EEXIST) continue;
    if (fd < 0) break;
    t->f = fdopen(fd, "w");
    if (t->f) return HL_OK;
    int saved = errno;
    close(fd);
    unlink(t->tmp);
    errno = saved;
    break;
  }
  return fail(e, HL_ERR_IO, t->tmp, errno, "%s", "cannot create");
}

int fs_tmp_commit(FsTmp *t, bool sync, HlError *e) {
  int bad = ferror(t->f) != 0;
  bad |= fflush(t->f) != 0;
  if (sync) bad |= fsync(fileno(t->f)) != 0 && errno != EINVAL; /* EINVAL: cannot be synced */
  int saved = errno;
  bad |= fclose(t->f) != 0;
  t->f = NULL;
  if (bad) saved = errno ? errno : saved;
  if (bad || rename(t->tmp, t->path) != 0) {
    if (!bad) saved = errno;
    unlink(t->tmp);
    return fail(e, HL_ERR_IO, t->path, saved, "%s", bad ? "write failed" : "cannot rename the temporary file");
  }
  return HL_OK;
}

void fs_tmp_abort(FsTmp *t) {
  if (t->f) fclose(t->f);
  t->f = NULL;
  if (t->tmp[0]) unlink(t->tmp);
}
