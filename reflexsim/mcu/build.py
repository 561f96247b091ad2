"""Compile the sketch as the Arduino IDE would, with avr-gcc against Debian's Arduino core.

Board: Arduino Nano (ATmega328P, 16 MHz, variant ``eightanaloginputs``), flags from the core's
``platform.txt`` (``-Os -flto``, ``-std=gnu++11 -fpermissive`` for C++, ``-std=gnu11`` for C;
``-DDECIMAL_DIG=9`` for the core's ``WString.cpp`` with this avr-libc). The sketch itself is
compiled with ``-Wall -Wextra`` and its warnings are reported; the core keeps the IDE's
default warning level.

Any sketch folder builds (``sketch_dir``): its main ``.ino`` is the one named like the folder,
or the only one; further ``.ino`` files are appended in name order and the functions they
define are declared before the first one, as the IDE does (:mod:`.prototypes`; a sketch a
prototype breaks builds as written). Given board parameters, the
generated ``reflex_config.h`` (figures and the ``[mcu]`` pin map) is put beside the sketch's
files in the build copy; the sketch may include it. The build writes the ELF and an Intel HEX
for avrdude (:func:`avrdude_command`).

The Arduino core is compiled once into a ``core.a`` cached under ``<cache>/core/<hash>/``
(its sources, flags and compiler), as the IDE caches it; each sketch then compiles only its
own files and links. The ELF is cached by a content hash of everything that goes into it
(sketch files with the generated config header, core sources, flags, compiler version) under
``$REFLEXSIM_CACHE/firmware/<hash>/`` (default ``~/.cache/reflexsim``).
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
import subprocess
import tempfile
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

from ..errors import BuildError, ToolchainError, UnreadableFileError
from ..files import read_regular_file
from ..params import BoardParams
from .fwconfig import FIRMWARE_DIR, render_config_header
from .prototypes import sketch_prototypes

__all__ = [
    "ToolchainError",
    "BuildError",
    "Toolchain",
    "BuildResult",
    "NANO_FLASH_BYTES",
    "NANO_RAM_BYTES",
    "ARDUINO_AVR_DIR",
    "cache_dir",
    "find_toolchain",
    "build_firmware",
    "size_report",
    "find_sketch",
    "avrdude_command",
    "prebuilt_firmware",
    "TOOL_TIMEOUT_S",
    "bundled_libraries",
]

#: Debian's arduino-core-avr tree.
ARDUINO_AVR_DIR = Path("/usr/share/arduino/hardware/arduino/avr")
#: Nano limits from boards.txt (``nano.menu.cpu.atmega328.upload.maximum_size`` — the
#: bootloader takes the top 2 KiB — and ``maximum_data_size``).
NANO_FLASH_BYTES = 30720
NANO_RAM_BYTES = 2048
MCU = "atmega328p"
F_CPU = 16_000_000
SKETCH = "reflex_gripper"

#: Longest one compiler, linker or objcopy call may take (s). A sketch file compiles in a few
#: seconds even on a loaded machine; a sketch that makes the compiler loop (an #include of a
#: device, runaway template recursion) is stopped with a BuildError instead of hanging.
TOOL_TIMEOUT_S = 300.0
#: Largest ELF ``--elf`` takes (bytes): a Nano image with full debug information is well under
#: a megabyte; a file beyond this is not one.
ELF_MAX_BYTES = 64 << 20

INSTALL_HINT = ("install it with: sudo apt-get install gcc-avr avr-libc binutils-avr "
                "arduino-core-avr (or `make system-packages`)")

_COMMON = ["-mmcu=" + MCU, f"-DF_CPU={F_CPU}L", "-DARDUINO=10807", "-DARDUINO_AVR_NANO",
           "-DARDUINO_ARCH_AVR", "-DDECIMAL_DIG=9", "-g", "-Os", "-ffunction-sections",
           "-fdata-sections", "-flto"]
_C_FLAGS = ["-std=gnu11", "-fno-fat-lto-objects"]
_CXX_FLAGS = ["-std=gnu++11", "-fpermissive", "-fno-exceptions", "-fno-threadsafe-statics",
              "-Wno-error=narrowing"]
_SKETCH_WARNINGS = ["-Wall", "-Wextra"]
_CORE_WARNINGS = ["-w"]  # the IDE's default ("compiler.warning_flags=-w")
#: Version of the rules that turn the sketch into its ``.ino.cpp`` (prototypes), hashed.
_SOURCE_RULES = "ino.cpp with prototypes, v1"
_LINK_FLAGS = ["-mmcu=" + MCU, "-Os", "-g", "-flto", "-fuse-linker-plugin", "-Wl,--gc-sections"]


@dataclass(frozen=True, slots=True)
class Toolchain:
    """Paths of the AVR toolchain and the Arduino core."""

    gcc: str
    gxx: str
    ar: str
    size: str
    objcopy: str
    core_dir: Path
    variant_dir: Path
    eeprom_dir: Path
    version: str


@dataclass(frozen=True, slots=True)
class BuildResult:
    """A built firmware.

    Attributes
    ----------
    elf : Path
        The ELF file (inside the cache).
    content_hash : str
        SHA-256 (hex) of all build inputs.
    flash_bytes, ram_bytes : int
        ``.text + .data`` and ``.data + .bss + .noinit`` (bytes).
    warnings : tuple of str
        Compiler diagnostics of the sketch (empty if clean).
    cached : bool
        True if the ELF came from the cache without compiling.
    hex : Path or None
        Intel HEX of the flash image (beside the ELF), for avrdude.
    sketch : str
        Name of the sketch (its main ``.ino`` without the suffix).
    """

    elf: Path
    content_hash: str
    flash_bytes: int
    ram_bytes: int
    warnings: tuple[str, ...]
    cached: bool
    hex: Path | None = None
    sketch: str = SKETCH


def cache_dir() -> Path:
    """reflexsim's cache folder: ``$REFLEXSIM_CACHE`` or ``~/.cache/reflexsim``."""
    env = os.environ.get("REFLEXSIM_CACHE")
    return Path(env) if env else Path.home() / ".cache" / "reflexsim"


