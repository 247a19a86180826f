/* Allocator handed to the solver core, so that an FMU can route memory through the
 * importer's callbacks while the core stays independent of FMI. */
#ifndef DS_ALLOC_H
#define DS_ALLOC_H

#include <stddef.h>

typedef struct DsAllocator {
    void *(*calloc_fn)(size_t nobj, size_t size); /* zeroed memory, or NULL */
    void (*free_fn)(void *p);
} DsAllocator;

#endif
