"""Build the C library for microcontrollers, run the shared test vectors on each, and report.

``make firmware`` runs this script (Python's standard library only; the in-the-loop check runs
in the venv). For each target it
builds the library with ``-std=c99 -Os`` and the strict warnings as errors, links a test
runner (``c/firmware/RumboFirmwareTests.c`` with the checks of ``c/tests/RumboVectorChecks.c``),
streams ``vectors/*.json`` to it as binary records (simavr's UART on AVR, semihosting on
ARM: the targets parse no JSON) and reads its results; it links sizing images (nothing,
apply + heading, the whole library) for flash and RAM, adds up ``-fstack-usage`` frames
along the deepest call chain, and writes ``build/firmware/report.json``.

On the ATmega328P it also runs the firmware in the loop: ``c/firmware/loop/RumboInTheLoop.ino``,
built with the Debian Arduino AVR core, reads a recorded sweep compiled into flash, prints the
Mongoose firmware's lines on the simulated UART and calibrates itself; ``c/firmware/loop_check.py``
(run with the repository's ``.venv``, which has rumbo) reads the capture with rumbo's mongoose
reader, runs ``rumbo fit`` on it and compares the board's calibration.

Counters: simavr's cycle counter on AVR (exact cycles). qemu models no cycle counter on
Cortex-M; run with ``-icount``, every instruction advances the virtual clock by a fixed
time, which SysTick counts, so the ARM numbers are instructions executed, not cycles.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import re
import shutil
import struct
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]
C_DIR = ROOT / "c"
FIRMWARE = C_DIR / "firmware"
LIBRARY = sorted((C_DIR / "Rumbo").glob("*.c"))
ONLINE_PARTS = (
    "RumboOnlineCalibrator",
    "RumboMoments",
    "RumboEllipsoid",
    "RumboAls",
    "RumboQuadric",
    "RumboLinearAlgebra",
    "RumboCoverage",
)
# The strict warnings of c/strict-warnings.txt (one flag a line), which CMake and the tests read too.
WARNINGS = [
    "-std=c99",
    *(line.strip() for line in (C_DIR / "strict-warnings.txt").read_text().splitlines() if line.startswith("-")),
]
KINDS = ("apply", "heading", "triad", "coverage", "online")
TIMED = (
    "RumboCalibrationApply",
    "RumboHeadingTiltCompensated",
    "RumboAttitudeTriad",
    "RumboOnlineCalibratorAddSample",
    "RumboOnlineCalibratorSolve",
)

AVR_GCC = ["avr-gcc"]
ARM_GCC = ["arm-none-eabi-gcc"]
ARM_LINK = ["-nostartfiles", "--specs=nano.specs", "--specs=nosys.specs", "-Wl,--gc-sections"]

# Each target: its compiler flags, the simulator that runs it, and which vectors it runs.
TARGETS = {
    "atmega328p": {
        "family": "avr",
        "mcu": "atmega328p",
        "frequency": 16_000_000,
        "flash": 32 * 1024,
        "ram": 2 * 1024,
        "flags": ["-mmcu=atmega328p"],
        "kinds": KINDS,
        "images": (("apply", "heading", "triad", "coverage"), ("online",)),
        "description": "ATmega328P, 8-bit AVR at 16 MHz, 32 KB flash, 2 KB RAM (the seed's Mongoose board); avr-gcc, avr-libc",
        "counter": "cycles (simavr's cycle counter)",
    },
    "atmega2560": {
        "family": "avr",
        "mcu": "atmega2560",
        "frequency": 16_000_000,
        "flash": 256 * 1024,
        "ram": 8 * 1024,
        "flags": ["-mmcu=atmega2560"],
        "kinds": ("online",),
        "description": "ATmega2560, the same 8-bit AVR core and avr-libc with 256 KB flash and 8 KB RAM (3-byte "
        "return addresses): the online calibrator's vectors on a larger AVR too",
        "counter": "cycles (simavr's cycle counter)",
    },
    "cortex-m4f": {
        "family": "arm",
        "machine": "mps2-an386",
        "linker_script": "mps2-an386.ld",
        "icount_shift": 7,
        "tick": (5, 16),  # 25 MHz SysTick (40 ns) over 2^7 ns per instruction
        "flags": ["-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16"],
        "kinds": KINDS,
        "description": "Cortex-M4F, hard float (STM32F4-class), qemu-system-arm -M mps2-an386",
        "counter": "instructions (qemu -icount, counted by SysTick; qemu models no cycle counter)",
    },
    "cortex-m0plus": {
        "family": "arm",
        "machine": "microbit",
        "linker_script": "microbit.ld",
        "icount_shift": 8,
        "tick": (125, 512),  # 16 MHz SysTick (62.5 ns) over 2^8 ns per instruction
        "flags": ["-mcpu=cortex-m0plus", "-mthumb", "-mfloat-abi=soft"],
        "kinds": KINDS,
        "description": "Cortex-M0+, no FPU (RP2040-class), soft float; built for the M0+ and run on qemu's Cortex-M0 "
        "(-M microbit, the same ARMv6-M instruction set)",
        "counter": "instructions (qemu -icount, counted by SysTick; qemu models no cycle counter)",
    },
}

# The budgets (issue 20): (target, what, limit, unit).
AVR_CYCLES_PER_MILLISECOND = 16_000


def run(command: list[str], **kwargs) -> subprocess.CompletedProcess:
    completed = subprocess.run(command, capture_output=True, text=True, **kwargs)
    if completed.returncode != 0 and not kwargs.get("check_later"):
        raise SystemExit(
            f"firmware: command failed ({completed.returncode}): {' '.join(map(str, command))}\n"
            f"{completed.stdout[-3000:]}{completed.stderr[-3000:]}"
        )
    return completed


# --------------------------------------------------------------------------- the vector stream
def result_codes() -> dict[str, int]:
    """RumboResult's names (without the prefix) and values, read from RumboResult.h."""
    text = (C_DIR / "Rumbo" / "RumboResult.h").read_text(encoding="utf-8")
    body = text[text.index("typedef enum {") : text.index("} RumboResult;")]
    return {name: index for index, name in enumerate(re.findall(r"RumboResult(\w+)", body))}


def _floats(values) -> bytes:
    flat = []

    def walk(value):
        if isinstance(value, list):
            for item in value:
                walk(item)
        else:
            flat.append(float(value) if value is not None else float("nan"))  # "nan", "inf" strings convert too

    walk(values)
    return struct.pack(f"<{len(flat)}f", *flat)


def _name(text: str) -> bytes:
    data = text.encode("utf-8")[:63]
    return bytes([len(data)]) + data


