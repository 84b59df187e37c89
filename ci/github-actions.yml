# The tracking-error regression as a GitHub Actions workflow. Copy this file to
# .github/workflows/coverage-regression.yml. In this repository it runs as is. In your own repository (your
# scenario files, your ci/matrix.toml and ci/baselines.json made with `harness regress --update`), replace the
# install step's `-e .` with coverage-harness from where you get it, e.g. "git+https://…/coverage-harness".
name: coverage regression
on:
  push:
  pull_request:
jobs:
  regress:
    runs-on: ubuntu-latest
    timeout-minutes: 30
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.11"
      - name: install
        run: python -m venv .venv && .venv/bin/pip install -q -e .
      - name: fly the regression matrix and compare with the baselines
        # exits 1 when a metric is worse than its baseline beyond tolerance or a flight did not complete;
        # the Markdown summary goes to the job's summary page ($GITHUB_STEP_SUMMARY)
        run: .venv/bin/harness regress --matrix ci/matrix.toml --junit regress.xml --workers 2
      - name: keep the flights (MCAP: open in Foxglove or `harness replay`) and the JUnit report
        if: always()
        uses: actions/upload-artifact@v4
        with:
          name: coverage-regression
          path: |
            regress.xml
            flightlogs/regress/
      - name: one check per flight and metric in the pull request
        if: always()
        uses: mikepenz/action-junit-report@v4
        with:
          report_paths: regress.xml
