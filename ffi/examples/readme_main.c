/* The README's C example, compiled and run by ffi/run.sh: this file supplies
 * what the snippet leaves out (includes, a generator, main) and #includes the
 * snippet, which run.sh extracts from README.md's first ```c block. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>

#include "misalloc.h"

static uint64_t rng_state = 7;

/* splitmix64 */
static uint64_t next_u64(void) {
    uint64_t z = (rng_state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

int main(void) {
#include "readme_snippet.h"
    if (s != MISALLOC_OK) return 1;
    printf("%.6f +- %.6f (%llu samples)\n", est.value, est.standard_error, (unsigned long long)est.samples);
    /* The integral of x^2 on [0, 1]: within four standard errors of 1/3. */
    return fabs(est.value - 1.0 / 3.0) < 4.0 * est.standard_error ? 0 : 1;
}
