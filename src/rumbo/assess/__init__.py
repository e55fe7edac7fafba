"""Is a calibration good? Quality numbers, trust findings, uncertainty, coverage and the
directions a recording missed, graded by one table (:mod:`rumbo.assess.grading`)."""
