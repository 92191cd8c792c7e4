"""Shipped data: ``experimental/`` holds the human paper's Tables 1 and 2 as printed, with a
card (``experimental/README.md``) giving the source of every number. Installed as
``trunklab.datasets``; generated databases written here are not part of the package.
"""

from pathlib import Path

EXPERIMENTAL_DIR = Path(__file__).resolve().parent / "experimental"
