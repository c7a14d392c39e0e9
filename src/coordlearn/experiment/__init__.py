"""The experiment of Section V: the protocol of runs and seeds (:mod:`.protocol`), the table
measures (:mod:`.metrics`), the result files (:mod:`.reporting`), the readings of the open
points (:mod:`.readings`) and the identification study on the baselines (:mod:`.identify`)."""
