#!/usr/bin/env bash
# The worst-case instruction bounds of the `worst` firmware: fits them,
# checks measurements against them, and prints them for EMBEDDED.md.
#
#   bash embedded/worst-bounds.sh fit WORST.txt > embedded/worst-bounds.txt
#       new bounds from a run of `worst` (embedded/target/report/worst.txt)
#   bash embedded/worst-bounds.sh check WORST.txt BOUNDS
#       each measured maximum with its bound; exits 1 if one exceeds it
#   bash embedded/worst-bounds.sh formulas BOUNDS
#       the bounds as the Markdown table of EMBEDDED.md
#   bash embedded/worst-bounds.sh tables WORST.txt
#       the measured maxima as the Markdown tables of EMBEDDED.md
#
# A measurement line is `<f32|f64> N=<n> <operation> <instructions> ...`
# (`check` appends ` bound=<bound> ok` or ` ... FAIL`, so its output can be
# fitted and tabulated again); a
# bounds line is `<operation> <f32|f64> a b c d`, the bound being
# a + b·N + c·N² + d·N³ instructions.
#
# The fit: the model's terms are fixed by the code's structure (`model`
# below: a constant for the default estimate, a cubic for the control-variate
# fit, otherwise linear in N); their coefficients are the least-squares fit to
# the maxima at every N measured, each raised by 2 % and rounded up, and then
# the constant a is the smallest integer that puts the bound at or above
# 1.02 times every measured maximum. So the bound holds with 2 % headroom at
# every N measured.
set -euo pipefail

usage() { sed -n '2,14p' "$0" >&2; exit 2; }

[ $# -ge 2 ] || usage
command="$1"
shift

case "$command" in
fit)
    awk '
    function model(op) {
        if (op == "estimate") return 0
        if (op == "estimate/ControlVariates") return 3
        return 1
    }
    $1 ~ /^f(32|64)$/ && $2 ~ /^N=/ {
        key = $3 " " $1
        n = substr($2, 3) + 0
        if (!(key in count)) { order[++keys] = key }
        k = ++count[key]
        xs[key, k] = n
        ys[key, k] = $4 + 0
    }
    END {
        print "# operation float a b c d: at most a + b·N + c·N² + d·N³ instructions"
        print "# (bash embedded/worst-bounds.sh fit embedded/target/report/worst.txt)"
        for (q = 1; q <= keys; q++) {
            key = order[q]
            split(key, parts, " ")
            degree = model(parts[1])
            m = count[key]
            # Least squares on the terms the model has: 1, N, N², N³ (degree 3
            # skips none; degree 1 uses 1 and N; degree 0 only 1).
            terms = (degree == 3) ? 4 : degree + 1
            for (i = 1; i <= terms; i++) { for (j = 1; j <= terms + 1; j++) { A[i, j] = 0 } }
            for (k = 1; k <= m; k++) {
                for (i = 1; i <= terms; i++) {
                    for (j = 1; j <= terms; j++) { A[i, j] += xs[key, k] ^ (i - 1) * xs[key, k] ^ (j - 1) }
                    A[i, terms + 1] += xs[key, k] ^ (i - 1) * ys[key, k]
                }
            }
            for (i = 1; i <= terms; i++) {
                p = i
                for (r = i + 1; r <= terms; r++) { if ((A[r, i] < 0 ? -A[r, i] : A[r, i]) > (A[p, i] < 0 ? -A[p, i] : A[p, i])) p = r }
                for (j = 1; j <= terms + 1; j++) { t = A[i, j]; A[i, j] = A[p, j]; A[p, j] = t }
                for (r = 1; r <= terms; r++) {
                    if (r == i || A[i, i] == 0) continue
                    f = A[r, i] / A[i, i]
                    for (j = 1; j <= terms + 1; j++) { A[r, j] -= f * A[i, j] }
                }
            }
            for (i = 1; i <= 4; i++) { coef[i] = 0 }
            for (i = 2; i <= terms; i++) {
                c = (A[i, i] == 0) ? 0 : A[i, terms + 1] / A[i, i]
                c = c * 1.02
                # Rounded up; never negative (a negative term would undercut the bound beyond the points measured).
                coef[i] = (c <= 0) ? 0 : ((c == int(c)) ? c : int(c) + 1)
            }
            a = -1e300
            for (k = 1; k <= m; k++) {
                x = xs[key, k]
                rest = coef[2] * x + coef[3] * x * x + coef[4] * x * x * x
                need = 1.02 * ys[key, k] - rest
                if (need > a) a = need
            }
            a = (a == int(a)) ? a : (a > 0 ? int(a) + 1 : int(a))
            # Never below zero: a bound is a count of instructions.
            if (a < 0) a = 0
            printf "%s %s %d %d %d %d\n", parts[1], parts[2], a, coef[2], coef[3], coef[4]
        }
    }' "$1"
    ;;
