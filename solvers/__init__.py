"""Driver plug-ins shipped with pcopt (installed as ``pcopt.solvers``)."""
