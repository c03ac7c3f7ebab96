/* term.c: replacing control characters in text shown on a terminal. */
#include "hypoload/term.h"

/* The one rule: how many bytes at p make a control character (a C0 byte, DEL, or a UTF-8
 * encoded C1 control U+0080..U+009F), 0 when p starts none. */
static int control_len(const unsigned char *p) {
  if (*p < 0x20 || *p == 0x7f) return 1;
  if (*p == 0xc2 && p[1] >= 0x80 && p[1] <= 0x9f) return 2;
  return 0;
}

char *term_safe(const char *s, char *buf, size_t n) {
  size_t k = 0;
  for (const unsigned char *p = (const unsigned char *)s; *p && k + 1 < n; p++) {
    int c = control_len(p);
    buf[k++] = c ? '?' : (char)*p;
    if (c == 2) p++;
  }
  buf[k] = '\0';
  return buf;
}

const char *term_name(TermNames *t, const char *s) {
  char *b = t->buf[t->next++ % TERM_NAMES_SLOTS];
  return term_safe(s ? s : "", b, TERM_NAMES_MAX);
}

int term_fputs(const char *s, FILE *f) {
  const unsigned char *run = (const unsigned char *)s, *p = run;
  int bad = 0;
  while (*p) {
    int c = *p == '\n' || *p == '\t' ? 0 : control_len(p);
    if (!c) { p++; continue; }
    bad |= fwrite(run, 1, (size_t)(p - run), f) != (size_t)(p - run);
    bad |= fputc('?', f) == EOF;
    p += c;
    run = p;
  }
  bad |= fwrite(run, 1, (size_t)(p - run), f) != (size_t)(p - run);
  return bad ? EOF : 0;
}
