"""Build hook: the wheel ships the top-level plug-in and data folders inside the pcopt namespace.

Only for a regular wheel: an editable install imports them from the checkout (pcopt/_layout.py),
so that an edit to a file in problems/ or solvers/ takes effect without reinstalling.
"""
from hatchling.builders.hooks.plugin.interface import BuildHookInterface

SHIPPED_INSIDE_PCOPT = {"problems": "pcopt/problems", "solvers": "pcopt/solvers", "studies": "pcopt/studies"}


class CustomBuildHook(BuildHookInterface):
    def initialize(self, version, build_data):
        if version == "standard":
            build_data["force_include"].update(SHIPPED_INSIDE_PCOPT)