def find_toolchain() -> Toolchain:
    """Locate avr-gcc and the Arduino core.

    Raises
    ------
    ToolchainError
        With the command that installs what is missing.
    """
    tools = {}
    for name in ("avr-gcc", "avr-g++", "avr-gcc-ar", "avr-size", "avr-objcopy"):
        path = shutil.which(name)
        if path is None:
            raise ToolchainError(f"{name} not found; {INSTALL_HINT}")
        tools[name] = path
    core = ARDUINO_AVR_DIR / "cores" / "arduino"
    variant = ARDUINO_AVR_DIR / "variants" / "eightanaloginputs"
    eeprom = ARDUINO_AVR_DIR / "libraries" / "EEPROM" / "src"
    for p in (core / "Arduino.h", variant / "pins_arduino.h", eeprom / "EEPROM.h"):
        if not p.is_file():
            raise ToolchainError(f"Arduino AVR core file {p} missing; {INSTALL_HINT}")
    if not Path("/usr/lib/avr/include/avr/io.h").is_file():
        raise ToolchainError(f"avr-libc headers missing; {INSTALL_HINT}")
    out = subprocess.run([tools["avr-gcc"], "--version"], capture_output=True, text=True,
                         check=True).stdout
    return Toolchain(tools["avr-gcc"], tools["avr-g++"], tools["avr-gcc-ar"], tools["avr-size"],
                     tools["avr-objcopy"], core, variant, eeprom, out.splitlines()[0])


def find_sketch(sketch_dir: str | Path) -> str:
    """The main ``.ino`` file name of an Arduino sketch folder: the one named like the folder,
    else the only one.

    Raises
    ------
    BuildError
        Not a folder, no ``.ino``, or several with none named like the folder.
    """
    d = Path(sketch_dir)
    if not d.is_dir():
        raise BuildError(f"sketch folder {d}: not a folder (give an Arduino sketch folder)")
    inos = sorted(p.name for p in d.iterdir() if p.suffix == ".ino" and p.is_file())
    if f"{d.resolve().name}.ino" in inos:
        return f"{d.resolve().name}.ino"
    if len(inos) == 1:
        return inos[0]
    if not inos:
        odd = sorted(p.name for p in d.iterdir() if p.suffix == ".ino")
        if odd:  # a folder, a FIFO, a dangling link named *.ino
            raise BuildError(f"sketch folder {d}: no .ino file in the folder ({', '.join(odd)}"
                             f" {'is' if len(odd) == 1 else 'are'} not a regular file)")
        raise BuildError(f"sketch folder {d}: no .ino file in the folder")
    raise BuildError(f"sketch folder {d}: {len(inos)} .ino files ({', '.join(inos)}) and none "
                     f"named {d.resolve().name}.ino; name the main one like the folder")


