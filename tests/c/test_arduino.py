"""The Arduino / PlatformIO packaging: the assembled library's metadata, and both example
sketches built for the ATmega328P (Arduino Uno, the seed's MCU) with avr-gcc and Debian's
Arduino AVR core (arduino-core-avr), as the Arduino IDE builds them.

Skips when avr-gcc or the core is missing; fails instead under RUMBO_REQUIRE_TOOLCHAINS=1
(CI sets it after tools/install_toolchains.sh)."""

from __future__ import annotations

import importlib.util
import json
import os
import pathlib
import re
import shutil
import subprocess

import pytest

from support.c_support import STRICT_WARNINGS

ROOT = pathlib.Path(__file__).resolve().parents[2]
CORE = pathlib.Path("/usr/share/arduino/hardware/arduino/avr")
MCU_FLAGS = [
    "-mmcu=atmega328p",
    "-DF_CPU=16000000L",
    "-DARDUINO=10807",
    "-DARDUINO_AVR_UNO",
    "-DARDUINO_ARCH_AVR",
    "-Os",
    "-ffunction-sections",
    "-fdata-sections",
]
# The IDE's flags for the core (platform.txt: warnings off, -fpermissive), without -flto.
# Debian's gcc-avr 5.4 defines no DECIMAL_DIG in C++, which WString.cpp of core 1.8.7 uses:
# 9 is its value for avr-gcc's 32-bit double.
CORE_CXX = ["-w", "-std=gnu++11", "-fpermissive", "-fno-exceptions", "-fno-threadsafe-statics", "-DDECIMAL_DIG=9"]
UNO_FLASH = 32256  # 32 KB less the 512-byte Optiboot boot loader
UNO_RAM = 2048
SKETCHES = ["RumboHeading", "RumboRecord"]


def _require(condition: bool, reason: str) -> None:
    if condition:
        return
    if os.environ.get("RUMBO_REQUIRE_TOOLCHAINS") == "1":
        pytest.fail(reason + " (RUMBO_REQUIRE_TOOLCHAINS=1)")
    pytest.skip(reason)