def vector_stream(kinds: tuple[str, ...]) -> bytes:
    """The binary records of RumboFirmwareTests.c for the vector files of these kinds."""
    documents = {
        name: json.loads((ROOT / "vectors" / f"{name}.json").read_text(encoding="utf-8"))
        for name in ("apply", "heading", "triad", "coverage", "online")
    }
    codes = result_codes()
    online = documents["online"]["tolerance"]
    out = bytearray(b"T")
    out += _floats(
        [
            documents["apply"]["tolerance"]["relative"],
            documents["heading"]["tolerance"]["degrees"],
            documents["triad"]["tolerance"]["absolute"],
            online["offset_relative_to_field"],
            online["matrix_relative"],
        ]
    )
    out += struct.pack("<i", online["coverage_cells"])
    zero3, zero9 = [0.0] * 3, [[0.0] * 3] * 3
    for case in documents["apply"]["cases"] if "apply" in kinds else []:
        out += b"A" + _name(case["name"]) + _floats([case["hard_iron_offset"], case["soft_iron_matrix"], case["raw"]])
        out += bytes([codes[case["result"]]]) + _floats(case["calibrated"] or zero3)
    for case in documents["heading"]["cases"] if "heading" in kinds else []:
        out += (
            b"H" + _name(case["name"]) + _floats([case["accelerometer"], case["magnetometer"], case["declination_deg"]])
        )
        out += bytes([codes[case["result"]]]) + _floats([case["heading_deg"] or 0.0])
    for case in documents["triad"]["cases"] if "triad" in kinds else []:
        out += b"Q" + _name(case["name"]) + _floats([case["accelerometer"], case["magnetometer"]])
        out += bytes([codes[case["result"]]]) + _floats(case["quaternion"] or [0.0] * 4)
    for case in documents["coverage"]["cases"] if "coverage" in kinds else []:
        out += b"C" + _floats(case["direction"]) + struct.pack("<i", case["cell"])
    for case in documents["online"]["cases"] if "online" in kinds else []:
        ok = case["result"] == "Ok"
        out += b"O" + _name(case["name"]) + struct.pack("<i", len(case["samples"]))
        out += _floats([case["field_strength"], case["coverage_centre"]]) + bytes([codes[case["result"]]])
        out += _floats(
            [
                case["hard_iron_offset"] if ok else zero3,
                case["soft_iron_matrix"] if ok else zero9,
                case["field_magnitude"] if ok else 0.0,
            ]
        )
        out += struct.pack("<i", case.get("coverage_cells", 0)) + _floats(case["samples"])
    return bytes(out + b"E")


def vector_counts(kinds: tuple[str, ...]) -> dict[str, int]:
    return {
        kind: len(json.loads((ROOT / "vectors" / f"{kind}.json").read_text(encoding="utf-8"))["cases"])
        for kind in kinds
    }


# --------------------------------------------------------------------------- building
def compiler(target: dict) -> list[str]:
    return AVR_GCC if target["family"] == "avr" else ARM_GCC


def build(
    name: str, target: dict, sources: list[pathlib.Path], directory: pathlib.Path, defines: list[str] = ()
) -> pathlib.Path:
    """Compiles each source (with -fstack-usage) and links the ELF directory/name.elf, libm included."""
    directory.mkdir(parents=True, exist_ok=True)
    flags = [*target["flags"], "-Os", *WARNINGS, "-ffunction-sections", "-fdata-sections", "-fstack-usage", *defines]
    objects = []
    for source in sources:
        obj = directory / f"{source.stem}.o"
        run([*compiler(target), *flags, "-I", str(C_DIR / "Rumbo"), "-c", str(source), "-o", str(obj)])
        objects.append(obj)
    elf = directory / f"{name}.elf"
    if target["family"] == "avr":
        link = [
            *AVR_GCC,
            *target["flags"],
            "-Wl,--gc-sections",
            f"-Wl,-Map={directory / name}.map",
            "-o",
            str(elf),
            *map(str, objects),
            "-lm",
        ]
    else:
        link = [
            *ARM_GCC,
            *target["flags"],
            *ARM_LINK,
            f"-Wl,-Map={directory / name}.map",
            "-L",
            str(FIRMWARE / "arm"),
            "-T",
            str(FIRMWARE / "arm" / target["linker_script"]),
            "-o",
            str(elf),
            *map(str, objects),
            "-lm",
        ]
    run(link)
    return elf


def platform_sources(target: dict) -> list[pathlib.Path]:
    if target["family"] == "avr":
        return [FIRMWARE / "avr" / "RumboPlatformAvr.c"]
    return [FIRMWARE / "arm" / "RumboPlatformArm.c", FIRMWARE / "arm" / "RumboStartupArm.c"]


def startup_sources(target: dict) -> list[pathlib.Path]:
    return [] if target["family"] == "avr" else [FIRMWARE / "arm" / "RumboStartupArm.c"]


def sections(target: dict, elf: pathlib.Path) -> tuple[int, int]:
    """(flash, RAM) bytes of a linked image: code, constants and initial data; data and bss."""
    size = "avr-size" if target["family"] == "avr" else "arm-none-eabi-size"
    text = run([size, "-A", str(elf)]).stdout
    table = {m.group(1): int(m.group(2)) for m in re.finditer(r"^(\.\S+)\s+(\d+)\s+\d+", text, re.MULTILINE)}
    flash = sum(value for key, value in table.items() if key in (".text", ".data", ".rodata", ".ARM.exidx", ".vectors"))
    ram = sum(value for key, value in table.items() if key in (".data", ".bss", ".noinit"))
    return flash, ram


# Calls through a function pointer, which the disassembly does not name: Solve and
# SolveLiGriffiths pass their quadric fit to RumboEllipsoidFit (the fits linked count).
INDIRECT_CALLS = {"RumboEllipsoidFit": ("RumboAlsFitQuadric", "RumboQuadricFitLiGriffiths")}


def stack_depth(target: dict, elf: pathlib.Path, directory: pathlib.Path, roots: list[str]) -> int:
    """The deepest stack of the roots' call trees, in bytes (stack_chain)."""
    return sum(frame for _, frame in stack_chain(target, elf, directory, roots))


def stack_chain(target: dict, elf: pathlib.Path, directory: pathlib.Path, roots: list[str]) -> list[tuple[str, int]]:
    """Deepest call chain of the roots' call trees, each function with its frame: -fstack-usage
    frames along the calls in the disassembly and those of INDIRECT_CALLS (libm's and libgcc's assembly routines have no
    .su entry and count 0; on AVR each call also pushes a 2- or 3-byte return address,
    counted in)."""
    frames: dict[str, int] = {}
    for su in directory.glob("*.su"):
        for line in su.read_text().splitlines():
            location, size, _ = line.split("\t")
            frames[location.rsplit(":", 1)[-1]] = int(size)
    objdump = "avr-objdump" if target["family"] == "avr" else "arm-none-eabi-objdump"
    calls: dict[str, set[str]] = {}
    current = None
    pattern = re.compile(r"\s(?:call|rcall|jmp|rjmp|bl|blx|b|b\.w)\s+[^<]*<([A-Za-z_][\w.]*)>")
    for line in run([objdump, "-d", str(elf)]).stdout.splitlines():
        header = re.match(r"^[0-9a-f]+ <([\w.]+)>:", line)
        if header:
            current = header.group(1)
            calls.setdefault(current, set())
            continue
        match = pattern.search(line)
        if current and match and match.group(1) != current and "+" not in match.group(1):
            calls[current].add(match.group(1))
    for caller, callees in INDIRECT_CALLS.items():
        if caller in calls:
            calls[caller].update(callee for callee in callees if callee in calls)
    address = 3 if target.get("mcu") == "atmega2560" else (2 if target["family"] == "avr" else 0)

    def chain(function: str, seen: frozenset) -> list[tuple[str, int]]:
        if function in seen:
            return []
        below = [chain(callee, seen | {function}) for callee in sorted(calls.get(function, ()))]
        deepest = max(below, key=lambda links: sum(frame for _, frame in links), default=[])
        return [(function, frames.get(function, 0) + address), *deepest]

    return max((chain(root, frozenset()) for root in roots), key=lambda links: sum(frame for _, frame in links))


