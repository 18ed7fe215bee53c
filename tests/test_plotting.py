import matplotlib

matplotlib.use("Agg")

import matplotlib as mpl

from hopslite.report.plotting import HOPS_COLOR, METHOD_COLORS, use_book_style


def test_hops_is_the_papers_blue_and_first_in_the_cycle():
    assert HOPS_COLOR == "#{:02x}{:02x}{:02x}".format(31, 119, 180)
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
    fig = show_matches([img, img[..., 0]], [img, img], [img, img], [True, False], row_labels=["q0", "q1"])
    axes = np.array(fig.axes).reshape(2, 3)
    assert mcolors.to_hex(axes[0, 1].spines["top"].get_edgecolor()) == CORRECT_COLOR
    assert mcolors.to_hex(axes[1, 1].spines["top"].get_edgecolor()) == WRONG_COLOR
    assert not axes[0, 0].spines["top"].get_visible()
    plt.close(fig)
    with pytest.raises(ValueError, match="one equal, nonzero length"):
        show_matches([img], [img, img], [img], [True])
