/* The C example of misalloc's C API on the host: runs demo.c and prints its
 * lines. Build and compare with the Rust twin: bash ffi/run.sh. */
#include <stdio.h>

#include "demo.h"

static void emit(const char *line) { puts(line); }

int main(void) { return misalloc_demo(emit); }
