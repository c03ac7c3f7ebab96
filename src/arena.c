/* arena.c: region allocator and the allocation hook (the only malloc in hypoload). */
#include "hypoload/arena.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

static void *default_alloc(void *ptr, size_t size, void *ud) {
  (void)ud;
  if (size == 0) {
    free(ptr);
    return NULL;
  }
  return realloc(ptr, size);
}

static HlAllocFn alloc_fn = default_alloc;
static void *alloc_ud;
static long fail_countdown; /* 0: never fail; test-only, see hl_alloc_fail_at */

void hl_set_allocator(HlAllocFn fn, void *ud) {
  alloc_fn = fn ? fn : default_alloc;
  alloc_ud = ud;
}

void hl_alloc_fail_at(long n) { fail_countdown = n > 0 ? n : 0; }

void *hl_realloc(void *ptr, size_t size) {
  if (size == 0) {
    hl_free(ptr);
    return NULL;
  }
  if (fail_countdown > 0 && --fail_countdown == 0) return NULL;
  return alloc_fn(ptr, size, alloc_ud);
}

void *hl_malloc(size_t size) { return hl_realloc(NULL, size ? size : 1); }

void *hl_calloc(size_t count, size_t size) {
  if (size && count > SIZE_MAX / size) return NULL;
  size_t bytes = count * size;
  void *p = hl_malloc(bytes);
  if (p && bytes) memset(p, 0, bytes);
  return p;
}

void hl_free(void *ptr) {
  if (ptr) alloc_fn(ptr, 0, alloc_ud);
}

struct ArenaBlock {
  ArenaBlock *prev;
  size_t size; /* usable bytes after the header */
  max_align_t data[];
};

enum { ARENA_MIN_BLOCK = 64 * 1024, ARENA_ALIGN = 16 };

void arena_init(Arena *a) { memset(a, 0, sizeof *a); }

void *arena_alloc(Arena *a, size_t size) {
  size_t need = (size + ARENA_ALIGN - 1) & ~(size_t)(ARENA_ALIGN - 1);
  if (need < size) return NULL; /* overflow */
  if (!a->head || a->head->size - a->used < need) {
    size_t bsize = need > ARENA_MIN_BLOCK ? need : ARENA_MIN_BLOCK;
    if (bsize > SIZE_MAX - sizeof(ArenaBlock)) return NULL;
    ArenaBlock *b = hl_malloc(sizeof(ArenaBlock) + bsize);
    if (!b) return NULL;
    b->prev = a->head;
    b->size = bsize;
    a->head = b;
    a->used = 0;
  }
  void *p = (char *)a->head->data + a->used;
  a->used += need;
  a->total += need;
  return p;
}

void *arena_calloc(Arena *a, size_t count, size_t size) {
  if (size && count > SIZE_MAX / size) return NULL;
  void *p = arena_alloc(a, count * size);
  if (p) memset(p, 0, count * size);
  return p;
}

char *arena_strndup(Arena *a, const char *s, size_t n) {
  char *p = arena_alloc(a, n + 1);
  if (!p) return NULL;
  memcpy(p, s, n);
  p[n] = '\0';
  return p;
}

char *arena_strdup(Arena *a, const char *s) { return arena_strndup(a, s, strlen(s)); }

void arena_free(Arena *a) {
  ArenaBlock *b = a->head;
  while (b) {
    ArenaBlock *prev = b->prev;
    hl_free(b);
    b = prev;
  }
  arena_init(a);
}
