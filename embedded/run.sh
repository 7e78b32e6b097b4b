#!/usr/bin/env bash
# misalloc on a Cortex-M4F (QEMU mps2-an386): builds and runs the firmware,
# compares its output with the host's bit for bit, proves the API panic-free
# and heap-free by linking, measures and checks the footprint budgets, and
# counts instructions per operation, typical and worst case (checked against
# the bounds of worst-bounds.txt), and decodes the defmt firmware's frames
# (defmt-print) and checks their text. Exits non-zero on any failure.
#
#   bash embedded/run.sh            (from anywhere; installs what it needs)
#
# Budgets (bytes) can be overridden from the environment; see EMBEDDED.md.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/.." && pwd)"
cd "$here"

RAM_BUDGET_F32_N3="${RAM_BUDGET_F32_N3:-128}"
RAM_BUDGET_F64_N3="${RAM_BUDGET_F64_N3:-256}"
RAM_BUDGET_F32_N3_CV="${RAM_BUDGET_F32_N3_CV:-192}"
# RAM budgets: the state for N = 3 in at most 128 bytes (f32) and 256 (f64);
# with ControlVariates as the estimator, at most 192 bytes (f32).
# Code: the 8 KiB budget is for the f32 one-sample hot path (below); the whole
# API (with the control-variate and precision-weighted estimators and the
# forgetting memory) is over
# 8 KiB, so its limits are regression limits, set a few per cent above its
# measured size (current figures in EMBEDDED.md).
CODE_BUDGET_F32="${CODE_BUDGET_F32:-49152}"
CODE_BUDGET_F64="${CODE_BUDGET_F64:-61440}"
# 8 KiB for the f32 one-sample hot path alone (new, record, update under any
# rule, select_rng, estimate), the part a firmware that only samples
# adaptively links; it must link no control-variate code (checked below).
CODE_BUDGET_HOT_PATH="${CODE_BUDGET_HOT_PATH:-8192}"
QEMU_TIMEOUT="${QEMU_TIMEOUT:-300}"

target=thumbv7em-none-eabihf
out="$here/target/$target/release"
report="$here/target/report"
mkdir -p "$report"

step() { printf '\n=== embedded: %s\n' "$*"; }
fail() { echo "embedded: FAIL: $*" >&2; exit 1; }

step "tools"
if ! command -v qemu-system-arm >/dev/null 2>&1; then
    if [ "$(id -u)" = 0 ]; then
        apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq qemu-system-arm >/dev/null
    else
        sudo apt-get update -qq && sudo DEBIAN_FRONTEND=noninteractive apt-get install -y -qq qemu-system-arm >/dev/null
    fi
fi
qemu-system-arm --version | head -n 1
# defmt-print decodes the defmt_log firmware's frames (step "defmt"); pinned,
# installed with cargo only if this version is not there.
DEFMT_PRINT_VERSION=1.2.0
if ! defmt-print --version 2>/dev/null | grep -qx "defmt-print $DEFMT_PRINT_VERSION"; then
    cargo install --locked defmt-print --version "$DEFMT_PRINT_VERSION"
fi
defmt-print --version | head -n 1
rustup target add "$target" >/dev/null 2>&1 || rustup target add "$target"
rustup component add llvm-tools >/dev/null 2>&1 || rustup component add llvm-tools
host_triple="$(rustc -vV | sed -n 's/^host: //p')"
llvm_bin="$(rustc --print sysroot)/lib/rustlib/$host_triple/bin"
size_tool="$llvm_bin/llvm-size"
nm_tool="$llvm_bin/llvm-nm"
[ -x "$size_tool" ] && [ -x "$nm_tool" ] || fail "llvm-size / llvm-nm not found in $llvm_bin"

# stdin from /dev/null: CI runs with no standard input, and QEMU's -nographic
# console fails on a closed one.
qemu() {
    timeout "$QEMU_TIMEOUT" qemu-system-arm -machine mps2-an386 -cpu cortex-m4 \
        -semihosting-config enable=on,target=native -nographic "$@" </dev/null
}

text_size() { "$size_tool" -A "$1" | awk '$1 == ".text" { print $2 }'; }

step "build the firmware (release: opt-level s, fat LTO, panic abort)"
cargo build --release -p firmware --bins

