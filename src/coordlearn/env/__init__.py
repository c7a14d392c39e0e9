"""The environment of Section III-A and V-A: the nine grid domains (:mod:`.domains`), the
compiled two-robot step with every open point of the rules (:mod:`.dynamics`) and the seeded
random stream every compiled loop draws from (:mod:`.rng`)."""
