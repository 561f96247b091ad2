"""Build (once, cached) and load the cffi extension wrapping ``shim.c`` over libsimavr.

The extension is compiled at first use into ``<cache>/shim/`` (see
:func:`reflexsim.mcu.build.cache_dir`), named by a hash of the C source, the declarations,
cffi and Python versions, so a changed shim is rebuilt and an unchanged one is reused.
Needs a C compiler, the Python headers and ``libsimavr-dev`` (its headers sit in
``/usr/include/simavr``; ``pkg-config simavr`` is broken in Debian's 1.6, so no pkg-config).
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import shutil
import sys
import sysconfig
import tempfile
from functools import lru_cache
from pathlib import Path
from typing import Any

from ..errors import ShimError
from .build import cache_dir

__all__ = ["ShimError", "CDEF", "SIMAVR_INCLUDE", "load_shim",
           "STOP_PIN", "STOP_ADC", "STOP_UART", "STOP_FULL", "STOP_DONE", "STOP_SAMPLE"]

SIMAVR_INCLUDE = Path("/usr/include/simavr")
STOP_PIN, STOP_ADC, STOP_UART, STOP_FULL, STOP_DONE, STOP_SAMPLE = 1, 2, 4, 8, 16, 32

CDEF = """
typedef struct rs_pin_event { uint64_t cycle; uint8_t port; uint8_t pin; uint8_t level;
                              uint8_t external; uint8_t driven; } rs_pin_event;
typedef struct rs_adc_event { uint64_t cycle; uint32_t kind; uint32_t src;
                              uint32_t delay; } rs_adc_event;
typedef struct rs_tx_byte { uint64_t cycle; uint32_t byte; } rs_tx_byte;
typedef struct rs_sample_event { uint64_t cycle; uint32_t mv; uint8_t channel;
                                 uint8_t served; } rs_sample_event;
typedef struct rs_sim rs_sim;
const char *rs_log(void);
void rs_log_clear(void);
rs_sim *rs_new(const char *elf_path, const char *mcu, uint32_t freq_hz, uint32_t vcc_mv,
               uint32_t avcc_mv, uint32_t aref_mv);
void rs_free(rs_sim *s);
void rs_buffer_bytes(rs_sim *s, uint64_t *out2);
int rs_watch_pin(rs_sim *s, int port, int pin, int stop);
int rs_pin_level(rs_sim *s, int port, int pin);
void rs_set_strict_level_int(rs_sim *s, int on);
unsigned rs_cycle_timer_count(rs_sim *s);
int rs_port_state(rs_sim *s, int port, uint8_t *out3);
void rs_set_pin(rs_sim *s, int port, int pin, int level);
void rs_set_adc_mv(rs_sim *s, int channel, uint32_t mv);
uint8_t rs_read_data(rs_sim *s, uint16_t addr);
void rs_set_stop_mask(rs_sim *s, unsigned mask);
uint64_t rs_cycle(rs_sim *s);
int rs_state(rs_sim *s);
unsigned rs_lost(rs_sim *s);
unsigned rs_run(rs_sim *s, uint64_t until);
void rs_set_sample_delay(rs_sim *s, uint32_t cycles);
uint64_t rs_samples(rs_sim *s);
void rs_sample_taken(rs_sim *s);
int rs_replay_load(rs_sim *s, const uint32_t *mv, const uint8_t *ch, uint64_t n_mv,
                   const uint64_t *cycle, const uint8_t *port, const uint8_t *pin,
                   const uint8_t *level, uint64_t n_pin);
uint64_t rs_replay_left(rs_sim *s);
unsigned rs_buffered(rs_sim *s);
unsigned rs_take_pins(rs_sim *s, rs_pin_event *out, unsigned max);
unsigned rs_take_adc(rs_sim *s, rs_adc_event *out, unsigned max);
unsigned rs_take_tx(rs_sim *s, rs_tx_byte *out, unsigned max);
unsigned rs_uart_send(rs_sim *s, const uint8_t *buf, unsigned n);
unsigned rs_uart_set_limit(rs_sim *s, unsigned n);
uint64_t rs_uart_dropped(rs_sim *s);
uint64_t rs_oc_glitches(rs_sim *s);
unsigned rs_uart_pending(rs_sim *s);
uint64_t rs_uart_fed(rs_sim *s);
uint64_t rs_uart_xoffs(rs_sim *s);
int rs_uart_xon(rs_sim *s);
void rs_serve(rs_sim *s, int channel);
int rs_sched_load(rs_sim *s, const uint64_t *lo, const uint64_t *hi, const uint32_t *mv,
                  uint64_t n, int refs);
void rs_sched_end(rs_sim *s, uint64_t end);
unsigned rs_take_samples(rs_sim *s, rs_sample_event *out, unsigned max);
unsigned rs_take_resets(rs_sim *s, uint64_t *out, unsigned max);
uint8_t rs_ddr_ever(rs_sim *s, int port);
void rs_eeprom_waits(rs_sim *s, uint64_t *out3);
int rs_eeprom(rs_sim *s, uint8_t *buf, uint16_t offset, uint32_t size, int write);
"""


def _source() -> str:
    return Path(__file__).with_name("shim.c").read_text(encoding="utf-8")


@lru_cache(maxsize=1)
def load_shim() -> tuple[Any, Any]:
    """``(ffi, lib)`` of the compiled shim, building it on first use."""
    import cffi

    if not (SIMAVR_INCLUDE / "sim_avr.h").is_file():
        raise ShimError("simavr headers not found in /usr/include/simavr; install them with: "
                        "sudo apt-get install libsimavr-dev simavr (or `make system-packages`)")
    src = _source()
    key = hashlib.sha256("\0".join([src, CDEF, cffi.__version__, sys.version,
                                    sysconfig.get_platform()]).encode()).hexdigest()[:16]
    modname = f"_reflexsim_simavr_{key}"
    out_dir = cache_dir() / "shim"
    suffix = sysconfig.get_config_var("EXT_SUFFIX") or ".so"
    so_path = out_dir / (modname + suffix)
    if not so_path.is_file():
        out_dir.mkdir(parents=True, exist_ok=True)
        ffi = cffi.FFI()
        ffi.cdef(CDEF)
        ffi.set_source(modname, src, include_dirs=[str(SIMAVR_INCLUDE)],
                       libraries=["simavr"], extra_compile_args=["-O2", "-std=gnu99"])
        with tempfile.TemporaryDirectory(dir=out_dir, prefix=".build-") as tmp:
            try:
                built = ffi.compile(tmpdir=tmp, verbose=False)
            except Exception as exc:  # distutils/setuptools raise a variety of errors
                raise ShimError(f"building the simavr shim failed: {exc}; it needs gcc, "
                                "python3-dev, libsimavr-dev and libffi-dev") from None
            os.replace(built, so_path) if Path(built).parent == Path(tmp) else \
                shutil.move(built, so_path)
    spec = importlib.util.spec_from_file_location(modname, so_path)
    if spec is None or spec.loader is None:  # pragma: no cover - importlib contract
        raise ShimError(f"cannot load {so_path}")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.ffi, mod.lib