def _assemble(directory: pathlib.Path) -> pathlib.Path:
    spec = importlib.util.spec_from_file_location("assemble", ROOT / "c" / "arduino" / "assemble.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.assemble(directory)


def _run(command: list[str]) -> str:
    completed = subprocess.run(command, capture_output=True, text=True)
    assert completed.returncode == 0, f"{' '.join(command)}\n{completed.stdout}{completed.stderr}"
    return completed.stdout + completed.stderr


@pytest.fixture(scope="module")
def library(tmp_path_factory) -> pathlib.Path:
    return _assemble(tmp_path_factory.mktemp("arduino"))


def test_metadata_agree(library):
    properties = dict(
        line.split("=", 1) for line in (library / "library.properties").read_text().splitlines() if "=" in line
    )
    manifest = json.loads((library / "library.json").read_text())
    version = re.search(r'__version__ = "([^"]+)"', (ROOT / "src" / "rumbo" / "__init__.py").read_text()).group(1)
    assert properties["name"] == manifest["name"] == "Rumbo"
    assert properties["version"] == manifest["version"] == version
    assert properties["includes"] == "Rumbo.h" and (library / "src" / "Rumbo.h").exists()
    for key in ("author", "maintainer", "sentence", "paragraph", "category", "architectures"):
        assert properties[key], key
    assert sorted(p.name for p in (library / "src").iterdir()) == sorted(
        p.name for p in (ROOT / "c" / "Rumbo").iterdir()
    )
    for example in manifest["examples"]:
        for name in example["files"]:
            assert (library / example["base"] / name).exists()
    assert sorted(example["name"] for example in manifest["examples"]) == SKETCHES


@pytest.fixture(scope="module")
def core(tmp_path_factory) -> list[pathlib.Path]:
    """The Arduino core and the Wire library compiled for the Uno (as the IDE does)."""
    _require(
        shutil.which("avr-gcc") is not None and shutil.which("avr-g++") is not None,
        "avr-gcc is not installed (tools/install_toolchains.sh)",
    )
    _require(
        (CORE / "cores" / "arduino" / "Arduino.h").exists(),
        f"the Arduino AVR core is not at {CORE} (Debian: arduino-core-avr)",
    )
    directory = tmp_path_factory.mktemp("core")
    wire = CORE / "libraries" / "Wire" / "src"
    includes = [
        "-I",
        str(CORE / "cores" / "arduino"),
        "-I",
        str(CORE / "variants" / "standard"),
        "-I",
        str(wire),
        "-I",
        str(wire / "utility"),
    ]
    sources = sorted((CORE / "cores" / "arduino").glob("*.c*")) + sorted((CORE / "cores" / "arduino").glob("*.S"))
    sources += [wire / "Wire.cpp", wire / "utility" / "twi.c"]
    objects = []
    for index, source in enumerate(sources):
        obj = directory / f"{index}-{source.stem}.o"
        if source.suffix == ".cpp":
            command = ["avr-g++", *MCU_FLAGS, *CORE_CXX, *includes]
        else:
            command = (
                ["avr-gcc", *MCU_FLAGS, "-w", "-x", "assembler-with-cpp"]
                if source.suffix == ".S"
                else ["avr-gcc", *MCU_FLAGS, "-w", "-std=gnu11"]
            )
            command += includes
        _run([*command, "-c", str(source), "-o", str(obj)])
        objects.append(obj)
    return objects


@pytest.mark.parametrize("sketch", SKETCHES)
def test_example_builds_for_the_atmega328p(library, core, sketch, tmp_path):
    includes = [
        "-I",
        str(CORE / "cores" / "arduino"),
        "-I",
        str(CORE / "variants" / "standard"),
        "-I",
        str(CORE / "libraries" / "Wire" / "src"),
        "-I",
        str(library / "src"),
    ]
    objects = list(core)
    for source in sorted((library / "src").glob("*.c")):  # the library as C99 with every strict warning an error
        obj = tmp_path / f"{source.stem}.o"
        _run(["avr-gcc", *MCU_FLAGS, *STRICT_WARNINGS, "-I", str(library / "src"), "-c", str(source), "-o", str(obj)])
        objects.append(obj)
    folder = library / "examples" / sketch
    program = (
        tmp_path / "sketch.cpp"
    )  # the IDE's sketch preprocessing: Arduino.h first (the sketches need no prototypes)
    program.write_text(f'#include <Arduino.h>\n#line 1 "{sketch}.ino"\n' + (folder / f"{sketch}.ino").read_text())
    obj = tmp_path / "sketch.o"
    _run(
        [
            "avr-g++",
            *MCU_FLAGS,
            "-std=gnu++11",
            "-fno-exceptions",
            "-fno-threadsafe-statics",
            "-Wall",
            "-Wextra",
            "-Werror",
            *includes,
            "-I",
            str(folder),
            "-c",
            str(program),
            "-o",
            str(obj),
        ]
    )
    elf = tmp_path / f"{sketch}.elf"
    _run(
        ["avr-gcc", "-mmcu=atmega328p", "-Os", "-Wl,--gc-sections", "-o", str(elf), str(obj), *map(str, objects), "-lm"]
    )
    sizes = {
        m.group(1): int(m.group(2))
        for m in re.finditer(r"^(\.\w+)\s+(\d+)", _run(["avr-size", "-A", str(elf)]), re.MULTILINE)
    }
    flash = sizes[".text"] + sizes.get(".data", 0)
    ram = sizes.get(".data", 0) + sizes.get(".bss", 0)
    assert flash <= UNO_FLASH, f"{sketch}: {flash} bytes of flash"
    assert ram <= UNO_RAM - 512, f"{sketch}: {ram} bytes of static RAM leave less than 512 bytes of stack"
