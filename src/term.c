/* term.c: replacing control characters in text shown on a terminal. */
#include "hypoload/term.h"

char *term_safe(const char *s, char *buf, size_t n) {
  size_t k = 0;
  for (const unsigned char *p = (const unsigned char *)s; *p && k + 1 < n; p++) {
    unsigned char c = *p;
    if (c < 0x20 || c == 0x7f) {
      buf[k++] = '?';
    } else if (c == 0xc2 && p[1] >= 0x80 && p[1] <= 0x9f) { /* a C1 control, UTF-8 encoded */
      buf[k++] = '?';
      p++;
    } else {
      buf[k++] = (char)c;
    }
  }
  buf[k] = '\0';
  return buf;
}
