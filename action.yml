# Composite GitHub Action: install dronesim (cached), check worlds against
# their golden references, upload and publish the JUnit report.
# Use it from a repository that has dronesim as a submodule (or vendored):
#   - uses: ./vendor/dronesim
#     with: { worlds: worlds/, golden-dir: golden/ }
# Publishing the report needs `permissions: checks: write` in the workflow.
name: dronesim golden check
description: Install dronesim with a build cache and check world files against their golden trajectories (JUnit report).
inputs:
  worlds:
    description: World files or directories (every *.ron in them), space-separated.
    required: false
    default: worlds/
  golden-dir:
    description: Directory of the references written by `dronesim golden bless`.
    required: false
    default: golden/
  junit:
    description: Where to write the JUnit XML report.
    required: false
    default: dronesim-junit.xml
  args:
    description: Extra arguments for `dronesim golden check` (e.g. `--tolerance 1e-6` or `--quiet`).
    required: false
    default: ""
  publish-report:
    description: Publish the JUnit report as a check run (needs `permissions checks write`).
    required: false
    default: "true"
runs:
  using: composite
  steps:
    - uses: dtolnay/rust-toolchain@stable
    - uses: Swatinem/rust-cache@v2
      with:
        workspaces: ${{ github.action_path }}
        cache-bin: "true"
    - name: Install dronesim
      shell: bash
      env:
        DRONESIM_SRC: ${{ github.action_path }}
      run: cargo install --locked --path "$DRONESIM_SRC"
    - name: dronesim golden check
      shell: bash
      env:
        WORLDS: ${{ inputs.worlds }}
        GOLDEN_DIR: ${{ inputs.golden-dir }}
        JUNIT: ${{ inputs.junit }}
        ARGS: ${{ inputs.args }}
      # WORLDS and ARGS are word-split on purpose (several paths or flags).
      run: dronesim golden check $WORLDS --dir "$GOLDEN_DIR" --junit "$JUNIT" $ARGS
    - name: Upload the JUnit report
      if: always()
      uses: actions/upload-artifact@v4
      with:
        name: dronesim-junit
        path: ${{ inputs.junit }}
        if-no-files-found: ignore
    - name: Publish the JUnit report
      if: always() && inputs.publish-report == 'true'
      uses: mikepenz/action-junit-report@v5
      with:
        report_paths: ${{ inputs.junit }}
