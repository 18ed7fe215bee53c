# CI: the README's test command (`make test`) on every push and pull request, in
# Debian with Python 3.11 and Debian's chromium (the browser checks of the built book),
# as `.ci/run` does on the project's own machine.
name: CI
on:
  push:
  pull_request:
jobs:
  test:
    runs-on: ubuntu-latest
    container: python:3.11-bookworm
    timeout-minutes: 60
    steps:
      - uses: actions/checkout@v4
      - name: Debian's chromium, for the browser checks of the built book
        run: apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium
      - name: Environment and caches
        id: env
        uses: ./.github/actions/environment
      - name: Gardens Point (real images, three conditions), for the chapters' real-data sections
        # data_scripts downloads and lays it out (32 MB) and points HOPSLITE_DATA at it for the
        # steps below; without it (the host unreachable) the book builds and reads as without data.
        continue-on-error: true
        run: |
          .venv/bin/python -m data_scripts.get_dataset gardens-point --root "$RUNNER_TEMP/hopslite-data" --no-progress
          echo "HOPSLITE_DATA=$RUNNER_TEMP/hopslite-data" >> "$GITHUB_ENV"
      - name: HDC-DELF descriptors of Gardens Point (computed and published by their authors)
        # data_scripts downloads the three MATLAB files (11 MB, from a pinned commit, SHA-256
        # checked) into gardens-point/descriptors/hdc-delf/; without them (or without the images
        # above) the Gardens Point chapters show the default extractor only.
        continue-on-error: true
        run: .venv/bin/python -m data_scripts.get_descriptors gardens-point --method hdc-delf --root "$RUNNER_TEMP/hopslite-data" --no-progress
      - name: Tests (unit, every chapter, the HTML built with -W, browser checks)
        run: make test
      - name: Save the descriptor/world cache (also after a failed test run)
        if: always() && steps.env.outputs.cache-key != '' && steps.env.outputs.cache-hit != 'true'
        uses: actions/cache/save@v4
        with:
          path: ~/.cache/hopslite
          key: ${{ steps.env.outputs.cache-key }}
