"""The viewer in a real browser: headless Chromium opens the viewer of a tiny trained shape space,
the page draws the surface, the boundary-blend slider makes the server mesh a new surface, the save button
writes a mesh and a screenshot, and the console stays free of errors.

Needs the system Chromium and playwright (`make install-browser`, part of `make test`). Without them the test
is skipped, except where DEEPCURRENTS_REQUIRE_BROWSER=1 (CI sets it): there a missing browser fails.
"""

import os

import numpy as np
import pytest

from deepcurrents.viewer.browser import ViewerProcess, chromium_path, open_page, slider

# A drawn page: the share of the canvas's pixels that differ from its background, at least.
MIN_DRAWN_SHARE = 0.01
# Milliseconds playwright may wait for the canvas to hold still before its screenshot: the page draws in software
# GL, and beside another test worker on a 2-core machine its frames come seconds apart.
SCREENSHOT_WAIT_MS = 120_000


def browser_or_skip():
    missing = []
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        missing.append("playwright")
    if chromium_path() is None:
        missing.append("chromium")
    if missing:
        why = f"{' and '.join(missing)} not installed: run `make install-browser`"
        if os.environ.get("DEEPCURRENTS_REQUIRE_BROWSER") == "1":
            pytest.fail(why)
        pytest.skip(why)


def drawn_share(png: bytes) -> tuple[float, float]:
    """(share of pixels unlike the most common colour, grey-level std) of a screenshot."""
    import io

    from PIL import Image

    a = np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).reshape(-1, 3).astype(int)
    colours, counts = np.unique(a, axis=0, return_counts=True)
    background = colours[counts.argmax()]
    return float((np.abs(a - background).sum(1) > 30).mean()), float(a.mean(1).std())


@pytest.mark.long
def test_viewer_in_headless_chromium(tiny_shape_space_ckpt, tmp_path):
    browser_or_skip()
    from playwright.sync_api import sync_playwright

    with ViewerProcess(tiny_shape_space_ckpt, "coarse=16", "fine=24", f"out={tmp_path / 'saved'}") as viewer, \
            sync_playwright() as pw:
        first = viewer.wait_for(lambda e: e["event"] == "mesh" and e["stage"] == "fine")
        browser, page, errors = open_page(pw, viewer.url)
        try:
            page.get_by_text(f"mesh #{first['count']} ").first.wait_for(timeout=60_000)
            page.wait_for_timeout(1500)  # a few frames
            share, std = drawn_share(page.locator("canvas").first.screenshot(timeout=SCREENSHOT_WAIT_MS))
            page.screenshot(path=str(tmp_path / "viewer.png"))
            assert share > MIN_DRAWN_SHARE and std > 1.0, f"blank canvas: {share:.4f} drawn, std {std:.2f}"

            thumb = slider(page, "Boundary blend")
            assert thumb.get_attribute("aria-valuenow") == "0"
            thumb.focus()
            page.keyboard.press("End")  # the slider to 1: shape B's loops
            # the fine surface of the new boundary (its coarse one may already be replaced on the page)
            moved = viewer.wait_for(lambda e: e["event"] == "mesh" and e["generation"] > first["generation"]
                                    and e["stage"] == "fine")
            assert thumb.get_attribute("aria-valuenow") == "1"
            assert moved["digest"] != first["digest"], "the surface did not change with the boundary"
            page.get_by_text(f"mesh #{moved['count']} ").first.wait_for(timeout=60_000)

            page.get_by_role("button", name="Save mesh (.ply) + screenshot").click()
            saved = viewer.wait_for(lambda e: e["event"] == "saved")
            ply = tmp_path / "saved" / os.path.basename(saved["mesh"])
            png = ply.with_suffix(".png")
            assert ply.is_file() and png.is_file()
            assert drawn_share(png.read_bytes())[0] > MIN_DRAWN_SHARE
            assert not [ln for ln in viewer.lines if "Traceback" in ln]
            assert errors == [], f"console errors: {errors}"
        finally:
            browser.close()
