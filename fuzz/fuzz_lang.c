/* fuzz_lang.c: libFuzzer harness for the study-language lexer, parser, evaluator and planner.
 *
 * Each input is a study file held in memory (any bytes: NUL, invalid UTF-8, huge lines). It
 * goes through lang_load_buffer with imports disabled (the fuzzer must not read the file
 * system) and, when it evaluates, through both plan renderers. Besides crashes, sanitizer
 * reports and leaks (libFuzzer's LeakSanitizer), the harness aborts on broken promises of
 * lang.h: a study with errors must report at least one error with a place (line and column
 * >= 1) and a message, and a study without errors must yield a plan.
 * Build and run: make fuzz (mk/lang.mk); docs/TESTING.md records the campaigns. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hypoload/arena.h"
#include "hypoload/lang.h"
#include "hypoload/plan.h"

typedef struct {
  int errors;
  int unplaced; /* errors without line/column or without a message */
} Tally;

static void sink(const LangDiag *d, void *ud) {
  Tally *t = ud;
  if (d->level != LANG_DIAG_ERROR) return;
  t->errors++;
  if (d->line < 1 || d->col < 1 || !d->message || !d->message[0] || !d->rendered) {
    t->unplaced++;
    fprintf(stderr, "fuzz_lang: unplaced error %d:%d: %s\n", d->line, d->col,
            d->message ? d->message : "(null)");
  }
}

static void broken_promise(const char *what) {
  fprintf(stderr, "fuzz_lang: %s\n", what);
  abort();
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  Tally t = {0, 0};
  LangOptions o;
  memset(&o, 0, sizeof o);
  o.flags = LANG_NO_IMPORTS;
  o.sink = sink;
  o.sink_ud = &t;
  /* A tenth of the default step budget keeps each input fast; the limit's behaviour is the
   * same at any budget. */
  o.max_steps = 2000000;
  LangStudy *s = NULL;
  LangStatus st = lang_load_buffer("fuzz.study", (const char *)data, size, &o, &s);
  if (st == LANG_OK) {
    if (!s) broken_promise("LANG_OK without a study");
    if (t.errors) broken_promise("LANG_OK but errors were reported");
    const HlPlan *p = lang_study_plan(s);
    if (!p) broken_promise("LANG_OK without a plan");
    size_t n = 0;
    char *j = plan_json(p, &n);
    hl_free(j);
    char *x = plan_text(p, &n);
    hl_free(x);
  } else if (st == LANG_EUSER) {
    if (s) broken_promise("LANG_EUSER but a study was returned");
    if (t.errors == 0) broken_promise("LANG_EUSER without any error diagnostic");
  } else if (st == LANG_ENOMEM) {
    /* Out of memory cannot happen under libFuzzer's RSS limit (malloc does not fail there), so
     * this status means an internal failure: a bug. */
    broken_promise("LANG_ENOMEM (internal failure)");
  } else {
    broken_promise("unknown status");
  }
  if (t.unplaced) broken_promise("an error without line, column or message");
  lang_study_free(s);
  return 0;
}