def size_images(name: str, target: dict, directory: pathlib.Path) -> dict:
    """Flash and RAM above an empty image, and the stack, of apply + heading and of the whole library."""
    empty = build(
        "empty",
        target,
        [FIRMWARE / "RumboSize.c", *startup_sources(target)],
        directory / "size-empty",
        ["-DRUMBO_SIZE_PART=0"],
    )
    base_flash, base_ram = sections(target, empty)
    result = {
        "flash_bytes": {},
        "ram_bytes": {},
        "stack_bytes": {},
        "empty_image": {"flash_bytes": base_flash, "ram_bytes": base_ram},
    }
    parts = {
        "apply_heading": (
            1,
            [C_DIR / "Rumbo" / f"{stem}.c" for stem in ("RumboCalibration", "RumboHeading")],
            ["RumboCalibrationApply", "RumboHeadingTiltCompensated"],
        ),
        "library": (
            2,
            LIBRARY,
            [
                "RumboCalibrationApply",
                "RumboHeadingTiltCompensated",
                "RumboHeadingTrue",
                "RumboAttitudeTriad",
                "RumboOnlineCalibratorInitialise",
                "RumboOnlineCalibratorAddSample",
                "RumboOnlineCalibratorSolve",
                "RumboOnlineCalibratorCoverageFraction",
            ],
        ),
        "online_calibrator": (
            3,
            [C_DIR / "Rumbo" / f"{stem}.c" for stem in ONLINE_PARTS],
            [
                "RumboOnlineCalibratorInitialise",
                "RumboOnlineCalibratorAddSample",
                "RumboOnlineCalibratorSolve",
                "RumboOnlineCalibratorCoverageFraction",
            ],
        ),
    }
    for part, (level, sources, roots) in parts.items():
        image_dir = directory / f"size-{part}"
        elf = build(
            part,
            target,
            [FIRMWARE / "RumboSize.c", *startup_sources(target), *sources],
            image_dir,
            [f"-DRUMBO_SIZE_PART={level}"],
        )
        flash, ram = sections(target, elf)
        result["flash_bytes"][part] = flash - base_flash
        result["ram_bytes"][part] = ram - base_ram
        result["stack_bytes"][part] = stack_depth(target, elf, image_dir, roots)
    nm = "avr-nm" if target["family"] == "avr" else "arm-none-eabi-nm"
    symbols = run([nm, "-S", str(image_dir / "online_calibrator.elf")]).stdout
    result["size_image_variables_bytes"] = sum(  # RumboSize.c's volatile input and output, not the library's
        int(m.group(1), 16)
        for m in re.finditer(r"^[0-9a-f]+ ([0-9a-f]+) [bBdD] (?:input|output)$", symbols, re.MULTILINE)
    )
    solve = stack_chain(target, image_dir / "online_calibrator.elf", image_dir, ["RumboOnlineCalibratorSolve"])
    result["stack_bytes"]["online_calibrator_solve"] = sum(frame for _, frame in solve)
    result["solve_stack_chain"] = [{"function": function, "bytes": frame} for function, frame in solve]
    result["online_module_bytes"] = module_memory(target, image_dir)
    result["online_image_bytes"] = {"flash_bytes": flash, "ram_bytes": ram}
    result["stack_bytes"]["online_calibrator_add_sample"] = stack_depth(
        target, image_dir / "online_calibrator.elf", image_dir, ["RumboOnlineCalibratorAddSample"]
    )
    result["module_flash_bytes"] = module_sizes(target, directory / "size-library")
    return result


def module_memory(target: dict, directory: pathlib.Path) -> dict[str, dict[str, int]]:
    """Flash (.text, .rodata, .progmem, .data's initial values) and RAM (.data, .bss) of each
    object of an image's directory, as linked: the sections --gc-sections kept, read from the
    link map of the image (<name>.map)."""
    sizes: dict[str, dict[str, int]] = {}
    for obj in sorted(directory.glob("*.o")):
        size = "avr-size" if target["family"] == "avr" else "arm-none-eabi-size"
        text = run([size, "-A", str(obj)]).stdout
        table = {m.group(1): int(m.group(2)) for m in re.finditer(r"^(\.\S+)\s+(\d+)", text, re.MULTILINE)}
        kept = linked_sections(directory, obj.name)
        flash = sum(
            v for k, v in table.items() if k in kept and k.startswith((".text", ".rodata", ".progmem", ".data"))
        )
        ram = sum(v for k, v in table.items() if k in kept and k.startswith((".data", ".bss")))
        sizes[obj.stem] = {"flash_bytes": flash, "ram_bytes": ram}
    return sizes


def linked_sections(directory: pathlib.Path, object_name: str) -> set[str]:
    """The input sections of one object that the link kept (from the image's link map)."""
    kept = set()
    for map_file in directory.glob("*.map"):
        text = map_file.read_text(encoding="utf-8", errors="replace")
        text = text[text.find("Linker script and memory map") :]
        for m in re.finditer(
            r"^ (\.[\w.]+)\s*\n?\s+0x[0-9a-f]+\s+0x([0-9a-f]+)\s+\S*" + re.escape(object_name) + r"$",
            text,
            re.MULTILINE,
        ):
            if int(m.group(2), 16):
                kept.add(m.group(1))
    return kept


def module_sizes(target: dict, directory: pathlib.Path) -> dict[str, int]:
    """.text + .rodata + .data of each library object (before linking, without libm)."""
    size = "avr-size" if target["family"] == "avr" else "arm-none-eabi-size"
    sizes = {}
    for source in LIBRARY:
        text = run([size, "-A", str(directory / f"{source.stem}.o")]).stdout
        sizes[source.stem] = sum(
            int(m.group(2)) for m in re.finditer(r"^(\.(?:text|rodata|data)\S*)\s+(\d+)", text, re.MULTILINE)
        )
    return sizes


