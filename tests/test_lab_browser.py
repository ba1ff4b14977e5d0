"""JupyterLab as a person uses it: a real Chromium opens the notebooks from the file browser.

The lab server is the one ``nox -s lab`` starts (the session's environment, its
``pendulum-dqn`` kernel and its settings), on a copy of ``notebooks/`` so that saving
touches no tracked file. Debian's ``chromium`` is driven by Playwright; Playwright's own
browser download is not used. Skipped, saying why, where either is missing.
"""

from __future__ import annotations

import json
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
OVERRIDES = Path(sys.prefix, "share", "jupyter", "lab", "settings", "overrides.json")
KERNEL = "pendulum-dqn"

playwright_api = pytest.importorskip("playwright.sync_api", reason="Playwright for Python is not installed")
pytestmark = [pytest.mark.integration, pytest.mark.skipif(
    CHROMIUM is None, reason="no Chromium on this machine (Debian: apt-get install chromium)")]


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


@pytest.fixture
def lab(tmp_path):
    """A JupyterLab server on 127.0.0.1 over a copy of the notebooks; ended by process id."""
    assert OVERRIDES.exists(), f"{OVERRIDES} is missing: `nox -s tests` writes JupyterLab's settings there"
    folder = tmp_path / "notebooks"
    folder.mkdir()
    for source in (ROOT / "notebooks").glob("*.py"):
        shutil.copy(source, folder)
    shutil.copy(ROOT / "jupytext.toml", tmp_path)  # the pairing, found by walking up from the notebooks
    port, token = free_port(), secrets.token_hex(16)
    command = [sys.executable, "-m", "jupyterlab", "--no-browser", f"--ServerApp.port={port}",
               "--ServerApp.ip=127.0.0.1", f"--IdentityProvider.token={token}", "--ServerApp.port_retries=0",
               f"--ServerApp.root_dir={folder}", "--LabApp.news_url=", "--LabApp.check_for_updates_class="
               "jupyterlab.NeverCheckForUpdate"]
    if hasattr(os, "geteuid") and os.geteuid() == 0:
        command.append("--allow-root")
    log = open(tmp_path / "lab.log", "w")
    server = subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    url = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 60
        while True:
            try:
                urllib.request.urlopen(f"{url}/api/status?token={token}", timeout=2)
                break
            except OSError:
                if server.poll() is not None or time.monotonic() > deadline:
                    raise RuntimeError(f"JupyterLab did not start: {(tmp_path / 'lab.log').read_text()[-2000:]}") \
                        from None
                time.sleep(0.5)
        yield {"url": f"{url}/lab?token={token}", "folder": folder}
    finally:
        os.killpg(server.pid, signal.SIGTERM)
        try:
            server.wait(timeout=20)
        except subprocess.TimeoutExpired:
            os.killpg(server.pid, signal.SIGKILL)
            server.wait()
        log.close()


ALL_CELLS_RAN = """() => {
    const panel = [...document.querySelectorAll('.jp-NotebookPanel')].find(p => !p.classList.contains('lm-mod-hidden'));
    const cells = [...panel.querySelectorAll('.jp-CodeCell')];
    const ran = cell => {
        const prompt = cell.querySelector('.jp-InputPrompt').textContent.trim();
        return /^\\[\\d+\\]:$/.test(prompt) || (prompt === '' && !cell.classList.contains('jp-mod-noOutputs'));
    };
    return cells.length > 0 && cells.every(ran);
}"""
"""In the notebook on show, every code cell has an execution count: none pending ([*]) or unrun ([ ]). A cell whose
input is collapsed (an exercise's answers) shows no prompt, so it counts as run once it has output."""


def open_by_double_click(page, name: str):
    """Double-click ``name`` in the file browser; return the notebook panel it opened as."""
    page.locator(".jp-DirListing-item", has_text=name).first.dblclick()
    panel = page.locator(".jp-NotebookPanel:has(.jp-Notebook):visible").last
    panel.wait_for(timeout=60_000)
    assert page.locator(".lm-TabBar-tab.lm-mod-current", has_text=name).count() >= 1
    assert page.locator(".jp-FileEditor:visible").count() == 0, f"{name} opened in the text editor"
    kernel = panel.locator(".jp-KernelName, .jp-Toolbar-kernelName").first
    kernel.wait_for(timeout=30_000)
    page.wait_for_function("element => element.textContent.includes('pendulum-dqn')", arg=kernel.element_handle(),
                           timeout=60_000)
    return panel


def test_notebooks_open_as_notebooks_with_the_project_kernel_and_run(lab):
    with playwright_api.sync_playwright() as playwright:
        browser = playwright.chromium.launch(
            executable_path=CHROMIUM, headless=True,
            args=["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync"])
        try:
            page = browser.new_page(viewport={"width": 1400, "height": 900})
            page.goto(lab["url"])
            page.locator(".jp-DirListing-item", has_text="01_environment.py").wait_for(timeout=60_000)
            open_by_double_click(page, "02_agent.py")
            panel = open_by_double_click(page, "01_environment.py")
            # run every cell from the Run menu, wait until the kernel is idle with no cell pending
            page.locator(".lm-MenuBar-itemLabel", has_text="Run").first.click()
            page.locator(".lm-Menu-itemLabel", has_text="Run All Cells").first.click()
            page.wait_for_function(ALL_CELLS_RAN, timeout=240_000)
            panel.click()
            page.keyboard.press("Control+s")
            executed = lab["folder"] / "01_environment.ipynb"  # the pair Jupytext writes on save
            deadline = time.monotonic() + 30
            while not executed.exists() and time.monotonic() < deadline:
                time.sleep(0.5)
        finally:
            browser.close()
    notebook = json.loads(executed.read_text())
    assert notebook["metadata"]["kernelspec"]["name"] == KERNEL
    outputs = [o for cell in notebook["cells"] if cell["cell_type"] == "code" for o in cell.get("outputs", [])]
    assert not [o for o in outputs if o["output_type"] == "error"], "a cell raised"
    assert any("image/png" in o.get("data", {}) for o in outputs), "no figure in the outputs"
