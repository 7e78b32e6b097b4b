/* The C demonstration shared by the host example (c_example.c) and the
 * Cortex-M4F firmware (ffi/firmware): the same loops, the same lines. */
#ifndef MISALLOC_DEMO_H
#define MISALLOC_DEMO_H

/* Runs every scenario, handing each output line (NUL-terminated, no newline)
 * to `emit`. Returns 0, or 1 if a call that must succeed failed. */
int misalloc_demo(void (*emit)(const char *line));

#endif