# --------------------------------------------------------------------------- running
def simulate(name: str, target: dict, elf: pathlib.Path, stream: pathlib.Path, harness: pathlib.Path | None) -> str:
    if target["family"] == "avr":
        command = [str(harness), target["mcu"], str(target["frequency"]), str(elf), str(stream)]
        completed = subprocess.run(command, capture_output=True, text=True, timeout=1800)
    else:
        shutil.copyfile(stream, elf.parent / "RumboVectors.bin")
        command = [
            "qemu-system-arm",
            "-M",
            target["machine"],
            "-nographic",
            "-monitor",
            "none",
            "-serial",
            "none",
            "-semihosting-config",
            "enable=on,target=native",
            "-icount",
            f"shift={target['icount_shift']}",
            "-kernel",
            str(elf),
        ]
        completed = subprocess.run(command, capture_output=True, text=True, timeout=1800, cwd=elf.parent)
    text = completed.stdout + completed.stderr  # qemu writes semihosting output to stderr
    if "RUMBO DONE" not in text:
        raise SystemExit(f"firmware: {name} did not finish (exit {completed.returncode}):\n{text[-3000:]}")
    return text


def parse(output: str) -> dict:
    parsed = {"failures": [], "vectors": {}, "worst": {}, "timing": {}}
    for line in output.splitlines():
        words = line.split()
        if line.startswith("RUMBO FAIL "):
            parsed["failures"].append(line[len("RUMBO FAIL ") :])
        elif line.startswith("RUMBO VECTORS "):
            parsed["vectors"][words[2]] = [int(words[3]), int(words[4])]
        elif line.startswith("RUMBO WORST "):
            parsed["worst"][words[2]] = int(words[3]) / 1e6
        elif line.startswith("RUMBO TIMING "):
            calls, total, longest = map(int, words[3:6])
            if calls:
                parsed["timing"][words[2]] = {"mean": round(total / calls, 1), "max": longest, "calls": calls}
        elif line.startswith("RUMBO DONE "):
            parsed["checks"], parsed["failed_checks"] = int(words[2]), int(words[3])
    return parsed


def merge(parts: list[dict]) -> dict:
    """The results of a target's images as one: vectors and checks added, largest errors."""
    merged = {"failures": [], "vectors": {}, "worst": {}, "timing": {}, "checks": 0, "failed_checks": 0}
    for part in parts:
        merged["failures"] += part["failures"]
        for kind, (passed, total) in part["vectors"].items():
            before = merged["vectors"].get(kind, [0, 0])
            merged["vectors"][kind] = [before[0] + passed, before[1] + total]
        for error, value in part["worst"].items():
            merged["worst"][error] = max(merged["worst"].get(error, 0.0), value)
        merged["timing"].update(part["timing"])
        merged["checks"] += part.get("checks", 0)
        merged["failed_checks"] += part.get("failed_checks", 0)
    return merged


def simavr_harness(directory: pathlib.Path) -> pathlib.Path:
    """Builds c/firmware/avr/RumboSimavr.c against libsimavr (pkg-config simavr)."""
    directory.mkdir(parents=True, exist_ok=True)
    harness = directory / "RumboSimavr"
    flags = run(["pkg-config", "--cflags", "--libs", "simavr"]).stdout.split()
    run(
        [
            "cc",
            "-std=c99",
            "-O2",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-o",
            str(harness),
            str(FIRMWARE / "avr" / "RumboSimavr.c"),
            *flags,
        ]
    )
    return harness


# --------------------------------------------------------------------------- firmware in the loop
ARDUINO_CORE = pathlib.Path("/usr/share/arduino/hardware/arduino/avr")
# The Arduino IDE's flags for an Uno (the seed's ATmega328P at 16 MHz), as tests/c/test_arduino.py builds the examples.
ARDUINO_FLAGS = [
    "-mmcu=atmega328p",
    "-DF_CPU=16000000L",
    "-DARDUINO=10807",
    "-DARDUINO_AVR_UNO",
    "-DARDUINO_ARCH_AVR",
    "-Os",
    "-ffunction-sections",
    "-fdata-sections",
]
ARDUINO_CORE_CXX = [
    "-w",
    "-std=gnu++11",
    "-fpermissive",
    "-fno-exceptions",
    "-fno-threadsafe-statics",
    "-DDECIMAL_DIG=9",
]
UNO_FLASH = 32 * 1024 - 512  # less the Optiboot boot loader
LOOP_RECORDING = ROOT / "src" / "rumbo" / "data" / "montevideo_sweep.csv"
LOOP_EVERY = 16  # every 16th sample of the 3000 of the recording: 188 samples, 3.8 s at 50 Hz, 2.2 KB of flash
ACCELEROMETER_COUNTS_PER_G = 256  # ADXL345 at full resolution, the Mongoose firmware's GRAVITY


def loop_samples_header(path: pathlib.Path) -> int:
    """RumboLoopSamples.h: the recording's magnetometer counts and accelerometer (as ADXL345
    counts) of every LOOP_EVERY-th sample, as an int16 table in flash. Returns the count."""
    lines = LOOP_RECORDING.read_text(encoding="utf-8").splitlines()
    header = lines[0].split(",")
    columns = [header.index(name) for name in ("mx", "my", "mz", "ax", "ay", "az")]
    rows = []
    for line in lines[1:][::LOOP_EVERY]:
        fields = line.split(",")
        values = [float(fields[index]) for index in columns]
        rows.append(
            [round(values[0]), round(values[1]), round(values[2])]
            + [round(v * ACCELEROMETER_COUNTS_PER_G) for v in values[3:]]
        )
    body = ",\n".join("    {" + ", ".join(str(value) for value in row) + "}" for row in rows)
    path.write_text(
        "/* Written by c/firmware/firmware.py from src/rumbo/data/montevideo_sweep.csv (every "
        f"{LOOP_EVERY}th sample): mx, my, mz (HMC5883L counts), ax, ay, az (ADXL345 counts, "
        f"{ACCELEROMETER_COUNTS_PER_G} per g). */\n"
        "#include <stdint.h>\n#if defined(__AVR__)\n#include <avr/pgmspace.h>\n#else\n#define PROGMEM\n#endif\n"
        f"#define RUMBO_LOOP_SAMPLES ({len(rows)}u)\n"
        f"static const int16_t rumboLoopSamples[RUMBO_LOOP_SAMPLES][6] PROGMEM = {{\n{body}\n}};\n",
        encoding="utf-8",
    )
    return len(rows)


