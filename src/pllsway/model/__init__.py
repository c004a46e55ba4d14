"""The PLL model (eq. 1-16, Fig. 2 and 4): simulation, closed-form steady state, capture maps."""
