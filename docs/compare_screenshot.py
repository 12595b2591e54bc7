"""The screenshot of the MLflow compare view in the README, made from the committed records.

    python docs/compare_screenshot.py [--out docs/mlflow_compare.png]

Needs Debian's chromium (``apt-get install chromium``) and ``pip install '.[docs]'``
(Playwright, driving that browser). Imports the records into a temporary store
(``amend.cli.mlflow_import``), starts ``mlflow ui`` on 127.0.0.1, opens the compare view of
the α sweep on univ, selects ``expert.alpha`` against Top 1/3/5 % and All minFDE in the
parallel coordinates plot, and saves the page. The server is stopped at the end.
"""

from __future__ import annotations

import argparse
import json
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from mlflow.tracking import MlflowClient
from playwright.sync_api import sync_playwright

from amend.cli.mlflow_import import import_all

STUDY = "amend: sweep alpha-univ"
METRICS = ("top1.fde", "top3.fde", "top5.fde", "all.fde")
SELECT = ".du-bois-light-select"  # the class of the MLflow UI's select boxes


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def wait_for(port: int, seconds: float = 60) -> None:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        with socket.socket() as probe:
            if probe.connect_ex(("127.0.0.1", port)) == 0:
                return
        time.sleep(0.5)
    raise TimeoutError(f"mlflow ui did not listen on 127.0.0.1:{port} within {seconds} s")


def screenshot(url: str, out: Path) -> None:
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path="/usr/bin/chromium")
        page = browser.new_page(viewport={"width": 1500, "height": 900})
        page.goto(url)
        page.get_by_text("Parallel Coordinates Plot").wait_for()
        metrics = page.locator(SELECT).nth(1)  # the Metrics select, after Parameters
        metrics.click()
        for metric in METRICS:
            page.keyboard.type(metric)
            page.locator(f"{SELECT}-item-option[title='{metric}']").click()  # clears the search
        page.keyboard.press("Escape")
        default = metrics.locator(f"{SELECT}-selection-item", has_text="all.ade").first
        default.locator(f"{SELECT}-selection-item-remove").click()
        page.wait_for_timeout(2000)
        # the compare view and its plot, without the assistant panel on the right
        page.screenshot(path=str(out), clip={"x": 0, "y": 0, "width": 1110, "height": 720})
        browser.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=Path("docs/mlflow_compare.png"))
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as scratch:
        uri = f"sqlite:///{Path(scratch) / 'mlflow.db'}"
        import_all(uri, Path.cwd())
        client = MlflowClient(tracking_uri=uri)
        experiment = client.get_experiment_by_name(STUDY)
        runs = [run.info.run_id for run in client.search_runs([experiment.experiment_id])]
        port = free_port()
        server = subprocess.Popen(
            [sys.executable, "-m", "mlflow", "ui", "--backend-store-uri", uri,
             "--host", "127.0.0.1", "--port", str(port)],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )  # fmt: skip
        try:
            wait_for(port)
            query = f"runs={json.dumps(runs)}&experiments={json.dumps([experiment.experiment_id])}"
            screenshot(f"http://127.0.0.1:{port}/#/compare-runs?{query}", args.out)
        finally:
            server.terminate()
            server.wait(timeout=30)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
