"""Scripts that fetch the paper's data sets, extract their descriptors or fetch published ones.

Run them as modules from the project root::

    python -m data_scripts.get_dataset NAME [--root R]
    python -m data_scripts.extract_descriptors DATASET --method M [--root R]
    python -m data_scripts.get_descriptors DATASET --method M [--root R]

They write the project's dataset layout (see ``data_scripts/README.md``) under the
data root: ``--root``, else the first entry of ``$HOPSLITE_DATA``, else
``~/.local/share/hopslite``.
"""
