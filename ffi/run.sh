#!/usr/bin/env bash
# The C API's checks (CI runs this; so can anyone, from anywhere):
#
#   bash ffi/run.sh            check everything, exit non-zero on any failure
#   bash ffi/run.sh --bless    rewrite ffi/src/generated.rs and ffi/include/misalloc.h first
#
# 1. ffi/src/generated.rs is its generator's output (ffi/tests/generated.rs),
#    and ffi/include/misalloc.h is cbindgen's (pinned version) for this source.
# 2. Host: the C example (ffi/examples/c_example.c + demo.c, C99, against the
#    static and the shared library) and the C++ example (sample_ld.cpp, C++17)
#    are built with warnings as errors, run, and their output diffed with the
#    Rust twin's (ffi/examples/twin): bit for bit. README.md's C example is
#    compiled and run (ffi/examples/readme_main.c).
# 3. Cortex-M4F: libmisalloc_ffi.a built no_std for thumbv7em-none-eabihf, the
#    C firmware (ffi/firmware + demo.c) linked with Debian's gcc-arm-none-eabi
#    (hard float), run under QEMU mps2-an386, its output diffed with the host's.
#    No allocator symbol may be in it.
# 4. Panic-free: the library built with `panic-never` (its panic handler calls
#    an undefined symbol) links into the firmware with every function of the
#    header kept (--gc-sections): no function can reach a panic.
#
# Installs what it needs: cbindgen (cargo install --locked, pinned), gcc, g++,
# gcc-arm-none-eabi with newlib, qemu-system-arm, the rustup target.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/.." && pwd)"
cd "$root"

CBINDGEN_VERSION=0.29.2
QEMU_TIMEOUT="${QEMU_TIMEOUT:-300}"
bless=0
[[ "${1:-}" == "--bless" ]] && bless=1

out="$root/target/ffi"
mkdir -p "$out"
step() { printf '\n=== ffi: %s\n' "$*"; }
fail() { echo "ffi: FAIL: $*" >&2; exit 1; }