check)
    [ $# -eq 2 ] || usage
    awk '
    FNR == NR {
        if ($0 !~ /^#/ && NF == 6) { bound[$1 " " $2] = $3 " " $4 " " $5 " " $6 }
        next
    }
    $1 ~ /^f(32|64)$/ && $2 ~ /^N=/ {
        key = $3 " " $1
        if (!(key in bound)) {
            print $0 " bound=none FAIL"
            print "no bound: " $0 > "/dev/stderr"
            status = 1
            next
        }
        split(bound[key], c, " ")
        n = substr($2, 3) + 0
        b = c[1] + c[2] * n + c[3] * n * n + c[4] * n * n * n
        if ($4 + 0 <= b) {
            print $0 " bound=" b " ok"
        } else {
            print $0 " bound=" b " FAIL"
            print "exceeds its bound: " $0 " bound=" b > "/dev/stderr"
            status = 1
        }
        seen[key] = 1
        next
    }
    { print }
    END {
        for (key in bound) {
            if (!(key in seen)) { print "a bound without a measurement: " key > "/dev/stderr"; status = 1 }
        }
        exit status
    }' "$2" "$1"
    ;;
formulas)
    awk '
    function term(c, power,   s) {
        if (c == 0) return ""
        s = (power == 0) ? c : ((c == 1 ? "" : c " · ") "N" (power == 1 ? "" : (power == 2 ? "²" : "³")))
        return s
    }
    function formula(a, b, c, d,   s, t, i, v) {
        s = (a == 0) ? "" : a
        v[1] = b; v[2] = c; v[3] = d
        for (i = 1; i <= 3; i++) {
            t = term(v[i], i)
            if (t != "") s = (s == "") ? t : s " + " t
        }
        return (s == "") ? "0" : s
    }
    $0 !~ /^#/ && NF == 6 {
        if (!($1 in seen)) { order[++ops] = $1; seen[$1] = 1 }
        f[$1, $2] = formula($3, $4, $5, $6)
    }
    END {
        print "| operation | bound, f32 | bound, f64 |"
        print "|---|---|---|"
        for (i = 1; i <= ops; i++) { printf "| `%s` | %s | %s |\n", order[i], f[order[i], "f32"], f[order[i], "f64"] }
    }' "$1"
    ;;
tables)
    awk '
    $1 ~ /^f(32|64)$/ && $2 ~ /^N=/ {
        n = substr($2, 3) + 0
        if (!($3 in seen)) { order[++ops] = $3; seen[$3] = 1 }
        if (!(n in ns)) { ns[n] = 1; nlist[++nn] = n }
        v[$1, $3, n] = $4
        state = $5; input = $6
        sub(/^state=/, "", state); sub(/^input=/, "", input)
        if (n >= top[$1, $3]) { top[$1, $3] = n; worst[$1, $3] = (input == "-") ? state : state ", " input }
    }
    function group(x,   s, r) {
        s = x ""; r = ""
        while (length(s) > 3) { r = " " substr(s, length(s) - 2) r; s = substr(s, 1, length(s) - 3) }
        return s r
    }
    END {
        split("f32 f64", floats, " ")
        for (q = 1; q <= 2; q++) {
            fl = floats[q]
            if (q == 2) print ""
            printf "| %s: operation |", fl
            for (i = 1; i <= nn; i++) printf " N = %d |", nlist[i]
            printf " worst state, input (at N = %d) |\n", nlist[nn]
            printf "|---|"
            for (i = 1; i <= nn; i++) printf "---:|"
            print "---|"
            for (o = 1; o <= ops; o++) {
                printf "| `%s` |", order[o]
                for (i = 1; i <= nn; i++) printf " %s |", group(v[fl, order[o], nlist[i]])
                printf " %s |\n", worst[fl, order[o]]
            }
        }
    }' "$1"
    ;;
*)
    usage
    ;;
esac