def build_loop_sketch(directory: pathlib.Path) -> tuple[pathlib.Path, int]:
    """The in-the-loop sketch built as the Arduino IDE builds an Uno sketch: the Debian
    Arduino AVR core (warnings off, as its platform.txt), the library as C99 with every
    strict warning an error, the sketch with -Wall -Wextra -Werror."""
    directory.mkdir(parents=True, exist_ok=True)
    samples = loop_samples_header(directory / "RumboLoopSamples.h")
    core = ARDUINO_CORE / "cores" / "arduino"
    includes = ["-I", str(core), "-I", str(ARDUINO_CORE / "variants" / "standard")]
    objects = []
    for index, source in enumerate(sorted(core.glob("*.c*")) + sorted(core.glob("*.S"))):
        obj = directory / f"core-{index}-{source.stem}.o"
        if source.suffix == ".cpp":
            command = ["avr-g++", *ARDUINO_FLAGS, *ARDUINO_CORE_CXX]
        elif source.suffix == ".S":
            command = ["avr-gcc", *ARDUINO_FLAGS, "-w", "-x", "assembler-with-cpp"]
        else:
            command = ["avr-gcc", *ARDUINO_FLAGS, "-w", "-std=gnu11"]
        run([*command, *includes, "-c", str(source), "-o", str(obj)])
        objects.append(obj)
    for source in LIBRARY:
        obj = directory / f"{source.stem}.o"
        run(
            [
                "avr-gcc",
                *ARDUINO_FLAGS,
                *WARNINGS,
                "-fstack-usage",
                "-I",
                str(C_DIR / "Rumbo"),
                "-c",
                str(source),
                "-o",
                str(obj),
            ]
        )
        objects.append(obj)
    sketch = FIRMWARE / "loop" / "RumboInTheLoop.ino"
    program = directory / "RumboInTheLoop.cpp"  # the IDE's preprocessing: Arduino.h first
    program.write_text(
        f'#include <Arduino.h>\n#line 1 "{sketch}"\n' + sketch.read_text(encoding="utf-8"), encoding="utf-8"
    )
    obj = directory / "RumboInTheLoop.o"
    run(
        [
            "avr-g++",
            *ARDUINO_FLAGS,
            "-std=gnu++11",
            "-fno-exceptions",
            "-fno-threadsafe-statics",
            "-Wall",
            "-Wextra",
            "-Werror",
            *includes,
            "-I",
            str(C_DIR / "Rumbo"),
            "-I",
            str(directory),
            "-c",
            str(program),
            "-o",
            str(obj),
        ]
    )
    elf = directory / "RumboInTheLoop.elf"
    run(
        ["avr-gcc", "-mmcu=atmega328p", "-Os", "-Wl,--gc-sections", "-o", str(elf), str(obj), *map(str, objects), "-lm"]
    )
    return elf, samples


def loop_python() -> str | None:
    """A Python with rumbo installed (the repository's .venv, else this one), or None."""
    for candidate in (ROOT / ".venv" / "bin" / "python", pathlib.Path(sys.executable)):
        if (
            candidate.exists()
            and subprocess.run([str(candidate), "-c", "import rumbo"], capture_output=True).returncode == 0
        ):
            return str(candidate)
    return None


def firmware_in_the_loop(directory: pathlib.Path, harness: pathlib.Path) -> dict:
    """Builds the in-the-loop sketch, runs it in simavr on an ATmega328P at 16 MHz with its
    UART captured (what the board would send over USB), and checks the capture with
    rumbo's reader and rumbo fit (c/firmware/loop_check.py)."""
    if not (ARDUINO_CORE / "cores" / "arduino" / "Arduino.h").exists() or shutil.which("avr-g++") is None:
        return {
            "passed": False,
            "why": f"no Arduino AVR core at {ARDUINO_CORE} or no avr-g++ (tools/install_toolchains.sh)",
        }
    elf, samples = build_loop_sketch(directory)
    sizes = {
        m.group(1): int(m.group(2))
        for m in re.finditer(r"^(\.\w+)\s+(\d+)", run(["avr-size", "-A", str(elf)]).stdout, re.MULTILINE)
    }
    flash = sizes[".text"] + sizes.get(".data", 0)
    completed = subprocess.run(
        [str(harness), "atmega328p", "16000000", str(elf)], capture_output=True, text=True, timeout=1800
    )
    capture = directory / "board.txt"
    capture.write_text(completed.stdout, encoding="ascii", errors="replace")
    entry = {
        "sketch": "c/firmware/loop/RumboInTheLoop.ino",
        "samples_in_flash": samples,
        "recording": f"src/rumbo/data/montevideo_sweep.csv, every {LOOP_EVERY}th sample, at 50 Hz",
        "capture": str(capture.relative_to(ROOT)) if capture.is_relative_to(ROOT) else str(capture),
        "flash_bytes": flash,
        "flash_limit_bytes": UNO_FLASH,
        "static_ram_bytes": sizes.get(".data", 0) + sizes.get(".bss", 0),
        "simavr_exit": completed.returncode,
    }
    recorded = record_over_pty(elf, directory, harness, samples)
    result = check_capture(capture, directory, recorded)
    if "why" in result:
        entry.update(result)
        return entry
    if recorded is None:
        result["rumbo_record"] = {"passed": False, "why": "rumbo record over the pseudo-terminal failed"}
        result["passed"] = False
    board = result.pop("board", {})
    if board:
        entry["ram_peak_bytes"] = TARGETS["atmega328p"]["ram"] - board.get("never_used_ram", 0)
        entry["cpu_share_calibrator_percent"] = round(100 * board["calibrator_us"] / board["elapsed_us"], 2)
        entry["cpu_share_loop_with_printing_percent"] = round(100 * board["loop_us"] / board["elapsed_us"], 2)
        entry["board"] = board
    entry.update(result)
    entry["passed"] = bool(
        result["passed"]
        and completed.returncode == 0
        and flash <= UNO_FLASH
        and entry.get("ram_peak_bytes", 1e9) <= 2048
    )
    return entry


