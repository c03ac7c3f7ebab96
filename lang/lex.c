/* lex.c: the study-language lexer — tokens on demand, error tokens instead of failures.
 *
 * Newlines are tokens only where they end something: at top level and directly inside { };
 * inside ( ) and [ ] they are skipped. Runs of newlines and comments give one TOK_NEWLINE.
 * Every byte is checked: NUL bytes and invalid UTF-8 give error tokens (the parser reports
 * them), so a 10 MB line or binary input costs one linear scan and no recursion. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "lang_impl.h"
#include "hypoload/utf8.h"

void lex_init(Lexer *lx, const SrcFile *f, Interner *in, Arena *a, uint32_t start, uint32_t end) {
  memset(lx, 0, sizeof *lx);
  lx->file = f;
  lx->in = in;
  lx->arena = a;
  lx->pos = start;
  lx->end = end;
  lx->last.type = TOK_NEWLINE; /* no newline token at the very start */
  if (start == 0 && end >= 3 && !memcmp(f->text, "\xEF\xBB\xBF", 3)) lx->pos = 3; /* UTF-8 byte order mark */
}

static const char *const tok_names[TOK_COUNT] = {
    [TOK_EOF] = "end of file", [TOK_NEWLINE] = "end of line", [TOK_ERROR] = "invalid input",
    [TOK_NAME] = "name", [TOK_NUMBER] = "number", [TOK_STRING] = "string",
    [TOK_LPAREN] = "'('", [TOK_RPAREN] = "')'", [TOK_LBRACKET] = "'['", [TOK_RBRACKET] = "']'",
    [TOK_LBRACE] = "'{'", [TOK_RBRACE] = "'}'", [TOK_COMMA] = "','", [TOK_DOT] = "'.'",
    [TOK_COLON] = "':'", [TOK_ASSIGN] = "'='", [TOK_ARROW] = "'=>'", [TOK_PLUS] = "'+'",
    [TOK_MINUS] = "'-'", [TOK_STAR] = "'*'", [TOK_SLASH] = "'/'", [TOK_CARET] = "'^'",
    [TOK_PERCENT] = "'%'", [TOK_EQ] = "'=='", [TOK_NE] = "'!='", [TOK_LT] = "'<'",
    [TOK_LE] = "'<='", [TOK_GT] = "'>'", [TOK_GE] = "'>='",
#define KW_NAME(id, text, cls) [TOK_##id] = "'" text "'",
    LANG_KEYWORDS(KW_NAME)
#undef KW_NAME
};

const char *lex_tok_name(TokType t) { return t < TOK_COUNT && tok_names[t] ? tok_names[t] : "token"; }

