/* load.c: the loader — read a study, resolve imports (relative, then stdlib/), evaluate, plan. */
#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "eval_impl.h"
#include "hypoload/fs.h"

struct LangStudy {
  Arena arena;
  HlPlan plan;
};

enum { MAX_FILE_BYTES = 256 * 1024 * 1024 };

SrcFile *src_from_buffer(Arena *a, const char *name, const char *bytes, size_t len) {
  if (len > MAX_FILE_BYTES) return NULL;
  SrcFile *f = arena_calloc(a, 1, sizeof *f);
  char *t = f ? arena_alloc(a, len + 1) : NULL;
  char *p = t ? arena_strdup(a, name ? name : "<input>") : NULL;
  if (!p) return NULL;
  if (len) memcpy(t, bytes, len);
  t[len] = '\0';
  f->path = p;
  f->text = t;
  f->len = len;
  f->arena = a;
  return f;
}

/* err: 0 ok, 1 cannot open, 2 too large / not a regular file, 3 out of memory */
bool src_read_file(Arena *a, const char *path, SrcFile **out, int *err) {
  *out = NULL;
  char *buf;
  size_t n;
  int st = fs_read_file(path, &(FsReadOpts){MAX_FILE_BYTES, true}, &buf, &n, NULL);
  if (st != HL_OK) {
    *err = st == HL_ERR_NOMEM ? 3 : st == HL_ERR_LIMIT ? 2 : 1;
    return false;
  }
  *out = src_from_buffer(a, path, buf, n);
  hl_free(buf);
  if (!*out) {
    *err = 3;
    return false;
  }
  *err = 0;
  return true;
}

static bool is_dir(const char *p) {
  struct stat st;
  return stat(p, &st) == 0 && S_ISDIR(st.st_mode);
}

static void dir_of(const char *path, char *buf, size_t n) {
  const char *slash = strrchr(path, '/');
  if (!slash) snprintf(buf, n, ".");
  else if (slash == path) snprintf(buf, n, "/");
  else snprintf(buf, n, "%.*s", (int)(slash - path), path);
}

/* Find the stdlib directory: option, $HYPOLOAD_STDLIB, nearest stdlib/ above dir, the caller's
 * fallback, ./stdlib. */
static const char *find_stdlib(Arena *a, const LangOptions *opt, const char *dir) {
  if (opt && opt->stdlib_dir) return opt->stdlib_dir;
  const char *env = getenv("HYPOLOAD_STDLIB");
  if (env && *env) return env;
  /* walk up textually so that messages show paths like the user's ("stdlib/..."), and use
   * ./stdlib when it is the same directory */
  char here[PATH_MAX], cwd_std[PATH_MAX];
  bool have_cwd = realpath("stdlib", cwd_std) != NULL;
  char rel[PATH_MAX] = "";
  for (int up = 0; up < 12; up++) {
    char cand[2 * PATH_MAX + 16];
    if (snprintf(cand, sizeof cand, "%s/%sstdlib", dir, rel) >= (int)sizeof cand) break;
    if (is_dir(cand)) {
      if (have_cwd && realpath(cand, here) && !strcmp(here, cwd_std)) return "stdlib";
      return arena_strdup(a, cand);
    }
    if (strlen(rel) + 4 >= sizeof rel) break;
    strcat(rel, "../");
  }
  if (opt && opt->stdlib_fallback && is_dir(opt->stdlib_fallback)) {
    if (have_cwd && realpath(opt->stdlib_fallback, here) && !strcmp(here, cwd_std)) return "stdlib";
    return arena_strdup(a, opt->stdlib_fallback);
  }
  return "stdlib";
}

static bool with_ext(const char *base, const char *rel, char *buf, size_t n) {
  size_t len = strlen(rel);
  bool has_ext = len > 6 && !strcmp(rel + len - 6, ".study");
  int w = base ? snprintf(buf, n, "%s/%s%s", base, rel, has_ext ? "" : ".study")
               : snprintf(buf, n, "%s%s", rel, has_ext ? "" : ".study");
  return w > 0 && (size_t)w < n;
}

static Module *find_module(Ev *ev, const char *real) {
  for (Module *m = ev->modules; m; m = m->next)
    if (!strcmp(m->path, real)) return m;
  return NULL;
}

static Rec *scope_exports(Ev *ev, Scope *s) {
  Rec *r = rec_new(ev, s->n);
  if (!r) return NULL;
  r->tag = NULL;
  for (uint32_t i = 0; i < s->n; i++)
    if (!rec_put(ev, r, s->order[i], s->vals[i], s->spans[i])) return NULL;
  return r;
}

