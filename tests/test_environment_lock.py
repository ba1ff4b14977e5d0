"""environment.lock: every package pinned, the required ones present, no CUDA build."""

import re
from pathlib import Path

LOCK = Path(__file__).resolve().parent.parent / "environment.lock"
REQUIRED = {"jupyterlab", "jupytext", "papermill", "ipykernel", "nox", "torch", "numpy", "scipy", "matplotlib",
            "gymnasium", "tqdm", "pytest", "ruff"}


def pins() -> dict[str, str]:
    lines = [line.strip() for line in LOCK.read_text().splitlines() if line.strip() and not line.startswith(" ")
             and not line.startswith("#")]
    assert all("==" in line for line in lines), [line for line in lines if "==" not in line]
    return dict(line.split("==", 1) for line in lines)


def test_every_package_pinned_and_required_ones_present():
    locked = pins()
    assert REQUIRED <= set(locked), REQUIRED - set(locked)
    assert locked["torch"].startswith("2.13.0")


def test_no_cuda_packages():
    cuda = [name for name in pins() if re.match(r"(nvidia-|triton|cuda)", name)]
    assert not cuda, cuda
