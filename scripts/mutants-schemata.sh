#!/usr/bin/env bash
# Mutation testing of the issue-29 modules by mutant schemata: cargo-mutants'
# own mutant list (same names, same line:col), every mutant compiled once into
# one build behind a run-time switch (DRONESIM_MUTANT), each judged by every
# unit and integration test that reaches its code. Not part of CI.
#
#   scripts/mutants-schemata.sh [OUTDIR] [FILE ...]
#
# OUTDIR (default out/mutants-schemata) receives caught.txt, missed.txt,
# unreached.txt, unjudged.txt, timeout.txt, fallback.txt, outcomes.json and
# progress.jsonl (one line per judged mutant; rerunning into the same OUTDIR
# at the same commit resumes). FILEs default to the issue-29 list.
# Knobs (environment): SCHEMATA_JOBS (2), SCHEMATA_BUDGET (seconds of tests
# per mutant before it is called unjudged, default 900), SCHEMATA_ONLY (a file
# of mutant names to judge), SCHEMATA_MEM_GB (6). Method, validation and the
# measured table: docs/testing.md, "Mutation testing by schemata".
#
# Needs cargo-mutants for the list: cargo install --locked cargo-mutants
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
out=$(realpath -m "${1:-out/mutants-schemata}")
shift || true
if [ $# -gt 0 ]; then
  files=("$@")
else
  mapfile -t files < <(ls src/sim/*.rs src/physics/rigid_world.rs src/aero/*.rs src/theory/*.rs \
    src/golden/*.rs src/scenario/*.rs src/record.rs src/geometry.rs src/bench/report.rs)
fi
(cd tools/mutants-schemata && cargo build --release --quiet)
# A scratch worktree at HEAD: the driver rewrites its files in place.
tree=$(mktemp -d /tmp/dronesim-schemata.XXXX)
git worktree add --detach "$tree" HEAD >/dev/null
trap 'git -C "$root" worktree remove --force "$tree"' EXIT
# Reuse this checkout's release dependencies if they are built.
[ -d target/release ] && cp -a target "$tree/target"
mkdir -p "$out"
python3 tools/mutants-schemata/schemata.py "$tree" "$out" "${files[@]}"
