"""Shell discretisations, selectable by name: naghdi, koiter, fvk."""

from leafshell.shell.models.fvk import FvKModel
from leafshell.shell.models.koiter import KoiterModel
from leafshell.shell.models.naghdi import NaghdiModel

MODELS = {"naghdi": NaghdiModel, "koiter": KoiterModel, "fvk": FvKModel}


def get_model(name: str):
    """The model class called ``name``; ValueError listing the choices otherwise."""
    try:
        return MODELS[name]
    except KeyError:
        raise ValueError(f"unknown model {name!r}; choose one of {', '.join(MODELS)}") from None
