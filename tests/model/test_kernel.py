"""The compiled PLL kernel against a plain Python loop: Newton steps, rotation, batch blocks."""

import numpy as np
import pytest

from pllsway import PLLModel

FS = 100.0


# Large loop gains and inputs make the phase step exceed 0.25 rad (the kernel's libm branch)
# and the Newton correction exceed 1e-3 rad (its long series); small ones stay on the short
# paths. tau_d values that are not whole samples exercise the interpolating delay.
KERNEL_CASES = [
    PLLModel(tau_d_s=0.2, f_q_hz=0.6, A_q_mm=1.0, phi_q_rad=0.3, tau_f_s=3.0, A_f=4.0,
             g=(0.5, 0.1, 0.2)),
    PLLModel(tau_d_s=0.137, f_q_hz=0.9, A_q_mm=0.4, phi_q_rad=-2.0, tau_f_s=0.05, A_f=40.0,
             g=(1.5, -0.2, 0.3)),
    PLLModel(tau_d_s=0.0, f_q_hz=0.3, A_q_mm=0.2, phi_q_rad=3.0, tau_f_s=0.2, A_f=8.0,
             g=(0.0, 0.0, 0.0)),
]


@pytest.mark.parametrize("model", KERNEL_CASES)
def test_compiled_loop_equals_a_plain_python_loop(model):
    from reference import plain_pll

    n = 4000
    u = 1.5 * np.sin(2 * np.pi * 0.7 * np.arange(n) / FS) + 0.3 * np.sin(
        2 * np.pi * 1.9 * np.arange(n) / FS)
    phase, x_p, cop = plain_pll(model, u.tolist(), FS)
    r = model.simulate(u, FS)
    # the reference solves each implicit step to rounding with libm cosines; the kernel stops
    # its Newton steps at ~1e-12 rad and rotates (cos, sin) between libm resyncs. Measured
    # differences stay below 5e-12 rad over these 4000 steps; 1e-10 leaves a margin for
    # other compilers' rounding, and a kernel that stopped after one Newton step or lost the
    # rotation's accuracy fails it (1e-8 to 1e-5 rad with these gains)
    np.testing.assert_allclose(r.phase, phase, rtol=0, atol=1e-10)
    np.testing.assert_allclose(r.x_p, x_p, rtol=0, atol=1e-10)
    np.testing.assert_allclose(r.cop, cop, rtol=0, atol=1e-9)


def test_oscillator_output_is_the_cosine_of_its_phase():
    # 60000 samples with steps up to ~1 rad: x_p is carried by rotation between libm
    # resyncs, so it must stay cos(phase) to within the rounding of the phase itself
    # (phase ~ 1e4 rad: ulp 2e-12)
    model = KERNEL_CASES[1]
    u = 4.0 * np.sin(2 * np.pi * 1.1 * np.arange(60000) / FS)
    r = model.simulate(u, FS)
    assert np.max(np.abs(np.diff(r.phase))) > 0.25  # the libm branch was taken
    np.testing.assert_allclose(r.x_p, np.cos(r.phase), rtol=0, atol=1e-11)


def test_batch_equals_single_runs_sample_for_sample():
    from pllsway.model.pll import simulate_batch

    rng = np.random.default_rng(5)
    cases = 300  # more than one block per thread
    n = 1500
    f = rng.uniform(0.3, 1.2, (cases, 1))
    A = rng.uniform(0.2, 4.0, (cases, 1))
    U = A * np.sin(2 * np.pi * f * np.arange(n) / FS)
    models = [KERNEL_CASES[i % 3] for i in range(cases)]
    r = simulate_batch(models, U, FS)
    for b in (0, 1, 2, 150, 299):
        single = models[b].simulate(U[b], FS)
        for name in ("u_delayed", "x_d", "x_f", "omega", "phase", "x_p", "x_F", "x_A", "a",
                     "cop"):
            # the same arithmetic in the same order in both layouts: equal to the last bit
            np.testing.assert_array_equal(getattr(r, name)[b], getattr(single, name),
                                          err_msg=f"row {b}, {name}")


NO_CACHE_FOLDER = '''
import numba.core.caching as caching

def refuse(self):  # every folder numba could cache in is unwritable
    raise PermissionError(13, "Permission denied", self.get_cache_path())

caching._CacheLocator.ensure_cache_path = refuse
import numpy as np
from pllsway.model import _kernel
from pllsway.model.pll import PLLModel

m = PLLModel(tau_d_s=0.2, f_q_hz=0.6, A_q_mm=0.5, phi_q_rad=0.0, tau_f_s=0.3, A_f=6.0,
             g=(1.0, 0.0, 0.0))
cop = m.simulate(np.sin(2 * np.pi * 0.5 * np.arange(1000) / 100.0), 100.0).cop
from pllsway.signal.sinusoids import extract_sinusoid  # the other compiled loop

s = extract_sinusoid(cop, 100.0, band=(0.25, 1.2))
print(_kernel.CACHE, cop.tobytes().hex(), np.array([s.freq, s.rho]).tobytes().hex())
'''


@pytest.mark.slow  # 7-8 s: make test is near its 5 minutes
def test_the_kernel_compiles_without_a_writable_cache_folder():
    """A read-only install with an unwritable HOME made numba raise at import ("cannot
    cache function: no locator available"), so every fit failed; the compiled loops (the
    simulation and the extraction's peak) now compile in the process, uncached, and give
    the cached loops' bits."""
    import subprocess
    import sys

    import numpy as np

    from pllsway.model.pll import PLLModel
    from pllsway.signal.sinusoids import extract_sinusoid

    r = subprocess.run([sys.executable, "-c", NO_CACHE_FOLDER], capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    cached, bits, peak = r.stdout.split()
    m = PLLModel(tau_d_s=0.2, f_q_hz=0.6, A_q_mm=0.5, phi_q_rad=0.0, tau_f_s=0.3, A_f=6.0,
                 g=(1.0, 0.0, 0.0))
    here = m.simulate(np.sin(2 * np.pi * 0.5 * np.arange(1000) / 100.0), 100.0).cop
    assert cached == "False" and bits == here.tobytes().hex()
    s = extract_sinusoid(here, 100.0, band=(0.25, 1.2))
    assert peak == np.array([s.freq, s.rho]).tobytes().hex()
