#!/usr/bin/env bash
# Runs every packed FMU alone in rust-fmi's fmi-sim (a third FMI master), outside the default
# test run: fmi-sim needs libclang and takes ~10 minutes to build here. Installs it into
# target/fmi-sim once. Checks the motor's steady wheel torque against its demand.
set -euo pipefail
cd "$(dirname "$0")/.."
root=target/fmi-sim
[ -x "$root/bin/fmi-sim" ] || cargo install --locked fmi-sim --version 0.7.0 --root "$root"
sim="$root/bin/fmi-sim"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for id in car trailer motor hitch; do
  RUST_BACKTRACE=0 "$sim" --model "dist/$id.fmu" -o "$tmp/$id.csv" co-simulation --step 0.001 >/dev/null
  echo "fmi-sim $id.fmu: $(($(wc -l < "$tmp/$id.csv") - 1)) output rows"
done
printf 'time,tau_cmd,omega_wheel,enable\n0,300,100,1\n1,300,100,1\n' > "$tmp/motor_in.csv"
RUST_BACKTRACE=0 "$sim" --model dist/motor.fmu -i "$tmp/motor_in.csv" -o "$tmp/motor.csv" co-simulation --step 0.001 >/dev/null
tail -n 1 "$tmp/motor.csv" | awk -F, '{ ok = ($2 > 299.999999 && $2 < 300.000001); printf "motor tau_wheel at t = %s: %s N.m (demand 300): %s\n", $1, $2, ok ? "ok" : "WRONG"; exit !ok }'
