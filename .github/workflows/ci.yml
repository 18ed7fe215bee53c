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
      - name: Tests (unit, every chapter, the HTML built with -W, browser checks)
        run: make test
      - name: Save the descriptor/world cache (also after a failed test run)
        if: always() && steps.env.outputs.cache-key != '' && steps.env.outputs.cache-hit != 'true'
        uses: actions/cache/save@v4
        with:
          path: ~/.cache/hopslite
          key: ${{ steps.env.outputs.cache-key }}
