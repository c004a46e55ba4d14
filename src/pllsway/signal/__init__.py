"""Signal processing: sinusoid extraction (eq. 5-10), AR noise (eq. 3-4), spectra, segmentation.

The bottom layer: it knows samples and frequencies, nothing of the PLL.
"""
