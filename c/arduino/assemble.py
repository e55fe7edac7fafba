"""Assemble the Arduino / PlatformIO library: ``Rumbo/`` with ``library.properties``,
``library.json``, ``src/`` (a copy of ``c/Rumbo``, the one source) and ``examples/``.

Usage: ``python3 c/arduino/assemble.py [OUTPUT_DIR]`` (default ``build/arduino``); writes
``OUTPUT_DIR/Rumbo/`` and ``OUTPUT_DIR/Rumbo.zip`` (Arduino IDE: Sketch → Include Library →
Add .ZIP Library; PlatformIO: ``lib_deps = file://.../Rumbo.zip``).
"""

from __future__ import annotations

import pathlib
import shutil
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]
PACKAGING = ROOT / "c" / "arduino"


def assemble(output: pathlib.Path) -> pathlib.Path:
    """Writes output/Rumbo (replacing it) and output/Rumbo.zip; returns the library folder."""
    library = output / "Rumbo"
    if library.exists():
        shutil.rmtree(library)
    (library / "src").mkdir(parents=True)
    for name in ("library.properties", "library.json"):
        shutil.copyfile(PACKAGING / name, library / name)
    for source in sorted((ROOT / "c" / "Rumbo").iterdir()):
        if source.suffix in (".c", ".h"):
            shutil.copyfile(source, library / "src" / source.name)
    shutil.copytree(PACKAGING / "examples", library / "examples")
    shutil.copyfile(ROOT / "LICENSE", library / "LICENSE")
    shutil.make_archive(str(output / "Rumbo"), "zip", root_dir=output, base_dir="Rumbo")
    return library


if __name__ == "__main__":
    print(assemble(pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "build" / "arduino"))
