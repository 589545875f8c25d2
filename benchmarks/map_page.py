"""The map page's screenshots (docs/view.md): ``flypath view`` pages opened in headless chromium
(Debian's, driven by playwright), the pointer on a route so that the readout shows.

1. ``map-page.png``: the bundled ``popup`` scene with a route from ``flypath plan`` and a flight
   from ``flypath fly`` (its abandoned first plan, its two detections and the pop-ups), the
   pointer on the flown route.
2. ``map-page-city.png``: a generated 1 km city (``flypath generate city --seed 0``) given a
   geographic origin (Oslo, 59.91 N 10.75 E, added here: generated cities have none) with two
   drones' routes (``d1`` corner to corner as generated, ``d2`` between the other two
   corners), zoomed in twice with the wheel, the pointer on drone ``d2``'s route: the readout
   and the pointer's latitude and longitude.

Run from the repository root (about 20 s; needs ``chromium`` on PATH and playwright)::

    python benchmarks/map_page.py --out docs/results/figures
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import tempfile
from pathlib import Path
from typing import Any

from flypath.cli import main as flypath

ORIGIN = [59.91, 10.75]
VIEWPORT = {"width": 1100, "height": 760}


def run(*argv: str) -> None:
    code = flypath(list(argv))
    if code != 0:
        sys.exit(f"flypath {' '.join(argv)}: exit {code}")


def hover(page: Any, selector: str, fraction: float = 0.5) -> None:
    """Move the mouse onto the point ``fraction`` along the length of the path ``selector``."""
    x, y = page.evaluate("""([sel, f]) => {
        const el = document.querySelector(sel);
        const q = el.getPointAtLength(el.getTotalLength() * f);
        const pt = document.getElementById('map').createSVGPoint();
        pt.x = q.x; pt.y = q.y;
        const s = pt.matrixTransform(el.getScreenCTM());
        return [s.x, s.y]; }""", [selector, fraction])
    page.mouse.move(x, y, steps=4)


def shoot(browser: Any, html: Path, png: Path, act: Any) -> str:
    page = browser.new_page(viewport=VIEWPORT)
    errors: list[str] = []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(html.resolve().as_uri())
    act(page)
    page.screenshot(path=str(png))
    readout = page.inner_text("#readout") + "\n" + page.inner_text("#pointer")
    page.close()
    if errors:
        sys.exit(f"{html}: errors in the page: {errors}")
    return readout


def popup_page(work: Path) -> Path:
    run("plan", "popup", "--seed", "0", "--out", str(work / "route.json"), "--no-plot")
    run("fly", "popup", "--seed", "0", "--out", str(work / "flight.json"), "--no-plot")
    out = work / "popup.html"
    run("view", "popup", f"planned={work / 'route.json'}", f"flown={work / 'flight.json'}",
        "--html", str(out))
    return out


def city_page(work: Path) -> Path:
    city = work / "city.json"
    run("generate", "city", "--size", "1000", "--seed", "0", "--out", str(city))
    data = json.loads(city.read_text(encoding="utf-8"))
    data["geo"] = {"origin": ORIGIN}
    city.write_text(json.dumps(data), encoding="utf-8")
    run("plan", str(city), "--out", str(work / "d1.json"), "--no-plot")
    # the second drone flies between the other two corners' crossings: the same city with
    # another start and goal (the plan command takes them from the scene)
    other = work / "city-b.json"
    data.update(start=[data["goal"][0], data["start"][1]], goal=[data["start"][0],
                                                                 data["goal"][1]])
    other.write_text(json.dumps(data), encoding="utf-8")
    run("plan", str(other), "--out", str(work / "d2.json"), "--no-plot")
    out = work / "city.html"
    run("view", str(city), f"d1={work / 'd1.json'}", f"d2={work / 'd2.json'}", "--html",
        str(out))
    return out


def zoom_on_d2(page: Any) -> None:
    hover(page, 'g.route[data-r="1"] .seg[data-s="4"]')
    page.mouse.wheel(0, -250)
    page.mouse.wheel(0, -250)
    hover(page, 'g.route[data-r="1"] .seg[data-s="4"]')


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="docs/results/figures", help="folder of the PNG files")
    args = ap.parse_args()
    from playwright.sync_api import sync_playwright

    exe = shutil.which("chromium")
    if exe is None:
        sys.exit("no chromium on PATH (apt-get install chromium)")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp, sync_playwright() as p:
        work = Path(tmp)
        pages = [(popup_page(work), out / "map-page.png",
                  lambda page: hover(page, 'g.route.flight .seg[data-s="4"]')),
                 (city_page(work), out / "map-page-city.png", zoom_on_d2)]
        browser = p.chromium.launch(executable_path=exe, args=["--no-sandbox", "--disable-gpu"])
        for html, png, act in pages:
            text = shoot(browser, html, png, act)
            print(f"wrote {png}:\n  " + text.replace("\n", "\n  "))
        browser.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
