"""A module as rl_zoo3's code sees it once the plugin has replaced some of its names (``optuna``, ``yaml``)."""

from types import ModuleType
from typing import Any


class ModuleWith(ModuleType):
    """
    ``module`` itself but for ``attributes``: what the zoo reads through a module's name (``optuna.create_study``,
    ``yaml.safe_load``) changes for the zoo alone, and the module stays as it is for every other caller.

    :param module: The module to stand in for
    :param attributes: The names that differ, and their values
    """

    def __init__(self, module: ModuleType, **attributes: Any):
        super().__init__(module.__name__, module.__doc__)
        self._module = module
        self.__dict__.update(attributes)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._module, name)
