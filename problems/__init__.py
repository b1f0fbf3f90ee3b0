"""Problem plug-ins shipped with pcopt (installed as ``pcopt.problems``)."""
