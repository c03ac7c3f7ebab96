/* arena.h: region allocation — the only place hypoload calls malloc.
 *
 * An Arena hands out memory that lives until arena_free(); nothing allocated from it is freed
 * one by one, so a phase (a study's AST and values, a graph's nodes) cannot leak.
 * Growable arrays that must stay contiguous (graph node arrays indexed by uint32_t) use
 * hl_realloc/hl_free, which go through the same allocator hook.
 *
 * Allocation failure is reported by a NULL return, never by aborting. For tests, an
 * allocator hook can make allocation number N fail (hl_alloc_fail_at). */
#ifndef HYPOLOAD_ARENA_H
#define HYPOLOAD_ARENA_H

#include <stddef.h>

/* Process-wide allocation hook: realloc semantics (size 0 frees and returns NULL). */
typedef void *(*HlAllocFn)(void *ptr, size_t size, void *ud);
void hl_set_allocator(HlAllocFn fn, void *ud);
/* Test helper: the n-th allocation from now fails (n >= 1); n = 0 disables. */
void hl_alloc_fail_at(long n);

void *hl_realloc(void *ptr, size_t size); /* NULL on failure; ptr is then untouched */
void *hl_malloc(size_t size);
void *hl_calloc(size_t count, size_t size); /* NULL on overflow or failure */
void hl_free(void *ptr);                    /* takes NULL */

typedef struct ArenaBlock ArenaBlock;
typedef struct {
  ArenaBlock *head;  /* newest block */
  size_t used;       /* bytes used in head */
  size_t total;      /* bytes handed out, for statistics */
} Arena;

void arena_init(Arena *a);
void *arena_alloc(Arena *a, size_t size);                 /* 16-byte aligned, NULL on failure */
void *arena_calloc(Arena *a, size_t count, size_t size);  /* zeroed; NULL on overflow */
char *arena_strndup(Arena *a, const char *s, size_t n);   /* NUL-terminated copy */
char *arena_strdup(Arena *a, const char *s);
void arena_free(Arena *a); /* frees every block; the arena can be reused after arena_init */

#endif
