/* data_scan.c: scanning text tables: decimal numbers, lines and label fields. */
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "data_impl.h"

/* ---- number scanning --------------------------------------------------------------------- */

static const double pow10_tab[] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                   1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                   1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};


/* Scans one decimal number in [p, end) that must be followed by a separator or end.
 * Fast path (Clinger): a mantissa below 2^53 times 10^e with |e| <= 22 is exact after one
 * correctly rounded multiplication or division; other numbers go to strtod. */
int data_scan_number(const char *p, const char *end, const char **after, double *v) {
  const char *s = p;
  int neg = 0;
  if (p < end && (*p == '-' || *p == '+')) neg = (*p++ == '-');
  uint64_t mant = 0;
  int digits = 0, exp10 = 0, any = 0;
  while (p < end && *p >= '0' && *p <= '9') {
    if (digits < 19) {
      mant = mant * 10 + (uint64_t)(*p - '0');
      if (mant) digits++;
    } else {
      exp10++;
    }
    p++;
    any = 1;
  }
  if (p < end && *p == '.') {
    p++;
    while (p < end && *p >= '0' && *p <= '9') {
      if (digits < 19) {
        mant = mant * 10 + (uint64_t)(*p - '0');
        if (mant) digits++;
        exp10--;
      }
      p++;
      any = 1;
    }
  }
  if (!any) {
    /* nan, inf, infinity in any case */
    const char *q = s + (s < end && (*s == '-' || *s == '+'));
    size_t left = (size_t)(end - q);
    if ((left >= 3 && strncasecmp(q, "nan", 3) == 0) || (left >= 3 && strncasecmp(q, "inf", 3) == 0)) {
      *after = q + 3;
      return NUM_NONFINITE;
    }
    *after = p;
    return NUM_BAD;
  }
  if (p < end && (*p == 'e' || *p == 'E')) {
    p++;
    int eneg = 0, e = 0, edig = 0;
    if (p < end && (*p == '-' || *p == '+')) eneg = (*p++ == '-');
    while (p < end && *p >= '0' && *p <= '9') {
      if (e < 100000) e = e * 10 + (*p - '0');
      p++;
      edig = 1;
    }
    if (!edig) {
      *after = p;
      return NUM_BAD;
    }
    exp10 += eneg ? -e : e;
  }
  *after = p;
  if (p < end && !(*p == ' ' || *p == '\t' || *p == ',' || *p == '\r' || *p == '\n'))
    return NUM_BAD;
  double x;
  if (digits < 19 && mant < ((uint64_t)1 << 53) && exp10 >= -22 && exp10 <= 22) {
    x = (double)mant;
    x = exp10 < 0 ? x / pow10_tab[-exp10] : x * pow10_tab[exp10];
  } else if (mant == 0) {
    x = 0.0;
  } else {
    char buf[400];
    size_t len = (size_t)(p - s);
    if (len >= sizeof buf) return NUM_BAD;
    memcpy(buf, s, len);
    buf[len] = 0;
    errno = 0;
    x = strtod(buf, NULL);
    if (!isfinite(x)) return NUM_NONFINITE;
    *v = x; /* strtod kept the sign */
    return NUM_OK;
  }
  *v = neg ? -x : x;
  return NUM_OK;
}

/* ---- line splitting ------------------------------------------------------------------------ */


/* Next line [*b, *e) without its line terminator; 0 at end of file. */
int data_next_line(DataLines *L, const char **b, const char **e) {
  if (L->p >= L->end) return 0;
  const char *s = L->p;
  const char *nl = memchr(s, '\n', (size_t)(L->end - s));
  const char *t = nl ? nl : L->end;
  L->p = nl ? nl + 1 : L->end;
  if (t > s && t[-1] == '\r') {
    t--;
    L->crlf = 1;
  }
  L->line++;
  *b = s;
  *e = t;
  return 1;
}

const char *data_skip_ws(const char *p, const char *e) {
  while (p < e && (*p == ' ' || *p == '\t' || *p == '\r')) p++;
  return p;
}
const char *data_rtrim(const char *b, const char *e) {
  while (e > b && (e[-1] == ' ' || e[-1] == '\t' || e[-1] == '\r')) e--;
  return e;
}
int data_blank(const char *b, const char *e) { return data_skip_ws(b, e) == e; }

/* Splits a label line into fields: tab-separated when it has tabs (fields trimmed; empty
 * fields kept), comma-separated for CSV, else whitespace-separated. Returns the count;
 * trailing empty fields are dropped. */
size_t data_split_fields(const char *b, const char *e, char sep, DataField *f, size_t max) {
  size_t n = 0;
  const char *line = b;
  if (sep == 0) {
    for (const char *p = b; p < e;) {
      p = data_skip_ws(p, e);
      if (p >= e) break;
      const char *q = p;
      while (q < e && *q != ' ' && *q != '\t') q++;
      if (n < max) f[n] = (DataField){p, q, (size_t)(p - line) + 1};
      n++;
      p = q;
    }
    return n;
  }
  const char *p = b;
  for (;;) {
    const char *q = p;
    while (q < e && *q != sep) q++;
    const char *fb = data_skip_ws(p, q), *fe = data_rtrim(fb, q);
    if (fe > fb && *fb == '"' && fe[-1] == '"' && fe - fb >= 2) {
      fb++;
      fe--;
    }
    if (n < max) f[n] = (DataField){fb, fe, (size_t)(fb - line) + 1};
    n++;
    if (q >= e) break;
    p = q + 1;
  }
  while (n > 0 && n <= max && f[n - 1].b == f[n - 1].e) n--;
  return n;
}
