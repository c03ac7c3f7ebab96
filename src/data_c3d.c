/* data_c3d.c: the C3D reader: header, parameter section, 3-D point and analog data, force-plate
 * parameters (the loads themselves are computed in data_c3d_plate.c). */
#include <ctype.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "data_impl.h"
#include "hypoload/c3d.h"
#include "hypoload/fs.h"

/* One parameter; data points into the set's copy of the parameter section. */
typedef struct {
  const char *group, *name;
  int type;           /* -1 char, 1 byte, 2 int16, 4 float */
  int ndim;
  unsigned dims[7];
  size_t count;       /* elements: the product of the dimensions (1 for a scalar) */
  const unsigned char *data;
} C3dParam;

struct C3dParamSet {
  int proc;
  size_t n;
  C3dParam *p;
};

enum { C3D_INTEL = 84, C3D_DEC = 85, C3D_MIPS = 86, C3D_BLOCK = 512 };

/* ---- numbers in the three processor formats ------------------------------------------------ */

static unsigned rd_u16(int proc, const unsigned char *p) {
  return proc == C3D_MIPS ? (unsigned)p[0] << 8 | p[1] : (unsigned)p[1] << 8 | p[0];
}
static int rd_i16(int proc, const unsigned char *p) { return (int16_t)rd_u16(proc, p); }

/* IEEE single (Intel little-endian, MIPS big-endian) or DEC VAX F-float: sign, 8-bit exponent
 * with bias 128 and a 23-bit fraction of 0.1f, stored as two little-endian 16-bit words, the word
 * holding the sign and exponent first. Exponent 0 is zero (the reserved operand reads as 0). */
static double rd_f32(int proc, const unsigned char *p) {
  uint32_t u;
  if (proc == C3D_MIPS) u = (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3];
  else if (proc == C3D_INTEL) u = (uint32_t)p[3] << 24 | (uint32_t)p[2] << 16 | (uint32_t)p[1] << 8 | p[0];
  else {
    u = (uint32_t)p[1] << 24 | (uint32_t)p[0] << 16 | (uint32_t)p[3] << 8 | p[2];
    unsigned e = (u >> 23) & 0xff;
    if (e == 0) return 0.0;
    double m = 1.0 + (double)(u & 0x7fffff) / 8388608.0;
    double v = ldexp(m, (int)e - 129);
    return u >> 31 ? -v : v;
  }
  float f;
  memcpy(&f, &u, sizeof f);
  return (double)f;
}

/* ---- parameters -------------------------------------------------------------------------- */

static const C3dParam *find_param(const struct C3dParamSet *s, const char *group, const char *name) {
  if (!s) return NULL;
  for (size_t i = 0; i < s->n; i++)
    if (strcasecmp(s->p[i].name, name) == 0 && strcasecmp(s->p[i].group, group) == 0) return &s->p[i];
  return NULL;
}

static double param_num(const struct C3dParamSet *s, const C3dParam *q, size_t k) {
  const unsigned char *p = q->data + k * (size_t)q->type;
  switch (q->type) {
  case 1: return (double)p[0];
  case 2: return (double)rd_i16(s->proc, p);
  case 4: return rd_f32(s->proc, p);
  }
  return 0;
}

long data_c3d_param_num(const C3dData *d, const char *group, const char *name, double *v, size_t max) {
  const C3dParam *q = find_param(d->params, group, name);
  if (!q || q->type < 0) return -1;
  for (size_t k = 0; k < q->count && k < max; k++) v[k] = param_num(d->params, q, k);
  return (long)q->count;
}

/* First numeric value of GROUP:NAME, or def. */
static double num_or(const struct C3dParamSet *s, const char *g, const char *n, double def) {
  const C3dParam *q = find_param(s, g, n);
  return q && q->type > 0 && q->count > 0 ? param_num(s, q, 0) : def;
}

/* String k of a char parameter of dims [len, n] (or one string of dims [len]), trimmed, into an
 * arena copy; NULL when absent. */
