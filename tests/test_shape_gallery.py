"""The sweep's shape gallery (leafshell.plot.shape_gallery): its grid, its captions' verdict
against the paper, the picture."""

import numpy as np

from leafshell.analysis import contradicts as disagrees
from leafshell.plot.shape_gallery import layout, plot_shape_gallery


def test_points_of_one_ratio_share_a_column_and_thicker_leaves_sit_higher():
    rows = [dict(B=0.30000000000000004, h=1e-3), dict(B=0.3, h=1e-2), dict(B=12.9, h=1e-2), dict(B=None, h=1e-2)]
    kept, xs, ys = layout(rows, "B", "h")
    assert len(kept) == 3 and xs == [0.3, 12.9] and ys == [1e-2, 1e-3]


def test_a_curl_contradicts_the_papers_fold_and_not_its_silence():
    assert disagrees("folds", "C-curl") and disagrees("curls", "folded-wavy")
    assert not disagrees("folds", "folded") and not disagrees("curls", "S-curl")
    assert not disagrees(None, "C-curl") and not disagrees("folds", None)


def test_the_gallery_tiles_each_points_picture(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.image import imread, imsave

    rows = []
    for i, (b, h, mode) in enumerate([(1.0, 1e-2, "C-curl"), (30.0, 1e-2, "folded"), (30.0, 1e-3, "S-curl")]):
        run = tmp_path / f"run{i}"
        run.mkdir()
        imsave(run / "shape_final.png", np.full((40, 60, 3), np.eye(3)[i]))  # red, green, blue
        rows.append(dict(B_v_over_B_l=b, h_over_W=h, mode=mode, stable=True, status="ok", fold_angle=0.5,
                         curl_angle=0.25, run_dir=run))
    rows.append(dict(B_v_over_B_l=1.0, h_over_W=1e-3, status="failed", run_dir=tmp_path / "missing"))
    png = plot_shape_gallery(rows, tmp_path / "g.png", paper=lambda r: "folds" if r["B_v_over_B_l"] > 12 else None)
    image = imread(png)
    for i in range(3):  # every point's picture is in it: a block of its colour
        assert np.sum(np.all(np.abs(image[..., :3] - np.eye(3)[i]) < 0.02, axis=-1)) > 500
    assert plot_shape_gallery([dict(mode="C-curl")], tmp_path / "none.png") is None
