"""Cohort studies: Table I, synthetic cohorts, stimulus design, cohort statistics."""