bool load_import(Ev *ev, const Node *imp, const SrcFile *from, Value *out) {
  if (ev->flags & LANG_NO_IMPORTS) return ev_error(ev, imp->span, "imports are disabled here");
  const char *rel = imp->str;
  if (!rel[0]) return ev_error(ev, imp->opspan, "empty import path");
  char dir[PATH_MAX], cand[3][PATH_MAX + 32];
  int nc = 0;
  dir_of(from->path, dir, sizeof dir);
  if (rel[0] == '/') {
    if (with_ext(NULL, rel, cand[nc], sizeof cand[nc])) nc++;
  } else {
    if (with_ext(dir, rel, cand[nc], sizeof cand[nc])) nc++;
    const char *srel = !strncmp(rel, "stdlib/", 7) ? rel + 7 : rel;
    if (with_ext(ev->stdlib_dir, srel, cand[nc], sizeof cand[nc])) nc++;
  }
  int found = -1;
  for (int i = 0; i < nc && found < 0; i++) {
    struct stat st;
    if (stat(cand[i], &st) != 0) continue;
    if (!S_ISREG(st.st_mode)) return ev_error(ev, imp->opspan, "cannot import '%s': not a regular file", cand[i]);
    found = i;
  }
  if (found < 0) {
    if (nc >= 2) return ev_error(ev, imp->opspan, "cannot find import '%s' (looked for %s and %s)", rel, cand[0], cand[1]);
    return ev_error(ev, imp->opspan, "cannot find import '%s' (looked for %s)", rel, nc ? cand[0] : rel);
  }
  char real[PATH_MAX];
  if (!realpath(cand[found], real)) return ev_error(ev, imp->opspan, "cannot open import '%s': %s", rel, strerror(errno));
  Module *m = find_module(ev, real);
  if (m && m->state == 1) {
    char chain[1024] = "";
    int start = 0;
    for (int i = 0; i < ev->nstack; i++)
      if (!strcmp(ev->stack[i], real)) start = i;
    for (int i = start; i < ev->nstack; i++) {
      const char *b = strrchr(ev->stack[i], '/');
      strncat(chain, b ? b + 1 : ev->stack[i], sizeof chain - strlen(chain) - 1);
      strncat(chain, " -> ", sizeof chain - strlen(chain) - 1);
    }
    const char *b = strrchr(real, '/');
    strncat(chain, b ? b + 1 : real, sizeof chain - strlen(chain) - 1);
    return ev_error(ev, imp->opspan, "import cycle: %s", chain);
  }
  if (m && m->state == 3) return false;
  if (m) {
    memset(out, 0, sizeof *out);
    out->kind = V_REC;
    out->u.r = m->exports;
    return true;
  }
  if (ev->nstack >= (int)(sizeof ev->stack / sizeof ev->stack[0]) - 1)
    return ev_error(ev, imp->opspan, "imports nested too deeply");
  m = arena_calloc(ev->a, 1, sizeof *m);
  if (!m || !(m->path = arena_strdup(ev->a, real))) return ev_oom(ev);
  m->state = 1;
  m->next = ev->modules;
  ev->modules = m;
  SrcFile *f;
  int err;
  if (!src_read_file(ev->a, cand[found], &f, &err)) {
    m->state = 3;
    if (err == 3) return ev_oom(ev);
    return ev_error(ev, imp->opspan, "cannot read import '%s'", cand[found]);
  }
  Ast ast;
  int before = ev->d->nerrors;
  if (!parse_file(f, ev->in, ev->a, ev->d, ev->max_depth, PARSE_STOP_FOREIGN, &ast)) {
    m->state = 3;
    return false;
  }
  if (ast.foreign) {
    m->state = 3;
    return ev_error(ev, imp->opspan, "the imported file '%s' does not look like a study file (its first statement does not parse)", rel);
  }
  if (ev->d->nerrors > before) {
    m->state = 3;
    return ev_error(ev, imp->opspan, "the imported file '%s' has errors", rel);
  }
  Scope *ms = scope_new(ev, ev->builtins, 64);
  if (!ms) return ev_oom(ev);
  int saved_collect = ev->collect;
  ev->collect = 0;
  ev->stack[ev->nstack++] = m->path;
  bool ok = eval_module(ev, f, &ast, ms);
  ev->nstack--;
  ev->collect = saved_collect;
  if (!ok || ev->d->nerrors > before) {
    m->state = 3;
    if (!ev->failed_step && !ev->d->oom) ev_error(ev, imp->opspan, "the imported file '%s' has errors", rel);
    return false;
  }
  m->exports = scope_exports(ev, ms);
  if (!m->exports) return ev_oom(ev);
  m->exports->tag = "module";
  m->state = 2;
  memset(out, 0, sizeof *out);
  out->kind = V_REC;
  out->u.r = m->exports;
  return true;
}