def record_over_pty(
    elf: pathlib.Path, directory: pathlib.Path, harness: pathlib.Path, samples: int
) -> pathlib.Path | None:
    """Runs the sketch again with its UART on a pseudo-terminal (RumboSimavr --pty) and
    records it with "rumbo record --port", as from the real board; returns the CSV (None
    if there is no rumbo to run)."""
    python = loop_python()
    if python is None:
        return None
    link = directory / "board-port"
    recorded = directory / "rumbo-record.csv"
    link.unlink(missing_ok=True)
    board = subprocess.Popen(
        [str(harness), "atmega328p", "16000000", str(elf), "--pty", str(link)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        for _ in range(200):
            if link.is_symlink() or board.poll() is not None:
                break
            subprocess.run(["sleep", "0.05"])
        rumbo = pathlib.Path(python).parent / "rumbo"
        record = subprocess.run(
            [
                str(rumbo),
                "record",
                "--port",
                str(link),
                "--samples",
                str(samples),
                "-o",
                str(recorded),
                "--force",
                "--quiet",
            ],
            capture_output=True,
            text=True,
            timeout=300,
        )
        board.wait(timeout=120)
    finally:
        if board.poll() is None:
            board.kill()
            board.wait()
        link.unlink(missing_ok=True)
    return recorded if record.returncode == 0 and recorded.exists() else None


def check_capture(capture: pathlib.Path, directory: pathlib.Path, recorded: pathlib.Path | None = None) -> dict:
    """c/firmware/loop_check.py on a capture (and what rumbo record saved): rumbo's reader and
    rumbo fit against the board."""
    python = loop_python()
    if python is None:
        return {"passed": False, "why": "no Python with rumbo installed (make venv) to read the capture"}
    checked = subprocess.run(
        [python, str(FIRMWARE / "loop_check.py"), str(capture), str(directory), *([str(recorded)] if recorded else [])],
        capture_output=True,
        text=True,
    )
    if checked.returncode != 0:
        return {"passed": False, "why": checked.stderr[-2000:]}
    return json.loads(checked.stdout)


def firmware_in_the_loop_arm(name: str, target: dict, directory: pathlib.Path) -> dict:
    """The same run on a Cortex-M in qemu (c/firmware/loop/RumboInTheLoop.c): the lines leave
    by semihosting, the counts are instructions (qemu -icount)."""
    directory.mkdir(parents=True, exist_ok=True)
    samples = loop_samples_header(directory / "RumboLoopSamples.h")
    defines = [
        f"-DRUMBO_PLATFORM_TICK_NUMERATOR={target['tick'][0]}u",
        f"-DRUMBO_PLATFORM_TICK_DENOMINATOR={target['tick'][1]}u",
        "-I",
        str(directory),
    ]
    sources = [FIRMWARE / "loop" / "RumboInTheLoop.c", *platform_sources(target), *LIBRARY]
    elf = build("RumboInTheLoop", target, sources, directory, defines)
    flash, ram = sections(target, elf)
    empty = directory / "empty.bin"
    empty.write_bytes(b"")
    text = simulate(name, target, elf, empty, None)
    capture = directory / "board.txt"
    capture.write_text(
        "".join(line + "\n" for line in text.splitlines() if line.startswith(("!", "#"))), encoding="ascii"
    )
    entry = {
        "program": "c/firmware/loop/RumboInTheLoop.c",
        "samples_in_flash": samples,
        "recording": f"src/rumbo/data/montevideo_sweep.csv, every {LOOP_EVERY}th sample",
        "capture": str(capture.relative_to(ROOT)) if capture.is_relative_to(ROOT) else str(capture),
        "flash_bytes": flash,
        "static_ram_bytes": ram,
        "counter": target["counter"],
    }
    result = check_capture(capture, directory)
    board = result.pop("board", {})
    if board:
        entry["instructions_per_sample_calibrator"] = round(board["calibrator_instructions"] / board["samples"], 1)
        entry["instructions_per_sample_loop_with_printing"] = round(board["loop_instructions"] / board["samples"], 1)
        entry["instructions_solve"] = board["solve_instructions"]
        entry["board"] = board
    entry.update(result)
    return entry


# --------------------------------------------------------------------------- budgets and report
def budgets(report: dict[str, dict]) -> list[dict]:
    """The issue's budgets, measured: each with its limit, the number and whether it is met."""
    rows = []
    avr = report.get("atmega328p")
    if avr and "cycles" in avr:
        apply_heading = (
            avr["cycles"]["RumboCalibrationApply"]["max"] + avr["cycles"]["RumboHeadingTiltCompensated"]["max"]
        )
        rows.append(
            {
                "target": "atmega328p",
                "budget": "apply + heading <= 1 ms at 16 MHz (longest calls)",
                "limit": 1.0,
                "measured": round(apply_heading / AVR_CYCLES_PER_MILLISECOND, 3),
                "unit": "ms",
                "met": apply_heading <= AVR_CYCLES_PER_MILLISECOND,
            }
        )
        flash = avr["flash_bytes"]["apply_heading"]
        rows.append(
            {
                "target": "atmega328p",
                "budget": "apply + heading <= 6 KB of flash with its share of libm",
                "limit": 6144,
                "measured": flash,
                "unit": "bytes",
                "met": flash <= 6144,
            }
        )
        online = avr["cycles"].get("RumboOnlineCalibratorAddSample")
        if online:
            per_sample = (
                online["mean"]
                + avr["cycles"]["RumboCalibrationApply"]["mean"]
                + avr["cycles"]["RumboHeadingTiltCompensated"]["mean"]
            )
            share = per_sample * 50 / avr["frequency"]
            rows.append(
                {
                    "target": "atmega328p",
                    "budget": "AddSample + apply + heading at 50 Hz < 10 % of the CPU (mean calls, simavr cycles)",
                    "limit": 10.0,
                    "measured": round(100 * share, 2),
                    "unit": "% CPU",
                    "met": share < 0.10,
                }
            )
        solve = avr["cycles"].get("RumboOnlineCalibratorSolve")
        if solve:
            seconds = solve["max"] / avr["frequency"]
            rows.append(
                {
                    "target": "atmega328p",
                    "budget": "Solve <= 2 s at 16 MHz (longest call, simavr cycles)",
                    "limit": 2.0,
                    "measured": round(seconds, 3),
                    "unit": "s",
                    "met": seconds <= 2.0,
                }
            )
        loop = avr.get("firmware_in_the_loop", {})
        if "flash_bytes" in loop:
            rows.append(
                {
                    "target": "atmega328p",
                    "budget": "the in-the-loop sketch (Arduino core, calibrator, apply, heading, samples) within "
                    f"{UNO_FLASH} B of flash (32 KB less the 0.5 KB Optiboot boot loader)",
                    "limit": UNO_FLASH,
                    "measured": loop["flash_bytes"],
                    "unit": "bytes",
                    "met": loop["flash_bytes"] <= UNO_FLASH,
                }
            )
        if "ram_peak_bytes" in loop:
            rows.append(
                {
                    "target": "atmega328p",
                    "budget": "the in-the-loop sketch's peak RAM (static + deepest stack, painted) within the 2 KB",
                    "limit": TARGETS["atmega328p"]["ram"],
                    "measured": loop["ram_peak_bytes"],
                    "unit": "bytes",
                    "met": loop["ram_peak_bytes"] <= TARGETS["atmega328p"]["ram"],
                }
            )
        fits = avr["online_calibrator_fits"]
        rows.append(
            {
                "target": "atmega328p",
                "budget": f"the online calibrator's state + deepest stack + tables in RAM <= {ONLINE_RAM_BUDGET} B "
                "(half the RAM), its code within the flash",
                "limit": ONLINE_RAM_BUDGET,
                "measured": fits["ram_bytes"],
                "unit": "bytes",
                "met": fits["fits"],
                "detail": fits["why"],
            }
        )
    m4 = report.get("cortex-m4f")
    if m4 and "cycles" in m4:
        count = m4["cycles"]["RumboCalibrationApply"]["max"] + m4["cycles"]["RumboHeadingTiltCompensated"]["max"]
        rows.append(
            {
                "target": "cortex-m4f",
                "budget": "apply + heading <= 1000 cycles (longest calls; counted in instructions)",
                "limit": 1000,
                "measured": count,
                "unit": "instructions",
                "met": count <= 1000,
            }
        )
    return rows


def state_size(target: dict, directory: pathlib.Path) -> int:
    """sizeof(RumboOnlineCalibrator) on the target: the size of an object of that type, compiled
    with the target's flags and read back from the symbol table."""
    directory.mkdir(parents=True, exist_ok=True)
    source = directory / "RumboStateSize.c"
    source.write_text(
        '#include "Rumbo.h"\nconst unsigned char rumboOnlineCalibratorState[sizeof(RumboOnlineCalibrator)] = {0};\n',
        encoding="utf-8",
    )
    obj = directory / "RumboStateSize.o"
    run(
        [
            *compiler(target),
            *target["flags"],
            "-Os",
            *WARNINGS,
            "-I",
            str(C_DIR / "Rumbo"),
            "-c",
            str(source),
            "-o",
            str(obj),
        ]
    )
    nm = "avr-nm" if target["family"] == "avr" else "arm-none-eabi-nm"
    symbols = run([nm, "-S", str(obj)]).stdout
    return int(re.search(r"^[0-9a-f]+ ([0-9a-f]+) \w rumboOnlineCalibratorState$", symbols, re.MULTILINE).group(1), 16)


# The RAM budget for the online calibrator on the ATmega328P (issue 28): half the chip.
ONLINE_RAM_BUDGET = 1024


def online_fit_on(target: dict, sizes: dict) -> dict:
    """Whether the online calibrator fits an ATmega328P, from the build's numbers: its state
    (sizeof), its deepest stack (Solve's chain, -fstack-usage) and its constant data in RAM
    (.data + .bss of the calibrator-alone image above an empty one) against half the RAM;
    its code (the same image) against the flash."""
    state = sizes["online_calibrator_state_bytes"]
    stack = sizes["stack_bytes"]["online_calibrator"]
    tables = sizes["ram_bytes"]["online_calibrator"] - sizes["size_image_variables_bytes"]
    ram = state + stack + tables
    flash = sizes["flash_bytes"]["online_calibrator"]
    fits = ram <= ONLINE_RAM_BUDGET and flash <= target["flash"]
    why = (
        f"RAM: state {state} B + deepest stack {stack} B (Solve) + constant tables in RAM {tables} B = {ram} B "
        f"(budget {ONLINE_RAM_BUDGET} B of {target['ram']} B); flash: {flash} B of {target['flash']} B"
    )
    return {
        "fits": fits,
        "ram_bytes": ram,
        "ram_budget_bytes": ONLINE_RAM_BUDGET,
        "state_bytes": state,
        "stack_bytes": stack,
        "tables_in_ram_bytes": tables,
        "flash_bytes": flash,
        "why": why,
    }


# The memory map in docs/c-library.md, between these markers, is written by memory_map() on every
# full run (all targets): the build's own numbers, never edited by hand.
DOCS = ROOT / "docs" / "c-library.md"
MAP_BEGIN = "<!-- memory map: written by c/firmware/firmware.py (make firmware); do not edit -->"
MAP_END = "<!-- end of the memory map -->"


def memory_map(report: dict[str, dict]) -> str:
    """The online calibrator's flash per module on each target, and the ATmega328P's RAM:
    state, Solve's deepest call chain, tables; the in-the-loop images."""
    targets = [name for name in TARGETS if name in report and "online_module_bytes" in report[name]]
    heads = {
        "atmega328p": "ATmega328P",
        "atmega2560": "ATmega2560",
        "cortex-m4f": "Cortex-M4F",
        "cortex-m0plus": "Cortex-M0+",
    }
    lines = [
        MAP_BEGIN,
        "",
        "The online calibrator linked alone (`Initialise`, `AddSample`, `Solve`, `CoverageFraction`;",
        "`c/firmware/RumboSize.c` part 3, `-Os`), bytes of flash per module as linked (the sections",
        "`--gc-sections` kept, from the link map), then what the image adds from libm and libgcc",
        "(float arithmetic on cores without an FPU, `sqrtf`, `atan2f`), and the RAM of its constant",
        "tables (`.data` + `.bss` of the library's objects):",
        "",
        "| module | " + " | ".join(heads[name] for name in targets) + " |",
        "| --- | " + " | ".join("---:" for _ in targets) + " |",
    ]
    modules = [
        module for module in ONLINE_PARTS if any(module in report[name]["online_module_bytes"] for name in targets)
    ]
    for module in modules:
        cells = [str(report[name]["online_module_bytes"].get(module, {}).get("flash_bytes", 0)) for name in targets]
        lines.append(f"| `{module}.c` | " + " | ".join(cells) + " |")
    own, total, tables = [], [], []
    for name in targets:
        entry = report[name]
        objects = entry["online_module_bytes"]
        library = sum(objects.get(module, {}).get("flash_bytes", 0) for module in modules)
        image = entry["online_image_bytes"]["flash_bytes"] - entry["empty_image"]["flash_bytes"]
        # RumboSize.c's main (and the ARM start-up code, in the empty image too) are not the calibrator's
        harness = objects.get("RumboSize", {}).get("flash_bytes", 0)
        own.append(str(image - library - harness))
        total.append(str(image - harness))
        tables.append(str(sum(objects.get(module, {}).get("ram_bytes", 0) for module in modules)))
    lines += [
        "| libm and libgcc | " + " | ".join(own) + " |",
        "| **flash in all** | " + " | ".join(f"**{value}**" for value in total) + " |",
        "| RAM of the constant tables | " + " | ".join(tables) + " |",
        "",
    ]
    avr = report.get("atmega328p")
    if avr and "solve_stack_chain" in avr:
        fits = avr["online_calibrator_fits"]
        lines += [
            "RAM on the ATmega328P: the state (`sizeof(RumboOnlineCalibrator)`), the deepest stack",
            "(`Solve`'s deepest call chain: `-fstack-usage` frames, return addresses included) and the",
            "tables, against the budget of half the chip's RAM:",
            "",
            "| what | bytes |",
            "| --- | ---: |",
            f"| state | {fits['state_bytes']} |",
        ]
        for link in avr["solve_stack_chain"]:
            if link["bytes"]:
                lines.append(f"| stack: `{link['function']}` | {link['bytes']} |")
        lines += [
            f"| constant tables in RAM | {fits['tables_in_ram_bytes']} |",
            f"| **in all** (budget {fits['ram_budget_bytes']}) | **{fits['ram_bytes']}** |",
            "",
        ]
    loops = [
        (name, report[name]["firmware_in_the_loop"])
        for name in TARGETS
        if "firmware_in_the_loop" in report.get(name, {})
    ]
    if loops:
        lines += [
            "Firmware in the loop (the whole program: runtime, calibrator, apply, heading, printing and the",
            "samples):",
            "",
            "| target | flash | static RAM | peak RAM (painted) |",
            "| --- | ---: | ---: | ---: |",
        ]
        for name, loop in loops:
            peak = loop.get("ram_peak_bytes", "—")
            lines.append(f"| {heads[name]} | {loop.get('flash_bytes')} | {loop.get('static_ram_bytes')} | {peak} |")
        lines.append("")
    lines.append(MAP_END)
    return "\n".join(lines)


def write_memory_map(report: dict[str, dict], output: pathlib.Path) -> None:
    """build/firmware/memory-map.md always; docs/c-library.md's block on a run of every target."""
    text = memory_map(report)
    (output / "memory-map.md").write_text(text + "\n", encoding="utf-8")
    if set(report) != set(TARGETS):
        return
    docs = DOCS.read_text(encoding="utf-8")
    if MAP_BEGIN in docs and MAP_END in docs:
        before, rest = docs.split(MAP_BEGIN, 1)
        after = rest.split(MAP_END, 1)[1]
        DOCS.write_text(before + text + after, encoding="utf-8")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--output", default=str(ROOT / "build" / "firmware"), help="build directory (default build/firmware)"
    )
    parser.add_argument("--targets", default=",".join(TARGETS), help="comma-separated targets (default: all)")
    args = parser.parse_args(argv)
    output = pathlib.Path(args.output).resolve()
    output.mkdir(parents=True, exist_ok=True)
    tools = {
        "avr": ["avr-gcc", "avr-size", "avr-nm", "avr-objdump", "pkg-config", "cc"],
        "arm": ["arm-none-eabi-gcc", "arm-none-eabi-size", "arm-none-eabi-nm", "qemu-system-arm"],
    }
    chosen = args.targets.split(",")
    missing = sorted({tool for name in chosen for tool in tools[TARGETS[name]["family"]] if shutil.which(tool) is None})
    if missing:
        print(f"firmware: missing {', '.join(missing)} (tools/install_toolchains.sh installs them)", file=sys.stderr)
        return 2
    harness = simavr_harness(output / "simavr") if any(TARGETS[name]["family"] == "avr" for name in chosen) else None
    report: dict[str, dict] = {}
    for name in chosen:
        target = TARGETS[name]
        directory = output / name
        directory.mkdir(parents=True, exist_ok=True)
        parts = []
        runner = {}
        for kinds in target.get("images", (target["kinds"],)):  # the ATmega328P: two images (32 KB of flash)
            image = "tests" if len(kinds) > 1 or kinds == target["kinds"] else f"tests-{'-'.join(kinds)}"
            stream = directory / f"RumboVectors-{image}.bin"
            stream.write_bytes(vector_stream(kinds))
            defines = [] if "online" in kinds else ["-DRUMBO_FIRMWARE_ONLINE=0"]
            if not set(kinds) & {"apply", "heading", "triad", "coverage"}:
                defines.append("-DRUMBO_FIRMWARE_BASIC=0")
            if target["family"] == "arm":
                defines += [
                    f"-DRUMBO_PLATFORM_TICK_NUMERATOR={target['tick'][0]}u",
                    f"-DRUMBO_PLATFORM_TICK_DENOMINATOR={target['tick'][1]}u",
                ]
            sources = [
                FIRMWARE / "RumboFirmwareTests.c",
                C_DIR / "tests" / "RumboVectorChecks.c",
                *platform_sources(target),
                *LIBRARY,
            ]
            elf = build("RumboFirmwareTests", target, sources, directory / image, defines)
            flash, ram = sections(target, elf)
            runner[image] = {"vectors": list(kinds), "flash_bytes": flash, "ram_bytes": ram}
            print(f"firmware: {name}: running the vectors ({', '.join(kinds)}) ...", flush=True)
            parts.append(parse(simulate(name, target, elf, stream, harness)))
        parsed = merge(parts)
        expected = vector_counts(target["kinds"])
        sizes = size_images(name, target, directory)
        entry = {
            "target": name,
            "description": target["description"],
            "vectors_passed": sum(parsed["vectors"][kind][0] for kind in target["kinds"]),
            "vectors_total": sum(expected.values()),
            "vectors": {f"{kind}.json": parsed["vectors"][kind] for kind in target["kinds"]},
            "checks": parsed.get("checks"),
            "failed_checks": parsed.get("failed_checks"),
            "failures": parsed["failures"][:20],
            "largest_error_over_tolerance": parsed["worst"],
            **{key: value for key, value in sizes.items()},
            "online_calibrator_state_bytes": state_size(target, directory / "state"),
            "test_runner": runner if len(runner) > 1 else next(iter(runner.values())),
            "cycles_unit": target["counter"],
            "cycles": parsed["timing"],
        }
        for kind in target["kinds"]:  # every vector of the files reached the target and was checked
            if parsed["vectors"][kind][1] != expected[kind]:
                entry["failures"].append(f"{kind}: {parsed['vectors'][kind][1]} vectors checked of {expected[kind]}")
                entry["vectors_passed"] -= parsed["vectors"][kind][0]
        if target["family"] == "avr":
            entry["frequency"] = target["frequency"]
        report[name] = entry
        print(f"firmware: {name}: {entry['vectors_passed']} of {entry['vectors_total']} vectors passed", flush=True)
    if "atmega328p" in report:
        report["atmega328p"]["online_calibrator_fits"] = online_fit_on(TARGETS["atmega328p"], report["atmega328p"])
        print("firmware: atmega328p: firmware in the loop (the in-the-loop sketch in simavr) ...", flush=True)
        loop = firmware_in_the_loop(output / "atmega328p" / "loop", harness)
        report["atmega328p"]["firmware_in_the_loop"] = loop
        if not loop["passed"]:
            report["atmega328p"]["failures"].append(
                f"firmware in the loop: {loop.get('why', 'see firmware_in_the_loop')}"
            )
        print(
            f"firmware: atmega328p: firmware in the loop: {loop.get('lines_read', 0)} lines read, agreement "
            f"{loop.get('agreement')}, {'passed' if loop['passed'] else 'FAILED'}",
            flush=True,
        )
    if "cortex-m4f" in report:
        print("firmware: cortex-m4f: firmware in the loop (RumboInTheLoop.c in qemu) ...", flush=True)
        loop = firmware_in_the_loop_arm("cortex-m4f", TARGETS["cortex-m4f"], output / "cortex-m4f" / "loop")
        report["cortex-m4f"]["firmware_in_the_loop"] = loop
        if not loop["passed"]:
            report["cortex-m4f"]["failures"].append(
                f"firmware in the loop: {loop.get('why', 'see firmware_in_the_loop')}"
            )
        print(
            f"firmware: cortex-m4f: firmware in the loop: {loop.get('lines_read', 0)} lines read, agreement "
            f"{loop.get('agreement')}, {'passed' if loop['passed'] else 'FAILED'}",
            flush=True,
        )
    rows = budgets(report)
    entries = list(report.values())
    for entry in entries:
        entry["budgets"] = [row for row in rows if row["target"] == entry["target"]]
    (output / "report.json").write_text(json.dumps(entries, indent=1) + "\n", encoding="utf-8")
    write_memory_map(report, output)
    passed = sum(entry["vectors_passed"] == entry["vectors_total"] and not entry["failures"] for entry in entries)
    for row in rows:
        print(
            f"firmware: budget {row['target']}: {row['budget']}: {row['measured']} {row['unit'] or ''} -> {'met' if row['met'] else 'MISSED'}"
        )
    print(f"firmware: report written to {output / 'report.json'}")
    print(f"firmware: {passed} passed, {len(entries) - passed} failed")
    return 0 if passed == len(entries) else 1


if __name__ == "__main__":
    raise SystemExit(main())
