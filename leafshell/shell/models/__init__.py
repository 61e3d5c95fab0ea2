"""Shell discretisations, selectable by name: naghdi, koiter, fvk, and koiter-hhj (koiter
with HHJ bending and the blended Regge membrane: leafshell.shell.models.hhj)."""

from functools import partial

from leafshell.shell.models.fvk import FvKModel
from leafshell.shell.models.koiter import KoiterModel
from leafshell.shell.models.naghdi import NaghdiModel

MODELS = {"naghdi": NaghdiModel, "koiter": KoiterModel, "fvk": FvKModel,
          "koiter-hhj": partial(KoiterModel, bending="hhj", membrane="blend")}
#: the model names, the one list that the command line, the options and the verification use
MODEL_NAMES = tuple(MODELS)


def get_model(name: str):
    """The model class (or class with preset options) called ``name``.

    Args:
        name: one of :data:`MODEL_NAMES`.

    Returns:
        A callable taking the model's options as keywords and returning a model instance.

    Raises:
        ValueError: an unknown name (the message lists the choices).
    """
    try:
        return MODELS[name]
    except KeyError:
        raise ValueError(f"unknown model {name!r}; choose one of {', '.join(MODELS)}") from None
