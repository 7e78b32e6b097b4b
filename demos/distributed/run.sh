#!/usr/bin/env bash
# The distributed demonstration, checked: builds demos/distributed against
# Debian's OpenMPI (installs openmpi-bin, libopenmpi-dev and libclang-dev if
# mpirun or the headers are missing), runs the schedule in one process without
# MPI and under `mpirun -n K` for K = 1, 2, 4 on this machine, and fails unless
# every run prints the same result line (estimate, standard error and α as
# bits).
set -euo pipefail
cd "$(dirname "$0")/../.."

if ! command -v mpirun >/dev/null 2>&1 || ! command -v mpicc >/dev/null 2>&1 || ! ldconfig -p | grep -q libclang; then
    sudo=()
    [ "$(id -u)" -eq 0 ] || sudo=(sudo)
    "${sudo[@]}" apt-get update -qq
    DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -qq openmpi-bin libopenmpi-dev libclang-dev
fi

cargo build --release -p distributed
cargo test --release -p distributed
bin=target/release/distributed

# Root in CI: OpenMPI refuses unless told; --oversubscribe for 4 ranks on 2 cores.
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
mpirun_args=(--oversubscribe)
[ "$(id -u)" -ne 0 ] || mpirun_args+=(--allow-run-as-root)

echo "=== one process, no MPI"
"$bin" --serial | tee target/distributed-serial.txt
want=$(grep '^result ' target/distributed-serial.txt)
for k in 1 2 4; do
    echo "=== mpirun -n $k"
    mpirun "${mpirun_args[@]}" -n "$k" "$bin" | tee "target/distributed-$k.txt"
    got=$(grep '^result ' "target/distributed-$k.txt")
    if [ "$got" != "$want" ]; then
        echo "$k ranks: $got" >&2
        echo "serial:  $want" >&2
        exit 1
    fi
done
echo "=== the same bits for one process and 1, 2, 4 ranks"
