#!/usr/bin/env bash
# Validates the CI recipes users copy: action.yml (composite action) and
# the GitHub and GitLab jobs README.md carries (docs/ci/*.yml, which README
# quotes verbatim; tests/it/first_five.rs checks the copies), against the
# official schemas vendored in check-jsonschema (installed by .ci/run).
#   CHECK_JSONSCHEMA=/path/to/check-jsonschema scripts/check-ci-recipes.sh
set -euo pipefail
cd "$(dirname "$0")/.."
J="${CHECK_JSONSCHEMA:-check-jsonschema}"
"$J" --builtin-schema vendor.github-actions action.yml
"$J" --builtin-schema vendor.github-workflows docs/ci/github-physics-regression.yml
"$J" --builtin-schema vendor.gitlab-ci docs/ci/gitlab-physics-regression.yml
# Each README block is the file, character for character.
for kind in github gitlab; do
    want="docs/ci/${kind}-physics-regression.yml"
    got="$(awk -v tag="<!-- ci: ${kind} -->" '$0 == tag {on = 1; next} on && /^```yaml$/ {in_block = 1; next} in_block && /^```$/ {exit} in_block {print}' README.md)"
    if [ "$got" != "$(cat "$want")" ]; then
        echo "README.md's ${kind} job differs from ${want}" >&2
        exit 1
    fi
done
echo "ci recipes: ok"
