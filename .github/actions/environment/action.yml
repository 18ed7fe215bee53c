# The steps both workflows share: pip's download cache, the pinned environment (.venv
# from requirements.txt, by `make env`), and the descriptor/world cache
# (~/.cache/hopslite) restored under a key that changes exactly when its entries
# would: the pinned requirements (torch, the weights package) and the code versions
# printed by `python -m hopslite cache-key` (world generator, extractor, augmentations).
name: hopslite environment
description: .venv from requirements.txt and the restored descriptor/world cache
outputs:
  cache-key:
    description: key of the descriptor/world cache (save it under this key)
    value: ${{ steps.key.outputs.key }}
  cache-hit:
    description: '"true" when the cache was restored under exactly that key'
    value: ${{ steps.restore.outputs.cache-hit }}
runs:
  using: composite
  steps:
    - name: pip's downloads
      uses: actions/cache@v4
      with:
        path: ~/.cache/pip
        key: pip-${{ runner.os }}-python3.11-${{ hashFiles('requirements.txt') }}
    - name: The environment (.venv from requirements.txt)
      shell: bash
      run: make env
    - name: Key of the descriptor/world cache
      id: key
      shell: bash
      run: echo "key=hopslite-${{ hashFiles('requirements.txt') }}-$(.venv/bin/python -m hopslite cache-key)" >> "$GITHUB_OUTPUT"
    - name: Restore the descriptor/world cache
      id: restore
      uses: actions/cache/restore@v4
      with:
        path: ~/.cache/hopslite
        key: ${{ steps.key.outputs.key }}
