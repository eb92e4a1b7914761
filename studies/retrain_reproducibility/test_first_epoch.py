"""The study's kernel sets: native is the plain environment, avx2 fresh_repro's limits, anything else is refused
by name (a typo must not run natively and be reported as another family)."""
import pytest

from studies.retrain_reproducibility.first_epoch import kernels


def test_the_kernel_sets_are_the_plain_environment_and_fresh_repros_limits():
    assert kernels("native") == {}
    assert kernels("avx2")["ATEN_CPU_CAPABILITY"] == "avx2"
    with pytest.raises(ValueError, match="--isa 'avx512'"):
        kernels("avx512")