static bool is_alpha(int c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_'; }
static bool is_digit(int c) { return c >= '0' && c <= '9'; }

static Token make(Lexer *lx, TokType t, uint32_t start) {
  Token k = {t, start, lx->pos, NULL, 0, NULL};
  return k;
}

static Token error_at(Lexer *lx, uint32_t start, uint32_t end, const char *msg) {
  Token k = {TOK_ERROR, start, end, NULL, 0, msg};
  lx->pos = end;
  return k;
}

/* Skip a string body starting after the opening quote; returns the offset after the closing
 * quote, or 0 when unterminated (a newline or the end comes first). Interpolations may hold
 * nested strings; nesting deeper than 16 is left to the parser's depth limit. */
static uint32_t skip_string(Lexer *lx, uint32_t p, int nest, uint32_t *bad) {
  const char *t = lx->file->text;
  int braces = 0;
  while (p < lx->end) {
    unsigned char c = (unsigned char)t[p];
    if (c == '\n' || c == 0) {
      if (c == 0 && !*bad) *bad = p + 1;
      if (c == '\n') return 0;
      p++;
      continue;
    }
    if (c == '\\') {
      p += p + 1 < lx->end ? 2 : 1;
      continue;
    }
    if (braces == 0 && c == '"') return p + 1;
    if (c == '{') braces++;
    else if (c == '}' && braces > 0) braces--;
    else if (c == '"' && braces > 0) {
      if (nest > 16) return 0;
      uint32_t q = skip_string(lx, p + 1, nest + 1, bad);
      if (!q) return 0;
      p = q;
      continue;
    }
    if (c >= 0x80) {
      size_t k = utf8_decode((const unsigned char *)t + p, lx->end - p, NULL);
      if (!k) {
        if (!*bad) *bad = p + 1;
        k = 1;
      }
      p += (uint32_t)k;
      continue;
    }
    p++;
  }
  return 0;
}

static void push(Lexer *lx, uint8_t c) {
  if (lx->depth < (int)sizeof lx->stack) lx->stack[lx->depth] = c;
  lx->depth++;
}

static void pop(Lexer *lx) {
  if (lx->depth > 0) lx->depth--;
}

static bool newlines_count(const Lexer *lx) {
  if (lx->depth == 0) return true;
  if (lx->depth > (int)sizeof lx->stack) return false;
  return lx->stack[lx->depth - 1] == '{';
}

static Token scan(Lexer *lx) {
  const char *t = lx->file->text;
  for (;;) {
    /* skip blanks, comments and newlines, remembering whether a newline counted */
    while (lx->pos < lx->end) {
      unsigned char c = (unsigned char)t[lx->pos];
      if (c == ' ' || c == '\t' || c == '\r') {
        lx->pos++;
      } else if (c == '\\' && lx->pos + 1 < lx->end && t[lx->pos + 1] == '\n') {
        lx->pos += 2; /* explicit line continuation */
      } else if (c == '\n') {
        if (newlines_count(lx) && !lx->pending_nl) {
          lx->pending_nl = true;
          lx->nl_pos = lx->pos > 0 && t[lx->pos - 1] == '\r' ? lx->pos - 1 : lx->pos;
        }
        lx->pos++;
      } else if (c == '#') {
        uint32_t start = lx->pos;
        while (lx->pos < lx->end && t[lx->pos] != '\n') {
          unsigned char d = (unsigned char)t[lx->pos];
          if (d == 0) {
            uint32_t bad = lx->pos;
            while (lx->pos < lx->end && t[lx->pos] != '\n') lx->pos++;
            Token k2 = {TOK_ERROR, bad, bad + 1, NULL, 0, "unexpected NUL byte"};
            return k2;
          }
          if (d >= 0x80) {
            size_t k = utf8_decode((const unsigned char *)t + lx->pos, lx->end - lx->pos, NULL);
            if (!k) {
              snprintf(lx->errbuf, sizeof lx->errbuf, "invalid UTF-8 byte 0x%02x", d);
              uint32_t bad = lx->pos;
              while (lx->pos < lx->end && t[lx->pos] != '\n') lx->pos++; /* the comment still ends the line */
              Token k2 = {TOK_ERROR, bad, bad + 1, NULL, 0, lx->errbuf};
              return k2;
            }
            lx->pos += (uint32_t)k;
          } else {
            lx->pos++;
          }
        }
        (void)start;
      } else {
        break;
      }
    }
    if (lx->pending_nl) {
      lx->pending_nl = false;
      if (lx->last.type != TOK_NEWLINE) {
        Token k = {TOK_NEWLINE, lx->nl_pos, lx->nl_pos, NULL, 0, NULL};
        return k;
      }
    }
    uint32_t start = lx->pos;
    if (lx->pos >= lx->end) {
      if (lx->last.type != TOK_NEWLINE && lx->last.type != TOK_EOF && newlines_count(lx)) {
        Token k = {TOK_NEWLINE, start, start, NULL, 0, NULL};
        return k;
      }
      return make(lx, TOK_EOF, start);
    }
    unsigned char c = (unsigned char)t[lx->pos];
    if (is_alpha(c)) {
      while (lx->pos < lx->end && (is_alpha(t[lx->pos]) || is_digit(t[lx->pos]))) lx->pos++;
      Name *n = intern(lx->in, t + start, lx->pos - start);
      if (!n) return error_at(lx, start, lx->pos, "out of memory");
      Token k = make(lx, n->kw ? (TokType)n->kw : TOK_NAME, start);
      k.name = n;
      return k;
    }
    if (is_digit(c) || (c == '.' && lx->pos + 1 < lx->end && is_digit(t[lx->pos + 1]))) {
      while (lx->pos < lx->end && is_digit(t[lx->pos])) lx->pos++;
      if (lx->pos < lx->end && t[lx->pos] == '.' && lx->pos + 1 < lx->end && is_digit(t[lx->pos + 1])) {
        lx->pos++;
        while (lx->pos < lx->end && is_digit(t[lx->pos])) lx->pos++;
      }
      if (lx->pos < lx->end && (t[lx->pos] == 'e' || t[lx->pos] == 'E')) {
        uint32_t q = lx->pos + 1;
        if (q < lx->end && (t[q] == '+' || t[q] == '-')) q++;
        if (q < lx->end && is_digit(t[q])) {
          while (q < lx->end && is_digit(t[q])) q++;
          lx->pos = q;
        }
      }
      size_t n = lx->pos - start;
      char buf[64];
      if (n >= sizeof buf) return error_at(lx, start, lx->pos, "number too long");
      memcpy(buf, t + start, n);
      buf[n] = '\0';
      char *endp;
      double v = strtod(buf, &endp);
      if (*endp || v != v || v > 1.7976931348623157e308)
        return error_at(lx, start, lx->pos, "number out of range");
      if (lx->pos < lx->end && (t[lx->pos] == 'e' || t[lx->pos] == 'E') &&
          (lx->pos + 1 >= lx->end || !is_alpha(t[lx->pos + 1]))) {
        /* "1e" or "1e+" with no digits (no unit starts with e) */
        uint32_t e = lx->pos + 1;
        if (e < lx->end && (t[e] == '+' || t[e] == '-')) e++;
        snprintf(lx->errbuf, sizeof lx->errbuf, "invalid number '%.*s' (the exponent needs digits, e.g. 1e5)",
                 (int)(e - start > 40 ? 40 : e - start), t + start);
        return error_at(lx, start, e, lx->errbuf);
      }
      Token k = make(lx, TOK_NUMBER, start);
      k.num = v;
      return k;
    }
    lx->pos++;
    switch (c) {
    case '(': push(lx, '('); return make(lx, TOK_LPAREN, start);
    case ')': pop(lx); return make(lx, TOK_RPAREN, start);
    case '[': push(lx, '['); return make(lx, TOK_LBRACKET, start);
    case ']': pop(lx); return make(lx, TOK_RBRACKET, start);
    case '{': push(lx, '{'); return make(lx, TOK_LBRACE, start);
    case '}': pop(lx); return make(lx, TOK_RBRACE, start);
    case ',': return make(lx, TOK_COMMA, start);
    case '.': return make(lx, TOK_DOT, start);
    case ':': return make(lx, TOK_COLON, start);
    case '+': return make(lx, TOK_PLUS, start);
    case '-': return make(lx, TOK_MINUS, start);
    case '*': return make(lx, TOK_STAR, start);
    case '/': return make(lx, TOK_SLASH, start);
    case '^': return make(lx, TOK_CARET, start);
    case '%': return make(lx, TOK_PERCENT, start);
    case '=':
      if (lx->pos < lx->end && t[lx->pos] == '=') { lx->pos++; return make(lx, TOK_EQ, start); }
      if (lx->pos < lx->end && t[lx->pos] == '>') { lx->pos++; return make(lx, TOK_ARROW, start); }
      return make(lx, TOK_ASSIGN, start);
    case '!':
      if (lx->pos < lx->end && t[lx->pos] == '=') { lx->pos++; return make(lx, TOK_NE, start); }
      return error_at(lx, start, lx->pos, "unexpected character '!' (write 'not' for negation)");
    case '<':
      if (lx->pos < lx->end && t[lx->pos] == '=') { lx->pos++; return make(lx, TOK_LE, start); }
      return make(lx, TOK_LT, start);
    case '>':
      if (lx->pos < lx->end && t[lx->pos] == '=') { lx->pos++; return make(lx, TOK_GE, start); }
      return make(lx, TOK_GT, start);
    case '"': {
      uint32_t bad = 0;
      uint32_t q = skip_string(lx, lx->pos, 0, &bad);
      if (!q) {
        uint32_t e = lx->pos;
        while (e < lx->end && t[e] != '\n') e++;
        return error_at(lx, start, e, "unterminated string");
      }
      if (bad) {
        unsigned char b = (unsigned char)t[bad - 1];
        if (b == 0) {
          Token k = error_at(lx, bad - 1, bad, "unexpected NUL byte");
          lx->pos = q;
          lx->pending = (Token){TOK_STRING, start, q, NULL, 0, NULL};
          lx->has_pending = true;
          return k;
        }
        snprintf(lx->errbuf, sizeof lx->errbuf, "invalid UTF-8 byte 0x%02x", b);
        Token k = error_at(lx, bad - 1, bad, lx->errbuf);
        lx->pos = q;
        lx->pending = (Token){TOK_STRING, start, q, NULL, 0, NULL};
        lx->has_pending = true;
        return k;
      }
      lx->pos = q;
      return make(lx, TOK_STRING, start);
    }
    case 0: return error_at(lx, start, lx->pos, "unexpected NUL byte");
    default:
      if (c >= 0x80) {
        size_t k = utf8_decode((const unsigned char *)t + start, lx->end - start, NULL);
        if (!k) {
          snprintf(lx->errbuf, sizeof lx->errbuf, "invalid UTF-8 byte 0x%02x", c);
          uint32_t e = start + 1;
          while (e < lx->end && (unsigned char)t[e] >= 0x80 &&
                 !utf8_decode((const unsigned char *)t + e, lx->end - e, NULL)) e++;
          return error_at(lx, start, e, lx->errbuf);
        }
        snprintf(lx->errbuf, sizeof lx->errbuf, "unexpected character '%.*s'", (int)k, t + start);
        return error_at(lx, start, start + (uint32_t)k, lx->errbuf);
      }
      if (c < 0x20 || c == 0x7f)
        snprintf(lx->errbuf, sizeof lx->errbuf, "unexpected control character 0x%02x", c);
      else
        snprintf(lx->errbuf, sizeof lx->errbuf, "unexpected character '%c'", c);
      return error_at(lx, start, lx->pos, lx->errbuf);
    }
  }
}

Token lex_next(Lexer *lx) {
  if (lx->has_pending) {
    lx->has_pending = false;
    lx->last = lx->pending;
    return lx->pending;
  }
  Token k = scan(lx);
  if (k.type == TOK_ERROR && k.msg == lx->errbuf) {
    char *m = arena_strdup(lx->arena, lx->errbuf);
    k.msg = m ? m : "invalid input";
  }
  lx->last = k;
  return k;
}