static const char *param_str(Arena *a, const C3dParam *q, size_t k) {
  if (!q || q->type != -1) return NULL;
  size_t len = q->ndim ? q->dims[0] : q->count, n = len ? q->count / len : 0;
  if (k >= n) return NULL;
  const char *b = (const char *)q->data + k * len, *e = b + len;
  while (b < e && (*b == ' ' || *b == 0)) b++;
  const char *z = memchr(b, 0, (size_t)(e - b));
  if (z) e = z;
  while (e > b && (e[-1] == ' ' || e[-1] == 0)) e--;
  return arena_strndup(a, b, (size_t)(e - b));
}
static size_t param_nstr(const C3dParam *q) {
  if (!q || q->type != -1) return 0;
  size_t len = q->ndim ? q->dims[0] : q->count;
  return len ? q->count / len : 0;
}

/* The parameter section at [b, end): records of groups (negative id) and parameters, each
 * linked to the next by a 16-bit offset. Every record is checked to lie inside the section. */
static int parse_params(C3dData *d, const unsigned char *b, size_t len, int proc, const char *name,
                        HlError *err) {
  struct C3dParamSet *s = arena_calloc(&d->arena, 1, sizeof *s);
  unsigned char *copy = arena_alloc(&d->arena, len ? len : 1);
  const char *gname[129] = {0}; /* group ids 1..128 */
  if (!s || !copy) return data_fail(err, HL_ERR_NOMEM, name, 0, 0, "out of memory");
  memcpy(copy, b, len);
  s->proc = proc;
  /* each record takes at least 6 bytes: a bound on the count before allocating */
  size_t cap = len / 6 + 1;
  s->p = arena_calloc(&d->arena, cap, sizeof *s->p);
  signed char *gid = arena_calloc(&d->arena, cap, 1);
  if (!s->p || !gid) return data_fail(err, HL_ERR_NOMEM, name, 0, 0, "out of memory");
  size_t pos = 4; /* after the section's 4-byte header */
  while (pos + 2 <= len) {
    int nl = (signed char)copy[pos];
    int id = (signed char)copy[pos + 1];
    if (nl == 0 || id == 0) break; /* end of the parameter section */
    size_t alen = (size_t)(nl < 0 ? -nl : nl);
    size_t q = pos + 2 + alen;
    if (q + 2 > len)
      return data_fail(err, HL_ERR_SYNTAX, name, 0, 0,
                       "parameter record at byte %zu runs past the end of the parameter section (%zu bytes)",
                       pos, len);
    const char *nm = arena_strndup(&d->arena, (const char *)copy + pos + 2, alen);
    if (!nm) return data_fail(err, HL_ERR_NOMEM, name, 0, 0, "out of memory");
    unsigned off = rd_u16(proc, copy + q);
    size_t next = off ? q + off : len;
    if (id < 0) {
      if (!gname[-id]) gname[-id] = nm;
    } else {
      C3dParam *p = &s->p[s->n];
      size_t r = q + 2;
      if (r + 2 > len) goto past;
      p->type = (signed char)copy[r];
      p->ndim = copy[r + 1];
      if (p->type != -1 && p->type != 1 && p->type != 2 && p->type != 4)
        return data_fail(err, HL_ERR_SYNTAX, name, 0, 0,
                         "parameter '%s' has data type %d (expected -1, 1, 2 or 4)", nm, p->type);
      if (p->ndim > 7)
        return data_fail(err, HL_ERR_SYNTAX, name, 0, 0,
                         "parameter '%s' has %d dimensions (at most 7)", nm, p->ndim);
      r += 2;
      if (r + (size_t)p->ndim > len) goto past;
      p->count = 1;
      for (int k = 0; k < p->ndim; k++) p->count *= (p->dims[k] = copy[r + k]);
      r += (size_t)p->ndim;
      size_t bytes = p->count * (size_t)(p->type < 0 ? 1 : p->type);
      if (bytes > len - r) goto past;
      p->data = copy + r;
      p->name = nm;
      gid[s->n++] = (signed char)id;
    }
    if (!off || next >= len) break;
    pos = next;
    continue;
  past:
    return data_fail(err, HL_ERR_SYNTAX, name, 0, 0,
                     "parameter '%s' at byte %zu: its data runs past the end of the parameter section (%zu bytes)",
                     nm, pos, len);
  }
  for (size_t i = 0; i < s->n; i++) s->p[i].group = gname[gid[i]] ? gname[gid[i]] : "";
  d->params = s;
  return 0;
}

/* ---- notes and labels -------------------------------------------------------------------- */

