#!/usr/bin/env bash
# Mutation testing with cargo-mutants (stable Rust): does the test suite
# notice when the code is changed? Not part of CI (it rebuilds per mutant).
#
#   scripts/mutants.sh                      # every file of the README table, each judged by its module's unit tests
#   scripts/mutants.sh src/contacts.rs ...  # chosen files (all unit tests: slower)
#   git diff main > /tmp/d.diff && cargo mutants --in-diff /tmp/d.diff -- --lib   # only the mutants a change touches (reviewers)
#   FILTER=vehicle:: scripts/mutants.sh src/vehicle/params.rs   # judged by that module's unit tests only (fast; a lower bound)
#
# Install once: cargo install --locked cargo-mutants
# Results: mutants.out/{caught,missed,timeout,unviable}.txt; in the default
# mode one per file, under out/mutants/<name>/mutants.out/.
#
# The default mode judges each file by the unit tests of its own module
# (the filter after the file name below), as the README's table was
# measured: a lower bound, and minutes per file instead of hours. The
# README numbers were measured in place (`--in-place`) in a scratch git
# worktree with a warm target directory; never run in place in a tree you
# are editing. Three randomised cbf tests and one predict test take
# 10-30 s per mutant in a debug build: the README says how they were
# staged (a first pass without them, then `--iterate` over the survivors
# with every test).
set -euo pipefail
cd "$(dirname "$0")/.."
if [ $# -gt 0 ]; then
  args=()
  for f in "$@"; do args+=(-f "$f"); done
  # Unit tests (`--lib`) exercise these modules directly and keep each
  # mutant to seconds; drop `-- --lib` to let the integration tests judge too.
  cargo mutants "${args[@]}" --timeout 300 -- --lib ${FILTER:-}
  exit
fi
while read -r file filter; do
  name=$(basename "$file" .rs)
  cargo mutants -f "$file" --timeout 300 -o "out/mutants/$name" -- --lib "$filter"
done <<'EOF'
src/contacts.rs contacts::
src/metrics/convergence.rs metrics::
src/metrics/tracker.rs metrics::
src/control/kabsch.rs control::
src/control/enclosing.rs control::
src/vehicle/mixer.rs vehicle::
src/vehicle/params.rs vehicle::
src/vehicle/inner_loop.rs vehicle::
src/avoidance/gain_modulation.rs avoidance::gain_modulation
src/avoidance/path_model.rs avoidance::path_model
src/avoidance/audit.rs avoidance::audit
src/avoidance/strategy.rs avoidance::strategy
src/avoidance/predict.rs avoidance::predict
src/avoidance/cbf.rs avoidance::cbf
EOF
