// The C++ example of misalloc's C API: a direct-lighting loop in the style of
// pbrt-v4's SampleLd, where the allocator decides per sample whether to
// sample the light or the BSDF (one-sample MIS, Strategy::Optimal), and the
// estimate comes with its standard error. Prints the bits of alpha, the
// estimate and its standard error every 2048 samples; the Rust twin
// (examples/twin/sample_ld.rs) prints the same lines. Build: bash ffi/run.sh.
//
// The scene: a Lambertian point (albedo 0.8, normal +z) at the origin under a
// disk light of radius 1 centred at (0.3, 0, 0.7), facing down, whose
// radiance grows across it, Le(p) = 2 + p.x. Sampling the light: a uniform
// point on the disk; sampling the BSDF: a cosine-weighted direction (Malley's
// method). Both by rejection from the square, so that only + - * / and sqrt
// are used (IEEE-exact, the same bits in Rust and in C++; built with
// -ffp-contract=off). Float is float, as pbrt's default.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>

#include "misalloc.h"

namespace {

using Float = float;
constexpr Float Pi = 3.14159265358979323846f;
constexpr Float InvPi = 0.31830988618379067154f;

struct Vector3f {
    Float x, y, z;
};

// splitmix64, as in demo.c.
struct Sampler {
    uint64_t state;
    uint64_t Bits() {
        uint64_t z = (state += 0x9E3779B97F4A7C15ull);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        return z ^ (z >> 31);
    }
    Float Get1D() { return misalloc_unit_interval_f32(Bits()); }
    // A uniform point of the unit disk, by rejection from [-1, 1]^2.
    void SampleDisk(Float *a, Float *b) {
        for (;;) {
            *a = 2.0f * Get1D() - 1.0f;
            *b = 2.0f * Get1D() - 1.0f;
            if (*a * *a + *b * *b <= 1.0f) return;
        }
    }
};

struct DiskLight {
    Float cx = 0.3f, cy = 0.0f, h = 0.7f, radius = 1.0f;
    Float Area() const { return Pi * radius * radius; }
    Float L(Float px) const { return 2.0f + px; }
};

struct Diffuse {
    Float albedo = 0.8f;
    Float f() const { return albedo * InvPi; }
    Float PDF(const Vector3f &wi) const { return wi.z * InvPi; }
};

// The MIS allocator over the two techniques, owned by the integrator.
struct MisAllocator {
    misalloc_state2_f32 state;  // caller-allocated, fixed-size
};

enum Technique : uint32_t { Light = 0, Bsdf = 1 };

// One sample of direct lighting at the shading point: choose a technique,
// sample it, evaluate both pdfs, record. Returns the contribution f / q.
Float SampleLd(const DiskLight &light, const Diffuse &bsdf, Sampler &sampler, MisAllocator &mis) {
    uint32_t technique;
    misalloc_state2_f32_select_u64(&mis.state, sampler.Bits(), &technique);
    Float a, b;
    sampler.SampleDisk(&a, &b);
    Float f = 0.0f, pdfs[2] = {0.0f, 0.0f};
    if (technique == Light) {
        Vector3f p{light.cx + light.radius * a, light.cy + light.radius * b, light.h};
        Float dist2 = p.x * p.x + p.y * p.y + p.z * p.z;
        Float invDist = 1.0f / std::sqrt(dist2);
        Vector3f wi{p.x * invDist, p.y * invDist, p.z * invDist};
        Float cosLight = wi.z;  // the light faces -z
        pdfs[Light] = dist2 / (cosLight * light.Area());
        pdfs[Bsdf] = bsdf.PDF(wi);
        f = light.L(p.x) * bsdf.f() * wi.z;
    } else {
        Float z2 = 1.0f - a * a - b * b;
        Vector3f wi{a, b, z2 > 0.0f ? std::sqrt(z2) : 0.0f};
        pdfs[Bsdf] = bsdf.PDF(wi);
        if (wi.z > 0.0f) {
            Float t = light.h / wi.z;
            Float px = t * wi.x, py = t * wi.y;
            Float dx = px - light.cx, dy = py - light.cy;
            if (dx * dx + dy * dy <= light.radius * light.radius) {
                pdfs[Light] = (t * t) / (wi.z * light.Area());
                f = light.L(px) * bsdf.f() * wi.z;
            }
        }
    }
    Float contribution = 0.0f;
    misalloc_status s = misalloc_state2_f32_record(&mis.state, technique, f, pdfs, &contribution);
    if (s != MISALLOC_OK) {
        // A grazing BSDF direction (pdf 0) is rejected, not averaged in.
        std::printf("# sample rejected: %s\n", misalloc_status_name(s));
        return 0.0f;
    }
    return contribution;
}

uint32_t Bits(Float x) {
    uint32_t b;
    std::memcpy(&b, &x, sizeof b);
    return b;
}

}  // namespace

int main() {
    DiskLight light;
    Diffuse bsdf;
    Sampler sampler{2024};
    MisAllocator mis;
    misalloc_config2_f32 config;
    if (misalloc_config2_f32_default(MISALLOC_STRATEGY_OPTIMAL, &config) != MISALLOC_OK ||
        misalloc_state2_f32_init(&mis.state, &config) != MISALLOC_OK) {
        return 1;
    }
    for (int i = 1; i <= 16384; i++) {
        SampleLd(light, bsdf, sampler, mis);
        if (i % 256 == 0) misalloc_state2_f32_update(&mis.state, nullptr);
        if (i % 2048 == 0) {
            Float alpha[2];
            misalloc_estimate_f32 e;
            misalloc_state2_f32_alpha(&mis.state, alpha);
            misalloc_state2_f32_estimate(&mis.state, &e);
            std::printf("sample_ld %d alpha=%08x,%08x estimate=%08x se=%08x n=%llu\n", i, Bits(alpha[0]),
                        Bits(alpha[1]), Bits(e.value), Bits(e.standard_error),
                        static_cast<unsigned long long>(e.samples));
        }
    }
    std::printf("# done\n");
    return 0;
}
