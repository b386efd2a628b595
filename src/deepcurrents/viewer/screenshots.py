"""The viewer's pictures in docs/: `python -m deepcurrents.viewer.screenshots shape_space=<ckpt> reconstruction=<ckpt>`.

Each checkpoint is opened in the viewer in headless Chromium, a few controls are set as a user would set them,
and the page is saved once the fine surface of the last change is shown:
- shape space: shapes 0 and 3, code and boundary blends at ½, the |ω| slice, the control-point handles;
- reconstruction: the target mesh (translucent green) and the pruned / trimmed parts (grey) beside the surface.
Writes docs/figures/viewer_<name>.png (or out=<folder>).
"""

from __future__ import annotations

import sys
from pathlib import Path

from deepcurrents.cli import parse_key_values, run_script
from deepcurrents.viewer.browser import REPO, ViewerProcess, control, open_page

KEYS = ("shape_space", "reconstruction", "out")


def _settle(viewer: ViewerProcess, page, last: dict) -> None:
    """Wait until the viewer has shown the fine surface of the last change (`last`: the newest mesh event seen
    before it), and the page has drawn it."""
    import queue

    while True:  # drain: the newest mesh event so far
        try:
            e = viewer.events.get(timeout=4.0)
        except queue.Empty:
            break
        if e["event"] == "mesh":
            last = e
    if last["stage"] != "fine":
        last = viewer.wait_for(lambda e: e["event"] == "mesh" and e["stage"] == "fine", timeout=300)
    page.get_by_text(f"mesh #{last['count']} ").first.wait_for(timeout=60_000)
    page.wait_for_timeout(2500)


def _close_notifications(page) -> None:
    for button in page.locator(".mantine-Notification-closeButton").all():
        button.click()


def shoot(name: str, ckpt: str, out: Path) -> Path:
    from playwright.sync_api import sync_playwright

    with ViewerProcess(ckpt) as viewer, sync_playwright() as pw:
        first = viewer.wait_for(lambda e: e["event"] == "mesh" and e["stage"] == "fine", timeout=300)
        browser, page, _ = open_page(pw, viewer.url, 1600, 1000)
        try:
            _close_notifications(page)
            if name == "shape_space":
                _choose(page, "Shape B", "shape 3")
                for label in ("Code blend", "Boundary blend"):
                    set_number(page, label, 0.5)  # typed: the page's arrow keys also move the camera
                page.get_by_label("Show slice").check()
                page.get_by_label("Drag control points").check()
            else:
                page.get_by_label("Target mesh").check()
                page.get_by_label("Pruned / trimmed parts").check()
            page.mouse.move(5, 5)  # no tooltip over the controls
            _settle(viewer, page, first)
            out.mkdir(parents=True, exist_ok=True)
            path = out / f"viewer_{name}.png"
            page.screenshot(path=str(path))
        finally:
            browser.close()
    print(f"wrote {path}")
    return path


def _choose(page, label: str, option: str) -> None:
    """Pick `option` in the dropdown labelled `label` (a Mantine select: click it, then the option)."""
    control(page, label).click()
    page.get_by_role("option", name=option, exact=True).click()


def set_number(page, label: str, value: float) -> None:
    """Type `value` into the number box of the slider labelled `label`."""
    box = control(page, label).locator("xpath=..").locator("input").last
    box.fill(f"{value:g}")
    box.press("Enter")


def main(argv: list[str]) -> list[Path]:
    args = parse_key_values(argv, KEYS, (), "python -m deepcurrents.viewer.screenshots shape_space=<ckpt> "
                            "reconstruction=<ckpt> [out=docs/figures]")
    out = Path(args.get("out") or REPO / "docs" / "figures")
    return [shoot(name, args[name], out) for name in ("shape_space", "reconstruction") if name in args]


if __name__ == "__main__":
    run_script(main, sys.argv[1:], __doc__)
