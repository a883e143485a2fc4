# .github/workflows/physics-regression.yml
name: physics regression
on:
  push:
  pull_request:
permissions:
  contents: read
  checks: write          # the JUnit report is published as a check run
jobs:
  golden:
    runs-on: ubuntu-latest
    steps:
      - uses: actions/checkout@v4
        with:
          submodules: recursive   # dronesim in vendor/dronesim
      - uses: ./vendor/dronesim   # its action.yml: install (cached), golden check, JUnit report
        with:
          worlds: worlds/
          golden-dir: golden/
