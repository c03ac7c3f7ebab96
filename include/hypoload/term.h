/* term.h: text made safe to show on a terminal (names from study and input files). */
#ifndef HYPOLOAD_TERM_H
#define HYPOLOAD_TERM_H

#include <stddef.h>

/* Copies s into buf (size n >= 1, always NUL-terminated, cut to fit) with every control
 * character (the C0 bytes, DEL, and the UTF-8 encoded C1 controls U+0080..U+009F) replaced by
 * '?', so that a name cannot move the cursor, change colours or start a terminal escape
 * sequence. Returns buf. */
char *term_safe(const char *s, char *buf, size_t n);

#endif
