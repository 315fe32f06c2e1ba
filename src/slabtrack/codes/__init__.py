"""Pure clause functions, one module per code: ``en16432`` (static-method reconstruction), ``ec2``
(Eurocode 2 SLS and fatigue), ``co2`` (emission functions).  Each docstring cites its equation."""