step "run the scenario on the Cortex-M4F"
qemu -kernel "$out/firmware" >"$report/firmware.txt" || fail "firmware exited non-zero (see $report/firmware.txt)"
grep -q '^# done$' "$report/firmware.txt" || fail "firmware did not finish"
echo "$(grep -vc '^#' "$report/firmware.txt") scenario lines"

step "compare with the host, bit for bit (the test suite's cross_target)"
(cd "$root" && MISALLOC_FIRMWARE_OUTPUT="$report/firmware.txt" cargo test --test suite cross_target:: -- --nocapture)

step "heap-free: no global allocator, no alloc crate, and it linked"
if "$nm_tool" -C "$out/firmware" | grep -Eq '__rust_alloc|__rg_alloc|__rdl_alloc|__rust_no_alloc_shim'; then
    fail "an allocator symbol is in the firmware"
fi
if grep -rqE 'extern crate alloc|global_allocator' "$root/src" "$root/support/src/lib.rs" "$root/support/src/scenario.rs" "$here/firmware/src" "$here/panic-never/src"; then
    fail "alloc or a global allocator is used"
fi
echo "firmware links without an allocator; no allocator symbol"

step "panic-never: the whole API, f32 and f64, links with a panic handler that cannot link"
cargo build --release -p panic-never
echo "linked: no panicking branch survives"
if cargo build --release -p panic-never --features deliberate-panic >"$report/deliberate-panic.log" 2>&1; then
    fail "panic-never linked with a deliberate out-of-bounds index: the proof is not live"
fi
grep -q 'undefined symbol: __misalloc_must_not_panic' "$report/deliberate-panic.log" \
    || fail "the deliberate panic failed for another reason (see $report/deliberate-panic.log)"
echo "and with one out-of-bounds index added, the link fails: undefined symbol: __misalloc_must_not_panic"

step "footprint: flash taken by the public API (panic-never probe, minus baseline and probe body)"
probe_size() { # features -> API bytes
    local features="$1" text body
    if [ -z "$features" ]; then
        cargo build -q --release -p panic-never --no-default-features
    else
        cargo build -q --release -p panic-never --no-default-features --features "$features"
    fi
    text="$(text_size "$out/panic-never")"
    body="$("$nm_tool" -S --radix=d "$out/panic-never" | awk '$4 ~ /panic_never(3api|10estimators|3hot|6hot_cv)8exercise/ { s += $2 } END { print s + 0 }')"
    echo "$text $body"
}
read -r base_text _ <<<"$(probe_size "")"
read -r f32_text f32_body <<<"$(probe_size f32)"
read -r f64_text f64_body <<<"$(probe_size f64)"
read -r both_text both_body <<<"$(probe_size f32,f64)"
read -r cv_hot_text cv_hot_body <<<"$(probe_size cv-hot-path)"
# The control-variate code is in modules of its own (control, regression,
# epochs); the cv-hot-path probe shows that the check can see it.
cv_symbols() { "$nm_tool" -C "$out/panic-never" | grep -cE 'misalloc::(control|regression|epochs)::' || true; }
[ "$(cv_symbols)" -gt 0 ] || fail "the cv-hot-path probe shows no control-variate symbol: the check below is not live"
read -r hot_text hot_body <<<"$(probe_size hot-path)"
[ "$(cv_symbols)" -eq 0 ] || fail "the default hot path links control-variate code"
echo "the default hot path links no control-variate symbol (the ControlVariates hot path does)"
code_hot=$((hot_text - base_text - hot_body))
code_cv_hot=$((cv_hot_text - base_text - cv_hot_body))
code_f32=$((f32_text - base_text - f32_body))
code_f64=$((f64_text - base_text - f64_body))
code_both=$((both_text - base_text - both_body))
{
    echo "| API | .text of probe | baseline | probe body | API code |"
    echo "|---|---:|---:|---:|---:|"
    echo "| f32 | $f32_text | $base_text | $f32_body | $code_f32 |"
    echo "| f64 | $f64_text | $base_text | $f64_body | $code_f64 |"
    echo "| f32 + f64 | $both_text | $base_text | $both_body | $code_both |"
    echo "| f32 hot path | $hot_text | $base_text | $hot_body | $code_hot |"
    echo "| f32 hot path, ControlVariates | $cv_hot_text | $base_text | $cv_hot_body | $code_cv_hot |"
} | tee "$report/footprint.md"
cargo build -q --release -p panic-never
echo "misalloc's own out-of-line functions in the f32 + f64 probe (the rest is inlined into the probe's call sites):"
"$nm_tool" -C -S --radix=d "$out/panic-never" | awk '$3 ~ /^[tT]$/ && $0 ~ /misalloc/ { s += $2 } END { print "  " s + 0 " bytes" }'
echo "firmware (scenario + samplers + fmt + semihosting): .text $(text_size "$out/firmware") bytes"

