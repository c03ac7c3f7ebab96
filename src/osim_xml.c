/* osim_xml.c: DOM helpers for the OpenSim readers: parsing, text, numbers, diagnostics. */
#include <errno.h>
#include <libxml/parser.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "osim_impl.h"
#include "hypoload/fs.h"

xmlDoc *osim_xml_parse(OsimRd *rd, const char *buf, size_t len) {
  if (len > (size_t)2147483647) {
    osim_fail(rd, NULL, HL_ERR_SYNTAX, "document larger than 2 GB");
    return NULL;
  }
  xmlParserCtxtPtr ctx = xmlNewParserCtxt();
  if (!ctx) {
    osim_fail(rd, NULL, HL_ERR_NOMEM, "out of memory creating the XML parser");
    return NULL;
  }
  int opts = XML_PARSE_NONET | XML_PARSE_NOERROR | XML_PARSE_NOWARNING | XML_PARSE_BIG_LINES | XML_PARSE_NOBLANKS |
             XML_PARSE_NOCDATA; /* no XML_PARSE_HUGE: keep libxml2's depth and size limits */
  xmlDoc *doc = xmlCtxtReadMemory(ctx, buf, (int)len, rd->file, NULL, opts);
  if (!doc || !ctx->wellFormed) {
    const xmlError *e = xmlCtxtGetLastError(ctx);
    char msg[300] = "not well-formed";
    int line = 0;
    if (e && e->message) {
      snprintf(msg, sizeof msg, "%s", e->message);
      size_t k = strlen(msg);
      while (k && (msg[k - 1] == '\n' || msg[k - 1] == ' ')) msg[--k] = 0;
      line = e->line;
    }
    if (rd->status == 0) {
      rd->status = HL_ERR_SYNTAX;
      if (rd->err) {
        rd->err->code = HL_ERR_SYNTAX;
        snprintf(rd->err->msg, sizeof rd->err->msg, "%s:%d: malformed XML: %s", rd->file, line, msg);
      }
    }
    if (doc) xmlFreeDoc(doc);
    doc = NULL;
  }
  xmlFreeParserCtxt(ctx);
  return doc;
}

char *osim_slurp(OsimRd *rd, const char *path, size_t *len) {
  char *buf;
  HlError fe;
  int st = fs_check_input(path, FS_MAX_MODEL_BYTES, &fe);
  if (st != HL_OK && st != HL_ERR_IO) { /* a device, FIFO or directory, or too large */
    osim_fail(rd, NULL, st, "%s", fe.msg);
    return NULL;
  }
  st = fs_read_file(path, &(FsReadOpts){FS_MAX_MODEL_BYTES, false}, &buf, len, &fe);
  if (st == HL_ERR_NOMEM) osim_fail(rd, NULL, HL_ERR_NOMEM, "out of memory reading the file");
  else if (st != HL_OK) osim_fail(rd, NULL, HL_ERR_IO, "%s", fe.msg);
  return buf;
}

int osim_slurp_file(const char *path, char **buf, size_t *len, HlError *err) {
  Arena tmp;
  arena_init(&tmp);
  OsimRd rd = {.arena = &tmp, .file = path, .err = err};
  *len = 0;
  *buf = osim_slurp(&rd, path, len);
  arena_free(&tmp);
  return *buf ? HL_OK : rd.status;
}

int osim_line(const xmlNode *n) { return n ? (int)xmlGetLineNo(n) : 0; }

const char *osim_name_attr(const xmlNode *n) {
  if (!n) return "";
  for (const xmlAttr *a = n->properties; a; a = a->next)
    if (a->name && strcmp((const char *)a->name, "name") == 0 && a->children &&
        a->children->content)
      return (const char *)a->children->content;
  return "";
}

bool osim_is(const xmlNode *n, const char *name) {
  return n && n->type == XML_ELEMENT_NODE && strcmp((const char *)n->name, name) == 0;
}

xmlNode *osim_first_elem(const xmlNode *n) {
  if (!n) return NULL;
  for (xmlNode *c = n->children; c; c = c->next)
    if (c->type == XML_ELEMENT_NODE) return c;
  return NULL;
}

xmlNode *osim_next_elem(const xmlNode *n) {
  for (xmlNode *c = n->next; c; c = c->next)
    if (c->type == XML_ELEMENT_NODE) return c;
  return NULL;
}

xmlNode *osim_child(const xmlNode *n, const char *name) {
  for (xmlNode *c = osim_first_elem(n); c; c = osim_next_elem(c))
    if (strcmp((const char *)c->name, name) == 0) return c;
  return NULL;
}

xmlNode *osim_socket(const xmlNode *n, const char *name) {
  xmlNode *c = osim_child(n, name);
  if (c) return c;
  char alt[128];
  snprintf(alt, sizeof alt, "%s_connectee_name", name);
  return osim_child(n, alt);
}

const char *osim_text(const xmlNode *n) {
  if (!n) return "";
  for (const xmlNode *c = n->children; c; c = c->next)
    if ((c->type == XML_TEXT_NODE || c->type == XML_CDATA_SECTION_NODE) && c->content) {
      const char *s = (const char *)c->content;
      for (const char *p = s; *p; p++)
        if (*p != ' ' && *p != '\t' && *p != '\n' && *p != '\r') return s;
    }
  return "";
}

