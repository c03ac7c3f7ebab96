/* run_json.c: is a text one well-formed JSON document? (the runner checks its cache records) */
#include <string.h>

#include "run_impl.h"

enum { RUN_JSON_MAX_DEPTH = 256 };

typedef struct {
  const char *s, *end;
} JsonScan;

static void skip_ws(JsonScan *j) {
  while (j->s < j->end && (*j->s == ' ' || *j->s == '\t' || *j->s == '\n' || *j->s == '\r')) j->s++;
}

static int is_digit(char c) { return c >= '0' && c <= '9'; }
static int is_hex(char c) { return is_digit(c) || (c >= 'a' && c <= 'f') || (c >= 'A' && c <= 'F'); }

static int scan_string(JsonScan *j) {
  j->s++; /* the opening quote */
  while (j->s < j->end) {
    unsigned char c = (unsigned char)*j->s++;
    if (c == '"') return 1;
    if (c < 0x20) return 0;
    if (c != '\\') continue;
    if (j->s >= j->end) return 0;
    c = (unsigned char)*j->s++;
    if (c == 'u') {
      for (int k = 0; k < 4; k++, j->s++)
        if (j->s >= j->end || !is_hex(*j->s)) return 0;
    } else if (!strchr("\"\\/bfnrt", c) || c == 0) {
      return 0;
    }
  }
  return 0;
}

static int scan_number(JsonScan *j) {
  if (j->s < j->end && *j->s == '-') j->s++;
  if (j->s >= j->end || !is_digit(*j->s)) return 0;
  if (*j->s == '0') j->s++;
  else while (j->s < j->end && is_digit(*j->s)) j->s++;
  if (j->s < j->end && *j->s == '.') {
    j->s++;
    if (j->s >= j->end || !is_digit(*j->s)) return 0;
    while (j->s < j->end && is_digit(*j->s)) j->s++;
  }
  if (j->s < j->end && (*j->s == 'e' || *j->s == 'E')) {
    j->s++;
    if (j->s < j->end && (*j->s == '+' || *j->s == '-')) j->s++;
    if (j->s >= j->end || !is_digit(*j->s)) return 0;
    while (j->s < j->end && is_digit(*j->s)) j->s++;
  }
  return 1;
}

static int scan_word(JsonScan *j, const char *w) {
  size_t n = strlen(w);
  if ((size_t)(j->end - j->s) < n || memcmp(j->s, w, n)) return 0;
  j->s += n;
  return 1;
}

static int scan_value(JsonScan *j, int depth) {
  skip_ws(j);
  if (j->s >= j->end || depth > RUN_JSON_MAX_DEPTH) return 0;
  char c = *j->s;
  if (c == '"') return scan_string(j);
  if (c == 't') return scan_word(j, "true");
  if (c == 'f') return scan_word(j, "false");
  if (c == 'n') return scan_word(j, "null");
  if (c != '{' && c != '[') return scan_number(j);
  char close = c == '{' ? '}' : ']';
  j->s++;
  skip_ws(j);
  if (j->s < j->end && *j->s == close) { j->s++; return 1; }
  for (;;) {
    if (c == '{') {
      skip_ws(j);
      if (j->s >= j->end || *j->s != '"' || !scan_string(j)) return 0;
      skip_ws(j);
      if (j->s >= j->end || *j->s++ != ':') return 0;
    }
    if (!scan_value(j, depth + 1)) return 0;
    skip_ws(j);
    if (j->s >= j->end) return 0;
    char d = *j->s++;
    if (d == close) return 1;
    if (d != ',') return 0;
  }
}

int run_json_valid(const char *s, size_t n) {
  JsonScan j = {s, s + n};
  if (!scan_value(&j, 0)) return 0;
  skip_ws(&j);
  return j.s == j.end;
}