def _sketch_files(sketch_dir: Path, board: BoardParams | None) -> tuple[str, dict[str, bytes]]:
    main = find_sketch(sketch_dir)
    files = {}
    for p in sorted(sketch_dir.iterdir()):
        if p.suffix in (".ino", ".h", ".cpp", ".c") and p.is_file():
            try:
                files[p.name] = data = p.read_bytes()
            except OSError as exc:
                raise BuildError(f"sketch file {p}: cannot read it "
                                 f"({exc.strerror or exc})") from None
            try:
                data.decode("utf-8")
            except UnicodeDecodeError as exc:
                raise BuildError(f"sketch file {p}: not UTF-8 text (byte {exc.start} is "
                                 f"{data[exc.start]:#04x}); a sketch is C++ source") from None
    if not files[main].strip():
        raise BuildError(f"sketch file {sketch_dir / main}: is empty; a sketch defines "
                         "setup() and loop()")
    if board is not None:
        files["reflex_config.h"] = render_config_header(board).encode()
    return main, files


def _sketch_source(sketch_dir: Path, main: str, files: dict[str, bytes], *,
                   prototypes: bool = True) -> str:
    """The ``.ino.cpp`` the IDE compiles: ``Arduino.h``, the main ``.ino``, then the others in
    name order, each under a ``#line`` directive so diagnostics name the real file; with
    ``prototypes``, the functions the ``.ino`` files define are declared before the first
    definition, as the IDE does (:mod:`.prototypes`)."""
    order = [main] + sorted(n for n in files if n.endswith(".ino") and n != main)
    texts = {name: files[name].decode("utf-8") for name in order}
    protos: list[str] = []
    at: tuple[str, int] | None = None
    if prototypes:
        for name in order:
            found, first = sketch_prototypes(texts[name])
            protos += [p for p in found if p not in protos]
            if at is None and first is not None:
                at = (name, first)
    parts = ["#include <Arduino.h>\n"]
    for name in order:
        text = texts[name]
        path = str(sketch_dir / name).replace("\\", "\\\\").replace('"', '\\"')
        if at is not None and at[0] == name and protos:
            off = at[1]
            line = text.count("\n", 0, off) + 1
            here = f'#line {line} "{path}"'
            text = (text[:off] + "\n" + "\n".join(protos) + f"\n{here}\n"
                    + " " * (off - text.rfind("\n", 0, off) - 1) + text[off:])
        parts.append(f'#line 1 "{path}"\n' + text + "\n")
    return "".join(parts)


def avrdude_command(hex_path: str | Path, port: str = "/dev/ttyUSB0",
                    baud: int = 115200) -> str:
    """The avrdude command that flashes ``hex_path`` onto a Nano through its bootloader
    (``-c arduino``; 115200 Bd for the Optiboot bootloader, 57600 for the old one).

    The port and the path are shell-quoted: the line is meant to be pasted into a shell, and
    ``--port 'x; rm -rf ~'`` must stay one argument."""
    import shlex

    return (f"avrdude -p {MCU} -c arduino -P {shlex.quote(str(port))} -b {int(baud)} -D "
            f"-U {shlex.quote(f'flash:w:{hex_path}:i')}")


def _core_sources(tc: Toolchain) -> list[Path]:
    return sorted(p for p in tc.core_dir.iterdir() if p.suffix in (".c", ".cpp", ".S"))


def _content_hash(tc: Toolchain, files: dict[str, bytes], core: list[Path]) -> str:
    h = hashlib.sha256()
    h.update(tc.version.encode())
    h.update(json.dumps([_COMMON, _C_FLAGS, _CXX_FLAGS, _SKETCH_WARNINGS, _LINK_FLAGS,
                         _SOURCE_RULES]).encode())
    for name, data in sorted(files.items()):
        h.update(name.encode() + b"\0" + hashlib.sha256(data).digest())
    for p in core + sorted(tc.core_dir.glob("*.h")) + [tc.variant_dir / "pins_arduino.h",
                                                       tc.eeprom_dir / "EEPROM.h"]:
        h.update(str(p).encode() + b"\0" + hashlib.sha256(p.read_bytes()).digest())
    return h.hexdigest()