const char *osim_child_str(OsimRd *rd, const xmlNode *n, const char *name) {
  xmlNode *c = osim_child(n, name);
  if (!c) return NULL;
  const char *s = osim_text(c);
  while (*s == ' ' || *s == '\t' || *s == '\n' || *s == '\r') s++;
  size_t k = strlen(s);
  while (k && (s[k - 1] == ' ' || s[k - 1] == '\t' || s[k - 1] == '\n' || s[k - 1] == '\r')) k--;
  char *r = arena_strndup(rd->arena, s, k);
  if (!r) osim_fail(rd, n, HL_ERR_NOMEM, "out of memory");
  return r;
}

int osim_nums(const char *s, double *out, int max) {
  int k = 0;
  for (;;) {
    while (*s == ' ' || *s == '\t' || *s == '\n' || *s == '\r' || *s == ',') s++;
    if (!*s) return k;
    char *end;
    double v = strtod(s, &end);
    if (end == s) return -1;
    if (k < max) out[k] = v;
    k++;
    s = end;
    if (*s && *s != ' ' && *s != '\t' && *s != '\n' && *s != '\r' && *s != ',') return -1;
  }
}

int osim_child_vec(OsimRd *rd, const xmlNode *n, const char *name, double *out, int k) {
  xmlNode *c = osim_child(n, name);
  if (!c) return 0;
  double tmp[16];
  int got = osim_nums(osim_text(c), tmp, 16);
  if (got != k) {
    if (got < 0)
      return osim_fail(rd, c, HL_ERR_INPUT, "expected %d number%s, found '%.40s'", k,
                       k == 1 ? "" : "s", osim_text(c)), -1;
    return osim_fail(rd, c, HL_ERR_INPUT, "expected %d number%s, found %d", k,
                     k == 1 ? "" : "s", got), -1;
  }
  /* NaN is never a value; +-Inf only where OpenSim writes it (unbounded control limits). */
  bool inf_ok = strcmp(name, "min_control") == 0 || strcmp(name, "max_control") == 0;
  for (int i = 0; i < k; i++)
    if (isnan(tmp[i]) || (!inf_ok && !isfinite(tmp[i])))
      return osim_fail(rd, c, HL_ERR_INPUT, "must hold finite numbers, found '%.40s'", osim_text(c)), -1;
  for (int i = 0; i < k; i++) out[i] = tmp[i];
  return 1;
}

int osim_child_num(OsimRd *rd, const xmlNode *n, const char *name, double *out) {
  return osim_child_vec(rd, n, name, out, 1);
}

int osim_child_bool(OsimRd *rd, const xmlNode *n, const char *name, bool *out) {
  xmlNode *c = osim_child(n, name);
  if (!c) return 0;
  const char *s = osim_text(c);
  while (*s == ' ' || *s == '\t' || *s == '\n' || *s == '\r') s++;
  if (strncmp(s, "true", 4) == 0 || strncmp(s, "1", 1) == 0) *out = true;
  else if (strncmp(s, "false", 5) == 0 || strncmp(s, "0", 1) == 0) *out = false;
  else return osim_fail(rd, c, HL_ERR_INPUT, "expected true or false, found '%.20s'", s), -1;
  return 1;
}

static void describe(const xmlNode *n, char *buf, size_t len) {
  buf[0] = 0;
  if (!n) return;
  const xmlNode *owner = n;
  /* name the nearest named ancestor when n itself is a property element */
  while (owner && owner->type == XML_ELEMENT_NODE && !*osim_name_attr(owner) && owner->parent &&
         owner->parent->type == XML_ELEMENT_NODE)
    owner = owner->parent;
  if (owner && owner != n && owner->type == XML_ELEMENT_NODE && *osim_name_attr(owner))
    snprintf(buf, len, "<%s> of <%s name=\"%s\">", (const char *)n->name,
             (const char *)owner->name, osim_name_attr(owner));
  else if (*osim_name_attr(n))
    snprintf(buf, len, "<%s name=\"%s\">", (const char *)n->name, osim_name_attr(n));
  else
    snprintf(buf, len, "<%s>", (const char *)n->name);
}

int osim_fail(OsimRd *rd, const xmlNode *n, int code, const char *fmt, ...) {
  if (rd->status != 0) return rd->status;
  rd->status = code;
  if (!rd->err) return code;
  rd->err->code = code;
  char what[200], msg[800];
  describe(n, what, sizeof what);
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(msg, sizeof msg, fmt, ap);
  va_end(ap);
  if (n)
    snprintf(rd->err->msg, sizeof rd->err->msg, "%s:%d: %s: %s", rd->file, osim_line(n), what, msg);
  else
    snprintf(rd->err->msg, sizeof rd->err->msg, "%s: %s", rd->file, msg);
  return code;
}

void osim_warn(OsimRd *rd, const xmlNode *n, const char *fmt, ...) {
  char what[200], msg[300], full[600];
  describe(n, what, sizeof what);
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(msg, sizeof msg, fmt, ap);
  va_end(ap);
  snprintf(full, sizeof full, "%s:%d: warning: %s%s%s", rd->file, osim_line(n), what,
           *what ? ": " : "", msg);
  char *s = arena_strdup(rd->arena, full);
  const char **slot = s ? osim_push((void **)rd->warnings, rd->nwarnings, &rd->wcap, sizeof *slot) : NULL;
  if (!slot) {
    osim_fail(rd, n, HL_ERR_NOMEM, "out of memory");
    return;
  }
  *slot = s;
}

void *osim_push(void **arr, int *n, int *cap, size_t size) {
  if (*n >= *cap) {
    int nc = *cap ? *cap * 2 : 8;
    void *na = hl_realloc(*arr, (size_t)nc * size);
    if (!na) return NULL;
    *arr = na;
    *cap = nc;
  }
  char *slot = (char *)*arr + (size_t)(*n) * size;
  memset(slot, 0, size);
  (*n)++;
  return slot;
}