step "RAM: size_of the state (on the target)"
sizes="$(grep '^# size_of SampleAllocator N=2,3,8:' "$report/firmware.txt")"
echo "$sizes"
cv_sizes="$(grep '^# size_of SampleAllocator N=3 with ControlVariates:' "$report/firmware.txt")"
echo "$cv_sizes"
read -r cv_f32_n3 cv_f64_n3 pw_f32_n3 pw_f64_n3 <<<"$(echo "$cv_sizes" | sed 's/.*ControlVariates: f32 \([0-9]*\), f64 \([0-9]*\); with PrecisionWeighted: f32 \([0-9]*\), f64 \([0-9]*\)/\1 \2 \3 \4/')"
read -r f32_n2 f32_n3 f32_n8 f64_n2 f64_n3 f64_n8 <<<"$(echo "$sizes" | sed 's/.*f32 \([0-9]*\) \([0-9]*\) \([0-9]*\), f64 \([0-9]*\) \([0-9]*\) \([0-9]*\)/\1 \2 \3 \4 \5 \6/')"
echo "| N | f32 | f64 |"
echo "|---:|---:|---:|"
echo "| 2 | $f32_n2 | $f64_n2 |"
echo "| 3 | $f32_n3 | $f64_n3 |"
echo "| 8 | $f32_n8 | $f64_n8 |"
echo "| 3, ControlVariates | $cv_f32_n3 | $cv_f64_n3 |"
echo "| 3, PrecisionWeighted | $pw_f32_n3 | $pw_f64_n3 |"

step "instructions per operation (QEMU -icount shift=0, SysTick, calibrated)"
qemu -icount shift=0 -kernel "$out/cost" | tee "$report/cost.txt" || fail "cost firmware exited non-zero"
grep -q '^# calibration: 40.000 ' "$report/cost.txt" || fail "unexpected SysTick calibration"
echo "# ControlVariates and Forgetting (cost_cv):" | tee -a "$report/cost.txt"
qemu -icount shift=0 -kernel "$out/cost_cv" | tee "$report/cost-cv.txt" | tee -a "$report/cost.txt" || fail "cost_cv firmware exited non-zero"
grep -q '^# calibration: 40.000 ' "$report/cost-cv.txt" || fail "unexpected SysTick calibration (cost_cv)"

step "interrupt-driven firmware (realtime): SysTick draws, the main loop records; the host replays the stream, bit for bit"
# Its own binary (its #[exception] SysTick would collide with cost's use of
# SysTick as a clock). -icount shift=0: the handler's instructions are counted
# on TIMER0 (40 instructions per tick, calibrated), and the run is repeatable.
cargo build --release -p realtime
qemu -icount shift=0 -kernel "$out/realtime" >"$report/realtime.txt" || fail "realtime firmware exited non-zero (see $report/realtime.txt)"
grep -q '^# done$' "$report/realtime.txt" || fail "realtime firmware did not finish"
[ "$(grep -c '^# calibration: 40.000 ' "$report/realtime.txt")" = 2 ] || fail "unexpected SysTick or TIMER0 calibration (realtime)"
grep '^# f' "$report/realtime.txt"
if "$nm_tool" -C "$out/realtime" | grep -Eq '__rust_alloc|__rg_alloc|__rdl_alloc|__rust_no_alloc_shim'; then
    fail "an allocator symbol is in the realtime firmware"
fi
if grep -rqE 'extern crate alloc|global_allocator' "$here/realtime/src" "$root/support/src/realtime.rs"; then
    fail "alloc or a global allocator is used (realtime)"
fi
if cargo tree -q -p misalloc -e normal,build | grep -q heapless; then
    fail "heapless is a dependency of misalloc"
fi
echo "no allocator; heapless is the firmware's dependency, not misalloc's"
(cd "$root" && MISALLOC_REALTIME_OUTPUT="$report/realtime.txt" cargo test --test suite realtime_replay:: -- --nocapture)

