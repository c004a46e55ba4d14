"""The capture-range map against eq. 16, and the paper's claims A-D."""

import numpy as np

from pllsway import PLLModel
from pllsway.model.capture import capture_map, check_claims


def test_capture_map_follows_eq16():
    m = PLLModel(tau_d_s=0.2, f_q_hz=0.6, A_q_mm=0.5, phi_q_rad=0.0, tau_f_s=0.5, A_f=4.0,
                 g=(1.0, 0.0, 0.0))
    F, A = np.linspace(0.2, 1.0, 41), np.linspace(0.25, 2.0, 8)
    cmap = capture_map(m, F, A)
    lam = 2 * 2 * np.pi * (F[None, :] - 0.6) / (A[:, None] * 4.0)
    assert cmap.locked[np.abs(lam) < 0.5].all()          # well inside eq. 16: locks
    assert not cmap.locked[np.abs(lam) > 1.5].any()      # well outside: does not
    # the edge of the locked region lies within a few grid cells of eq. 16's
    cell = F[1] - F[0]
    for i, a in enumerate(A):
        fl = F[cmap.locked[i]]
        half = a * 4.0 / (4 * np.pi)
        assert abs(fl.max() - (0.6 + half)) <= 3 * cell or fl.max() >= F[-1] - cell
    claims = {c["claim"]: c["passed"] for c in check_claims(cmap)}
    assert claims == {"A": True, "B": True, "C": True, "D": True}
