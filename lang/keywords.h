/* keywords.h: the reserved words of the study language — the one list.
 *
 * X(token_suffix, "spelling", class) with class KW_CORE (expression and statement keywords),
 * KW_DECL (declaration block kinds) or KW_CONTEXT (words that are keywords only in one place,
 * still ordinary names elsewhere: report directives and `by`). The lexer builds TOK_<suffix>
 * from the first two classes; editor grammars (docs/editors/) are generated from this file.
 * ORDER: the declaration kinds are in the order of HlBlockKind in plan.h. */
#ifndef LANG_KEYWORDS_H
#define LANG_KEYWORDS_H

#define LANG_KEYWORDS(X)          \
  X(LET, "let", KW_CORE)          \
  X(FN, "fn", KW_CORE)            \
  X(IF, "if", KW_CORE)            \
  X(THEN, "then", KW_CORE)        \
  X(ELSE, "else", KW_CORE)        \
  X(FOR, "for", KW_CORE)          \
  X(IN, "in", KW_CORE)            \
  X(IMPORT, "import", KW_CORE)    \
  X(AS, "as", KW_CORE)            \
  X(EXTENDS, "extends", KW_CORE)  \
  X(TRUE, "true", KW_CORE)        \
  X(FALSE, "false", KW_CORE)      \
  X(AND, "and", KW_CORE)          \
  X(OR, "or", KW_CORE)            \
  X(NOT, "not", KW_CORE)          \
  X(SUBJECT, "subject", KW_DECL)  \
  X(MODEL, "model", KW_DECL)      \
  X(CONDITION, "condition", KW_DECL) \
  X(TRIALS, "trials", KW_DECL)    \
  X(PROBLEM, "problem", KW_DECL)  \
  X(ADAPTATION, "adaptation", KW_DECL) \
  X(REPORT, "report", KW_DECL)

/* Contextual words: directives inside `report` blocks, and `by`. Ordinary names elsewhere. */
#define LANG_CONTEXT_WORDS(X)             \
  X(TABLE, "table", KW_CONTEXT)           \
  X(FIGURE, "figure", KW_CONTEXT)         \
  X(PRESCRIPTION, "prescription", KW_CONTEXT) \
  X(BY, "by", KW_CONTEXT)

#endif