step "tools"
need=()
command -v cc >/dev/null 2>&1 || need+=(gcc)
command -v g++ >/dev/null 2>&1 || need+=(g++)
command -v arm-none-eabi-gcc >/dev/null 2>&1 || need+=(gcc-arm-none-eabi)
[ -e /usr/lib/arm-none-eabi/newlib/thumb/v7e-m+fp/hard/libm.a ] || need+=(libnewlib-arm-none-eabi)
command -v qemu-system-arm >/dev/null 2>&1 || need+=(qemu-system-arm)
if [ ${#need[@]} -gt 0 ]; then
    sudo=()
    [ "$(id -u)" = 0 ] || sudo=(sudo)
    "${sudo[@]}" apt-get update -qq
    "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${need[@]}" >/dev/null
fi
if [ "$(cbindgen --version 2>/dev/null)" != "cbindgen $CBINDGEN_VERSION" ]; then
    cargo install --locked cbindgen --version "$CBINDGEN_VERSION"
fi
rustup target add thumbv7em-none-eabihf >/dev/null 2>&1 || rustup target add thumbv7em-none-eabihf
cc --version | head -n 1
g++ --version | head -n 1
arm-none-eabi-gcc --version | head -n 1
cbindgen --version

step "generated.rs and the header are current"
if [ "$bless" = 1 ]; then
    MISALLOC_FFI_BLESS=1 cargo test --quiet -p misalloc-ffi --test generated
fi
cargo test --quiet -p misalloc-ffi --test generated
cbindgen --quiet --config ffi/cbindgen.toml --crate misalloc-ffi --output "$out/misalloc.h" ffi
if [ "$bless" = 1 ]; then
    cp "$out/misalloc.h" ffi/include/misalloc.h
fi
diff -u ffi/include/misalloc.h "$out/misalloc.h" ||
    fail "ffi/include/misalloc.h is stale: run bash ffi/run.sh --bless"
echo "misalloc.h: $(grep -cE '^[a-z].*[ *]misalloc_[a-z0-9_]+\(.*\);$' ffi/include/misalloc.h) functions, current"

step "host: the libraries and the Rust twin"
cargo build --quiet --release -p misalloc-ffi --lib --example twin
lib="$root/target/release"
"$lib/examples/twin" >"$out/twin.txt"
"$lib/examples/twin" sample_ld >"$out/twin_sample_ld.txt"

step "host: the C example (static and shared library) against the Rust twin"
cflags=(-O2 -ffp-contract=off -Wall -Wextra -Werror -Iffi/include -Iffi/examples)
cc -std=c99 -pedantic "${cflags[@]}" ffi/examples/c_example.c ffi/examples/demo.c \
    "$lib/libmisalloc_ffi.a" -lm -lpthread -ldl -o "$out/c_example"
"$out/c_example" >"$out/c_example.txt"
diff -u "$out/twin.txt" "$out/c_example.txt" || fail "the C example differs from the Rust twin"
cc -std=c99 -pedantic "${cflags[@]}" ffi/examples/c_example.c ffi/examples/demo.c \
    -L"$lib" -lmisalloc_ffi -lm -o "$out/c_example_shared"
LD_LIBRARY_PATH="$lib" "$out/c_example_shared" >"$out/c_example_shared.txt"
diff -u "$out/twin.txt" "$out/c_example_shared.txt" || fail "the C example (shared library) differs"
echo "$(wc -l <"$out/c_example.txt") lines, bit-identical to Rust (static and shared)"

step "host: the README's C example compiles and runs"
awk '/^```c$/ { on = 1; next } on && /^```$/ { exit } on' README.md >"$out/readme_snippet.h"
[ -s "$out/readme_snippet.h" ] || fail "no \`\`\`c block in README.md"
cc -std=c99 "${cflags[@]}" -I"$out" ffi/examples/readme_main.c "$lib/libmisalloc_ffi.a" -lm -lpthread -ldl \
    -o "$out/readme_example"
"$out/readme_example" || fail "the README's C example failed"

step "host: the C++ SampleLd example against the Rust twin"
g++ -std=c++17 "${cflags[@]}" ffi/examples/sample_ld.cpp "$lib/libmisalloc_ffi.a" -lm -lpthread -ldl \
    -o "$out/sample_ld"
"$out/sample_ld" >"$out/sample_ld.txt"
diff -u "$out/twin_sample_ld.txt" "$out/sample_ld.txt" || fail "the C++ example differs from the Rust twin"
echo "$(wc -l <"$out/sample_ld.txt") lines, bit-identical to Rust"
tail -n 2 "$out/sample_ld.txt"

step "Cortex-M4F: libmisalloc_ffi.a (no_std) and the C firmware under QEMU mps2-an386"
# `cargo rustc --crate-type staticlib`: the cdylib of [lib] has no meaning on this target.
cargo rustc --quiet --release --target thumbv7em-none-eabihf -p misalloc-ffi --no-default-features --lib \
    --crate-type staticlib
thumb_lib="$root/target/thumbv7em-none-eabihf/release/libmisalloc_ffi.a"
arm_flags=(-mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 -ffp-contract=off -O2 -std=c99
    -Wall -Wextra -Werror -ffunction-sections -fdata-sections -Iffi/include -Iffi/examples)
arm_link=(-nostartfiles -T ffi/firmware/link.ld -Wl,--gc-sections -Wl,-z,noexecstack)
fw_sources=(ffi/firmware/startup.c ffi/firmware/main.c ffi/examples/demo.c)
arm-none-eabi-gcc "${arm_flags[@]}" "${arm_link[@]}" "${fw_sources[@]}" "$thumb_lib" -lm -lc -lgcc \
    -o "$out/firmware.elf"
arm-none-eabi-size "$out/firmware.elf"
if arm-none-eabi-nm "$out/firmware.elf" | grep -Eq ' (malloc|_malloc_r|_sbrk|__rust_alloc|__rg_alloc)$'; then
    fail "an allocator symbol is in the firmware"
fi
timeout "$QEMU_TIMEOUT" qemu-system-arm -machine mps2-an386 -cpu cortex-m4 \
    -semihosting-config enable=on,target=native -nographic -kernel "$out/firmware.elf" \
    </dev/null >"$out/firmware.txt" || fail "the firmware failed (see $out/firmware.txt)"
diff -u "$out/c_example.txt" "$out/firmware.txt" || fail "the firmware differs from the host"
echo "$(wc -l <"$out/firmware.txt") lines, bit-identical to the host (and so to Rust); no allocator linked"

step "panic-free: every function of the header linked with the panic-never library"
cargo rustc --quiet --release --target thumbv7em-none-eabihf -p misalloc-ffi --no-default-features \
    --features panic-never --lib --crate-type staticlib --target-dir "$root/target/ffi-panic-never"
{
    echo '/* Generated by ffi/run.sh: the address of every function of misalloc.h. */'
    echo '#include "misalloc.h"'
    echo 'void *const misalloc_all_functions[] = {'
    sed -nE 's/^[a-z].*[ *](misalloc_[a-z0-9_]+)\(.*\);$/    (void *)\1,/p' ffi/include/misalloc.h
    echo '};'
} >"$out/keep_all.c"
arm-none-eabi-gcc "${arm_flags[@]}" -Wno-pedantic -DMISALLOC_KEEP_ALL "${arm_link[@]}" "${fw_sources[@]}" \
    "$out/keep_all.c" "$root/target/ffi-panic-never/thumbv7em-none-eabihf/release/libmisalloc_ffi.a" \
    -lm -lc -lgcc -o "$out/firmware_all.elf" ||
    fail "a function of the C API can reach a panic (misalloc_ffi_panic_is_reachable is referenced)"
echo "$(grep -c '(void \*)' "$out/keep_all.c") functions kept, no panic path"

echo
echo "ffi: all checks passed"
