/* adapt_law.c: the registry of adaptation laws. To add a law, write src/adapt_law_<name>.c
 * defining `const AdaptLaw adapt_law_<name>`, declare it in adapt_impl.h and add it here. */
#include <string.h>

#include "adapt_impl.h"

/* ORDER ADAPT_LAWS: the first entry is the default law. */
#define ADAPT_LAWS(X) X(wisdom2015) X(wisdom2015_disuse)

#define ADAPT_LAW_PTR(name) &adapt_law_##name,
static const AdaptLaw *const laws[] = {ADAPT_LAWS(ADAPT_LAW_PTR)};
#undef ADAPT_LAW_PTR

size_t adapt_law_count(void) { return sizeof laws / sizeof laws[0]; }

const AdaptLaw *adapt_law_at(size_t i) { return i < adapt_law_count() ? laws[i] : NULL; }

const AdaptLaw *adapt_law_find(const char *name) {
  if (!name) return laws[0];
  for (size_t i = 0; i < adapt_law_count(); i++)
    if (!strcmp(laws[i]->name, name)) return laws[i];
  return NULL;
}

int adapt_rest_is_active(const AdaptLaw *law, const AdaptParams *p) {
  return law && law->rest_rate && law->rest_active && law->rest_active(p);
}
