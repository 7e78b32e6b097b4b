/* Minimal start-up for QEMU mps2-an386 (Cortex-M4F): the vector table, the
 * reset handler (copy .data, zero .bss, enable the FPU, run main) and ARM
 * semihosting for output and exit. No newlib start files, no heap. */
#include <stdint.h>

extern uint32_t _data_load[], _data_start[], _data_end[], _bss_start[], _bss_end[], _stack_top[];
int main(void);
void reset_handler(void);

static void fault_handler(void) {
    for (;;) {
    }
}

__attribute__((section(".vectors"), used)) static void (*const vectors[16])(void) = {
    (void (*)(void))_stack_top, reset_handler, fault_handler, fault_handler, fault_handler, fault_handler,
    fault_handler,
};

/* ARM semihosting: operation in r0, argument in r1, result in r0. */
static int semihost(int op, const void *arg) {
    register int r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

/* Writes a NUL-terminated string to QEMU's standard output: SYS_WRITE to the
 * handle of ":tt" opened for writing (SYS_WRITE0 would go to its stderr). */
void semihost_write0(const char *s) {
    static int handle = -1;
    if (handle < 0) {
        uint32_t open_args[3] = {(uint32_t)(uintptr_t)":tt", 4 /* "w" */, 3 /* strlen(":tt") */};
        handle = semihost(0x01 /* SYS_OPEN */, open_args);
    }
    uint32_t len = 0;
    while (s[len]) len++;
    uint32_t write_args[3] = {(uint32_t)handle, (uint32_t)(uintptr_t)s, len};
    semihost(0x05 /* SYS_WRITE */, write_args);
}

void semihost_exit(int failed) {
    /* ADP_Stopped_ApplicationExit (QEMU exits 0) or RunTimeErrorUnknown (exits 1). */
    semihost(0x18 /* SYS_EXIT */, (const void *)(uintptr_t)(failed ? 0x20023 : 0x20026));
    for (;;) {
    }
}

void reset_handler(void) {
    uint32_t *src = _data_load, *dst = _data_start;
    while (dst < _data_end) *dst++ = *src++;
    for (dst = _bss_start; dst < _bss_end;) *dst++ = 0;
    /* CPACR: full access to CP10 and CP11 (the FPU), before any float instruction. */
    *(volatile uint32_t *)0xE000ED88 |= 0xFu << 20;
    __asm__ volatile("dsb\n\tisb" ::: "memory");
    semihost_exit(main());
}
