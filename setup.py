"""Maps the repository's top-level folders into the single ``trunklab`` import namespace.

``datagen/``, ``sweeps/``, ``surrogates/`` and ``datasets/`` stay where the design card puts
them and install as ``trunklab.datagen``, ``trunklab.sweeps``, ``trunklab.surrogates`` and
``trunklab.datasets``; ``trunklab/`` holds the public face. Nothing else is installed at the
top level. The metadata lives in ``pyproject.toml``; only the package map is computed here,
because ``pyproject.toml`` cannot list sub-packages under a mapped folder by itself.
"""

from setuptools import find_packages, setup

FOLDERS = {
    "trunklab": "trunklab",
    "trunklab.datagen": "datagen",
    "trunklab.sweeps": "sweeps",
    "trunklab.surrogates": "surrogates",
    "trunklab.datasets": "datasets",
}

packages: list[str] = []
for package, folder in FOLDERS.items():
    packages.append(package)
    packages.extend(f"{package}.{sub}" for sub in find_packages(folder))

setup(packages=packages, package_dir=FOLDERS)
