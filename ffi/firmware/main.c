/* The C firmware: the demonstration of ffi/examples/demo.c on a Cortex-M4F,
 * linked with libmisalloc_ffi.a (thumbv7em-none-eabihf, no_std), printing
 * over semihosting. ffi/run.sh compares its lines with the host's. */
#include "demo.h"

void semihost_write0(const char *s);

#ifdef MISALLOC_KEEP_ALL
/* ffi/run.sh's panic-never link: every function of the header, kept. */
extern void *const misalloc_all_functions[];
void *volatile misalloc_keep_sink;
#endif

static void emit(const char *line) {
    semihost_write0(line);
    semihost_write0("\n");
}

int main(void) {
#ifdef MISALLOC_KEEP_ALL
    misalloc_keep_sink = (void *)misalloc_all_functions;
#endif
    return misalloc_demo(emit);
}
