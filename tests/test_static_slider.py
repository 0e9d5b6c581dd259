import base64
import json
import re

import numpy as np
import pytest

from fpulib.ensembles.ensemble import Setting
from fpulib.viz.static_slider import tolerance_slider
from fpulib.viz.widgets import run_draw


@pytest.mark.slow
def test_static_slider_embeds_one_real_frame_per_tolerance_and_draw():
    setting = Setting(n=8, percent=1.0)
    html = tolerance_slider(setting, tolerances=(0.0, 1.0, 10.0), draws=2, title="N = 8")
    payload = json.loads(re.search(r'<script type="application/json" class="fss-frames">(.*?)</script>', html).group(1))
    assert sorted(payload) == ["0,0", "0,1", "1,0", "1,1", "2,0", "2,1"]
    for frame in payload.values():
        assert frame["src"].startswith("data:image/png;base64,")
        assert base64.b64decode(frame["src"].split(",", 1)[1])[:8] == b"\x89PNG\r\n\x1a\n"
    # the caption of each frame is the R of that draw, computed independently here
    _, metrics, _ = run_draw(Setting(n=8, percent=10.0), 1)
    assert f"R = {metrics.R:.2f}" in payload["2,1"]["caption"] or metrics.label == "diverged"
    # starts at the setting's tolerance, loads nothing from elsewhere
    assert 'value="1"' in html and "±1 %" in html
    assert not re.search(r'(src|href)="https?://', html)
    # draws at tolerance 0 are all the homogeneous chain
    assert payload["0,0"]["caption"].split(":")[1] == payload["0,1"]["caption"].split(":")[1]
    assert np.isfinite(metrics.R) or metrics.label == "diverged"


@pytest.mark.long
def test_reusing_the_layout_gives_the_same_png_bytes():
    # frames laid out once and reused (the default) against each frame laid out by constrained layout,
    # on a grid that includes a diverged frame (laid out on its own) and tolerances far apart
    import matplotlib.pyplot as plt

    from fpulib.viz.plot import use_book_style
    from fpulib.viz.static_slider import render_frames

    use_book_style()
    before = plt.get_fignums()  # figures another test in this process left open are not this one's
    setting = Setting(n=16, percent=1.0, terms="linear", coupling="asymmetric")
    grid = (1.0, 20.0, 40.0, 60.0)
    alone, captions = render_frames(setting, grid, draws=2, reuse_layout=False)
    reused, again = render_frames(setting, grid, draws=2)
    assert "diverged" in captions["3,1"] and again == captions
    assert [k for k in alone if alone[k] != reused[k]] == []
    assert plt.get_fignums() == before  # every frame's figure closed
