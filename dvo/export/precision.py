"""The arithmetic of an exported program (`dvo export --precision`), and where each kind runs.

* `fp32`: float32 throughout, both formats (`torch-export`, `onnx`).
* `bf16`: the encoder, the ConvLSTMs, the attention and the heads in bfloat16 (`torch.autocast`, traced into
  the program), the SE(3) maps and the pose composition in float32; `torch-export` only (ONNX Runtime's CPU
  provider has no bfloat16 convolution). It pays only on a CPU that multiplies bfloat16 natively
  (`AVX512_BF16` or `AMX_BF16`); elsewhere oneDNN emulates it, slower than float32 (a 256-channel 3x3
  convolution at 48x160: 3.6x slower on AVX-512 without BF16), so it is refused there.
* `int8`: ONNX Runtime's static quantisation, QDQ, int8 weights per output channel, uint8 activations whose
  ranges are calibrated on windows of the training split (`dvo.export.quantize`); `onnx` only.
"""

from __future__ import annotations

from enum import Enum
from pathlib import Path

from dvo.errors import ConfigError

CPUINFO = Path("/proc/cpuinfo")
BF16_FLAGS = ("avx512_bf16", "amx_bf16")  # /proc/cpuinfo flags of native bfloat16 arithmetic


class Precision(str, Enum):
    """The precisions of `dvo export --precision`."""

    FP32 = "fp32"
    BF16 = "bf16"
    INT8 = "int8"

    @property
    def formats(self) -> tuple[str, ...]:
        """The `dvo export --format` values it is written as."""
        return {Precision.FP32: ("torch-export", "onnx"), Precision.BF16: ("torch-export",),
                Precision.INT8: ("onnx",)}[self]


def cpu_flags() -> set[str]:
    """The instruction-set flags of this machine's CPU (`/proc/cpuinfo`; empty where there is none)."""
    if not CPUINFO.is_file():
        return set()
    for line in CPUINFO.read_text().splitlines():
        key, _, value = line.partition(":")
        if key.strip() == "flags":
            return set(value.split())
    return set()


def check_precision(precision: Precision, fmt: str) -> None:
    """Refuse a precision that the format cannot hold or this machine cannot run well.

    Raises:
        ConfigError: int8 as torch-export, bf16 as ONNX, bf16 on a CPU without native bfloat16 arithmetic.
    """
    if fmt not in precision.formats:
        raise ConfigError(f"--precision {precision.value} is written as --format {' or '.join(precision.formats)}, "
                          f"not {fmt}" + (" (ONNX Runtime's CPU provider has no bfloat16 convolution)"
                                          if precision is Precision.BF16 else ""))
    if precision is Precision.BF16 and not set(BF16_FLAGS) & cpu_flags():
        raise ConfigError(f"--precision bf16: this CPU has no native bfloat16 arithmetic (no {' or '.join(BF16_FLAGS)} "
                          "in /proc/cpuinfo), where it runs slower than fp32; use --precision int8 or fp32")