static LangStatus load(Arena *arena, SrcFile *f, const LangOptions *opt, HlPlan *plan, Diag *d) {
  Interner in;
  if (!intern_init(&in, arena)) return diag_oom(d), LANG_ENOMEM;
  int max_depth = opt && opt->max_depth > 0 ? opt->max_depth : 200;
  Ast ast;
  if (!parse_file(f, &in, arena, d, max_depth, 0, &ast)) return LANG_ENOMEM;
  if (d->nerrors) return d->oom ? LANG_ENOMEM : LANG_EUSER;
  Ev ev;
  memset(&ev, 0, sizeof ev);
  ev.a = arena;
  ev.d = d;
  ev.in = &in;
  ev.flags = opt ? opt->flags : 0;
  ev.max_steps = opt && opt->max_steps > 0 ? opt->max_steps : 5000000;
  ev.max_depth = max_depth;
  char dir[PATH_MAX];
  dir_of(f->path, dir, sizeof dir);
  ev.main_dir = arena_strdup(arena, dir);
  ev.stdlib_dir = find_stdlib(arena, opt, dir);
  ev.n_directives = intern(&in, "directives", 10);
  if (!ev.main_dir || !ev.stdlib_dir || !ev.n_directives) return diag_oom(d), LANG_ENOMEM;
  ev.builtins = scope_new(&ev, NULL, 64);
  if (!ev.builtins || !bi_install(&ev, ev.builtins)) return diag_oom(d), LANG_ENOMEM;
  Scope *ms = scope_new(&ev, ev.builtins, 64);
  if (!ms) return diag_oom(d), LANG_ENOMEM;
  char real[PATH_MAX];
  ev.stack[ev.nstack++] = realpath(f->path, real) ? arena_strdup(arena, real) : f->path;
  if (!ev.stack[0]) return diag_oom(d), LANG_ENOMEM;
  Module *self = arena_calloc(arena, 1, sizeof *self);
  if (!self) return diag_oom(d), LANG_ENOMEM;
  self->path = (char *)ev.stack[0];
  self->state = 1;
  ev.modules = self;
  ev.collect = 1;
  eval_module(&ev, f, &ast, ms);
  if (!d->nerrors) plan_build(&ev, f->path, ms, plan);
  if (d->oom) return LANG_ENOMEM;
  return d->nerrors ? LANG_EUSER : LANG_OK;
}

static LangStatus finish(LangStudy *s, LangStatus st, LangStudy **out) {
  if (st != LANG_OK) {
    arena_free(&s->arena);
    hl_free(s);
    return st;
  }
  *out = s;
  return LANG_OK;
}

static void oom_report(const LangOptions *opt) {
  if (!opt || !opt->sink) return;
  LangDiag ld = {LANG_DIAG_ERROR, "", 0, 0, "out of memory", "error: out of memory\n"};
  opt->sink(&ld, opt->sink_ud);
}

LangStatus lang_load_buffer(const char *name, const char *bytes, size_t len, const LangOptions *opt, LangStudy **out) {
  *out = NULL;
  LangStudy *s = hl_calloc(1, sizeof *s);
  if (!s) return oom_report(opt), LANG_ENOMEM;
  arena_init(&s->arena);
  Diag d;
  diag_init(&d, &s->arena, opt);
  SrcFile *f = src_from_buffer(&s->arena, name, bytes ? bytes : "", bytes ? len : 0);
  if (!f) {
    if (len > MAX_FILE_BYTES) diag_error(&d, (Span){NULL, 0, 0}, "%s: input too large", name ? name : "<input>");
    else diag_oom(&d);
    return finish(s, d.oom ? LANG_ENOMEM : LANG_EUSER, out);
  }
  return finish(s, load(&s->arena, f, opt, &s->plan, &d), out);
}

LangStatus lang_load_file(const char *path, const LangOptions *opt, LangStudy **out) {
  *out = NULL;
  LangStudy *s = hl_calloc(1, sizeof *s);
  if (!s) return oom_report(opt), LANG_ENOMEM;
  arena_init(&s->arena);
  Diag d;
  diag_init(&d, &s->arena, opt);
  SrcFile *f;
  int err;
  if (!src_read_file(&s->arena, path, &f, &err)) {
    if (err == 3) diag_oom(&d);
    else if (err == 2) diag_error(&d, (Span){NULL, 0, 0}, "%s: not a regular file or too large", path);
    else diag_error(&d, (Span){NULL, 0, 0}, "%s: cannot open: %s", path, strerror(errno));
    return finish(s, err == 3 ? LANG_ENOMEM : LANG_EUSER, out);
  }
  return finish(s, load(&s->arena, f, opt, &s->plan, &d), out);
}

const HlPlan *lang_study_plan(const LangStudy *s) { return s ? &s->plan : NULL; }

LangStudy *lang_study_free(LangStudy *s) {
  if (!s) return NULL;
  arena_free(&s->arena);
  hl_free(s);
  return NULL;
}
