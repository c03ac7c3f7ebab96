/* utf8.h: the one UTF-8 decoder and encoder (lexer, diagnostics quoting, JSON strings). */
#ifndef HYPOLOAD_UTF8_H
#define HYPOLOAD_UTF8_H

#include <stddef.h>

/* Length (1..4) of the valid UTF-8 sequence at s, which has n bytes left (n >= 1); 0 if the
 * bytes there are not valid UTF-8 (overlong forms, surrogates and code points past U+10FFFF
 * are invalid, as is a sequence cut off by the end). If cp is not NULL it receives the code
 * point of a valid sequence. */
size_t utf8_decode(const unsigned char *s, size_t n, unsigned *cp);

/* Writes code point cp (at most U+10FFFF) as UTF-8 to out (room for 4 bytes); returns the
 * number of bytes written (1..4). */
size_t utf8_encode(unsigned cp, char *out);

#endif