_INCLUDE = re.compile(rb'^\s*#\s*include\s*[<"]([\w./-]+)\.h[>"]', re.M)


def bundled_libraries(files: dict[str, bytes]) -> list[Path]:
    """The ``src`` folders of the Arduino core's bundled libraries (``Wire``, ``SPI``,
    ``SoftwareSerial``, ...) whose main header a sketch file includes."""
    wanted = {m.decode() for data in files.values() for m in _INCLUDE.findall(data)}
    root = ARDUINO_AVR_DIR / "libraries"
    if not root.is_dir():
        return []
    return [lib / "src" for lib in sorted(root.iterdir())
            if lib.name in wanted and (lib / "src" / f"{lib.name}.h").is_file()]


def _library_sources(libs: list[Path]) -> list[Path]:
    return sorted(p for lib in libs for p in lib.rglob("*") if p.suffix in (".c", ".cpp"))


def _missing_header_hint(exc: BuildError) -> BuildError:
    """``exc`` with a hint when the compiler did not find a header (a library the build
    does not have)."""
    m = re.search(r"fatal error: ([\w./-]+\.h): No such file", str(exc))
    if m is None:
        return exc
    return BuildError(f"{exc}\n(the build has the Arduino core and its bundled libraries "
                      "EEPROM, SPI, SoftwareSerial and Wire; put the files of any other "
                      f"library, e.g. {m[1]} and its sources, into the sketch folder)")


def _compile_cmd(tc: Toolchain, src: Path, obj: Path, includes: list[Path],
                 warnings: list[str]) -> list[str]:
    inc = [f"-I{p}" for p in includes]
    if src.suffix == ".S":
        return [tc.gcc, "-c", "-x", "assembler-with-cpp", *_COMMON, *inc, str(src), "-o", str(obj)]
    if src.suffix == ".c":
        return [tc.gcc, "-c", *_COMMON, *_C_FLAGS, *warnings, *inc, str(src), "-o", str(obj)]
    return [tc.gxx, "-c", *_COMMON, *_CXX_FLAGS, *warnings, *inc, str(src), "-o", str(obj)]


def _run(cmd: list[str], what: str) -> str:
    """Run a tool; its stderr (diagnostics) on success, :class:`BuildError` on failure."""
    try:  # stdin closed: an #include of /dev/stdin cannot wait on the user's terminal
        proc = subprocess.run(cmd, capture_output=True, text=True, errors="replace",
                              stdin=subprocess.DEVNULL, timeout=TOOL_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        raise BuildError(f"{Path(cmd[0]).name} on {what} took more than {TOOL_TIMEOUT_S:g} s; "
                         "stopped (does the sketch include a device or recurse without "
                         "end?)") from None
    if proc.returncode != 0:
        raise BuildError(f"{Path(cmd[0]).name} failed on {what}:\n{proc.stderr.strip()}")
    return proc.stderr


def size_report(elf: Path, tc: Toolchain | None = None) -> tuple[int, int]:
    """``(flash_bytes, ram_bytes)`` of an ELF from ``avr-size -A``."""
    tc = tc or find_toolchain()
    out = subprocess.run([tc.size, "-A", str(elf)], capture_output=True, text=True,
                         check=True).stdout
    sec = {m[1]: int(m[2]) for m in re.finditer(r"^(\.\w+)\s+(\d+)", out, re.M)}
    flash = sec.get(".text", 0) + sec.get(".data", 0)
    ram = sec.get(".data", 0) + sec.get(".bss", 0) + sec.get(".noinit", 0)
    return flash, ram


def _publish(staged: Path, out_dir: Path) -> None:
    """Move the finished build ``staged`` to ``out_dir`` so a reader never sees it half there.

    A first build is one directory rename (atomic). If ``out_dir`` exists (``force``, or a
    concurrent build of the same inputs won the race) the directory stays and each file is
    swapped in with :func:`os.replace`, the ELF before ``build.json`` (the cache's "complete"
    mark), so a reader sees the old or the new file, never a missing one.
    """
    try:
        os.rename(staged, out_dir)
        return
    except OSError:
        if not out_dir.is_dir():
            raise
    for name in sorted(os.listdir(staged), key=lambda n: n == "build.json"):
        os.replace(staged / name, out_dir / name)


def _core_archive(tc: Toolchain, core: list[Path], cache: Path) -> Path:
    """The Arduino core compiled into ``core.a`` once per core, flags and compiler (cached
    under ``<cache>/core/<hash>/``, as the IDE caches it): every sketch links the same one."""
    digest = _content_hash(tc, {}, core)
    out_dir = cache / "core" / digest[:20]
    core_a = out_dir / "core.a"
    if core_a.is_file():
        return core_a
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=out_dir.parent, prefix=".build-") as tmp:
        work = Path(tmp)
        includes = [tc.core_dir, tc.variant_dir, tc.eeprom_dir]
        jobs = [(src, work / (src.name + ".o"), includes, _CORE_WARNINGS) for src in core]
        with ThreadPoolExecutor(max_workers=os.cpu_count() or 2) as pool:
            list(pool.map(lambda j: _run(_compile_cmd(tc, *j), j[0].name), jobs))
        staged = work / "out"
        staged.mkdir()
        _run([tc.ar, "rcs", str(staged / "core.a"), *(str(j[1]) for j in jobs)], "core.a")
        _publish(staged, out_dir)
    return core_a


