/* term.h: text made safe to show on a terminal (names from study and input files). */
#ifndef HYPOLOAD_TERM_H
#define HYPOLOAD_TERM_H

#include <stddef.h>
#include <stdio.h>

/* Copies s into buf (size n >= 1, always NUL-terminated, cut to fit) with every control
 * character (the C0 bytes, DEL, and the UTF-8 encoded C1 controls U+0080..U+009F) replaced by
 * '?', so that a name cannot move the cursor, change colours or start a terminal escape
 * sequence. Returns buf. */
char *term_safe(const char *s, char *buf, size_t n);

/* Several names made safe for one printf: each term_name call fills the next of
 * TERM_NAMES_SLOTS buffers in turn (a name cut to TERM_NAMES_MAX - 1 bytes; NULL gives "").
 * Declare one TermNames per printing function: `TermNames tn = {0}; ... term_name(&tn, b->name)`. */
enum { TERM_NAMES_SLOTS = 8, TERM_NAMES_MAX = 512 };
typedef struct {
  char buf[TERM_NAMES_SLOTS][TERM_NAMES_MAX];
  unsigned next;
} TermNames;
const char *term_name(TermNames *t, const char *s);

/* Writes the text s to the stream f the caller opened, every control character but '\n' and
 * '\t' replaced by '?' as term_safe does (for multi-line text: a plan, a quoted diagnostic whose
 * caret line may align with tabs). 0, or EOF on a write error. */
int term_fputs(const char *s, FILE *f);

#endif
