"""Vehicle–track dynamics (paper §3, §5.2): the bogie models (:mod:`~slabtrack.dynamics.vehicle`), random
irregularities (:mod:`~slabtrack.dynamics.irregularity`), the coupled modal simulation
(:mod:`~slabtrack.dynamics.interaction` with its compiled :mod:`~slabtrack.dynamics.kernels`), one passage
as a pure function (:mod:`~slabtrack.dynamics.passage`) and the contact-force study of Fig. 8 and
Tables 6–7 (:mod:`~slabtrack.dynamics.contact_study`)."""