static int c3d_note(C3dData *d, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static int c3d_note(C3dData *d, const char *fmt, ...) {
  char buf[300];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(buf, sizeof buf, fmt, ap);
  va_end(ap);
  const char **nn = arena_alloc(&d->arena, (d->nnotes + 1) * sizeof *nn);
  char *s = arena_strdup(&d->arena, buf);
  if (!nn || !s) return -1;
  if (d->nnotes) memcpy(nn, d->notes, d->nnotes * sizeof *nn);
  nn[d->nnotes++] = s;
  d->notes = nn;
  return 0;
}

/* n labels from GROUP:LABELS, LABELS2, LABELS3 ...; missing or empty ones become prefix<k>,
 * blanks become '_', repeated ones get a suffix _2, _3 ... */
static const char **labels(C3dData *d, const char *group, size_t n, const char *prefix) {
  const char **out = arena_calloc(&d->arena, n ? n : 1, sizeof *out);
  if (!out) return NULL;
  size_t k = 0;
  for (int part = 1; k < n && part < 100; part++) {
    char pn[24];
    if (part == 1) snprintf(pn, sizeof pn, "LABELS");
    else snprintf(pn, sizeof pn, "LABELS%d", part);
    const C3dParam *q = find_param(d->params, group, pn);
    if (!q) break;
    for (size_t i = 0; i < param_nstr(q) && k < n; i++) out[k++] = param_str(&d->arena, q, i);
  }
  for (size_t i = 0; i < n; i++) {
    char buf[96];
    if (!out[i] || !*out[i]) {
      snprintf(buf, sizeof buf, "%s%zu", prefix, i + 1);
      out[i] = arena_strdup(&d->arena, buf);
      if (!out[i]) return NULL;
    }
    char *w = (char *)out[i];
    for (; *w; w++)
      if (isspace((unsigned char)*w) || *w == ',') *w = '_';
    const char *base = out[i];
    for (size_t j = 0, dup = 1; j < i; j++)
      if (strcmp(out[i], out[j]) == 0) {
        snprintf(buf, sizeof buf, "%.80s_%zu", base, ++dup);
        out[i] = arena_strdup(&d->arena, buf);
        if (!out[i]) return NULL;
        j = (size_t)-1; /* check the new name again */
      }
  }
  return out;
}

/* Metres per unit of a length unit name; 0 when unknown. */
static double length_scale(const char *u) {
  if (!u) return 0;
  if (strcasecmp(u, "mm") == 0) return 1e-3;
  if (strcasecmp(u, "cm") == 0) return 1e-2;
  if (strcasecmp(u, "dm") == 0) return 1e-1;
  if (strcasecmp(u, "m") == 0) return 1.0;
  return 0;
}

/* ---- the reader -------------------------------------------------------------------------- */

void data_c3d_defaults(C3dOptions *o) {
  memset(o, 0, sizeof *o);
  o->threshold = DATA_STANCE_N;
  o->rot[0] = o->rot[4] = o->rot[8] = 1;
}

C3dData *data_c3d_free(C3dData *d) {
  if (!d) return NULL;
  data_table_free(d->markers);
  data_table_free(d->analog);
  data_table_free(d->forces);
  Arena a = d->arena;
  arena_free(&a);
  return NULL;
}

static void rotate(const double R[9], double *x, double *y, double *z) {
  double a = *x, b = *y, c = *z;
  *x = R[0] * a + R[1] * b + R[2] * c;
  *y = R[3] * a + R[4] * b + R[5] * c;
  *z = R[6] * a + R[7] * b + R[8] * c;
}

/* ---- force platforms --------------------------------------------------------------------- */

/* N*m per unit of a moment channel's ANALOG:UNITS; ls (m per point unit) when it says nothing. */
static double moment_scale(const char *u, double ls) {
  if (!u || !*u) return ls;
  if (!strcasecmp(u, "Nmm") || !strcasecmp(u, "N.mm") || !strcasecmp(u, "N*mm") || !strcasecmp(u, "N mm"))
    return 1e-3;
  if (!strcasecmp(u, "Nm") || !strcasecmp(u, "N.m") || !strcasecmp(u, "N*m") || !strcasecmp(u, "N m"))
    return 1.0;
  return ls;
}

static int oom(C3dData *d, HlError *err) {
  return data_fail(err, HL_ERR_NOMEM, d->path, 0, 0, "out of memory");
}

/* FORCE_PLATFORM:USED, TYPE, CHANNEL, CORNERS, ORIGIN, CAL_MATRIX into d->plates, and the loads
 * of every plate of type 1 to 4 into d->forces (other types are skipped with a note). */
static int plates(C3dData *d, const C3dOptions *o, double ls, HlError *err) {
  const struct C3dParamSet *S = d->params;
  const char *name = d->path;
  double used = num_or(S, "FORCE_PLATFORM", "USED", 0);
  if (!(used >= 1)) return 0;
  if (!d->analog)
    return c3d_note(d, "FORCE_PLATFORM:USED is %g but the file has no analog channels; no forces", used)
               ? oom(d, err) : 0;
  const C3dParam *qt = find_param(S, "FORCE_PLATFORM", "TYPE"), *qc = find_param(S, "FORCE_PLATFORM", "CHANNEL"),
                 *qk = find_param(S, "FORCE_PLATFORM", "CORNERS"), *qo = find_param(S, "FORCE_PLATFORM", "ORIGIN"),
                 *qm = find_param(S, "FORCE_PLATFORM", "CAL_MATRIX"), *qu = find_param(S, "ANALOG", "UNITS");
  size_t np = used > 65535 ? 65535 : (size_t)used;
  const char *what = !qt || qt->type < 0 || qt->count < np ? "TYPE"
                     : !qc || qc->type < 0 || qc->count < 6 * np ? "CHANNEL"
                     : !qk || qk->type < 0 || qk->count < 12 * np ? "CORNERS"
                     : !qo || qo->type < 0 || qo->count < 3 * np ? "ORIGIN" : NULL;
  if (what)
    return data_fail(err, HL_ERR_SYNTAX, name, 0, 0,
                     "FORCE_PLATFORM:USED says %zu plates but FORCE_PLATFORM:%s is missing or too short", np, what);
  size_t nch = qc->ndim >= 2 ? qc->dims[0] : qc->count / np;
  if (nch * np > qc->count || nch < 6)
    return data_fail(err, HL_ERR_SYNTAX, name, 0, 0,
                     "FORCE_PLATFORM:CHANNEL (%zu values) does not hold 6 or more channels for each of %zu plates",
                     qc->count, np);
  d->plates = arena_calloc(&d->arena, np, sizeof *d->plates);
  double *chs = arena_calloc(&d->arena, np * 8, sizeof *chs);
  if (!d->plates || !chs) return oom(d, err);
  size_t n = 0, ntype4 = 0;
  for (size_t i = 0; i < np; i++) {
    C3dPlate *p = &d->plates[n];
    double ty = param_num(S, qt, i);
    if (!(ty >= 1 && ty <= 4) || ty != floor(ty)) {
      if (c3d_note(d, "force plate %zu has type %g, not handled (types 1 to 4); skipped", i + 1, ty))
        return oom(d, err);
      continue;
    }
    p->type = (int)ty;
    size_t need = p->type == 3 ? 8 : 6;
    if (nch < need)
      return data_fail(err, HL_ERR_SYNTAX, name, 0, 0,
                       "force plate %zu of type %d needs %zu channels, FORCE_PLATFORM:CHANNEL gives %zu",
                       i + 1, p->type, need, nch);
    for (size_t k = 0; k < need; k++) {
      double c = param_num(S, qc, i * nch + k);
      if (!(c >= 1 && c <= (double)d->nanalog))
        return data_fail(err, HL_ERR_SYNTAX, name, 0, 0,
                         "force plate %zu: FORCE_PLATFORM:CHANNEL names analog channel %g, the file has %zu",
                         i + 1, c, d->nanalog);
      p->channel[k] = (size_t)c - 1;
      const char *u = param_str(&d->arena, qu, p->channel[k]);
      /* forces in N; type 1's centre of pressure in a length unit; moments of types 1, 2 */
      double sc = 1.0;
      if (p->type == 1 && (k == 3 || k == 4)) sc = length_scale(u) ? length_scale(u) : ls;
      else if ((p->type == 1 && k == 5) || (p->type == 2 && k >= 3)) sc = moment_scale(u, ls);
      chs[8 * n + k] = sc;
    }
    for (int k = 0; k < 12; k++) p->corners[k] = param_num(S, qk, 12 * i + (size_t)k) * ls;
    for (int k = 0; k < 3; k++) p->origin[k] = param_num(S, qo, 3 * i + (size_t)k) * ls;
    if (p->type != 1 && p->origin[2] > 0) {
      /* the guide's ORIGIN points from the transducer to the surface, so its z is <= 0 with the
       * plate's z down; a positive z was written the other way round */
      if (c3d_note(d, "force plate %zu: FORCE_PLATFORM:ORIGIN z is positive; taken as its opposite", i + 1))
        return oom(d, err);
      if (p->type == 3) p->origin[2] = -p->origin[2];
      else
        for (int k = 0; k < 3; k++) p->origin[k] = -p->origin[k];
    }
    if (p->type == 4) {
      size_t idx = qm && qm->count >= 36 * np ? i : ntype4;
      if (!qm || qm->type < 0 || qm->count < 36 * (idx + 1))
        return data_fail(err, HL_ERR_SYNTAX, name, 0, 0,
                         "force plate %zu is of type 4 but FORCE_PLATFORM:CAL_MATRIX is missing or too short", i + 1);
      for (int k = 0; k < 36; k++) p->cal[k] = param_num(S, qm, 36 * idx + (size_t)k) * (k % 6 >= 3 ? ls : 1.0);
      ntype4++;
    }
    n++;
  }
  d->nplates = n;
  if (!n) return 0;
  static const char *const cols[9] = {"ground_force_vx", "ground_force_vy", "ground_force_vz",
                                      "ground_force_px", "ground_force_py", "ground_force_pz",
                                      "ground_torque_x", "ground_torque_y", "ground_torque_z"};
  static const char *const cu[9] = {"N", "N", "N", "m", "m", "m", "N*m", "N*m", "N*m"};
  const char **fn = arena_calloc(&d->arena, 9 * n, sizeof *fn), **fu = arena_calloc(&d->arena, 9 * n, sizeof *fu);
  if (!fn || !fu) return oom(d, err);
  for (size_t i = 0; i < n; i++)
    for (int k = 0; k < 9; k++) {
      char buf[40];
      if (i) snprintf(buf, sizeof buf, "%zu_%s", i, cols[k]);
      else snprintf(buf, sizeof buf, "%s", cols[k]);
      fn[9 * i + (size_t)k] = arena_strdup(&d->arena, buf);
      fu[9 * i + (size_t)k] = cu[k];
      if (!fn[9 * i + (size_t)k]) return oom(d, err);
    }
  const DataTable *A = d->analog;
  DataTable *F = d->forces = data_table_new(A->nrows, 9 * n, fn, fu);
  if (!F) return oom(d, err);
  F->path = d->path;
  memcpy(F->time, A->time, A->nrows * sizeof *F->time);
  for (size_t i = 0; i < n; i++) {
    const C3dPlate *p = &d->plates[i];
    size_t need = p->type == 3 ? 8 : 6;
    for (size_t r = 0; r < A->nrows; r++) {
      double ch[8], w[9];
      for (size_t k = 0; k < need; k++) ch[k] = data_table_col(A, p->channel[k])[r] * chs[8 * i + k];
      data_c3d_plate_wrench(p, ch, o->threshold, w);
      rotate(o->rot, &w[0], &w[1], &w[2]);
      rotate(o->rot, &w[3], &w[4], &w[5]);
      rotate(o->rot, &w[6], &w[7], &w[8]);
      for (int k = 0; k < 9; k++) data_table_col(F, 9 * i + (size_t)k)[r] = w[k];
    }
  }
  return 0;
}

static int c3d_parse(C3dData *d, const unsigned char *b, size_t len, const C3dOptions *o, HlError *err) {
  const char *name = d->path;
  if (len < C3D_BLOCK)
    return data_fail(err, HL_ERR_SYNTAX, name, 0, 0,
                     "not a C3D file: %zu bytes, shorter than the 512-byte header", len);
  if (b[1] != 0x50)
    return data_fail(err, HL_ERR_SYNTAX, name, 0, 0,
                     "not a C3D file: the header's second byte is %d (expected 80)", b[1]);
  size_t pblock = b[0];
  if (pblock < 1 || (pblock - 1) * C3D_BLOCK + 4 > len)
    return data_fail(err, HL_ERR_SYNTAX, name, 0, 0,
                     "the header puts the parameter section at block %zu, past the end of the file (%zu bytes)",
                     pblock, len);
  const unsigned char *P = b + (pblock - 1) * C3D_BLOCK;
  int proc = P[3];
  if (proc != C3D_INTEL && proc != C3D_DEC && proc != C3D_MIPS)
    return data_fail(err, HL_ERR_UNSUPPORTED, name, 0, 0,
                     "unknown processor type %d (expected 84 Intel, 85 DEC or 86 SGI/MIPS)", proc);
  d->processor = proc;
  size_t nblocks = P[2], plen = nblocks * C3D_BLOCK, pavail = len - (pblock - 1) * C3D_BLOCK;
  if (nblocks == 0) plen = pavail < 256 * C3D_BLOCK ? pavail : 256 * C3D_BLOCK;
  if (plen > pavail)
    return data_fail(err, HL_ERR_SYNTAX, name, 0, 0,
                     "the parameter section (%zu blocks from block %zu) runs past the end of the file (%zu bytes)",
                     nblocks, pblock, len);
  int st = parse_params(d, P, plen, proc, name, err);
  if (st) return st;
  const struct C3dParamSet *S = d->params;

  /* header words (16-bit, 1-based word numbers as in the user guide) */
  size_t npoints = rd_u16(proc, b + 2), nanalog_words = rd_u16(proc, b + 4);
  long first = (long)rd_u16(proc, b + 6), last = (long)rd_u16(proc, b + 8);
  double scale = rd_f32(proc, b + 12);
  size_t dblock = rd_u16(proc, b + 16), spf = rd_u16(proc, b + 18);
  double rate = rd_f32(proc, b + 20);
  const C3dParam *q;
  /* the header's 16-bit frame numbers saturate at 65535; TRIAL:ACTUAL_START_FIELD and
   * ACTUAL_END_FIELD (two 16-bit words each, low word first) then hold the true ones */
  const C3dParam *qa = find_param(S, "TRIAL", "ACTUAL_START_FIELD"), *qb = find_param(S, "TRIAL", "ACTUAL_END_FIELD");
  if (last == 65535 && qa && qb && qa->type == 2 && qb->type == 2 && qa->count >= 2 && qb->count >= 2) {
    first = (long)rd_u16(proc, qa->data) + 65536L * (long)rd_u16(proc, qa->data + 2);
    last = (long)rd_u16(proc, qb->data) + 65536L * (long)rd_u16(proc, qb->data + 2);
  }
  if ((q = find_param(S, "POINT", "DATA_START")) && q->type == 2 && q->count >= 1)
    dblock = rd_u16(proc, q->data);
  double prate = num_or(S, "POINT", "RATE", 0);
  if (prate > 0 && isfinite(prate)) rate = prate;
  double arate = num_or(S, "ANALOG", "RATE", 0);
  if (!(rate > 0) && npoints == 0 && spf > 0 && arate > 0 && isfinite(arate))
    rate = arate / (double)spf; /* an analog-only file may leave the frame rate 0 */
  if (!(rate > 0) || !isfinite(rate))
    return data_fail(err, HL_ERR_SYNTAX, name, 0, 0, "the frame rate %g is not a positive number", rate);
  if (!isfinite(scale) || scale == 0)
    return data_fail(err, HL_ERR_SYNTAX, name, 0, 0, "the point scale factor %g is not a nonzero number", scale);
  if (last < first)
    return data_fail(err, HL_ERR_SYNTAX, name, 0, 0, "the last frame %ld comes before the first frame %ld", last, first);
  size_t nframes = (size_t)(last - first + 1);
  size_t nanalog = 0;
  if (nanalog_words) {
    if (spf == 0 || nanalog_words % spf)
      return data_fail(err, HL_ERR_SYNTAX, name, 0, 0,
                       "%zu analog samples per frame cannot be %zu samples of each channel", nanalog_words, spf);
    nanalog = nanalog_words / spf;
  }
  int isf = scale < 0;
  size_t word = isf ? 4 : 2;
  size_t frame_bytes = (npoints * 4 + nanalog_words) * word;
  if (frame_bytes == 0)
    return data_fail(err, HL_ERR_UNSUPPORTED, name, 0, 0, "the file holds no points and no analog channels");
  if (dblock < 1 || (dblock - 1) * C3D_BLOCK > len)
    return data_fail(err, HL_ERR_SYNTAX, name, 0, 0,
                     "the data section starts at block %zu, past the end of the file (%zu bytes)", dblock, len);
  size_t doff = (dblock - 1) * C3D_BLOCK;
  if (nframes > (len - doff) / frame_bytes) {
    /* Some writers leave a wrong frame count in the header and in POINT:FRAMES (Optotrak: 1149
     * declared, 29 written). A data section ending exactly at the end of the file on a frame
     * boundary is taken as complete; anything else is a truncated file. */
    size_t have = (len - doff) / frame_bytes;
    if (have >= 1 && (len - doff) % frame_bytes == 0) {
      if (c3d_note(d, "the header declares %zu frames, the file holds %zu whole frames; %zu read", nframes, have, have))
        return data_fail(err, HL_ERR_NOMEM, name, 0, 0, "out of memory");
      nframes = have;
      last = first + (long)nframes - 1;
    }
  }
  if (nframes > (len - doff) / frame_bytes)
    return data_fail(err, HL_ERR_SYNTAX, name, 0, 0,
                     "truncated: %zu frames of %zu bytes from byte %zu need %zu bytes, the file has %zu",
                     nframes, frame_bytes, doff, doff + nframes * frame_bytes, len);
  d->is_float = isf;
  d->point_scale = scale;
  d->point_rate = rate;
  d->first_frame = first;
  d->last_frame = last;
  d->npoints = npoints;
  d->nanalog = nanalog;
  d->analog_per_frame = spf;
  d->nframes = nframes;
  if (!(arate > 0) || !isfinite(arate)) arate = rate * (double)spf;
  else if (nanalog && fabs(arate - rate * (double)spf) > 1e-6 * arate &&
           c3d_note(d, "ANALOG:RATE %g Hz differs from %zu samples per frame at %g Hz", arate, spf, rate))
    return data_fail(err, HL_ERR_NOMEM, name, 0, 0, "out of memory");
  d->analog_rate = nanalog ? arate : 0;

  /* units */
  const char *units = param_str(&d->arena, find_param(S, "POINT", "UNITS"), 0);
  double ls = length_scale(units);
  if (ls == 0) {
    if (c3d_note(d, "POINT:UNITS '%s' %s; taken as mm", units ? units : "",
                 units ? "is not a length unit" : "is absent"))
      return data_fail(err, HL_ERR_NOMEM, name, 0, 0, "out of memory");
    ls = 1e-3;
  }
  d->point_units = units ? units : "mm";

  /* markers */
  const char **pl = labels(d, "POINT", npoints, "M");
  const char **mn = arena_calloc(&d->arena, 3 * npoints + 1, sizeof *mn);
  const char **mu = arena_calloc(&d->arena, 3 * npoints + 1, sizeof *mu);
  if (!pl || !mn || !mu) return data_fail(err, HL_ERR_NOMEM, name, 0, 0, "out of memory");
  for (size_t m = 0; m < npoints; m++)
    for (int k = 0; k < 3; k++) {
      char buf[112];
      snprintf(buf, sizeof buf, "%s_%c", pl[m], "xyz"[k]);
      mn[3 * m + (size_t)k] = arena_strdup(&d->arena, buf);
      mu[3 * m + (size_t)k] = "m";
      if (!mn[3 * m + (size_t)k]) return data_fail(err, HL_ERR_NOMEM, name, 0, 0, "out of memory");
    }
  DataTable *mk = d->markers = data_table_new(nframes, 3 * npoints, mn, mu);
  if (!mk) return data_fail(err, HL_ERR_NOMEM, name, 0, 0, "out of memory");
  mk->format = DATA_FMT_TRC;
  mk->header = DATA_HDR_TRC;
  mk->path = d->path;
  double t0 = (double)(first - 1) / rate;
  for (size_t f = 0; f < nframes; f++) mk->time[f] = t0 + (double)f / rate;

  /* analog scaling: (raw - OFFSET) * GEN_SCALE * SCALE */
  double gen = num_or(S, "ANALOG", "GEN_SCALE", 1.0);
  double *asc = arena_calloc(&d->arena, nanalog + 1, sizeof *asc);
  double *aoff = arena_calloc(&d->arena, nanalog + 1, sizeof *aoff);
  if (!asc || !aoff) return data_fail(err, HL_ERR_NOMEM, name, 0, 0, "out of memory");
  const C3dParam *qs = find_param(S, "ANALOG", "SCALE"), *qo = find_param(S, "ANALOG", "OFFSET");
  const char *afmt = param_str(&d->arena, find_param(S, "ANALOG", "FORMAT"), 0);
  int unsig = afmt && strcasecmp(afmt, "UNSIGNED") == 0;
  for (size_t c = 0; c < nanalog; c++) {
    asc[c] = gen * (qs && qs->type > 0 && c < qs->count ? param_num(S, qs, c) : 1.0);
    aoff[c] = qo && qo->type > 0 && c < qo->count ? param_num(S, qo, c) : 0.0;
    if (unsig && qo && qo->type == 2 && aoff[c] < 0) aoff[c] += 65536.0;
  }
  if (nanalog) {
    const char **an = labels(d, "ANALOG", nanalog, "A");
    const char **au = arena_calloc(&d->arena, nanalog, sizeof *au);
    const C3dParam *qu = find_param(S, "ANALOG", "UNITS");
    if (!an || !au) return data_fail(err, HL_ERR_NOMEM, name, 0, 0, "out of memory");
    for (size_t c = 0; c < nanalog; c++) au[c] = param_str(&d->arena, qu, c);
    d->analog = data_table_new(nframes * spf, nanalog, an, au);
    if (!d->analog) return data_fail(err, HL_ERR_NOMEM, name, 0, 0, "out of memory");
    d->analog->path = d->path;
    for (size_t k = 0; k < nframes * spf; k++) d->analog->time[k] = t0 + (double)k / arate;
  }

  /* the data section: per frame, npoints x (X, Y, Z, residual word), then spf x nanalog samples */
  size_t nrow = nframes * spf;
  for (size_t f = 0; f < nframes; f++) {
    const unsigned char *p = b + doff + f * frame_bytes;
    for (size_t m = 0; m < npoints; m++, p += 4 * word) {
      double x, y, z, w;
      if (isf) {
        x = rd_f32(proc, p), y = rd_f32(proc, p + 4), z = rd_f32(proc, p + 8), w = rd_f32(proc, p + 12);
      } else {
        x = rd_i16(proc, p) * scale, y = rd_i16(proc, p + 2) * scale, z = rd_i16(proc, p + 4) * scale;
        w = rd_i16(proc, p + 6);
      }
      double *cx = mk->data + (3 * m) * nframes + f, *cy = cx + nframes, *cz = cy + nframes;
      if (w < 0 || !isfinite(x) || !isfinite(y) || !isfinite(z)) {
        *cx = *cy = *cz = NAN;
        mk->ngaps++;
        continue;
      }
      x *= ls, y *= ls, z *= ls;
      rotate(o->rot, &x, &y, &z);
      *cx = x, *cy = y, *cz = z;
    }
    for (size_t s = 0; s < spf && nanalog; s++)
      for (size_t c = 0; c < nanalog; c++, p += word) {
        double raw = isf ? rd_f32(proc, p) : unsig ? (double)rd_u16(proc, p) : (double)rd_i16(proc, p);
        d->analog->data[c * nrow + f * spf + s] = (raw - aoff[c]) * asc[c];
      }
  }
  return plates(d, o, ls, err);
}

int data_c3d_parse(const char *name, const unsigned char *buf, size_t len, const C3dOptions *opt,
                   C3dData **out, HlError *err) {
  *out = NULL;
  C3dOptions o;
  if (opt) o = *opt;
  else data_c3d_defaults(&o);
  Arena a;
  arena_init(&a);
  C3dData *d = arena_calloc(&a, 1, sizeof *d);
  if (!d) {
    arena_free(&a);
    return data_fail(err, HL_ERR_NOMEM, name, 0, 0, "out of memory");
  }
  d->arena = a;
  memcpy(d->rot, o.rot, sizeof d->rot);
  d->threshold = o.threshold;
  d->path = arena_strdup(&d->arena, name ? name : "");
  if (!d->path) {
    data_c3d_free(d);
    return data_fail(err, HL_ERR_NOMEM, name, 0, 0, "out of memory");
  }
  int st = c3d_parse(d, buf, len, &o, err);
  if (st) {
    data_c3d_free(d);
    return st;
  }
  *out = d;
  return 0;
}

int data_c3d_read(const char *path, const C3dOptions *opt, C3dData **out, HlError *err) {
  char *buf;
  size_t len;
  *out = NULL;
  FsReadOpts ro = {.max_bytes = 0, .regular_only = true};
  int st = fs_read_file(path, &ro, &buf, &len, err);
  if (st) {
    if (err) {
      char m[sizeof err->msg];
      memcpy(m, err->msg, sizeof m);
      data_fail(err, st, path, 0, 0, "%s", m);
    }
    return st;
  }
  st = data_c3d_parse(path, (const unsigned char *)buf, len, opt, out, err);
  hl_free(buf);
  return st;
}
