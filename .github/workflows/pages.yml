# Pages: build the book (the README's `make book`) on every push to main and publish
# _build/html with GitHub's own Pages actions. Enable it once in the repository's
# Settings -> Pages -> Source: "GitHub Actions" (docs/publishing.md).
name: Pages
on:
  push:
    branches: [main]
  workflow_dispatch:
permissions:
  contents: read
  pages: write
  id-token: write
concurrency:
  group: pages
  cancel-in-progress: false
jobs:
  build:
    runs-on: ubuntu-latest
    container: python:3.11-bookworm
    timeout-minutes: 60
    steps:
      - uses: actions/checkout@v4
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
      - name: Build the book
        run: make book
      - name: Publish the filled cache beside the book (HOPSLITE_CACHE_URL of the Colab setup cell)
        # Served at https://OWNER.github.io/REPO/cache/; a Pages site must stay under 1 GB.
        run: .venv/bin/python -m hopslite publish-cache _build/html/cache --max-mb 900
      - name: Save the descriptor/world cache
        if: always() && steps.env.outputs.cache-key != '' && steps.env.outputs.cache-hit != 'true'
        uses: actions/cache/save@v4
        with:
          path: ~/.cache/hopslite
          key: ${{ steps.env.outputs.cache-key }}
      - uses: actions/configure-pages@v5
      - uses: actions/upload-pages-artifact@v3
        with:
          path: _build/html
  deploy:
    needs: build
    runs-on: ubuntu-latest
    environment:
      name: github-pages
      url: ${{ steps.deployment.outputs.page_url }}
    steps:
      - id: deployment
        uses: actions/deploy-pages@v4
