/* The C demonstration of misalloc's C API: adaptive one-sample loops in f64
 * and f32, control variates, budgets, fork and merge, and bad input, printing
 * the bits of every result. No libc beyond sqrt: the same file runs on the
 * host (c_example.c) and on a Cortex-M4F (ffi/firmware), and its lines must
 * equal those of the Rust twin (examples/twin.rs) bit for bit.
 *
 * Floating-point: only + - * / and sqrt, which IEEE 754 rounds correctly, in
 * the order written; build with -ffp-contract=off (no fused multiply-add). */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "demo.h"
#include "misalloc.h"

/* splitmix64: the random bits of every loop, in C and in the Rust twin. */
static uint64_t next_bits(uint64_t *s) {
    uint64_t z = (*s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

/* A line under construction. */
typedef struct {
    char text[512];
    unsigned len;
} line_t;

static void put_str(line_t *l, const char *s) {
    while (*s && l->len + 1 < sizeof l->text) l->text[l->len++] = *s++;
    l->text[l->len] = 0;
}

static void put_hex(line_t *l, uint64_t v, int digits) {
    static const char hex[] = "0123456789abcdef";
    char buf[17];
    for (int i = digits - 1; i >= 0; i--) {
        buf[i] = hex[v & 15];
        v >>= 4;
    }
    buf[digits] = 0;
    put_str(l, buf);
}

static void put_u64(line_t *l, uint64_t v) {
    char buf[21];
    int i = 20;
    buf[i] = 0;
    do {
        buf[--i] = (char)('0' + v % 10);
        v /= 10;
    } while (v);
    put_str(l, buf + i);
}

static void put_f64(line_t *l, double x) {
    uint64_t b;
    memcpy(&b, &x, sizeof b);
    put_hex(l, b, 16);
}

static void put_f32(line_t *l, float x) {
    uint32_t b;
    memcpy(&b, &x, sizeof b);
    put_hex(l, b, 8);
}

static void put_status(line_t *l, const char *what, misalloc_status s) {
    put_str(l, " ");
    put_str(l, what);
    put_str(l, "=");
    put_str(l, misalloc_status_name(s));
}

static int failed;

#define CHECK(call)                                      \
    do {                                                 \
        if ((call) != MISALLOC_OK) failed = 1;           \
    } while (0)

static void put_estimate_f64(line_t *l, const misalloc_estimate_f64 *e) {
    put_str(l, " estimate=");
    put_f64(l, e->value);
    put_str(l, " se=");
    put_f64(l, e->standard_error);
    put_str(l, " n=");
    put_u64(l, e->samples);
}

/* Three techniques on [0, 1]: p0 = 1, p1 = 2x, p2 = 2(1 - x), for the
 * integral of f(x) = x^2 (1/3). Returns x drawn by technique i from u. */
static double draw3(uint32_t i, double u) {
    if (i == 0) return u;
    if (i == 1) return sqrt(u);
    return 1.0 - sqrt(1.0 - u);
}

static void pdfs3(double x, double p[3]) {
    p[0] = 1.0;
    p[1] = 2.0 * x;
    p[2] = 2.0 * (1.0 - x);
}

static void report3_f64(void (*emit)(const char *), const char *name, const misalloc_state3_f64 *s) {
    line_t l = {{0}, 0};
    double alpha[3];
    uint64_t n[3];
    misalloc_estimate_f64 e;
    CHECK(misalloc_state3_f64_alpha(s, alpha));
    CHECK(misalloc_state3_f64_samples(s, n));
    CHECK(misalloc_state3_f64_estimate(s, &e));
    put_str(&l, name);
    put_str(&l, " alpha=");
    for (int k = 0; k < 3; k++) {
        if (k) put_str(&l, ",");
        put_f64(&l, alpha[k]);
    }
    put_str(&l, " samples=");
    for (int k = 0; k < 3; k++) {
        if (k) put_str(&l, ",");
        put_u64(&l, n[k]);
    }
    put_estimate_f64(&l, &e);
    emit(l.text);
}

/* The one-sample loop: select from 64 bits, draw, record, update every 256. */
static void loop3_f64(misalloc_state3_f64 *s, uint64_t *rng, int samples) {
    for (int step = 1; step <= samples; step++) {
        uint32_t i;
        double p[3];
        CHECK(misalloc_state3_f64_select_u64(s, next_bits(rng), &i));
        double x = draw3(i, misalloc_unit_interval_f64(next_bits(rng)));
        pdfs3(x, p);
        CHECK(misalloc_state3_f64_record(s, i, x * x, p, NULL));
        if (step % 256 == 0) CHECK(misalloc_state3_f64_update(s, NULL));
    }
}

static void scenario_f64(void (*emit)(const char *)) {
    static const misalloc_strategy strategies[] = {MISALLOC_STRATEGY_MEQ, MISALLOC_STRATEGY_SIGMA_EQ,
                                                   MISALLOC_STRATEGY_MEQ_EFFICIENT, MISALLOC_STRATEGY_OPTIMAL,
                                                   MISALLOC_STRATEGY_KLEISS_PITTAU};
    static const char *names[] = {"f64 MEq", "f64 SigmaEq", "f64 MEqEfficient", "f64 Optimal", "f64 KleissPittau"};
    for (unsigned k = 0; k < sizeof strategies / sizeof strategies[0]; k++) {
        misalloc_config3_f64 config;
        misalloc_state3_f64 s; /* on the stack: no malloc anywhere */
        uint64_t rng = 7 + k;
        CHECK(misalloc_config3_f64_default(strategies[k], &config));
        config.costs[2] = 2.0;
        config.floor = 0.02;
        CHECK(misalloc_state3_f64_init(&s, &config));
        loop3_f64(&s, &rng, 4096);
        report3_f64(emit, names[k], &s);
    }
}

/* Budgets, fork and merge, take_estimate on one MEq state. */
static void scenario_parallel(void (*emit)(const char *)) {
    misalloc_config3_f64 config;
    misalloc_state3_f64 main_state, worker;
    uint64_t rng = 99, worker_rng = 100;
    line_t l = {{0}, 0};
    uint32_t counts[3];
    misalloc_estimate_f64 e;
    CHECK(misalloc_config3_f64_default(MISALLOC_STRATEGY_MEQ, &config));
    config.costs[0] = 1.0;
    config.costs[1] = 3.0;
    config.costs[2] = 0.5;
    CHECK(misalloc_state3_f64_init(&main_state, &config));
    loop3_f64(&main_state, &rng, 1024);
    CHECK(misalloc_state3_f64_fork(&main_state, &worker));
    loop3_f64(&worker, &worker_rng, 1024);
    CHECK(misalloc_state3_f64_merge(&main_state, &worker));
    CHECK(misalloc_state3_f64_update(&main_state, NULL));
    report3_f64(emit, "merged", &main_state);

    put_str(&l, "budgets sample=");
    CHECK(misalloc_state3_f64_sample_budget(&main_state, 1000, 2, counts));
    for (int k = 0; k < 3; k++) {
        if (k) put_str(&l, ",");
        put_u64(&l, counts[k]);
    }
    put_str(&l, " cost=");
    CHECK(misalloc_state3_f64_cost_budget(&main_state, 1000.0, counts));
    for (int k = 0; k < 3; k++) {
        if (k) put_str(&l, ",");
        put_u64(&l, counts[k]);
    }
    emit(l.text);

    l.len = 0;
    put_str(&l, "take");
    CHECK(misalloc_state3_f64_take_estimate(&main_state, &e));
    put_estimate_f64(&l, &e);
    put_status(&l, "again", misalloc_state3_f64_take_estimate(&main_state, &e));
    emit(l.text);
}

/* f32, two techniques, Optimal, select from a uniform made in C. */
static void scenario_f32(void (*emit)(const char *)) {
    misalloc_config2_f32 config;
    misalloc_state2_f32 s;
    uint64_t rng = 3;
    line_t l = {{0}, 0};
    float alpha[2];
    misalloc_estimate_f32 e;
    CHECK(misalloc_config2_f32_default(MISALLOC_STRATEGY_OPTIMAL, &config));
    CHECK(misalloc_state2_f32_init(&s, &config));
    for (int step = 1; step <= 8192; step++) {
        uint32_t i;
        float u = (float)(next_bits(&rng) >> 40) * (1.0f / 16777216.0f);
        float v = misalloc_unit_interval_f32(next_bits(&rng));
        CHECK(misalloc_state2_f32_select(&s, u, &i));
        float x = i == 0 ? v : sqrtf(v);
        float p[2] = {1.0f, 2.0f * x};
        CHECK(misalloc_state2_f32_record(&s, i, x * x * x, p, NULL));
        if (step % 512 == 0) CHECK(misalloc_state2_f32_update(&s, NULL));
    }
    CHECK(misalloc_state2_f32_alpha(&s, alpha));
    CHECK(misalloc_state2_f32_estimate(&s, &e));
    put_str(&l, "f32 Optimal alpha=");
    put_f32(&l, alpha[0]);
    put_str(&l, ",");
    put_f32(&l, alpha[1]);
    put_str(&l, " estimate=");
    put_f32(&l, e.value);
    put_str(&l, " se=");
    put_f32(&l, e.standard_error);
    put_str(&l, " n=");
    put_u64(&l, e.samples);
    emit(l.text);
}

/* Control variates: f = 1 + x lies in the span of the pdfs 1 and 2x. */
static void scenario_cv(void (*emit)(const char *)) {
    misalloc_config2_f64 config;
    misalloc_cv_state2_f64 s;
    uint64_t rng = 1;
    line_t l = {{0}, 0};
    double alpha[2];
    misalloc_estimate_f64 e;
    CHECK(misalloc_config2_f64_default(MISALLOC_STRATEGY_OPTIMAL, &config));
    CHECK(misalloc_cv_state2_f64_init(&s, &config));
    for (int step = 1; step <= 2048; step++) {
        uint32_t i;
        CHECK(misalloc_cv_state2_f64_select_u64(&s, next_bits(&rng), &i));
        double u = misalloc_unit_interval_f64(next_bits(&rng));
        double x = i == 0 ? u : sqrt(u);
        double p[2] = {1.0, 2.0 * x};
        CHECK(misalloc_cv_state2_f64_record(&s, i, 1.0 + x, p, NULL));
        if (step % 256 == 0) CHECK(misalloc_cv_state2_f64_update(&s, NULL));
    }
    CHECK(misalloc_cv_state2_f64_alpha(&s, alpha));
    CHECK(misalloc_cv_state2_f64_estimate(&s, &e));
    put_str(&l, "cv Optimal alpha=");
    put_f64(&l, alpha[0]);
    put_str(&l, ",");
    put_f64(&l, alpha[1]);
    put_estimate_f64(&l, &e);
    emit(l.text);
}

/* Bad input: every call returns its code and changes nothing. */
static void scenario_errors(void (*emit)(const char *)) {
    misalloc_config2_f64 config;
    misalloc_state2_f64 s, before;
    misalloc_state3_f64 other;
    line_t l = {{0}, 0};
    double nan = 0.0 / 0.0;
    double p[2] = {1.0, 0.5};
    double bad[2] = {nan, 0.5};
    uint32_t i;
    static unsigned char raw[MISALLOC_STATE2_F64_SIZE + MISALLOC_STATE_ALIGN];
    CHECK(misalloc_config2_f64_default(MISALLOC_STRATEGY_MEQ, &config));
    CHECK(misalloc_state2_f64_init(&s, &config));
    CHECK(misalloc_state2_f64_record(&s, 0, 1.0, p, NULL));
    memcpy(&before, &s, sizeof s);
    put_str(&l, "errors");
    put_status(&l, "nan_f", misalloc_state2_f64_record(&s, 0, nan, p, NULL));
    put_status(&l, "nan_pdf", misalloc_state2_f64_record(&s, 0, 1.0, bad, NULL));
    put_status(&l, "technique", misalloc_state2_f64_record(&s, 2, 1.0, p, NULL));
    put_status(&l, "null_pdfs", misalloc_state2_f64_record(&s, 0, 1.0, NULL, NULL));
    put_status(&l, "null_state", misalloc_state2_f64_record(NULL, 0, 1.0, p, NULL));
    put_status(&l, "nan_budget", misalloc_state2_f64_cost_budget(&s, nan, &i));
    put_status(&l, "same", memcmp(&before, &s, sizeof s) == 0 ? MISALLOC_OK : MISALLOC_ERROR_UNKNOWN);
    emit(l.text);

    l.len = 0;
    put_str(&l, "blocks");
    memset(raw, 0, sizeof raw);
    put_status(&l, "zeroed", misalloc_state2_f64_select((misalloc_state2_f64 *)(void *)raw, 0.5, &i));
    put_status(&l, "misaligned", misalloc_state2_f64_select((misalloc_state2_f64 *)(void *)(raw + 1), 0.5, &i));
    {
        misalloc_config3_f64 c3;
        CHECK(misalloc_config3_f64_default(MISALLOC_STRATEGY_MEQ, &c3));
        CHECK(misalloc_state3_f64_init(&other, &c3));
    }
    put_status(&l, "wrong_n", misalloc_state2_f64_select((misalloc_state2_f64 *)(void *)&other, 0.5, &i));
    config.floor = nan;
    put_status(&l, "nan_floor", misalloc_state2_f64_init(&s, &config));
    config.floor = 0.0;
    config.warmup = 1;
    put_status(&l, "warmup", misalloc_state2_f64_init(&s, &config));
    config.warmup = 8;
    config.strategy = 42;
    put_status(&l, "strategy", misalloc_state2_f64_init(&s, &config));
    CHECK(misalloc_state2_f64_release(&s));
    put_status(&l, "released", misalloc_state2_f64_select(&s, 0.5, &i));
    emit(l.text);
}

int misalloc_demo(void (*emit)(const char *line)) {
    failed = 0;
    scenario_f64(emit);
    scenario_parallel(emit);
    scenario_f32(emit);
    scenario_cv(emit);
    scenario_errors(emit);
    emit(failed ? "# FAILED" : "# done");
    return failed;
}