def build_firmware(board: BoardParams | None = None, *, cache: Path | None = None,
                   sketch_dir: Path = FIRMWARE_DIR, force: bool = False) -> BuildResult:
    """Build (or fetch from the cache) the sketch's ELF.

    Parameters
    ----------
    board : BoardParams, optional
        Generate ``reflex_config.h`` from these figures; ``None`` uses the committed header
        as the IDE would.
    cache : Path, optional
        Cache folder (default :func:`cache_dir`).
    sketch_dir : Path
        An Arduino sketch folder (any main ``.ino`` name, see :func:`find_sketch`).
    force : bool
        Rebuild even if cached.

    Raises
    ------
    ToolchainError, BuildError
    """
    tc = find_toolchain()
    sketch_dir = Path(sketch_dir)
    main, files = _sketch_files(sketch_dir, board)
    name = Path(main).stem
    core = _core_sources(tc)
    libs = bundled_libraries(files)
    lib_files = {f"\0lib/{p}": p.read_bytes() for p in _library_sources(libs)
                 + sorted(q for lib in libs for q in lib.rglob("*.h"))}
    digest = _content_hash(tc, {**files, **lib_files, "\0main": main.encode()}, core)
    out_dir = (cache or cache_dir()) / "firmware" / digest[:20]
    elf = out_dir / f"{name}.elf"
    hex_path = out_dir / f"{name}.hex"
    meta_path = out_dir / "build.json"
    if not force and elf.is_file() and hex_path.is_file() and meta_path.is_file():
        meta = json.loads(meta_path.read_text())
        return BuildResult(elf, digest, meta["flash_bytes"], meta["ram_bytes"],
                           tuple(meta["warnings"]), cached=True, hex=hex_path, sketch=name)
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=out_dir.parent, prefix=".build-") as tmp:
        work = Path(tmp)
        src_dir = work / name
        src_dir.mkdir()
        for fname, data in files.items():
            (src_dir / fname).write_bytes(data)
        # What the IDE does with .ino files: include Arduino.h, keep the sketch's line numbers.
        sketch_cpp = work / f"{name}.ino.cpp"
        sketch_cpp.write_text(_sketch_source(sketch_dir, main, files), encoding="utf-8")
        includes = [tc.core_dir, tc.variant_dir, tc.eeprom_dir, *libs]
        jobs = [(sketch_cpp, work / "sketch.o", [src_dir, *includes], _SKETCH_WARNINGS)]
        jobs += [(src_dir / f, work / f"sketch_{f}.o", [src_dir, *includes], _SKETCH_WARNINGS)
                 for f in sorted(files) if f.endswith((".c", ".cpp"))]
        jobs += [(src, work / f"lib{i}_{src.name}.o", includes, _CORE_WARNINGS)
                 for i, src in enumerate(_library_sources(libs))]
        core_a = _core_archive(tc, core, cache or cache_dir())

        def compile_job(j):
            try:
                return _run(_compile_cmd(tc, *j), j[0].name)
            except BuildError:
                if j[0] != sketch_cpp:
                    raise
                # A generated prototype the sketch cannot take (a type it declares after
                # its first function): the sketch as written, if that compiles.
                sketch_cpp.write_text(_sketch_source(sketch_dir, main, files,
                                                     prototypes=False), encoding="utf-8")
                try:
                    return _run(_compile_cmd(tc, *j), j[0].name)
                except BuildError:
                    sketch_cpp.write_text(_sketch_source(sketch_dir, main, files),
                                          encoding="utf-8")
                    return _run(_compile_cmd(tc, *j), j[0].name)

        with ThreadPoolExecutor(max_workers=os.cpu_count() or 2) as pool:
            try:
                diags = list(pool.map(compile_job, jobs))
            except BuildError as exc:
                raise _missing_header_hint(exc) from None
        warnings = tuple(line for d in diags for line in d.splitlines() if line.strip())
        _run([tc.gcc, "-w", *_LINK_FLAGS, "-o", str(work / elf.name),
              *(str(j[1]) for j in jobs), str(core_a), "-lm"], "link")
        flash, ram = size_report(work / elf.name, tc)
        if flash > NANO_FLASH_BYTES:
            raise BuildError(f"sketch needs {flash} bytes of flash; the Nano has "
                             f"{NANO_FLASH_BYTES}")
        if ram > NANO_RAM_BYTES:
            raise BuildError(f"sketch needs {ram} bytes of RAM; the Nano has {NANO_RAM_BYTES}")
        staged = work / "out"
        staged.mkdir()
        shutil.copy2(work / elf.name, staged / elf.name)
        _run([tc.objcopy, "-O", "ihex", "-R", ".eeprom", str(work / elf.name),
              str(staged / hex_path.name)], "objcopy")
        (staged / "build.json").write_text(json.dumps(
            {"flash_bytes": flash, "ram_bytes": ram, "warnings": list(warnings),
             "toolchain": tc.version}, indent=1))
        _publish(staged, out_dir)
    return BuildResult(elf, digest, flash, ram, warnings, cached=False, hex=hex_path, sketch=name)