step "worst-case instructions per operation (QEMU -icount shift=0; bounds: worst-bounds.txt)"
worst_start=$SECONDS
# worst: every operation of the default estimator; worst_cv: the control-variate
# estimate (a binary of its own, as cost_cv is).
: >"$report/worst-raw.txt"
for bin in worst worst_cv; do
    qemu -icount shift=0 -kernel "$out/$bin" >"$report/$bin.log" || fail "$bin firmware exited non-zero (see $report/$bin.log)"
    grep -q '^# calibration: 40.000 ' "$report/$bin.log" || fail "unexpected SysTick calibration ($bin)"
    grep -q '^# done$' "$report/$bin.log" || fail "$bin firmware did not finish"
    cat "$report/$bin.log" >>"$report/worst-raw.txt"
done
# Every maximum against its bound (a + b·N + c·N² + d·N³, worst-bounds.txt);
# worst.txt is the measurement with each bound appended.
bash "$here/worst-bounds.sh" check "$report/worst-raw.txt" "$here/worst-bounds.txt" >"$report/worst.txt" \
    || fail "a worst-case instruction count exceeds its bound (see $report/worst.txt; new bounds: EMBEDDED.md)"
echo "$(grep -c ' ok$' "$report/worst.txt") maxima (operation, float type, N) within their bounds ($((SECONDS - worst_start)) s)"
# EMBEDDED.md shows the same bounds: each row of the bounds table is in it.
while IFS= read -r row; do
    grep -Fxq -- "$row" "$root/EMBEDDED.md" || fail "EMBEDDED.md lacks the bound row: $row"
done < <(bash "$here/worst-bounds.sh" formulas "$here/worst-bounds.txt")
echo "EMBEDDED.md's bound table is worst-bounds.txt's"

step "defmt: a firmware that logs an Error and a state with the library's defmt::Format (--features defmt), decoded and checked"
# Its own build, so that no other binary changes. DEFMT_LOG=info keeps the
# info! lines (defmt's default level is error). Over semihosting the frames
# go to QEMU's standard output (defmt-semihosting), captured in defmt.bin;
# defmt-print decodes them with the ELF's format strings into defmt.txt, and
# the host's run of the same scenario (the support crate's defmt_check)
# checks the text: the three lines, their words, every number of the
# refusal and of the α and estimate line bit for bit. defmt-print skips a
# malformed frame and still exits 0, so the check is on the text.
DEFMT_LOG=info cargo build -q --release -p firmware --features defmt --bin defmt_log
qemu -kernel "$out/defmt_log" >"$report/defmt.bin" || fail "defmt_log firmware exited non-zero"
defmt_bytes=$(wc -c <"$report/defmt.bin")
[ "$defmt_bytes" -gt 0 ] || fail "defmt_log wrote no defmt frames"
defmt-print -e "$out/defmt_log" --log-format '{L} {s}' <"$report/defmt.bin" >"$report/defmt.txt" \
    || fail "defmt-print could not decode the frames (see $report/defmt.bin)"
cat "$report/defmt.txt"
(cd "$root" && cargo run -q -p misalloc-support --example defmt_check -- "$report/defmt.txt") \
    || fail "the decoded defmt text is not the host's (see $report/defmt.txt)"
echo "defmt_log: $defmt_bytes bytes of defmt frames, decoded to $(wc -l <"$report/defmt.txt") lines, the host's text"

step "budgets"
status=0
check() { # name value budget
    if [ "$2" -le "$3" ]; then
        echo "ok   $1: $2 <= $3 bytes"
    else
        echo "FAIL $1: $2 > $3 bytes"
        status=1
    fi
}
check "state SampleAllocator<3, f32>" "$f32_n3" "$RAM_BUDGET_F32_N3"
check "state SampleAllocator<3, f64>" "$f64_n3" "$RAM_BUDGET_F64_N3"
check "state SampleAllocator<3, f32, ControlVariates<3, f32>>" "$cv_f32_n3" "$RAM_BUDGET_F32_N3_CV"
check "code of the f32 API" "$code_f32" "$CODE_BUDGET_F32"
check "code of the f64 API" "$code_f64" "$CODE_BUDGET_F64"
check "code of the f32 one-sample hot path" "$code_hot" "$CODE_BUDGET_HOT_PATH"
[ "$status" = 0 ] || fail "a footprint budget is exceeded"

echo
echo "embedded: all checks passed"
