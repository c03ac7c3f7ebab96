/* editor_tables.c: prints the interpreter's keyword, unit and builtin tables, one entry a line.
 *
 * Built and run by tools/gen_editors.sh, which turns the lines into the editor grammars of
 * docs/editors/ and the study-language view of the unit table, stdlib/units.study. Reading the X-macro tables through the C preprocessor (instead of scraping
 * the headers as text) means the grammars see exactly what the lexer sees.
 * Output lines: "keyword CLASS SPELLING", "unit NAME FACTOR m kg s A K mol cd ANGLE",
 * "builtin WHERE NAME". */
#include <stdio.h>

#include "builtins_table.h"
#include "keywords.h"
#include "units_table.h"

int main(void) {
#define PRINT_KEYWORD(suffix, spelling, cls) printf("keyword %s %s\n", #cls, spelling);
  LANG_KEYWORDS(PRINT_KEYWORD)
  LANG_CONTEXT_WORDS(PRINT_KEYWORD)
#undef PRINT_KEYWORD
#define PRINT_UNIT(ident, name, factor, m, kg, s, A, K, mol, cd, flags)                      \
  printf("unit %s %.17g %d %d %d %d %d %d %d %d\n", name, (double)(factor), m, kg, s, A, K, mol, \
         cd, (flags) & UNIT_ANGLE ? 1 : 0);
  LANG_UNITS(PRINT_UNIT)
#undef PRINT_UNIT
#define PRINT_BUILTIN(ident, name, where) printf("builtin %s %s\n", #where, name);
  LANG_BUILTINS(PRINT_BUILTIN)
#undef PRINT_BUILTIN
  return 0;
}
