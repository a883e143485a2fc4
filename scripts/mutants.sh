#!/usr/bin/env bash
# Mutation testing with cargo-mutants (stable Rust): does the test suite
# notice when the code is changed? Not part of CI (it rebuilds per mutant).
#
#   scripts/mutants.sh                      # every file of the docs/testing.md table, each judged by its module's unit tests
#   scripts/mutants.sh src/contacts.rs ...  # chosen files (all unit tests: slower)
#   git diff main > /tmp/d.diff && cargo mutants --in-diff /tmp/d.diff -- --lib   # only the mutants a change touches (reviewers)
#   FILTER=vehicle:: scripts/mutants.sh src/vehicle/params.rs   # judged by that module's unit tests only (fast; a lower bound)
#
# Install once: cargo install --locked cargo-mutants
# Results: mutants.out/{caught,missed,timeout,unviable}.txt; in the default
# mode one per file, under out/mutants/<name>/mutants.out/.
#
# The default mode judges each file by the unit tests of its own module
# (the filter after the file name below), as the docs/testing.md table was
# measured: a lower bound, and minutes per file instead of hours. The
# docs/testing.md numbers were measured in place (`--in-place`) in a scratch git
# worktree with a warm target directory; never run in place in a tree you
# are editing. The `mutants` profile (Cargo.toml: opt-level 1, no debug
# info) runs the randomised cbf and predict tests in under a second per
# mutant, where a debug build took 10-30 s; an incremental rebuild of one
# mutated file takes about 2 s on a 2-core machine.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ $# -gt 0 ]; then
  args=()
  for f in "$@"; do args+=(-f "$f"); done
  # Unit tests (`--lib`) exercise these modules directly and keep each
  # mutant to seconds; drop `-- --lib` to let the integration tests judge too.
  cargo mutants "${args[@]}" --profile mutants --timeout 120 -- --lib ${FILTER:-}
  exit
fi
while read -r file filter; do
  name=$(basename "$file" .rs)
  cargo mutants -f "$file" --profile mutants --timeout 120 -o "out/mutants/$name" -- --lib "$filter"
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
