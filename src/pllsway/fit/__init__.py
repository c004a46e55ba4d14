"""Fitting one subject: trial measurement, lock, identification (eq. 17-26, nls), evaluation
(eq. 27-28), bootstrap intervals."""
