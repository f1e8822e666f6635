"""The status bits (fieldahrs.status): one distinct power of two each, named alike by
fieldahrs.Status and, read from the headers' text, by the C kernel and the FMU."""
import pathlib
import re

import fieldahrs as fa
from fieldahrs import status

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _bits():
    return {k: v for k, v in vars(status).items() if k.isupper()}


def test_each_bit_is_a_distinct_power_of_two_and_the_enum_names_it():
    bits = _bits()
    assert len(bits) == 23 and len(set(bits.values())) == len(bits)
    assert all(v > 0 and v & (v - 1) == 0 for v in bits.values())
    assert {m.name: int(m) for m in fa.Status if m.name != "OK"} == bits


def test_the_c_kernel_and_the_fmu_name_the_same_bits():
    """The kernel's FA_* defines (INVALID_PARAMETERS, the FMU's own, is not one of them) and the
    FMU's description of its status output, "1=GYRO_INVALID; 2=...", list every bit."""
    kernel = (ROOT / "fmu_src/native/fieldahrs_kernel.h").read_text()
    defines = {m.group(1): int(m.group(2)) for m in re.finditer(r"#define FA_(\w+) (\d+)\b", kernel)}
    model = (ROOT / "fmu_src/AttitudeEstimatorNative/model.h").read_text()
    line = next(ln for ln in model.splitlines() if ln.lstrip().startswith("X(status,"))
    described = {m.group(2): int(m.group(1)) for m in re.finditer(r"(\d+)=([A-Z_]+)", line)}
    bits = _bits()
    assert described == bits
    for name, v in bits.items():
        if name != "INVALID_PARAMETERS":
            assert defines.get(name) == v, f"FA_{name} is {defines.get(name)}, fieldahrs.status.{name} {v}"
