import matplotlib

matplotlib.use("Agg")

import matplotlib as mpl

from hopslite.report.plotting import HOPS_COLOR, METHOD_COLORS, use_book_style


def test_hops_is_the_papers_blue_and_first_in_the_cycle():
    assert HOPS_COLOR == f"#{31:02x}{119:02x}{180:02x}"
    assert METHOD_COLORS["HOPS"] == HOPS_COLOR
    use_book_style()
    assert mpl.rcParams["axes.prop_cycle"].by_key()["color"][0] == HOPS_COLOR
    # one colour per method: a key and its label (hops, HOPS) share it, no two methods do
    from hopslite.maps import method_key

    def method(name):
        try:
            return method_key(name)
        except ValueError:
            return name  # "best single", "theory"

    by_method = {method(name): color for name, color in METHOD_COLORS.items()}
    assert all(METHOD_COLORS[name] == by_method[method(name)] for name in METHOD_COLORS)
    assert len(set(by_method.values())) == len(by_method)


def test_heatmap_annotates_finite_cells_only():
    import matplotlib.pyplot as plt
    import numpy as np
    import pytest

    from hopslite.report.plotting import heatmap

    fig, ax = plt.subplots()
    heatmap([[1.0, np.nan], [3.0, 4.0]], ["a", "b"], ["x", "y"], ax=ax, colorbar_label="%")
    assert sorted(t.get_text() for t in ax.texts) == ["1.0", "3.0", "4.0"]
    assert [t.get_text() for t in ax.get_xticklabels()] == ["x", "y"]
    with pytest.raises(ValueError, match=r"values has shape \(2, 2\); expected \(1, 2\)"):
        heatmap([[1, 2], [3, 4]], ["a"], ["x", "y"], ax=ax)
    plt.close(fig)


def test_show_matches_borders_follow_correctness():
    import matplotlib.colors as mcolors
    import matplotlib.pyplot as plt
    import numpy as np
    import pytest

    from hopslite.report.plotting import CORRECT_COLOR, WRONG_COLOR, show_matches

    img = np.zeros((4, 6, 3), np.uint8)
    fig = show_matches(
        [img, img[..., 0]], [img, img], [img, img], [True, False], row_labels=["q0", "q1"]
    )
    axes = np.array(fig.axes).reshape(2, 3)
    assert mcolors.to_hex(axes[0, 1].spines["top"].get_edgecolor()) == CORRECT_COLOR
    assert mcolors.to_hex(axes[1, 1].spines["top"].get_edgecolor()) == WRONG_COLOR
    assert not axes[0, 0].spines["top"].get_visible()
    plt.close(fig)
    with pytest.raises(ValueError, match="one equal, nonzero length"):
        show_matches([img], [img, img], [img], [True])


def test_illegible_text_flags_small_text_in_a_wide_figure_only():
    import matplotlib.pyplot as plt

    from hopslite.report.plotting import COLUMN_IN, illegible_text

    use_book_style()
    fig, ax = plt.subplots(figsize=(COLUMN_IN, 3))  # fits the column: drawn 1:1
    ax.plot([0, 1], [0, 1], label="HOPS")
    ax.legend()
    ax.set_xlabel("dimension")
    assert illegible_text(fig) == []
    fig.set_size_inches(15, 3)  # shrunk by about 2.2 into the column: 10-11 pt -> ~6 px
    small = dict(illegible_text(fig))
    assert "dimension" in small and "HOPS" in small and all(px < 9 for px in small.values())
    ax.set_xlabel("dimension", fontsize=30)
    assert "dimension" not in dict(illegible_text(fig))
    plt.close(fig)


def test_palette_is_distinct_and_starts_with_hops():
    import pytest

    from hopslite.report.plotting import PALETTE, palette

    assert palette(3) == PALETTE[:3] and palette(1) == [HOPS_COLOR]
    assert len(set(PALETTE)) == len(PALETTE)
    with pytest.raises(ValueError, match="n must be an integer from 1 to"):
        palette(len(PALETTE) + 1)