def prebuilt_firmware(elf: str | Path, *, cache: Path | None = None) -> BuildResult:
    """A :class:`BuildResult` for an ELF built elsewhere (``--elf``): its size report and an
    Intel HEX written into the cache (named by the ELF's hash).

    Raises
    ------
    BuildError
        The file is missing, not an AVR ELF, or too big for the Nano.
    """
    elf = Path(elf)
    try:
        data = read_regular_file(elf, ELF_MAX_BYTES, "an ELF file")
    except UnreadableFileError as exc:
        reason = f"cannot read it ({exc.strerror})" if exc.kind == "unreadable" else exc.reason
        raise BuildError(f"--elf {elf}: {reason}") from None
    head = data[:20]
    # ELF magic, and e_machine 83 = EM_AVR (little-endian half-word at offset 18).
    if head[:4] != b"\x7fELF" or int.from_bytes(head[18:20], "little") != 83:
        raise BuildError(f"--elf {elf}: not an AVR ELF file (build it for the ATmega328P)")
    tc = find_toolchain()
    digest = hashlib.sha256(data).hexdigest()
    flash, ram = size_report(elf, tc)
    if flash > NANO_FLASH_BYTES or ram > NANO_RAM_BYTES:
        raise BuildError(f"--elf {elf}: needs {flash} bytes of flash and {ram} of RAM; the Nano "
                         f"has {NANO_FLASH_BYTES} and {NANO_RAM_BYTES}")
    out_dir = (cache or cache_dir()) / "hex" / digest[:20]
    out_dir.mkdir(parents=True, exist_ok=True)
    hex_path = out_dir / f"{elf.stem}.hex"
    if not hex_path.is_file():
        tmp = out_dir / f".{elf.stem}.hex.tmp"
        _run([tc.objcopy, "-O", "ihex", "-R", ".eeprom", str(elf), str(tmp)], "objcopy")
        os.replace(tmp, hex_path)
    return BuildResult(elf, digest, flash, ram, (), cached=True, hex=hex_path, sketch=elf.stem)