def test_figures_shown_in_ipython_are_checked(monkeypatch):
    import types
    import warnings

    import IPython
    import matplotlib.pyplot as plt
    import pytest
    from IPython.core.formatters import PNGFormatter
    from matplotlib.figure import Figure

    from hopslite.report.plotting import IllegibleFigureWarning

    fig, ax = plt.subplots(figsize=(16, 3))  # before the fake shell: pyplot hooks into a real one
    png = PNGFormatter()
    png.for_type(Figure, lambda fig, *a, **k: b"png")  # as the inline backend registers it
    shell = types.SimpleNamespace(
        display_formatter=types.SimpleNamespace(formatters={"image/png": png})
    )
    monkeypatch.setattr(IPython, "get_ipython", lambda: shell)
    use_book_style()
    use_book_style()  # a second call does not wrap twice
    ax.set_xlabel("a label shrunk below 9 px")
    with pytest.warns(
        IllegibleFigureWarning, match=r"text\(s\) below 9 px at the book.s 690 px column"
    ):
        assert png.lookup_by_type(Figure)(fig) == b"png"
    fig.set_size_inches(6, 3)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        png.lookup_by_type(Figure)(fig)
    plt.close(fig)


def test_inline_figures_are_shown_at_twice_the_pixel_density(monkeypatch):
    """The inline backend's PNG renderer is replaced by IPython's retina one: twice the
    pixels, the displayed size (half of them) in the output's metadata, still checked."""
    import base64
    import struct
    import types
    from functools import partial

    import IPython
    import matplotlib.pyplot as plt
    from IPython.core.formatters import PNGFormatter
    from IPython.core.pylabtools import print_figure
    from matplotlib.figure import Figure

    fig, ax = plt.subplots(figsize=(4, 2))
    png = PNGFormatter()
    png.for_type(Figure, partial(print_figure, fmt="png", base64=True, bbox_inches="tight"))
    shell = types.SimpleNamespace(
        display_formatter=types.SimpleNamespace(formatters={"image/png": png})
    )
    monkeypatch.setattr(IPython, "get_ipython", lambda: shell)
    use_book_style()
    data, meta = png.lookup_by_type(Figure)(fig)
    width, height = struct.unpack(">II", base64.b64decode(data)[16:24])
    assert (meta["width"], meta["height"]) == (width // 2, height // 2)
    assert 340 <= meta["width"] <= 420  # about 4 in at the style's 100 dpi, tightly cropped


def test_plot_projection_sweep_draws_mean_band_and_full_size_line():
    import matplotlib
    import pandas as pd
    import pytest

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from hopslite.report.plotting import HOPS_COLOR, plot_projection_sweep

    rows = [
        {
            "dataset": "d",
            "query": "q",
            "method": m,
            "dim": o,
            "seed": s,
            "recall": r,
            "full_dim": 64,
        }
        for m, base in (("HOPS", 0.5), ("best single", 0.4))
        for o in (16, 32, 64)
        for s, r in ((0, base + o / 640), (1, base + o / 640 + 0.1))
    ]
    fig, ax = plt.subplots()
    stats = plot_projection_sweep(ax, pd.DataFrame(rows), ticks=[16, 64])
    assert stats["HOPS"].loc[64, "mean"] == pytest.approx(65.0)
    assert stats["best single"].loc[16, "min"] == pytest.approx(42.5)
    assert ax.get_lines()[0].get_color() == HOPS_COLOR
    dashed = [line for line in ax.get_lines() if line.get_linestyle() == "--"]
    assert len(dashed) == 1 and dashed[0].get_ydata()[0] == pytest.approx(
        55.0
    )  # best single at 64
    assert [t.get_text() for t in ax.get_xticklabels()] == ["16", "64"]
    with pytest.raises(ValueError, match="one \\(dataset, query\\)"):
        plot_projection_sweep(ax, pd.DataFrame(rows).assign(query=["a", "b"] * 6))
    with pytest.raises(ValueError, match="no 'best single' rows"):
        plot_projection_sweep(ax, pd.DataFrame(rows[:6]))
    plt.close(fig)
